// Bindings of the IK kernels (cpp/ik.hpp) into armangle._core.
//
// Batch entries (ik_packed, ik_poses, ik_from_planes, fk_packed) take numpy arrays of any
// strides, check shapes and indices (ValueError naming the argument) and release the GIL;
// the IK ones split their entries over `threads` threads (cpp/parallel.hpp; 0: the default).
// The one-pose entries (fk_single, ik_single) are the hot path of armangle.fk / ik / ik_all
// for one pose, where a call's overhead is most of its time: they read their arguments
// straight through numpy's C API (a float64 array's data pointer and strides, no buffer
// request), allocate only their outputs, return None for an argument they do not take (the
// caller then takes its general path), and deliberately KEEP the GIL: releasing and
// re-acquiring it costs ~0.1-0.2 us, a visible share of a call of well under a microsecond
// of work, and one pose has nothing to run in parallel. They are the only entries of the
// module that keep it around real work (cpp/README.md).
#include <nanobind/stl/string.h>

#include <cstdint>
#include <stdexcept>
#include <string>

#include "bind.hpp"
#include "bind_args.hpp"
#include "ik.hpp"
#include "bind_numpy.hpp"
#include "parallel.hpp"

namespace armangle {

namespace {

using ik::PACK_SIZE;

// Entries (of g GCs each) per thread, at least: MIN_SOLUTIONS_PER_THREAD solutions.
idx ik_min_entries(idx g) {
    return std::max<idx>(1, parallel::MIN_SOLUTIONS_PER_THREAD / std::max<idx>(g, 1));
}

[[noreturn]] void fail(const char* fn, const std::string& what) {
    throw std::invalid_argument(std::string(fn) + ": " + what);
}

// The flat pack (PACK_SIZE,) of the one-pose entries: its data when contiguous, else a copy
// into `local`. Raises for anything but a float64 vector of PACK_SIZE entries.
const double* pack_of(PyObject* o, double* local, const char* fn) {
    View<const double, 1> v;
    if (!f64_view<1>(o, {PACK_SIZE}, &v))
        fail(fn, "pack must be a float64 array of shape (" + std::to_string(PACK_SIZE) + ",)");
    if (v.stride[0] == 1) return v.data;
    for (idx i = 0; i < PACK_SIZE; ++i) local[i] = v(i);
    return local;
}

// The same for a pack given as a nanobind array (the batch entries).
const double* pack_of(const NpIn<double, 1>& a, double* local, const char* fn) {
    if (static_cast<idx>(a.shape(0)) != PACK_SIZE)
        fail(fn, "pack must have shape (" + std::to_string(PACK_SIZE) + ",), got (" + std::to_string(a.shape(0)) +
                     ",)");
    const View<const double, 1> v = view(a);
    if (v.stride[0] == 1) return v.data;
    for (idx i = 0; i < PACK_SIZE; ++i) local[i] = v(i);
    return local;
}

PyObject* new_f64(int nd, npy_intp* dims) {
    PyObject* o = PyArray_SimpleNew(nd, dims, NPY_DOUBLE);
    if (!o) throw nb::python_error();
    return o;
}

PyObject* new_bool(int nd, npy_intp* dims) {
    PyObject* o = PyArray_SimpleNew(nd, dims, NPY_BOOL);
    if (!o) throw nb::python_error();
    return o;
}

void check_gcs(const View<const std::int64_t, 1>& gcs, const char* fn) {
    for (idx k = 0; k < gcs.shape[0]; ++k)
        if (gcs(k) < 0 || gcs(k) > 7) fail(fn, "gcs must hold GC indices 0..7, got " + std::to_string(gcs(k)));
}

void check_index(const View<const std::int64_t, 1>& ix, idx n, const char* fn, const char* name) {
    for (idx k = 0; k < ix.shape[0]; ++k)
        if (ix(k) < 0 || ix(k) >= n)
            fail(fn, std::string(name) + " must index 0.." + std::to_string(n - 1) + ", got " + std::to_string(ix(k)));
}

void check_seed(const NpIn<double, 2>& seed, bool has_seed, idx m, const char* fn) {
    if (seed.shape(1) != 7 || static_cast<idx>(seed.shape(0)) < (has_seed ? m : 1))
        fail(fn, has_seed ? "seed must have shape (m, 7), one row per entry" : "seed must have shape (k >= 1, 7)");
}

// The (q, status, within) outputs of m entries and G GCs, as new numpy arrays.
struct Outputs {
    nb::object q, status, within;
    View<double, 3> qv;
    View<std::int8_t, 1> sv;
    View<bool, 2> wv;
    Outputs(idx m, idx g) {
        npy_intp dq[3] = {static_cast<npy_intp>(m), static_cast<npy_intp>(g), 7};
        npy_intp ds[1] = {static_cast<npy_intp>(m)};
        npy_intp dw[2] = {static_cast<npy_intp>(m), static_cast<npy_intp>(g)};
        q = nb::steal(new_f64(3, dq));
        PyObject* s = PyArray_SimpleNew(1, ds, NPY_INT8);
        if (!s) throw nb::python_error();
        status = nb::steal(s);
        within = nb::steal(new_bool(2, dw));
        qv = View<double, 3>(static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(q.ptr()))),
                             {m, g, 7});
        sv = View<std::int8_t, 1>(
            static_cast<std::int8_t*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(status.ptr()))), {m});
        wv = View<bool, 2>(static_cast<bool*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(within.ptr()))),
                           {m, g});
    }
    nb::tuple tuple() const { return nb::make_tuple(q, status, within); }
};

}  // namespace

