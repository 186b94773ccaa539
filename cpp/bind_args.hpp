// Argument checks shared by the binding files: shapes (ValueError naming the argument)
// and the arm's PlaneArgs from the fields of the Python named tuple.
//
//   View<T, N> view(a)                               any NpIn / NpOut array
//   void need_shape(a, {e0, e1, ...}, "fn", "name")   -1 leaves an extent free
//   void bad_arg("fn", "message")                     throws ValueError "fn: message"
//   NpIn<T, N> array_arg<T, N>(h, {e0, ...}, "fn", "name", "dtype", convert)
//                                                    an input array of one dtype and shape
//   plane::PlaneArgs plane_args_of(dh0_inv, tool_inv, use_dh0, use_tool, geom, cos_alpha,
//                                  sin_alpha, orth_tol, reach_tol, "fn")
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "bind.hpp"
#include "plane.hpp"

namespace armangle {

template <class A, std::size_t N>
void need_shape(const A& a, const std::array<idx, N>& ext, const char* fn, const char* name) {
    bool ok = a.ndim() == N;
    for (std::size_t k = 0; ok && k < N; ++k)
        if (ext[k] >= 0 && static_cast<idx>(a.shape(k)) != ext[k]) ok = false;
    if (ok) return;
    std::string want = "(", got = "(";
    for (std::size_t k = 0; k < N; ++k) {
        want += (ext[k] >= 0 ? std::to_string(ext[k]) : std::string("n")) + (k + 1 < N ? ", " : "");
    }
    for (std::size_t k = 0; k < a.ndim(); ++k)
        got += std::to_string(a.shape(k)) + (k + 1 < a.ndim() ? ", " : "");
    if (N == 1) want += ",";
    if (a.ndim() == 1) got += ",";
    throw std::invalid_argument(std::string(fn) + ": " + name + " must have shape " + want + "), got " + got +
                                ")");
}

[[noreturn]] inline void bad_arg(const std::string& fn, const std::string& msg) {
    throw std::invalid_argument(fn + ": " + msg);
}

// An input array (a field of a tuple argument): T with N axes and the given extents (-1: any);
// converted from another dtype or layout only with `convert`.
template <class T, std::size_t N>
NpIn<T, N> array_arg(nb::handle h, const std::array<idx, N>& ext, const char* fn, const char* name,
                     const char* dtype, bool convert) {
    NpIn<T, N> a;
    if (!nb::try_cast(h, a, convert))
        bad_arg(fn, std::string(name) + " must be a " + dtype + " array of " + std::to_string(N) + " axes");
    need_shape(a, ext, fn, name);
    return a;
}

inline plane::PlaneArgs plane_args_of(const NpIn<double, 2>& dh0_inv, const NpIn<double, 2>& tool_inv,
                                      bool use_dh0, bool use_tool, const NpIn<double, 1>& geom,
                                      const NpIn<double, 1>& cos_alpha, const NpIn<double, 1>& sin_alpha,
                                      double orth_tol, double reach_tol, const char* fn) {
    need_shape(dh0_inv, std::array<idx, 2>{4, 4}, fn, "dh0_inv");
    need_shape(tool_inv, std::array<idx, 2>{4, 4}, fn, "tool_inv");
    need_shape(geom, std::array<idx, 1>{6}, fn, "geom");
    need_shape(cos_alpha, std::array<idx, 1>{7}, fn, "cos_alpha");
    need_shape(sin_alpha, std::array<idx, 1>{7}, fn, "sin_alpha");
    plane::PlaneArgs a;
    a.dh0_inv = view(dh0_inv);
    a.tool_inv = view(tool_inv);
    a.use_dh0 = use_dh0;
    a.use_tool = use_tool;
    a.geom = view(geom);
    a.cos_alpha = view(cos_alpha);
    a.sin_alpha = view(sin_alpha);
    a.orth_tol = orth_tol;
    a.reach_tol = reach_tol;
    return a;
}

}  // namespace armangle
