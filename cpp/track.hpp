// The online walk of armangle.tracking for the nearest-step cost: pose by pose, the limits
// narrowed to q_prev +- step (the same arcs as armangle.feasible.limit_args and
// armangle.kinematics.joint_args build, without margins), the nearest in-limit solution under
// them (nearest::nearest_range), and its step checked on the computed joints, in one call for
// the whole path.
//
// namespace armangle::track
//   struct Narrowed { ok; lim; ja; the arrays they view }
//   void narrowed_args(sign, offset, lower, upper, q, step (7,), Narrowed& out)
//   idx walk_nearest(pose (n, 4, 4), q0, step, sign, offset, lower, upper (7,), args,
//                    q_out (n, 7), psi_out (n,), gc_out (n,))
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "common.hpp"
#include "ik.hpp"
#include "nearest.hpp"
#include "plane.hpp"
#include "singular.hpp"
#include "sweep.hpp"
#include "view.hpp"

namespace armangle::track {

using V1 = View<const double, 1>;
using V2 = View<const double, 2>;
using V3 = View<const double, 3>;
using W1 = View<double, 1>;
using W2 = View<double, 2>;

constexpr int PSI[6] = {0, 1, 2, 4, 5, 6};

// numpy's maximum and minimum of two doubles (NaN propagates).
inline double np_maximum(double a, double b) { return (std::isnan(a) || a >= b) ? a : b; }
inline double np_minimum(double a, double b) { return (std::isnan(a) || a <= b) ? a : b; }

// The limits intersected with q +- step: LimitArgs and JointArgs viewing this struct's arrays
// (so it is filled in place and not copied), and whether every joint's intersection is
// non-empty (JointLimits.around).
struct Narrowed {
    bool ok = true;
    sweep::LimitArgs lim;
    ik::JointArgs ja;
    double lo[7], hi[7], start[7], width[7];
    double js[6], jw[6], cos_end[12], sin_end[12], zeros[6] = {}, ones[6] = {1, 1, 1, 1, 1, 1};
    double split_start[4], split_width[4], mid_bounds[24];
    Narrowed() = default;
    Narrowed(const Narrowed&) = delete;
    Narrowed& operator=(const Narrowed&) = delete;
};

inline void narrowed_args(V1 sign, V1 offset, V1 lower, V1 upper, V1 q, V1 step, Narrowed& n) {
    for (int j = 0; j < 7; ++j) {
        n.lo[j] = np_maximum(lower(j), q(j) - step(j));
        n.hi[j] = np_minimum(upper(j), q(j) + step(j));
    }
    n.ok = true;
    for (int j = 0; j < 7; ++j)
        if (!(n.lo[j] < n.hi[j])) n.ok = false;
    for (int j = 0; j < 7; ++j) {
        const double a = sign(j) * n.lo[j] + offset(j);
        const double b = sign(j) * n.hi[j] + offset(j);
        n.start[j] = np_minimum(a, b);
        n.width[j] = n.hi[j] - n.lo[j];
    }
    for (int m = 0; m < 6; ++m) {
        n.js[m] = n.start[PSI[m]];
        n.jw[m] = n.width[PSI[m]];
    }
    bool plain = true;
    for (int m = 0; m < 6; ++m)
        if (n.js[m] < -PI || n.js[m] + n.jw[m] > PI) plain = false;
    for (int m = 0; m < 6; ++m) {
        const double e0 = n.js[m], e1 = n.js[m] + n.jw[m];
        n.cos_end[2 * m] = std::cos(e0);
        n.cos_end[2 * m + 1] = std::cos(e1);
        n.sin_end[2 * m] = std::sin(e0);
        n.sin_end[2 * m + 1] = std::sin(e1);
    }
    const double* s = n.start;
    const double* w = n.width;
    n.split_start[0] = s[0] + s[2];
    n.split_start[1] = s[0] - s[2] - w[2];
    n.split_start[2] = s[4] + s[6];
    n.split_start[3] = s[4] - s[6] - w[6];
    n.split_width[0] = n.split_width[1] = w[0] + w[2];
    n.split_width[2] = n.split_width[3] = w[4] + w[6];
    const V1 js(n.js, {6}), jw(n.jw, {6}), zeros(n.zeros, {6});
    singular::midpoint_bounds(js, jw, zeros, plain, sweep::MIDPOINT_TOL, W2(n.mid_bounds, {6, 4}));
    sweep::LimitArgs& l = n.lim;
    l.start = js;
    l.width = jw;
    l.cos_end = V2(n.cos_end, {6, 2});
    l.sin_end = V2(n.sin_end, {6, 2});
    l.plain = plain;
    l.start4 = n.start[3];
    l.width4 = n.width[3];
    l.margin = zeros;
    l.cos_margin = V1(n.ones, {6});
    l.margin4 = 0.0;
    l.split_start = V2(n.split_start, {2, 2});
    l.split_width = V2(n.split_width, {2, 2});
    l.mid_bounds = V2(n.mid_bounds, {6, 4});
    bool identity = true;
    for (int j = 0; j < 7; ++j)
        if (sign(j) != 1.0 || offset(j) != 0.0 || n.lo[j] < -PI || n.hi[j] > PI) identity = false;
    ik::JointArgs& ja = n.ja;
    ja.sign = sign;
    ja.offset = offset;
    ja.lower = V1(n.lo, {7});
    ja.upper = V1(n.hi, {7});
    ja.start = V1(n.start, {7});
    ja.width = V1(n.width, {7});
    ja.identity = identity;
}

// Walk poses (n, 4, 4) from q0 (7,) with the nearest solution within step (7,) each step:
// joints into q_out (n, 7), arm angles into psi_out, GC indices into gc_out. Returns how many
// poses were reached (the walk stops at the first pose with none, or whose nearest solution
// fails the step or limit check on its joints).
inline idx walk_nearest(V3 pose, V1 q0, V1 step, V1 sign, V1 offset, V1 lower, V1 upper,
                        const plane::PlaneArgs& args, W2 q_out, W1 psi_out, View<std::int64_t, 1> gc_out) {
    double q_prev[7], seed_dh[7], d2[1];
    for (int j = 0; j < 7; ++j) q_prev[j] = q0(j);
    Narrowed n;
    const V1 qp(q_prev, {7});
    for (idx k = 0; k < pose.shape[0]; ++k) {
        narrowed_args(sign, offset, lower, upper, qp, step, n);
        if (!n.ok) return k;
        for (int j = 0; j < 7; ++j) seed_dh[j] = sign(j) * q_prev[j] + offset(j);
        const idx ext[3] = {1, 4, 4}, str[3] = {0, pose.stride[1], pose.stride[2]};
        const V3 one(pose[k].data, ext, str);
        const idx qe[2] = {1, 7}, qs[2] = {0, q_out.stride[1]};
        nearest::nearest_range(one, V2(q_prev, {1, 7}), V2(seed_dh, {1, 7}), args, n.lim, n.ja,
                               std::numeric_limits<double>::infinity(), W2(q_out[k].data, qe, qs),
                               View<std::int64_t, 1>(&gc_out(k), {1}), W1(&psi_out(k), {1}), W1(d2, {1}), 0, 1);
        if (gc_out(k) < 0) return k;
        for (int j = 0; j < 7; ++j) {
            const double v = q_out(k, j);
            if (!(std::abs(v - q_prev[j]) <= step(j) && lower(j) <= v && v <= upper(j))) return k;
        }
        for (int j = 0; j < 7; ++j) q_prev[j] = q_out(k, j);
    }
    return pose.shape[0];
}

}  // namespace armangle::track
