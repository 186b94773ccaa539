// The arm plane's per-pose kernels: pose checks, the DH chain and the arm-angle
// parameterization (the math: armangle.arm_plane.arm_plane, armangle.validation.pose_defects).
//
// namespace armangle::plane
//   constants   OK, UNREACHABLE, NONFINITE, INVALID_ROTATION, INVALID_LAST_ROW (IKStatus),
//               STRETCH_TOL, FOLD_TOL; tables SRC, ROW, COL, SGN (coefficient sources)
//   struct PlaneArgs { dh0_inv, tool_inv (4, 4); use_dh0, use_tool; geom (6,);
//                      cos_alpha, sin_alpha (7,); orth_tol, reach_tol }
//   struct PoseCheck { int status; double deviation; }
//   struct PlaneResult { int status; double distance; int window; }   WINDOW_BIT
//   struct PlaneWork (the work arrays of plane_range); PlaneWork plane_work()
//   PoseCheck pose_check(p (4, 4), tol)
//   void pose_defects(pose (n, 4, 4), tol, status (n,) int8 out, dev (n,) out)
//   void mm3(a, b, out) / mm4(a, b, out)              3x3 / 4x4 products; copy4(src, dst)
//   void dh_rot(theta, ca, sa, out (3, 3))            Rz(theta) Rx(alpha): armangle.dh.dh_rotation
//   void dh_chain(theta (7,), d (7,), ca, sa, frames (8, 4, 4) out)
//   void dh_frames(theta (n, 7), d, ca, sa, out (n, 8, 4, 4))
//   void fk(theta (n, 7), d, ca, sa, dh0, tool, use_dh0, use_tool, out (n, 4, 4))
//   void dh_pose(p, args, out, tmp)                   dh0^-1 @ p @ tool^-1
//   double wrist_vector(t07, d_bs, d_wt, x_sw (3,))   (Python: _wrist)
//   PlaneResult plane_one(p, args, x_sw (3,), theta4 (2,), shoulder, wrist (2, 3, 3, 3), work, bend = NaN)
//   PlaneResult plane_range(..., work, g_lo, g_hi, bend = NaN)   (bend: the window's, below)
//   void coefficients_one(shoulder, wrist, out (2, 6, 2, 3))
//   void coefficients_range(shoulder, wrist, out, g_lo, g_hi)
// wrap_mod is armangle::wrap_mod (common.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "common.hpp"
#include "view.hpp"

