// Bindings of the exact feasible sets (cpp/sweep.hpp) into armangle._core: the sweep from
// poses (feasible_range, feasible_sets) or from stored arm planes (sweep_range), the per-pose
// output arrays (feasible_arrays) and the sweep's constants (the intervals of a
// FeasibleArrays alone: feasible_intervals, bind_singular.cpp). The arm's PlaneArgs, a LimitArgs
// and a FeasibleArrays arrive as the Python named tuples (read field by field; the arrays
// through their strides, never copied); outputs are written in place or allocated here.
// The batch entries split their poses over `threads` threads (cpp/parallel.hpp; 0: the
// default), at least parallel::MIN_POSES_PER_THREAD each, with the GIL released.
#include <nanobind/stl/string.h>

#include <Python.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "bind.hpp"
#include "bind_args.hpp"
#include "parallel.hpp"
#include "sweep.hpp"

namespace armangle {

namespace {

using I8 = std::int8_t;
using I64 = std::int64_t;
using parallel::MIN_POSES_PER_THREAD;

[[noreturn]] void bad(const std::string& fn, const std::string& msg) { bad_arg(fn, msg); }

// A tuple argument (a named tuple) with exactly `size` fields.
nb::tuple fields_of(nb::handle h, std::size_t size, const char* fn, const char* name, const char* type) {
    if (!PyTuple_Check(h.ptr()) || static_cast<std::size_t>(PyTuple_GET_SIZE(h.ptr())) != size)
        bad(fn, std::string(name) + " must be a " + type + " (" + std::to_string(size) + " fields)");
    return nb::borrow<nb::tuple>(h);
}

double float_of(nb::handle h, const char* fn, const char* name) {
    const double v = PyFloat_AsDouble(h.ptr());
    if (v == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        bad(fn, std::string(name) + " must be a number");
    }
    return v;
}

bool bool_of(nb::handle h, const char* fn, const char* name) {
    const int v = PyObject_IsTrue(h.ptr());
    if (v < 0) {
        PyErr_Clear();
        bad(fn, std::string(name) + " must be a truth value");
    }
    return v != 0;
}

// A float64 input field of N axes with the given extents (-1: any).
template <std::size_t N>
NpIn<double, N> in_field(nb::handle h, const std::array<idx, N>& ext, const char* fn, const char* name) {
    return array_arg<double, N>(h, ext, fn, name, "float64", true);
}

// An output field: a writable array of T with N axes, the given extents (-1: any), not converted.
template <class T, int N>
NpOut<T, N> out_field(nb::handle h, const std::array<idx, N>& ext, const char* fn, const char* name,
                      const char* dtype) {
    NpOut<T, N> a;
    if (!nb::try_cast(h, a, false))
        bad(fn, std::string(name) + " must be a writable " + dtype + " array of " + std::to_string(N) + " axes");
    need_shape(a, ext, fn, name);
    return a;
}

// A LimitArgs named tuple and the arrays its views read (kept alive while they are used).
struct Limits {
    NpIn<double, 1> start, width, margin, cos_margin;
    NpIn<double, 2> cos_end, sin_end, split_start, split_width, mid_bounds;
    sweep::LimitArgs args;
};

Limits limits_of(nb::handle h, const char* fn) {
    const nb::tuple t = fields_of(h, 13, fn, "lim", "LimitArgs");
    Limits l;
    l.start = in_field<1>(t[0], {6}, fn, "lim.start");
    l.width = in_field<1>(t[1], {6}, fn, "lim.width");
    l.cos_end = in_field<2>(t[2], {6, 2}, fn, "lim.cos_end");
    l.sin_end = in_field<2>(t[3], {6, 2}, fn, "lim.sin_end");
    l.margin = in_field<1>(t[7], {6}, fn, "lim.margin");
    l.cos_margin = in_field<1>(t[8], {6}, fn, "lim.cos_margin");
    l.split_start = in_field<2>(t[10], {2, 2}, fn, "lim.split_start");
    l.split_width = in_field<2>(t[11], {2, 2}, fn, "lim.split_width");
    l.mid_bounds = in_field<2>(t[12], {6, 4}, fn, "lim.mid_bounds");
    sweep::LimitArgs& a = l.args;
    a.start = view(l.start);
    a.width = view(l.width);
    a.cos_end = view(l.cos_end);
    a.sin_end = view(l.sin_end);
    a.plain = bool_of(t[4], fn, "lim.plain");
    a.start4 = float_of(t[5], fn, "lim.start4");
    a.width4 = float_of(t[6], fn, "lim.width4");
    a.margin = view(l.margin);
    a.cos_margin = view(l.cos_margin);
    a.margin4 = float_of(t[9], fn, "lim.margin4");
    a.split_start = view(l.split_start);
    a.split_width = view(l.split_width);
    a.mid_bounds = view(l.mid_bounds);
    return l;
}

// A PlaneArgs named tuple and the arrays its views read.
struct Plane {
    NpIn<double, 2> dh0_inv, tool_inv;
    NpIn<double, 1> geom, cos_alpha, sin_alpha;
    plane::PlaneArgs args;
};

Plane plane_of(nb::handle h, const char* fn) {
    const nb::tuple t = fields_of(h, 9, fn, "args", "PlaneArgs");
    Plane p;
    p.dh0_inv = in_field<2>(t[0], {4, 4}, fn, "args.dh0_inv");
    p.tool_inv = in_field<2>(t[1], {4, 4}, fn, "args.tool_inv");
    p.geom = in_field<1>(t[4], {6}, fn, "args.geom");
    p.cos_alpha = in_field<1>(t[5], {7}, fn, "args.cos_alpha");
    p.sin_alpha = in_field<1>(t[6], {7}, fn, "args.sin_alpha");
    p.args = plane_args_of(p.dh0_inv, p.tool_inv, bool_of(t[2], fn, "args.use_dh0"), bool_of(t[3], fn, "args.use_tool"),
                           p.geom, p.cos_alpha, p.sin_alpha, float_of(t[7], fn, "args.orth_tol"),
                           float_of(t[8], fn, "args.reach_tol"), fn);
    return p;
}

// A FeasibleArrays named tuple (or plain tuple of its 12 arrays) of n rows, written in place.
struct Outs {
    NpOut<I8, 1> status;
    NpOut<double, 4> roots;
    NpOut<I64, 4> bits;
    NpOut<double, 3> singular;
    NpOut<I8, 3> degenerate;
    NpOut<bool, 2> theta4_ok;
    NpOut<I8, 3> order;
    NpOut<I64, 2> starts, ends, count;
    NpOut<double, 3> points;
    NpOut<I64, 4> point_joints;
    sweep::FeasibleArrays arrays;
};

Outs outs_of(nb::handle h, const char* fn) {
    const nb::tuple t = fields_of(h, 12, fn, "out", "FeasibleArrays");
    Outs o;
    o.status = out_field<I8, 1>(t[0], {-1}, fn, "out.status", "int8");
    const idx n = static_cast<idx>(o.status.shape(0));
    o.roots = out_field<double, 4>(t[1], {n, 2, 6, 8}, fn, "out.roots", "float64");
    o.bits = out_field<I64, 4>(t[2], {n, 2, 2, 6}, fn, "out.bits", "int64");
    o.singular = out_field<double, 3>(t[3], {n, 2, 4}, fn, "out.singular", "float64");
    o.degenerate = out_field<I8, 3>(t[4], {n, 2, 2}, fn, "out.degenerate", "int8");
    o.theta4_ok = out_field<bool, 2>(t[5], {n, 8}, fn, "out.theta4_ok", "bool");
    o.order = out_field<I8, 3>(t[6], {n, 2, 48}, fn, "out.order", "int8");
    o.starts = out_field<I64, 2>(t[7], {n, 8}, fn, "out.starts", "int64");
    o.ends = out_field<I64, 2>(t[8], {n, 8}, fn, "out.ends", "int64");
    o.count = out_field<I64, 2>(t[9], {n, 8}, fn, "out.count", "int64");
    o.points = out_field<double, 3>(t[10], {n, 8, 4}, fn, "out.points", "float64");
    o.point_joints = out_field<I64, 4>(t[11], {n, 8, 4, 2}, fn, "out.point_joints", "int64");
    sweep::FeasibleArrays& a = o.arrays;
    a.status = view(o.status);
    a.roots = view(o.roots);
    a.bits = view(o.bits);
    a.singular = view(o.singular);
    a.degenerate = view(o.degenerate);
    a.theta4_ok = view(o.theta4_ok);
    a.order = view(o.order);
    a.starts = view(o.starts);
    a.ends = view(o.ends);
    a.count = view(o.count);
    a.points = view(o.points);
    a.point_joints = view(o.point_joints);
    return o;
}

// New arrays for n poses (zeros; point_joints must start as zeros) and their views.
nb::tuple new_arrays(idx n, sweep::FeasibleArrays& a) {
    return nb::make_tuple(new_array<I8, 1>({n}, &a.status), new_array<double, 4>({n, 2, 6, 8}, &a.roots),
                          new_array<I64, 4>({n, 2, 2, 6}, &a.bits), new_array<double, 3>({n, 2, 4}, &a.singular),
                          new_array<I8, 3>({n, 2, 2}, &a.degenerate), new_array<bool, 2>({n, 8}, &a.theta4_ok),
                          new_array<I8, 3>({n, 2, 48}, &a.order), new_array<I64, 2>({n, 8}, &a.starts),
                          new_array<I64, 2>({n, 8}, &a.ends), new_array<I64, 2>({n, 8}, &a.count),
                          new_array<double, 3>({n, 8, 4}, &a.points),
                          new_array<I64, 4>({n, 8, 4, 2}, &a.point_joints));
}

void need_range(idx first, idx stop, idx n, const char* fn) {
    if (first < 0 || first > n) bad(fn, "first must be in [0, n], got " + std::to_string(first));
    if (stop < first || stop > n)
        bad(fn, "stop must be in [first, n] (n = " + std::to_string(n) + "), got " + std::to_string(stop));
}

// The intervals of the arrays a: (intervals (n, 8, K, 2), binding (n, 8, K, 2), count (n, 8)),
// K the largest merged count (at least 1): views of arrays as wide as the largest count
// before merging, as the compiled kernel returned them.
nb::tuple intervals_of(const sweep::FeasibleArrays& a, int threads) {
    const idx n = a.count.shape[0];
    const idx kmax = bounds::intervals_width(a);
    View<double, 4> ivv;
    View<I64, 4> bv;
    View<I64, 2> cv;
    nb::object intervals = nb::cast(new_array<double, 4>({n, 8, kmax, 2}, &ivv));
    nb::object binding = nb::cast(new_array<I64, 4>({n, 8, kmax, 2}, &bv));
    nb::object merged = nb::cast(new_array<I64, 2>({n, 8}, &cv));
    std::atomic<idx> kept{1};
    {
        nb::gil_scoped_release release;
        parallel::parallel_for(n, threads, 4 * MIN_POSES_PER_THREAD, [&](idx lo, idx hi) {
            const idx k = bounds::feasible_intervals_range(a, ivv, bv, cv, lo, hi);
            idx seen = kept.load();
            while (k > seen && !kept.compare_exchange_weak(seen, k)) {
            }
        });
    }
    if (kept.load() != kmax) {
        const nb::object all = nb::steal(PySlice_New(nullptr, nullptr, nullptr));
        const nb::object head = nb::steal(PySlice_New(nullptr, nb::int_(kept.load()).ptr(), nullptr));
        const nb::tuple cut = nb::make_tuple(all, all, head);
        intervals = intervals[cut];
        binding = binding[cut];
    }
    return nb::make_tuple(intervals, binding, merged);
}

}  // namespace

void register_feasible(nb::module_& m) {
    m.def(
        "sweep_constants",
        []() {
            nb::dict d;
            d["MIDPOINT_TOL"] = sweep::MIDPOINT_TOL;
            d["TANGENT_TOL"] = sweep::TANGENT_TOL;
            return d;
        },
        "The sweep's tolerances (armangle.kernels.sweep): MIDPOINT_TOL, TANGENT_TOL.");
    m.def(
        "feasible_arrays",
        [](idx n) {
            if (n < 0) bad("feasible_arrays", "n must be at least 0, got " + std::to_string(n));
            sweep::FeasibleArrays a;
            return new_arrays(n, a);
        },
        nb::arg("n"),
        "The 12 arrays of a FeasibleArrays for n poses (status, roots, bits, singular, degenerate, "
        "theta4_ok, order, starts, ends, count, points, point_joints), zero-filled.");
    m.def(
        "feasible_range",
        [](NpIn<double, 3> pose, nb::handle args, nb::handle lim, nb::handle out, idx first, idx stop,
           long long threads) {
            const char* fn = "feasible_range";
            const int nt = parallel::thread_count(threads, fn);
            need_shape(pose, std::array<idx, 3>{-1, 4, 4}, fn, "pose");
            const Plane p = plane_of(args, fn);
            const Limits l = limits_of(lim, fn);
            const Outs o = outs_of(out, fn);
            const idx n = static_cast<idx>(pose.shape(0));
            if (o.arrays.status.shape[0] != n) bad(fn, "out must have as many rows as pose");
            need_range(first, stop, n, fn);
            const auto pv = view(pose);
            nb::gil_scoped_release release;
            parallel::parallel_for(stop - first, nt, MIN_POSES_PER_THREAD, [&](idx a, idx b) {
                sweep::feasible_range(pv, p.args, l.args, o.arrays, first + a, first + b);
            });
        },
        nb::arg("pose"), nb::arg("args"), nb::arg("lim"), nb::arg("out"), nb::arg("first"), nb::arg("stop"),
        nb::arg("threads") = 0,
        "Feasible sets of poses first..stop-1 of pose (n, 4, 4) (PlaneArgs args, LimitArgs lim) into "
        "the rows of out (a FeasibleArrays of n rows), split over threads threads (0: the default); "
        "releases the GIL, so disjoint ranges may also run in Python threads.");
    m.def(
        "sweep_range",
        [](NpIn<double, 5> coef, NpIn<double, 5> split, NpIn<double, 3> sing, NpIn<I8, 3> deg, NpIn<double, 2> theta4,
           NpIn<I8, 1> status, nb::handle lim, nb::handle out, idx first, idx stop, int g_lo, int g_hi,
           long long threads) {
            const char* fn = "sweep_range";
            const int nt = parallel::thread_count(threads, fn);
            const idx n = static_cast<idx>(status.shape(0));
            need_shape(coef, std::array<idx, 5>{n, 2, 6, 2, 3}, fn, "coef");
            need_shape(split, std::array<idx, 5>{n, 2, 6, 2, 3}, fn, "split");
            need_shape(sing, std::array<idx, 3>{n, 2, 4}, fn, "sing");
            need_shape(deg, std::array<idx, 3>{n, 2, 2}, fn, "deg");
            need_shape(theta4, std::array<idx, 2>{n, 2}, fn, "theta4");
            const Limits l = limits_of(lim, fn);
            const Outs o = outs_of(out, fn);
            if (o.arrays.status.shape[0] != n) bad(fn, "out must have as many rows as status");
            need_range(first, stop, n, fn);
            if (!(0 <= g_lo && g_lo < g_hi && g_hi <= 2))
                bad(fn, "g_lo, g_hi must satisfy 0 <= g_lo < g_hi <= 2, got " + std::to_string(g_lo) + ", " +
                            std::to_string(g_hi));
            nb::gil_scoped_release release;
            const View<const double, 5> c = view(coef), s = view(split);
            const View<const double, 3> sg = view(sing);
            const View<const double, 2> t4 = view(theta4);
            const View<const I8, 3> d = view(deg);
            const View<const I8, 1> st = view(status);
            parallel::parallel_for(stop - first, nt, MIN_POSES_PER_THREAD, [&](idx a, idx b) {
                if (g_lo == 0 && g_hi == 2) {
                    sweep::sweep_range(c, s, sg, d, t4, st, l.args, o.arrays, first + a, first + b);
                    return;
                }
                Small<bool, 2, 2, 6, 9> ok;
                for (idx i = first + a; i < first + b; ++i) {
                    sweep::sweep_gc4(c[i], s[i], sg[i], d[i], t4[i], static_cast<int>(st(i)), l.args, o.arrays, i,
                                     ok.view(), g_lo, g_hi);
                    sweep::clear_gcs(o.arrays, i, g_lo, g_hi);
                }
            });
        },
        nb::arg("coef"), nb::arg("split"), nb::arg("sing"), nb::arg("deg"), nb::arg("theta4"), nb::arg("status"),
        nb::arg("lim"), nb::arg("out"), nb::arg("first"), nb::arg("stop"), nb::arg("g_lo") = 0, nb::arg("g_hi") = 2,
        nb::arg("threads") = 0,
        "Feasible sets of poses first..stop-1 from their arm planes (coef, split (n, 2, 6, 2, 3), sing "
        "(n, 2, 4), deg (n, 2, 2) int8, theta4 (n, 2), status (n,) int8) under the LimitArgs lim into out; "
        "for GC4 g_lo..g_hi-1 only (the other GC4's sets emptied) when those are not 0, 2; split over "
        "threads threads (0: the default).");
    m.def(
        "sweep_intervals",
        [](nb::handle out, long long threads) {
            const int nt = parallel::thread_count(threads, "sweep_intervals");
            const Outs o = outs_of(out, "sweep_intervals");
            return intervals_of(o.arrays, nt);
        },
        nb::arg("out"), nb::arg("threads") = 0,
        "feasible_intervals of a FeasibleArrays as the sweep wrote it (its masks not checked): "
        "(intervals (n, 8, K, 2), binding (n, 8, K, 2), count (n, 8)); split over threads threads.");
    m.def(
        "feasible_sets",
        [](NpIn<double, 3> pose, nb::handle args, nb::handle lim, long long threads) {
            const char* fn = "feasible_sets";
            const int nt = parallel::thread_count(threads, fn);
            need_shape(pose, std::array<idx, 3>{-1, 4, 4}, fn, "pose");
            const Plane p = plane_of(args, fn);
            const Limits l = limits_of(lim, fn);
            const idx n = static_cast<idx>(pose.shape(0));
            sweep::FeasibleArrays a;
            nb::tuple arrays = new_arrays(n, a);
            const auto pv = view(pose);
            {
                nb::gil_scoped_release release;
                parallel::parallel_for(n, nt, MIN_POSES_PER_THREAD, [&](idx lo, idx hi) {
                    sweep::feasible_range(pv, p.args, l.args, a, lo, hi);
                });
            }
            nb::tuple iv = intervals_of(a, nt);
            return nb::make_tuple(iv[0], iv[1], iv[2], arrays);
        },
        nb::arg("pose"), nb::arg("args"), nb::arg("lim"), nb::arg("threads") = 0,
        "feasible_arrays, feasible_range over all poses of pose (n, 4, 4) and feasible_intervals in one "
        "call, split over threads threads (0: the default): (intervals, binding, count, the 12 arrays "
        "of a FeasibleArrays).");
}

}  // namespace armangle