void register_ik(nb::module_& m) {
    if (_import_array() < 0) throw nb::python_error();

    m.def(
        "ik_constants",
        []() {
            nb::dict d;
            d["NEAR_SINGULAR"] = ik::NEAR_SINGULAR;
            d["LIMIT_TOL"] = ik::LIMIT_TOL;
            d["SPLIT_TOL"] = ik::SPLIT_TOL;
            d["PACK_SIZE"] = ik::PACK_SIZE;
            d["PLANE_PACK_SIZE"] = ik::PLANE_PACK_SIZE;
            d["D_AT"] = ik::D_AT;
            d["OFFSET_AT"] = ik::OFFSET_AT;
            nb::list signs;
            for (const auto& g : ik::GC_SIGNS) signs.append(nb::make_tuple(g[0], g[1], g[2]));
            d["GC_SIGNS"] = signs;
            return d;
        },
        "The IK kernels' constants (armangle.kernels.ik's of the same names) and the GC sign table.");

    m.def(
        "fk_single",
        [](nb::handle q, nb::handle pack) -> nb::object {
            View<const double, 1> qv;
            if (!f64_view<1>(q.ptr(), {7}, &qv)) return nb::none();
            double local[PACK_SIZE];
            const double* p = pack_of(pack.ptr(), local, "fk_single");
            npy_intp dims[2] = {4, 4};
            nb::object out = nb::steal(new_f64(2, dims));
            View<double, 2> ov(static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(out.ptr()))),
                               {4, 4});
            if (!ik::fk_single(qv, p, ov)) return nb::none();
            return out;
        },
        nb::arg("q"), nb::arg("pack"),
        "The tool pose (4, 4) of one joint vector q, a float64 (7,) array of any strides [rad], "
        "with the arm's constants packed by armangle.kernels.ik.pack_args; None where q is not "
        "such an array or not finite.");

    m.def(
        "ik_single",
        [](nb::handle pose, nb::handle psi, nb::handle gcs, nb::handle pack) -> nb::object {
            View<const double, 2> pv;
            if (!f64_view<2>(pose.ptr(), {4, 4}, &pv)) return nb::none();
            double a;
            PyObject* po = psi.ptr();
            if (PyFloat_Check(po)) {
                a = PyFloat_AS_DOUBLE(po);
            } else if (PyLong_CheckExact(po)) {
                a = PyLong_AsDouble(po);
                if (a == -1.0 && PyErr_Occurred()) {
                    PyErr_Clear();
                    return nb::none();
                }
            } else {
                return nb::none();
            }
            if (!std::isfinite(a)) return nb::none();
            double local[PACK_SIZE];
            const double* p = pack_of(pack.ptr(), local, "ik_single");
            std::int64_t one = 0;
            View<const std::int64_t, 1> gv;
            const bool single = PyLong_Check(gcs.ptr());
            if (single) {
                one = PyLong_AsLongLong(gcs.ptr());
                if (one == -1 && PyErr_Occurred()) throw nb::python_error();
                gv = View<const std::int64_t, 1>(&one, {1});
            } else {
                PyArrayObject* ga = PyArray_Check(gcs.ptr()) ? reinterpret_cast<PyArrayObject*>(gcs.ptr()) : nullptr;
                if (!ga || PyArray_NDIM(ga) != 1 || PyArray_TYPE(ga) != NPY_INT64 || !PyArray_ISNOTSWAPPED(ga) ||
                    !PyArray_ISALIGNED(ga))
                    fail("ik_single", "gcs must be a GC index (int) or an int64 array (G,) of them");
                const idx ext[1] = {static_cast<idx>(PyArray_DIM(ga, 0))};
                const idx str[1] = {static_cast<idx>(PyArray_STRIDE(ga, 0)) / 8};
                gv = View<const std::int64_t, 1>(static_cast<const std::int64_t*>(PyArray_DATA(ga)), ext, str);
            }
            check_gcs(gv, "ik_single");
            const idx g = gv.shape[0];
            npy_intp dq[2] = {static_cast<npy_intp>(g), 7};
            npy_intp dw[1] = {static_cast<npy_intp>(g)};
            // One GC given as an int: q (7,) and within () (as the rows of the (G, ...) forms).
            nb::object q = nb::steal(single ? new_f64(1, dq + 1) : new_f64(2, dq));
            nb::object within = nb::steal(single ? new_bool(0, nullptr) : new_bool(1, dw));
            View<double, 2> qv(static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(q.ptr()))),
                               {g, 7});
            View<bool, 1> wv(static_cast<bool*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(within.ptr()))),
                             {g});
            const int st = ik::ik_single(pv, a, gv, p, qv, wv);
            return nb::make_tuple(q, st, within);
        },
        nb::arg("pose"), nb::arg("psi"), nb::arg("gcs"), nb::arg("pack"),
        "IK of one pose, a float64 (4, 4) array of any strides, at one finite arm angle psi "
        "(float or int) [rad]: (q, status, within) for the GC indices gcs, an int64 array (G,) "
        "(q (G, 7) [rad], within (G,)) or one int (q (7,), within ()); the arm's constants "
        "packed by armangle.kernels.ik.pack_args. None where pose or psi is not of that kind.");

    m.def(
        "ik_packed",
        [](NpIn<double, 3> pose, NpIn<std::int64_t, 1> pose_idx, NpIn<double, 1> psi, NpIn<std::int64_t, 1> gcs,
           NpIn<double, 1> pack, NpIn<double, 2> seed, bool has_seed, NpOut<double, 3> q, NpOut<std::int8_t, 1> status,
           NpOut<bool, 2> within, idx first, idx stop, long long threads) {
            const char* fn = "ik_packed";
            const int nt = parallel::thread_count(threads, fn);
            const idx mm = static_cast<idx>(psi.shape(0)), g = static_cast<idx>(gcs.shape(0));
            need_shape(pose, std::array<idx, 3>{-1, 4, 4}, fn, "pose");
            need_shape(pose_idx, std::array<idx, 1>{mm}, fn, "pose_idx");
            need_shape(q, std::array<idx, 3>{mm, g, 7}, fn, "q");
            need_shape(status, std::array<idx, 1>{mm}, fn, "status");
            need_shape(within, std::array<idx, 2>{mm, g}, fn, "within");
            check_seed(seed, has_seed, mm, fn);
            if (first < 0 || stop > mm || first > stop) fail(fn, "need 0 <= first <= stop <= len(psi)");
            double local[PACK_SIZE];
            const double* p = pack_of(pack, local, fn);
            const auto gv = view(gcs);
            const auto iv = view(pose_idx);
            check_gcs(gv, fn);
            check_index(iv, static_cast<idx>(pose.shape(0)), fn, "pose_idx");
            const auto pv = view(pose);
            const auto sv = view(psi);
            const auto dv = view(seed);
            const auto qv = view(q);
            const auto stv = view(status);
            const auto wv = view(within);
            nb::gil_scoped_release release;
            parallel::parallel_for(stop - first, nt, ik_min_entries(g), [&](idx a, idx b) {
                ik::ik_packed(pv, iv, sv, gv, p, dv, has_seed, qv, stv, wv, first + a, first + b);
            });
        },
        nb::arg("pose"), nb::arg("pose_idx"), nb::arg("psi"), nb::arg("gcs"), nb::arg("pack"), nb::arg("seed"),
        nb::arg("has_seed"), nb::arg("q").noconvert(), nb::arg("status").noconvert(), nb::arg("within").noconvert(),
        nb::arg("first"), nb::arg("stop"), nb::arg("threads") = 0,
        "IK of entries first..stop-1, entry k = (pose[pose_idx[k]] of poses (n, 4, 4), psi[k]), for "
        "the GC indices gcs (G,), into q (m, G, 7) [rad], status (m,) int8 and within (m, G) bool; "
        "seed (m, 7) DH angles when has_seed (else any (1, 7)); the arm's constants packed by "
        "armangle.core_args.pack_args. Consecutive entries of one pose share its plane. The range "
        "is split over threads threads (0: the default, armangle._core.default_threads()), each "
        "entry computed on its own (the same result for any count); the GIL is released, so "
        "disjoint ranges may also run in parallel Python threads.");

    m.def(
        "ik_poses",
        [](NpIn<double, 3> pose, NpIn<std::int64_t, 1> pose_idx, NpIn<double, 1> psi, NpIn<std::int64_t, 1> gcs,
           NpIn<double, 1> pack, NpIn<double, 2> seed, bool has_seed, long long threads) {
            const char* fn = "ik_poses";
            const int nt = parallel::thread_count(threads, fn);
            const idx mm = static_cast<idx>(psi.shape(0)), g = static_cast<idx>(gcs.shape(0));
            need_shape(pose, std::array<idx, 3>{-1, 4, 4}, fn, "pose");
            need_shape(pose_idx, std::array<idx, 1>{mm}, fn, "pose_idx");
            check_seed(seed, has_seed, mm, fn);
            double local[PACK_SIZE];
            const double* p = pack_of(pack, local, fn);
            const auto gv = view(gcs);
            const auto iv = view(pose_idx);
            check_gcs(gv, fn);
            check_index(iv, static_cast<idx>(pose.shape(0)), fn, "pose_idx");
            Outputs out(mm, g);
            const auto pv = view(pose);
            const auto sv = view(psi);
            const auto dv = view(seed);
            {
                nb::gil_scoped_release release;
                parallel::parallel_for(mm, nt, ik_min_entries(g), [&](idx a, idx b) {
                    ik::ik_packed(pv, iv, sv, gv, p, dv, has_seed, out.qv, out.sv, out.wv, a, b);
                });
            }
            return out.tuple();
        },
        nb::arg("pose"), nb::arg("pose_idx"), nb::arg("psi"), nb::arg("gcs"), nb::arg("pack"), nb::arg("seed"),
        nb::arg("has_seed"), nb::arg("threads") = 0,
        "ik_packed over all entries into new arrays: (q, status, within).");

    m.def(
        "ik_from_planes",
        [](NpIn<double, 5> coef, NpIn<double, 5> split, NpIn<double, 3> sing, NpIn<std::int8_t, 3> deg,
           NpIn<double, 2> theta4, NpIn<std::int8_t, 1> status, NpIn<std::int64_t, 1> plane_idx, NpIn<double, 1> psi,
           NpIn<std::int64_t, 1> gcs, NpIn<double, 1> sign, NpIn<double, 1> offset, NpIn<double, 1> lower,
           NpIn<double, 1> upper, NpIn<double, 1> start, NpIn<double, 1> width, bool identity, NpIn<double, 2> seed,
           bool has_seed, long long threads) {
            const char* fn = "ik_from_planes";
            const int nt = parallel::thread_count(threads, fn);
            const idx n = static_cast<idx>(coef.shape(0));
            const idx mm = static_cast<idx>(psi.shape(0)), g = static_cast<idx>(gcs.shape(0));
            need_shape(coef, std::array<idx, 5>{n, 2, 6, 2, 3}, fn, "coef");
            need_shape(split, std::array<idx, 5>{n, 2, 6, 2, 3}, fn, "split");
            need_shape(sing, std::array<idx, 3>{n, 2, 4}, fn, "sing");
            need_shape(deg, std::array<idx, 3>{n, 2, 2}, fn, "deg");
            need_shape(theta4, std::array<idx, 2>{n, 2}, fn, "theta4");
            need_shape(status, std::array<idx, 1>{n}, fn, "status");
            need_shape(plane_idx, std::array<idx, 1>{mm}, fn, "plane_idx");
            const NpIn<double, 1>* fields[6] = {&sign, &offset, &lower, &upper, &start, &width};
            const char* names[6] = {"sign", "offset", "lower", "upper", "start", "width"};
            for (int k = 0; k < 6; ++k) need_shape(*fields[k], std::array<idx, 1>{7}, fn, names[k]);
            check_seed(seed, has_seed, mm, fn);
            const auto gv = view(gcs);
            const auto iv = view(plane_idx);
            check_gcs(gv, fn);
            check_index(iv, n, fn, "plane_idx");
            ik::JointArgs ja{view(sign), view(offset), view(lower), view(upper), view(start),
                             view(width), identity};
            Outputs out(mm, g);
            const auto cv = view(coef), spv = view(split);
            const auto sgv = view(sing);
            const auto dgv = view(deg);
            const auto t4v = view(theta4);
            const auto stv = view(status);
            const auto sv = view(psi);
            const auto dv = view(seed);
            {
                nb::gil_scoped_release release;
                parallel::parallel_for(mm, nt, ik_min_entries(g), [&](idx a, idx b) {
                    ik::ik_from_planes(cv, spv, sgv, dgv, t4v, stv, iv, sv, gv, ja, dv, has_seed, out.qv, out.sv,
                                       out.wv, a, b);
                });
            }
            return out.tuple();
        },
        nb::arg("coef"), nb::arg("split"), nb::arg("sing"), nb::arg("deg"), nb::arg("theta4"), nb::arg("status"),
        nb::arg("plane_idx"), nb::arg("psi"), nb::arg("gcs"), nb::arg("sign"), nb::arg("offset"), nb::arg("lower"),
        nb::arg("upper"), nb::arg("start"), nb::arg("width"), nb::arg("identity"), nb::arg("seed"),
        nb::arg("has_seed"), nb::arg("threads") = 0,
        "IK from arm planes already computed (coef, split (n, 2, 6, 2, 3), sing (n, 2, 4), deg (n, 2, 2) "
        "int8, theta4 (n, 2), status (n,) int8, as in armangle.arm_plane.ArmPlane), entries k = (plane "
        "plane_idx[k], psi[k]), with the JointArgs fields (sign .. identity): (q (m, G, 7), status (m,), "
        "within (m, G)); the entries split over threads threads as ik_packed's.");

    m.def(
        "fk_packed",
        [](NpIn<double, 2> q, NpIn<double, 1> pack) {
            const char* fn = "fk_packed";
            need_shape(q, std::array<idx, 2>{-1, 7}, fn, "q");
            double local[PACK_SIZE];
            const double* p = pack_of(pack, local, fn);
            const idx n = static_cast<idx>(q.shape(0));
            npy_intp dims[3] = {static_cast<npy_intp>(n), 4, 4};
            nb::object out = nb::steal(new_f64(3, dims));
            View<double, 3> ov(static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(out.ptr()))),
                               {n, 4, 4});
            {
                nb::gil_scoped_release release;
                ik::fk_packed(view(q), p, ov);
            }
            return out;
        },
        nb::arg("q"), nb::arg("pack"),
        "Tool poses (n, 4, 4) of joint vectors q (n, 7) [rad], the arm's constants packed by "
        "armangle.kernels.ik.pack_args.");
}

}  // namespace armangle
