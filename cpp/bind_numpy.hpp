// numpy's C API for the one-pose entries (bind_ik.cpp, bind_packed.cpp), whose calls are short
// enough that a generic array conversion is a large share of them: a float64 array's data and
// strides read straight from the array object, and outputs made with PyArray_SimpleNew. Each
// file that includes this calls _import_array() in its register_ function (numpy's API table
// is per file here).
#pragma once

#include <nanobind/nanobind.h>

#include "view.hpp"

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

namespace armangle {

// The data and element strides of a float64 numpy array of N axes with the given extents
// (-1: any), native byte order and aligned; false for anything else.
template <int N>
bool f64_view(PyObject* o, const idx (&ext)[N], View<const double, N>* out) {
    if (!PyArray_Check(o)) return false;
    PyArrayObject* a = reinterpret_cast<PyArrayObject*>(o);
    if (PyArray_NDIM(a) != N || PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(a) || !PyArray_ISALIGNED(a))
        return false;
    idx shape[N], str[N];
    for (int k = 0; k < N; ++k) {
        shape[k] = static_cast<idx>(PyArray_DIM(a, k));
        if (ext[k] >= 0 && shape[k] != ext[k]) return false;
        str[k] = static_cast<idx>(PyArray_STRIDE(a, k)) / static_cast<idx>(sizeof(double));
    }
    *out = View<const double, N>(static_cast<const double*>(PyArray_DATA(a)), shape, str);
    return true;
}

// A new uninitialised C-contiguous numpy array of type `type` (an NPY_ type number) and N axes.
template <int N>
nanobind::object new_np(const npy_intp (&dims)[N], int type) {
    PyObject* o = PyArray_SimpleNew(N, const_cast<npy_intp*>(dims), type);
    if (!o) throw nanobind::python_error();
    return nanobind::steal(o);
}

// Its data.
template <class T>
T* np_data(const nanobind::object& o) {
    return static_cast<T*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(o.ptr())));
}

}  // namespace armangle
