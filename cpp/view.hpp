// Strided array views for the kernels: the C++ counterpart of the numpy arrays the
// kernels read and write. A View<T, N> is a pointer with N extents and N strides (in
// elements, not bytes); it owns nothing. v(i, j) is an element, v[i] the (N-1)-view of row i,
// as `a[i, j]` and `a[i]` of a numpy array, so that a kernel reads like its formula.
// Buffers (Buf<T, N>) own their memory; Small<T, N...> is a fixed-size stack array.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace armangle {

using idx = std::int64_t;

template <class T, int N>
struct View {
    static_assert(N >= 1, "a View has at least one axis");
    T* data = nullptr;
    idx shape[N] = {};
    idx stride[N] = {};

    View() = default;
    // C-contiguous view of `data` with the given extents.
    View(T* d, const std::array<idx, N>& ext) : data(d) {
        idx s = 1;
        for (int k = N - 1; k >= 0; --k) {
            shape[k] = ext[k];
            stride[k] = s;
            s *= ext[k];
        }
    }
    View(T* d, const idx* ext, const idx* str) : data(d) {
        for (int k = 0; k < N; ++k) {
            shape[k] = ext[k];
            stride[k] = str[k];
        }
    }

    template <class... I>
    T& operator()(I... i) const {
        static_assert(sizeof...(I) == N, "one index per axis");
        return data[offset(std::make_integer_sequence<int, N>{}, static_cast<idx>(i)...)];
    }

    // Row i: a view of one axis fewer (for N == 1 use v(i)).
    auto operator[](idx i) const {
        static_assert(N >= 2, "operator[] of a 1-D view: use v(i)");
        View<T, N - 1> r;
        r.data = data + i * stride[0];
        for (int k = 1; k < N; ++k) {
            r.shape[k - 1] = shape[k];
            r.stride[k - 1] = stride[k];
        }
        return r;
    }

    // Rows first..stop-1 (of axis 0) as a view of their own, as `a[first:stop]`.
    View rows(idx first, idx stop) const {
        View r = *this;
        r.data = data + first * stride[0];
        r.shape[0] = stop - first;
        return r;
    }

    idx size() const {
        idx n = 1;
        for (int k = 0; k < N; ++k) n *= shape[k];
        return n;
    }
    bool contiguous() const {
        idx s = 1;
        for (int k = N - 1; k >= 0; --k) {
            if (shape[k] != 1 && stride[k] != s) return false;
            s *= shape[k];
        }
        return true;
    }
    // Every element set to v.
    void fill(T v) const { fill_rec<0>(data, v); }
    // Every element copied from o (same shape).
    template <class U>
    void assign(const View<U, N>& o) const { copy_rec<0, U>(data, o.data, o); }
    operator View<const T, N>() const { return View<const T, N>(data, shape, stride); }

private:
    // The element offset as one unrolled sum (a loop over the axes measured 20% slower).
    template <int... K, class... I>
    idx offset(std::integer_sequence<int, K...>, I... i) const {
        return ((i * stride[K]) + ...);
    }
    template <int K>
    void fill_rec(T* p, T v) const {
        for (idx i = 0; i < shape[K]; ++i) {
            if constexpr (K == N - 1) p[i * stride[K]] = v;
            else fill_rec<K + 1>(p + i * stride[K], v);
        }
    }
    template <int K, class U>
    void copy_rec(T* p, const U* q, const View<U, N>& o) const {
        for (idx i = 0; i < shape[K]; ++i) {
            if constexpr (K == N - 1) p[i * stride[K]] = q[i * o.stride[K]];
            else copy_rec<K + 1, U>(p + i * stride[K], q + i * o.stride[K], o);
        }
    }
};

// An owning, zero-initialised C-contiguous buffer with a view of it.
template <class T, int N>
struct Buf {
    std::vector<T> mem;
    View<T, N> v;
    Buf() = default;
    explicit Buf(const std::array<idx, N>& ext) {
        idx n = 1;
        for (idx e : ext) n *= e;
        mem.assign(static_cast<std::size_t>(n), T());
        v = View<T, N>(mem.data(), ext);
    }
    View<T, N> view() { return v; }
};

// A fixed-size C-contiguous stack array, e.g. Small<double, 3, 3> m; m.view()(i, j).
template <class T, idx... E>
struct Small {
    static constexpr int N = sizeof...(E);
    std::array<T, (E * ...)> mem{};
    View<T, N> view() { return View<T, N>(mem.data(), std::array<idx, N>{E...}); }
};

}  // namespace armangle
