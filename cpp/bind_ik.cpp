// Bindings of the IK kernels (cpp/ik.hpp) into armangle._core.
//
// Batch entries (ik_packed, ik_poses, ik_from_planes, fk_packed) take numpy arrays of any
// strides, check shapes and indices (ValueError naming the argument) and release the GIL;
// the IK ones split their entries over `threads` threads (cpp/parallel.hpp; 0: the default).
// The one-pose entries (fk_one, ik_one, fk_single, ik_single) are the hot path of armangle.fk
// / ik / ik_all for one pose, where a call's overhead is most of its time: they read their arguments
// straight through numpy's C API (a float64 array's data pointer and strides, no buffer
// request), allocate only their outputs, return None for an argument they do not take (the
// caller then takes its general path), and deliberately KEEP the GIL: releasing and
// re-acquiring it costs ~0.1-0.2 us, a visible share of a call of well under a microsecond
// of work, and one pose has nothing to run in parallel. They are the only entries of the
// module that keep it around real work (cpp/README.md).
#include <nanobind/stl/string.h>

#include <cstdint>
#include <limits>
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

// The one-call entries of armangle.ik / ik_all / fk (ik_one, fk_one): plain CPython
// METH_FASTCALL functions (no nanobind dispatch) that take the arm itself and read its packed
// constants from the arm's instance dict (kinematics.py caches them there under the name given
// to set_one_call, arms being immutable), and build the IKSolutions result themselves. They
// return None for any call they do not take (no cached pack, an argument not of the one-pose
// kind, a status other than OK): the Python wrapper then takes its general path, which
// validates and raises as before. The registered result type and constants, kept for good.
struct OneCall {
    PyTypeObject* solutions = nullptr;  // IKSolutions (a tuple subclass)
    PyObject* true0 = nullptr;          // read-only bool arrays (): valid, within of one GC
    PyObject* false0 = nullptr;
    PyObject* ok0 = nullptr;     // read-only int8 array () 0: status
    PyObject* valid8 = nullptr;  // read-only bool array (8,) of True
    PyObject* pack_name = nullptr;  // interned str: the arm attribute holding its pack
};
OneCall one_call;

// The read-only within arrays (8,) of ik_one for all GCs, one per pattern of flags (bit k:
// GC k within), made at their first use and kept.
PyObject* within8[256] = {};

PyObject* within_pattern(const bool* w) {
    int bits = 0;
    for (int k = 0; k < 8; ++k) bits |= (w[k] ? 1 : 0) << k;
    PyObject*& o = within8[bits];
    if (!o) {
        npy_intp dw[1] = {8};
        PyObject* a = PyArray_SimpleNew(1, dw, NPY_BOOL);
        if (!a) return nullptr;
        bool* d = static_cast<bool*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(a)));
        for (int k = 0; k < 8; ++k) d[k] = w[k];
        PyArray_CLEARFLAGS(reinterpret_cast<PyArrayObject*>(a), NPY_ARRAY_WRITEABLE);
        o = a;
    }
    Py_INCREF(o);
    return o;
}

// The arm's cached pack (PACK_SIZE,) float64 C-contiguous, or nullptr (no error set).
const double* cached_pack(PyObject* arm) {
    if (!one_call.pack_name) return nullptr;
    PyObject* dict = PyObject_GenericGetDict(arm, nullptr);
    if (!dict) {
        PyErr_Clear();
        return nullptr;
    }
    PyObject* pack = PyDict_GetItemWithError(dict, one_call.pack_name);  // borrowed
    Py_DECREF(dict);  // the arm keeps it (and the pack) alive
    if (!pack) {
        PyErr_Clear();
        return nullptr;
    }
    if (!PyArray_CheckExact(pack)) return nullptr;
    PyArrayObject* a = reinterpret_cast<PyArrayObject*>(pack);
    if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != PACK_SIZE || PyArray_TYPE(a) != NPY_DOUBLE ||
        !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISNOTSWAPPED(a) || !PyArray_ISALIGNED(a))
        return nullptr;
    return static_cast<const double*>(PyArray_DATA(a));
}

