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

#include "common.hpp"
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
// nullptr where it is not compiled in (the Python side then serves that kind through CasADi).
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

// The joint offsets of an arm whose joints are not its DH angles (ArmAngleObjective.plain
// false): q_offset = q - joint_sign * theta per column, theta the raw DH angles at psi (the
// atan2 / acos of the plane's joint coefficients, as ArmAngleObjective.theta) and q their
// representatives in [lower, lower + 2 pi) of the limits, or the one below where that is
// nearer the range (SRSArm.joints_from_dh).
struct Offsets {
    bool plain = true;
    View<const double, 4> coef;  // (8, 6, 2, 3): the columns' joint coefficients
    double sign[7] = {}, offset[7] = {}, lower[7] = {}, upper[7] = {};
};

// numpy's clip of one value to [-1, 1] (NaN stays NaN).
inline double clip1(double x) { return x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x); }

// x mod 2 pi with numpy's convention (fmod, then + 2 pi for a negative remainder; +0.0 for 0).
inline double np_mod_2pi(double x) {
    double r = std::fmod(x, TWO_PI);
    if (r != 0.0) {
        if (r < 0.0) r += TWO_PI;
    } else {
        r = 0.0;
    }
    return r;
}

// q_offset (7) of column col at psi into qoff.
inline void joint_offsets(const Offsets& o, double psi, std::int64_t col, double theta4, double cos2,
                          double cos6, double* qoff) {
    const double s = std::sin(psi), co = std::cos(psi);
    double num[6], den[6];
    for (int j = 0; j < 6; ++j) {
        num[j] = o.coef(col, j, 0, 0) * s + o.coef(col, j, 0, 1) * co + o.coef(col, j, 0, 2);
        den[j] = o.coef(col, j, 1, 0) * s + o.coef(col, j, 1, 1) * co + o.coef(col, j, 1, 2);
    }
    const double th[7] = {std::atan2(num[0], den[0]), cos2 * std::acos(clip1(num[1])), std::atan2(num[2], den[2]),
                          theta4,                     std::atan2(num[3], den[3]),     cos6 * std::acos(clip1(num[4])),
                          std::atan2(num[5], den[5])};
    for (int i = 0; i < 7; ++i) {
        const double q = o.sign[i] * (th[i] - o.offset[i]);
        const double shifted = o.lower[i] + np_mod_2pi(q - o.lower[i]);
        const double below = shifted - TWO_PI;
        const bool use_below = (shifted > o.upper[i]) && ((o.lower[i] - below) < (shifted - o.upper[i]));
        qoff[i] = (use_below ? below : shifted) - o.sign[i] * th[i];
    }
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
    Offsets offsets;         // plain: q_offset stays the zeros given at construction
    double qoff[7] = {};     // otherwise each column's, computed here

    // Work arrays large enough for every function in fns (the largest of their sizes).
    Caller(const std::vector<casadi_work_fn>& works, const double* offsets, const double* start,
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
    if (!c.offsets.plain) {
        joint_offsets(c.offsets, psi, col, c.theta4(col), c.cos26(col, 0), c.cos26(col, 1), c.qoff);
        c.arg[4] = c.qoff;
    }
    const int status = fn(c.arg.data(), c.res.data(), c.iw.data(), c.w.data(), 0);
    if (status != 0) return NAN;
    return c.scal[1];
}

}  // namespace armangle::ccall