namespace armangle::plane {

using V1 = View<const double, 1>;
using V2 = View<const double, 2>;
using V3 = View<const double, 3>;
using W1 = View<double, 1>;
using W2 = View<double, 2>;
using W3 = View<double, 3>;
using W4 = View<double, 4>;

// IKStatus codes (armangle.exceptions.IKStatus).
constexpr int OK = 0;
constexpr int UNREACHABLE = 1;
constexpr int NONFINITE = 2;
constexpr int INVALID_ROTATION = 3;
constexpr int INVALID_LAST_ROW = 4;

// Within this of 1 (of -1), cos(theta_4) is 1 (-1): the elbow stretched (folded).
constexpr double STRETCH_TOL = 1e-12;
// A shoulder-wrist distance at most this times d_se + d_ew is the wrist on the shoulder.
constexpr double FOLD_TOL = 1e-12;

// Where each psi joint's numerator and denominator come from for GC2 = GC6 = +1: matrix
// (0 = R_s, 1 = R_w), row, column and sign (0: the unused denominator of a cos-type joint).
constexpr int SRC[6][2] = {{0, 0}, {0, 0}, {0, 0}, {1, 1}, {1, 1}, {1, 1}};
constexpr int ROW[6][2] = {{1, 0}, {2, 0}, {2, 2}, {1, 0}, {2, 0}, {2, 2}};
constexpr int COL[6][2] = {{1, 1}, {1, 0}, {2, 0}, {2, 2}, {2, 0}, {1, 0}};
constexpr double SGN[6][2] = {{-1.0, -1.0}, {-1.0, 0.0}, {1.0, -1.0}, {1.0, 1.0}, {1.0, 0.0}, {1.0, -1.0}};

// An arm's constants for the arm plane (armangle.arm_plane.plane_args).
struct PlaneArgs {
    V2 dh0_inv;      // (4, 4)
    V2 tool_inv;     // (4, 4)
    bool use_dh0 = false;
    bool use_tool = false;
    V1 geom;         // (d_bs, d_se, d_ew, d_wt, min reach, max reach)
    V1 cos_alpha;    // (7,)
    V1 sin_alpha;    // (7,)
    double orth_tol = 0.0;
    double reach_tol = 0.0;
};

struct PoseCheck {
    int status;
    double deviation;
};

struct PlaneResult {
    int status;
    double distance;
    int window = 0;  // 0; 1: in the stretched window, 2: in the folded one (t4 from the window)
};

// Or-ed into the status a one-pose entry reports for a pose in a window, taken at bend 0
// (no bend given): the Python wrapper then takes the window's path (armangle.arm.window).
constexpr int WINDOW_BIT = 16;

// Work arrays of plane_range: two 4x4 and seven 3x3.
struct PlaneWork {
    Small<double, 4, 4> t07, tmp;
    Small<double, 3, 3> rs0, r1, r2, m, ux, uu, m2;
};

inline PlaneWork plane_work() { return PlaneWork(); }

// (status, max |R^T R - I|) of one pose: OK, NONFINITE (deviation 0), INVALID_ROTATION (not
// proper orthonormal to tol) or INVALID_LAST_ROW (not (0, 0, 0, 1) to tol).
inline PoseCheck pose_check(V2 p, double tol) {
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            if (!std::isfinite(p(i, j))) return {NONFINITE, 0.0};
    double dev = 0.0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            const double g = std::abs(p(0, i) * p(0, j) + p(1, i) * p(1, j) + p(2, i) * p(2, j) -
                                      (i == j ? 1.0 : 0.0));
            if (g > dev || std::isnan(g)) dev = g;  // NaN sticks, as numpy's max
        }
    }
    const double det = (p(0, 0) * (p(1, 1) * p(2, 2) - p(1, 2) * p(2, 1)) -
                        p(0, 1) * (p(1, 0) * p(2, 2) - p(1, 2) * p(2, 0)) +
                        p(0, 2) * (p(1, 0) * p(2, 1) - p(1, 1) * p(2, 0)));
    if (dev > tol || det <= 0.0 || std::isnan(dev)) return {INVALID_ROTATION, dev};
    const double bottom = std::max(std::max(std::max(std::abs(p(3, 0)), std::abs(p(3, 1))), std::abs(p(3, 2))),
                                   std::abs(p(3, 3) - 1.0));
    if (bottom > tol) return {INVALID_LAST_ROW, dev};
    return {OK, dev};
}

inline void pose_defects(V3 pose, double tol, View<std::int8_t, 1> status, W1 dev) {
    const idx n = pose.shape[0];
    for (idx i = 0; i < n; ++i) {
        const PoseCheck c = pose_check(pose[i], tol);
        status(i) = static_cast<std::int8_t>(c.status);
        dev(i) = c.deviation;
    }
}

// dst = src, entry by entry (4, 4).
inline void copy4(V2 src, W2 dst) {
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) dst(i, j) = src(i, j);
}

inline void mm3(V2 a, V2 b, W2 out) {
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) out(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
}

inline void mm4(V2 a, V2 b, W2 out) {
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            out(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j) + a(i, 3) * b(3, j);
}

// Rz(theta) Rx(alpha) from the twist's cosine and sine into out (3, 3): the formula of
// armangle.dh.dh_rotation, term for term.
inline void dh_rot(double theta, double ca, double sa, W2 out) {
    const double c = std::cos(theta), s = std::sin(theta);
    const double zero = 0.0 * c;
    out(0, 0) = c;
    out(0, 1) = -s * ca;
    out(0, 2) = s * sa;
    out(1, 0) = s;
    out(1, 1) = c * ca;
    out(1, 2) = -c * sa;
    out(2, 0) = zero;
    out(2, 1) = zero + sa;
    out(2, 2) = zero + ca;
}