// psi from a float (or float subclass) or an exact int, finite; false for anything else.
bool one_psi(PyObject* o, double* a) {
    if (PyFloat_Check(o)) {
        *a = PyFloat_AS_DOUBLE(o);
    } else if (PyLong_CheckExact(o)) {
        *a = PyLong_AsDouble(o);
        if (*a == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            return false;
        }
    } else {
        return false;
    }
    return std::isfinite(*a);
}

// The GC index of an exact tuple of three exact ints +-1 (the order of ik::GC_SIGNS); -1 else.
int one_gc(PyObject* o) {
    if (!PyTuple_CheckExact(o) || PyTuple_GET_SIZE(o) != 3) return -1;
    int k = 0;
    for (int j = 0; j < 3; ++j) {
        PyObject* s = PyTuple_GET_ITEM(o, j);
        if (!PyLong_CheckExact(s)) return -1;
        int overflow = 0;
        const long v = PyLong_AsLongAndOverflow(s, &overflow);
        if (overflow || (v != 1 && v != -1)) return -1;
        k = 2 * k + (v < 0 ? 1 : 0);
    }
    return k;
}

PyObject* none() { Py_RETURN_NONE; }

// ik_one(arm, pose, psi, gc): IKSolutions of GC gc (q (7,)); ik_one(arm, pose, psi): of all 8
// (q (8, 7)).
PyObject* ik_one(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
    if (nargs != 3 && nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "ik_one(arm, pose, psi[, gc]) takes 3 or 4 arguments");
        return nullptr;
    }
    if (!one_call.solutions) return none();
    const double* p = cached_pack(args[0]);
    if (!p) return none();
    View<const double, 2> pv;
    if (!f64_view<2>(args[1], {4, 4}, &pv)) return none();
    double a;
    if (!one_psi(args[2], &a)) return none();
    const bool all = nargs == 3;
    std::int64_t one = 0;
    if (!all) {
        one = one_gc(args[3]);
        if (one < 0) return none();
    }
    static const std::int64_t every[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    const idx g = all ? 8 : 1;
    const View<const std::int64_t, 1> gv(all ? every : &one, {g});
    npy_intp dq[2] = {static_cast<npy_intp>(g), 7};
    PyObject* q = all ? PyArray_SimpleNew(2, dq, NPY_DOUBLE) : PyArray_SimpleNew(1, dq + 1, NPY_DOUBLE);
    if (!q) return nullptr;
    bool w[8] = {};
    const View<double, 2> qv(static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(q))), {g, 7});
    const View<bool, 1> wv(w, {g});
    const int st = ik::ik_single(pv, a, gv, p, qv, wv);
    if (st != 0) {
        Py_DECREF(q);
        return none();
    }
    PyObject* within = nullptr;
    if (all) {
        within = within_pattern(w);
        if (!within) {
            Py_DECREF(q);
            return nullptr;
        }
    } else {
        within = w[0] ? one_call.true0 : one_call.false0;
        Py_INCREF(within);
    }
    PyObject* out = one_call.solutions->tp_alloc(one_call.solutions, 4);
    if (!out) {
        Py_DECREF(q);
        Py_DECREF(within);
        return nullptr;
    }
    PyObject* valid = all ? one_call.valid8 : one_call.true0;
    Py_INCREF(valid);
    Py_INCREF(one_call.ok0);
    PyTuple_SET_ITEM(out, 0, q);
    PyTuple_SET_ITEM(out, 1, valid);
    PyTuple_SET_ITEM(out, 2, within);
    PyTuple_SET_ITEM(out, 3, one_call.ok0);
    return out;
}

// fk_one(arm, q): the tool pose (4, 4) of one finite float64 joint vector (7,), or None.
PyObject* fk_one(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "fk_one(arm, q) takes 2 arguments");
        return nullptr;
    }
    const double* p = cached_pack(args[0]);
    if (!p) return none();
    View<const double, 1> qv;
    if (!f64_view<1>(args[1], {7}, &qv)) return none();
    npy_intp dims[2] = {4, 4};
    PyObject* out = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    if (!out) return nullptr;
    const View<double, 2> ov(static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(out))), {4, 4});
    if (!ik::fk_single(qv, p, ov)) {
        Py_DECREF(out);
        return none();
    }
    return out;
}

