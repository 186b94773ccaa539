// Column-by-column calls of the generated arm-angle objectives (cpp/generated/*.c, compiled
// into this module) for the Chebyshev search (cheb_resolve.hpp, cheb_select.hpp).
//
// A generated function is int f(const double** arg, double** res, long long* iw, double* w,
// int mem): arg and res hold pointers to its inputs and outputs, iw and w are work arrays of
// the sizes its _work function reports. Inputs 0..3 (psi, the column's 36 plane
// coefficients, its two cos signs, theta_4) change with every call; inputs 4..6 (the joint
// offsets, the start joints, the robot's parameters) are set once per search. The outputs go
// to scal[1] (the value) and scal[2] (the derivative, for the variant that has one).
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "view.hpp"

extern "C" {
int arm_angle_objective_s2(const double** arg, double** res, long long* iw, double* w, int mem);
int arm_angle_objective_s2_work(long long* sz_arg, long long* sz_res, long long* sz_iw, long long* sz_w);
int arm_angle_objective_s6_d(const double** arg, double** res, long long* iw, double* w, int mem);
int arm_angle_objective_s6_d_work(long long* sz_arg, long long* sz_res, long long* sz_iw, long long* sz_w);
int arm_angle_objective_s12(const double** arg, double** res, long long* iw, double* w, int mem);
int arm_angle_objective_s12_work(long long* sz_arg, long long* sz_res, long long* sz_iw, long long* sz_w);
}

namespace armangle::ccall {

using casadi_fn = int (*)(const double**, double**, long long*, double*, int);
using casadi_work_fn = int (*)(long long*, long long*, long long*, long long*);

// The generated objective of this many Magnus steps with or without the derivative output,
// nullptr where it is not compiled in (the Python side then takes the numpy search).
inline casadi_fn objective_of(int n_steps, bool derivative, casadi_work_fn* work = nullptr) {
    casadi_fn f = nullptr;
    casadi_work_fn w = nullptr;
    if (n_steps == 2 && !derivative) {
        f = &arm_angle_objective_s2;
        w = &arm_angle_objective_s2_work;
    } else if (n_steps == 6 && derivative) {
        f = &arm_angle_objective_s6_d;
        w = &arm_angle_objective_s6_d_work;
    } else if (n_steps == 12 && !derivative) {
        f = &arm_angle_objective_s12;
        w = &arm_angle_objective_s12_work;
    }
    if (work) *work = w;
    return f;
}

// The pointer and work arrays of the calls of one search, and the inputs shared by its
// columns. coef (8, 36), cos26 (8, 2) and theta4 (8,) are the task's eight columns
// (C-contiguous rows); offsets (7,), start (7,) and params (P,) contiguous.
struct Caller {
    std::vector<const double*> arg;
    std::vector<double*> res;
    std::vector<long long> iw;
    std::vector<double> w;
    double scal[3] = {0.0, 0.0, 0.0};
    View<const double, 2> coef;
    View<const double, 2> cos26;
    View<const double, 1> theta4;

    // Work arrays large enough for every function in fns (the largest of their sizes).
    Caller(std::initializer_list<casadi_work_fn> works, const double* offsets, const double* start,
           const double* params) {
        long long big[4] = {7, 2, 1, 1};
        for (casadi_work_fn wf : works) {
            long long sz[4] = {0, 0, 0, 0};
            wf(&sz[0], &sz[1], &sz[2], &sz[3]);
            for (int k = 0; k < 4; ++k)
                if (sz[k] > big[k]) big[k] = sz[k];
        }
        arg.assign(static_cast<std::size_t>(big[0]), nullptr);
        res.assign(static_cast<std::size_t>(big[1]), nullptr);
        iw.assign(static_cast<std::size_t>(big[2]), 0);
        w.assign(static_cast<std::size_t>(big[3]), 0.0);
        res[0] = &scal[1];
        res[1] = &scal[2];
        arg[4] = offsets;
        arg[5] = start;
        arg[6] = params;
    }
};

// The objective fn of column col at psi (scal[1]; the derivative, where fn has it, stays in
// scal[2]); NaN where the function reports a failure.
inline double column_value(casadi_fn fn, Caller& c, double psi, std::int64_t col) {
    c.scal[0] = psi;
    c.arg[0] = &c.scal[0];
    c.arg[1] = &c.coef(col, 0);
    c.arg[2] = &c.cos26(col, 0);
    c.arg[3] = &c.theta4(col);
    const int status = fn(c.arg.data(), c.res.data(), c.iw.data(), c.w.data(), 0);
    if (status != 0) return NAN;
    return c.scal[1];
}

}  // namespace armangle::ccall