// Poses of DH frames 0..7 in frame 0 for one theta (7,) into frames (8, 4, 4).
inline void dh_chain(V1 theta, V1 d, V1 ca, V1 sa, W3 frames) {
    Small<double, 3, 3> rot_s;
    W2 rot = rot_s.view();
    W2 f0 = frames[0];
    f0.fill(0.0);
    for (int i = 0; i < 4; ++i) f0(i, i) = 1.0;
    for (int k = 0; k < 7; ++k) {
        dh_rot(theta(k), ca(k), sa(k), rot);
        W2 prev = frames[k], nw = frames[k + 1];
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j)
                nw(i, j) = prev(i, 0) * rot(0, j) + prev(i, 1) * rot(1, j) + prev(i, 2) * rot(2, j);
            nw(i, 3) = prev(i, 3) + d(k) * prev(i, 2);
            nw(3, i) = 0.0;
        }
        nw(3, 3) = 1.0;
    }
}

// Poses of DH frames 0..7 for DH angles theta (n, 7) into out (n, 8, 4, 4).
inline void dh_frames(V2 theta, V1 d, V1 ca, V1 sa, W4 out) {
    const idx n = theta.shape[0];
    for (idx i = 0; i < n; ++i) dh_chain(theta[i], d, ca, sa, out[i]);
}

// Tool poses dh0 @ T_07(theta) @ tool for DH angles theta (n, 7) into out (n, 4, 4).
inline void fk(V2 theta, V1 d, V1 ca, V1 sa, V2 dh0, V2 tool, bool use_dh0, bool use_tool, W3 out) {
    const idx n = theta.shape[0];
    Small<double, 8, 4, 4> frames_s;
    Small<double, 4, 4> tmp_s;
    W3 frames = frames_s.view();
    W2 tmp = tmp_s.view();
    for (idx i = 0; i < n; ++i) {
        dh_chain(theta[i], d, ca, sa, frames);
        W2 o = out[i];
        copy4(frames[7], o);
        if (use_tool) {
            mm4(o, tool, tmp);
            copy4(tmp, o);
        }
        if (use_dh0) {
            mm4(dh0, o, tmp);
            copy4(tmp, o);
        }
    }
}

// DH frame 7 in DH frame 0: dh0^-1 @ p @ tool^-1 (either factor skipped). p may be out.
inline void dh_pose(V2 p, const PlaneArgs& args, W2 out, W2 tmp) {
    copy4(p, out);
    if (args.use_dh0) {
        mm4(args.dh0_inv, out, tmp);
        copy4(tmp, out);
    }
    if (args.use_tool) {
        mm4(out, args.tool_inv, tmp);
        copy4(tmp, out);
    }
}

// Shoulder-to-wrist vector into x_sw and its length.
inline double wrist_vector(V2 t07, double d_bs, double d_wt, W1 x_sw) {
    for (int i = 0; i < 3; ++i) x_sw(i) = t07(i, 3) - d_wt * t07(i, 2);
    x_sw(2) -= d_bs;
    return std::sqrt((x_sw(0) * x_sw(0) + x_sw(1) * x_sw(1)) + x_sw(2) * x_sw(2));
}