PyMethodDef one_call_methods[] = {
    {"ik_one", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&ik_one)), METH_FASTCALL,
     "ik_one(arm, pose, psi[, gc]): the IKSolutions of one float64 pose (4, 4) of any strides at "
     "one finite arm angle (float or int) [rad], for the GC gc (a tuple of three ints +-1; q (7,)) "
     "or, without gc, all 8 (q (8, 7)), with the pack cached on the arm (set_one_call); None where the "
     "call is not of that kind or the status is not OK."},
    {"fk_one", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&fk_one)), METH_FASTCALL,
     "fk_one(arm, q): the tool pose (4, 4) of one finite float64 joint vector q (7,) of any strides "
     "[rad], with the pack cached on the arm (set_one_call); None for anything else."},
    {nullptr, nullptr, 0, nullptr}};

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
        "set_one_call",
        [](nb::handle solutions, nb::handle true0, nb::handle false0, nb::handle ok0, nb::handle valid8,
           nb::str pack_name) {
            if (!PyType_Check(solutions.ptr()) || !PyType_IsSubtype(reinterpret_cast<PyTypeObject*>(solutions.ptr()),
                                                                     &PyTuple_Type))
                fail("set_one_call", "solutions must be a tuple subclass");
            const auto is = [](nb::handle o, int type, int nd, npy_intp n) {
                if (!PyArray_CheckExact(o.ptr())) return false;
                PyArrayObject* a = reinterpret_cast<PyArrayObject*>(o.ptr());
                return PyArray_TYPE(a) == type && PyArray_NDIM(a) == nd && (nd == 0 || PyArray_DIM(a, 0) == n) &&
                       !PyArray_ISWRITEABLE(a);
            };
            if (!is(true0, NPY_BOOL, 0, 0) || !is(false0, NPY_BOOL, 0, 0) || !is(ok0, NPY_INT8, 0, 0) ||
                !is(valid8, NPY_BOOL, 1, 8))
                fail("set_one_call", "true0, false0 (bool ()), ok0 (int8 ()) and valid8 (bool (8,)) must be "
                                     "read-only numpy arrays");
            PyObject* name = pack_name.ptr();
            Py_INCREF(name);
            PyUnicode_InternInPlace(&name);
            PyObject* olds[6] = {reinterpret_cast<PyObject*>(one_call.solutions), one_call.true0, one_call.false0,
                                 one_call.ok0, one_call.valid8, one_call.pack_name};
            one_call.solutions = reinterpret_cast<PyTypeObject*>(solutions.inc_ref().ptr());
            one_call.true0 = true0.inc_ref().ptr();
            one_call.false0 = false0.inc_ref().ptr();
            one_call.ok0 = ok0.inc_ref().ptr();
            one_call.valid8 = valid8.inc_ref().ptr();
            one_call.pack_name = name;
            for (PyObject* o : olds) Py_XDECREF(o);
        },
        nb::arg("solutions"), nb::arg("true0"), nb::arg("false0"), nb::arg("ok0"), nb::arg("valid8"),
        nb::arg("pack_name"),
        "Register what ik_one and fk_one build their results from: the IKSolutions type, the read-only "
        "constants they share between results, and the name of the arm attribute (in its instance dict) "
        "holding its own pack.");
    if (PyModule_AddFunctions(m.ptr(), one_call_methods) < 0) throw nb::python_error();

    m.def(
        "ik_single",
        [](nb::handle pose, nb::handle psi, nb::handle gcs, nb::handle pack, double bend) -> nb::object {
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
            const int st = ik::ik_single(pv, a, gv, p, qv, wv, bend);
            return nb::make_tuple(q, st, within);
        },
        nb::arg("pose"), nb::arg("psi"), nb::arg("gcs"), nb::arg("pack"),
        nb::arg("bend") = std::numeric_limits<double>::quiet_NaN(),
        "IK of one pose, a float64 (4, 4) array of any strides, at one finite arm angle psi "
        "(float or int) [rad]: (q, status, within) for the GC indices gcs, an int64 array (G,) "
        "(q (G, 7) [rad], within (G,)) or one int (q (7,), within ()); the arm's constants "
        "packed by armangle.kernels.ik.pack_args. None where pose or psi is not of that kind. "
        "The status has WINDOW_BIT or-ed in for a pose in a window with no bend given; bend: the "
        "window's bend [rad].");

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
