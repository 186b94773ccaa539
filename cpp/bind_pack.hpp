// Shape checks and packed-constant arrays for the bindings of the packed and nearest kernels.
//
//   void check_shape(a, {e0, e1, ...}, "fn", "name")   need_shape; -1 leaves an extent free
//   struct PackRef { const double* data; }            a pack array's entries, contiguous
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind.hpp"
#include "bind_args.hpp"

namespace armangle {

// need_shape (bind_args.hpp) with the extents as a braced list: check_shape(a, {n, 8}, ...).
template <class A, std::size_t N>
void check_shape(const A& a, const idx (&ext)[N], const char* fn, const char* name) {
    std::array<idx, N> e;
    for (std::size_t k = 0; k < N; ++k) e[k] = ext[k];
    need_shape(a, e, fn, name);
}

// The entries of a 1-D float64 pack as one contiguous array (the array's own memory, or a
// copy where it is strided); at least `need` entries, else ValueError.
struct PackRef {
    const double* data = nullptr;
    std::vector<double> copy;
    PackRef(const NpIn<double, 1>& a, idx need, const char* fn) {
        const idx n = static_cast<idx>(a.shape(0));
        if (n < need)
            throw std::invalid_argument(std::string(fn) + ": pack must have at least " + std::to_string(need) +
                                        " entries, got " + std::to_string(n));
        if (a.stride(0) == 1 || n <= 1) {
            data = a.data();
        } else {
            copy.resize(static_cast<std::size_t>(n));
            for (idx i = 0; i < n; ++i) copy[static_cast<std::size_t>(i)] = a.data()[i * a.stride(0)];
            data = copy.data();
        }
    }
};

}  // namespace armangle