// The arm plane of one pose into x_sw (3,), theta4 (2,), shoulder and wrist (2, 3, 3, 3) for
// GC4 indices g_lo..g_hi-1; returns the status and the shoulder-to-wrist distance (NaN for a
// malformed pose, whose plane is a finite placeholder: that of the identity pose).
inline PlaneResult plane_range(V2 p, const PlaneArgs& args, W1 x_sw, W1 theta4, W4 shoulder, W4 wrist,
                               PlaneWork& work, int g_lo, int g_hi, double bend = NAN) {
    W2 t07 = work.t07.view(), tmp = work.tmp.view(), rs0 = work.rs0.view(), r1 = work.r1.view(),
       r2 = work.r2.view(), m = work.m.view(), ux = work.ux.view(), uu = work.uu.view(), m2 = work.m2.view();
    const V1 geom = args.geom, ca = args.cos_alpha, sa = args.sin_alpha;
    const double d_bs = geom(0), d_se = geom(1), d_ew = geom(2), d_wt = geom(3), lo_reach = geom(4),
                 hi_reach = geom(5);
    int status = pose_check(p, args.orth_tol).status;
    if (status == OK) {
        dh_pose(p, args, t07, tmp);
    } else {
        t07.fill(0.0);
        for (int i = 0; i < 4; ++i) t07(i, i) = 1.0;
        dh_pose(t07, args, t07, tmp);
    }
    double dist = wrist_vector(t07, d_bs, d_wt, x_sw);
    double measured = status == OK ? dist : NAN;
    const double cos4 = (dist * dist - d_se * d_se - d_ew * d_ew) / (2.0 * d_se * d_ew);  // Eqn. 2.3
    // The wrist on the shoulder (only with d_se = d_ew, folded): u is the joint-1 axis.
    bool on_shoulder = dist <= FOLD_TOL * (d_se + d_ew);
    const double slack = FOLD_TOL * (d_se + d_ew);  // absolute round-off of |x_sw| near the fold
    const bool too_near = dist < lo_reach * (1.0 - args.reach_tol) - slack || (on_shoulder && lo_reach > slack);
    if (status == OK && (dist > hi_reach * (1.0 + args.reach_tol) || too_near)) status = UNREACHABLE;
    double t4;
    int window = 0;
    if (status == OK) {
        // Exactly stretched (folded) within STRETCH_TOL; elsewhere theta_4 = pi - C, C the
        // elbow's angle of the triangle by Kahan's formula from the three sides.
        // In the window every bend t up to sqrt(2 STRETCH_TOL) reaches the pose as well as the
        // pose can say (|x_sw| separates bends only to ~1e-15 / t rad), so the pose stands for
        // the family q(psi, t) and its sets are the union over t (docs/singular.md, "inside the
        // window"; armangle.arm.window computes it). The plane is that of `bend` there (NaN:
        // bend 0, the stretched arm) and says so in `window`; the one-pose entries or
        // WINDOW_BIT into their status for the Python wrapper. No single bend would do: near
        // a side singularity theta_1 is the azimuth of a tilt of the size of the bend, and
        // configurations of different bends at one psi and GC differ by up to pi
        // (tests/test_limit_settle.py, test_a_single_bend_cannot_hold_the_window). Kahan's
        // value, used above the window, fails the same way where theta_2 = 0 (iiwa14, q2 = 0,
        // theta_4 = -1e-4: IK at the own arm angle past a limit in 60 of 60).
        const double a = std::max(d_se, d_ew), b = std::min(d_se, d_ew);
        if (cos4 >= 1.0 - STRETCH_TOL && std::abs(dist - (a + b)) <= slack) {
            window = 1;
            t4 = std::isnan(bend) ? 0.0 : bend;
        } else if (on_shoulder || (cos4 <= -1.0 + STRETCH_TOL && std::abs(dist - (a - b)) <= slack)) {
            window = on_shoulder ? 0 : 2;
            t4 = std::isnan(bend) || on_shoulder ? PI : PI - bend;
        } else {
            const double c = std::min(std::max(dist, a - b), a + b);
            const double mu = b >= c ? c - (a - b) : b - (a - c);
            const double den = (a + (b + c)) * ((a - c) + b);
            const double half =
                den > 0.0 ? std::atan(std::sqrt(std::max(((a - b) + c) * mu, 0.0) / den)) : 0.5 * PI;
            t4 = PI - 2.0 * half;
        }
    } else {
        x_sw(0) = 0.0;
        x_sw(1) = 0.0;
        x_sw(2) = 1.0;
        dist = 1.0;
        on_shoulder = false;
        t4 = 0.5 * PI;
    }
    theta4(0) = t4;
    theta4(1) = -t4;

    double u0, u1, u2;
    if (on_shoulder) {
        u0 = 0.0;
        u1 = 0.0;
        u2 = 1.0;
        x_sw(0) = 0.0;
        x_sw(1) = 0.0;
        x_sw(2) = 0.0;
        measured = 0.0;
    } else {
        u0 = x_sw(0) / dist;
        u1 = x_sw(1) / dist;
        u2 = x_sw(2) / dist;
    }
    const double rho = std::hypot(u0, u1);
    const double theta1 = std::atan2(u1, u0);
    const double elev = std::atan2(-u2, rho);
    ux.fill(0.0);
    ux(0, 1) = -u2;
    ux(0, 2) = u1;
    ux(1, 0) = u2;
    ux(1, 2) = -u0;
    ux(2, 0) = -u1;
    ux(2, 1) = u0;
    uu(0, 0) = u0 * u0;
    uu(0, 1) = u0 * u1;
    uu(0, 2) = u0 * u2;
    uu(1, 0) = u1 * u0;
    uu(1, 1) = u1 * u1;
    uu(1, 2) = u1 * u2;
    uu(2, 0) = u2 * u0;
    uu(2, 1) = u2 * u1;
    uu(2, 2) = u2 * u2;
    mm3(ux, ux, m2);
    for (int g = g_lo; g < g_hi; ++g) {
        const double th4 = theta4(g);
        // Reference plane: theta_3 = 0, theta_1 = atan2(y_sw, x_sw); in frame 1 the wrist is
        // at (rho, -z, 0) and the elbow chain puts it at Rz(theta2) v.
        const double vx = d_ew * std::sin(th4);
        const double vy = -d_se - d_ew * std::cos(th4);
        // On the shoulder: the limit of the triangle, the upper arm square to u.
        const double ang = on_shoulder ? (g == 0 ? 0.0 : PI) : std::atan2(vy, vx);
        const double theta2 = wrap_mod(elev - ang + PI, TWO_PI) - PI;
        dh_rot(theta1, ca(0), sa(0), r1);
        dh_rot(theta2, ca(1), sa(1), r2);
        mm3(r1, r2, m);
        dh_rot(0.0, ca(2), sa(2), r1);
        mm3(m, r1, rs0);
        W3 sh = shoulder[g];
        mm3(ux, rs0, sh[0]);
        mm3(m2, rs0, sh[1]);
        mm3(uu, rs0, sh[2]);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) sh(1, i, j) = -sh(1, i, j);
        dh_rot(th4, ca(3), sa(3), r2);  // R34; R_w = R34^T R_s^T R_tip
        for (int k = 0; k < 3; ++k) {
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j)
                    m(i, j) = r2(0, i) * sh(k, j, 0) + r2(1, i) * sh(k, j, 1) + r2(2, i) * sh(k, j, 2);
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j)
                    wrist(g, k, i, j) = m(i, 0) * t07(0, j) + m(i, 1) * t07(1, j) + m(i, 2) * t07(2, j);
        }
    }
    return {status, measured, window};
}

