// Conversions between nanobind arrays and the kernels' views, for the binding files
// (bind_*.cpp). Arrays arrive as numpy arrays of any strides; they are read through their
// strides, never copied. Outputs are allocated here as numpy arrays.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <array>
#include <cstring>
#include <string>

#include "view.hpp"

namespace armangle {

namespace nb = nanobind;

// A numpy array of T with N axes, any strides (device: CPU).
template <class T, int N>
using NpIn = nb::ndarray<const T, nb::numpy, nb::ndim<N>, nb::device::cpu>;
template <class T, int N>
using NpOut = nb::ndarray<T, nb::numpy, nb::ndim<N>, nb::device::cpu>;

// The View of a numpy input or output array (any strides), its scalar type and axis count
// deduced from the array's type.
template <class T, class Fw, class Dev, nb::ssize_t... S>
View<T, static_cast<int>(sizeof...(S))> view(const nb::ndarray<T, Fw, nb::shape<S...>, Dev>& a) {
    constexpr int N = static_cast<int>(sizeof...(S));
    idx ext[N], str[N];
    for (int k = 0; k < N; ++k) {
        ext[k] = static_cast<idx>(a.shape(k));
        str[k] = static_cast<idx>(a.stride(k));
    }
    return View<T, N>(a.data(), ext, str);
}

// A new zero-filled C-contiguous numpy array of the given shape; its view through `out`.
template <class T, int N>
NpOut<T, N> new_array(const std::array<idx, N>& ext, View<T, N>* out) {
    idx n = 1;
    for (idx e : ext) n *= e;
    T* data = new T[static_cast<std::size_t>(n > 0 ? n : 1)];
    std::memset(data, 0, sizeof(T) * static_cast<std::size_t>(n > 0 ? n : 1));
    nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
    size_t shape[N];
    for (int k = 0; k < N; ++k) shape[k] = static_cast<size_t>(ext[k]);
    if (out) *out = View<T, N>(data, ext);
    return NpOut<T, N>(data, N, shape, owner);
}

}  // namespace armangle