// plane_range for both GC4.
inline PlaneResult plane_one(V2 p, const PlaneArgs& args, W1 x_sw, W1 theta4, W4 shoulder, W4 wrist,
                             PlaneWork& work, double bend = NAN) {
    return plane_range(p, args, x_sw, theta4, shoulder, wrist, work, 0, 2, bend);
}

// The psi joints' coefficients (2, 6, 2, 3) for GC4 indices g_lo..g_hi-1, each one entry
// of the shoulder or wrist matrices (2, 3, 3, 3) times a sign.
inline void coefficients_range(View<const double, 4> shoulder, View<const double, 4> wrist, W4 out, int g_lo,
                               int g_hi) {
    for (int g = g_lo; g < g_hi; ++g) {
        for (int j = 0; j < 6; ++j) {
            for (int e = 0; e < 2; ++e) {
                const V3 mat = SRC[j][e] == 0 ? shoulder[g] : wrist[g];
                const int r = ROW[j][e], c = COL[j][e];
                const double sg = SGN[j][e];
                for (int k = 0; k < 3; ++k) out(g, j, e, k) = mat(k, r, c) * sg;
            }
        }
    }
}

inline void coefficients_one(View<const double, 4> shoulder, View<const double, 4> wrist, W4 out) {
    coefficients_range(shoulder, wrist, out, 0, 2);
}

}  // namespace armangle::plane
