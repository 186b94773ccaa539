// The algorithmic singular set and the sweep's small tests (the math: the docstring of the
// Python module armangle.kernels.singular and armangle.feasible). Where theta_2 (theta_6) is
// 0 or pi only the sum (difference) of theta_1 and theta_3 (theta_5 and theta_7) is defined;
// the "split" coefficients are those of the sum, the difference and the tilt
// sin(theta_2) (cos, sin)(theta_1), each linear in (sin psi, cos psi, 1) like the joints'.
//
// namespace armangle::singular
//   constants   SINGULAR_TOL, DEGENERATE_TOL, SNAP_TOL, LIMIT_TOL, RUN_TOL, FLAT (Python _FLAT);
//               COS_TYPE[6] (configurations.COS_TYPE)
//   struct Flags { bool plus, minus; }
//   double circle_distance(a, b)
//   bool in_arc(theta, start, width, tol)
//   bool in_limits(theta, start, width, plain, tol)
//   bool off_singular(t, margin, tol)
//   void midpoint_bounds(start (6,), width (6,), margin (6,), plain, tol, out (6, 4))
//   Flags midpoint_flags(bounds (4,), cos_type, v_n, v_d, width, tol)
//   void split_coefficients_one(shoulder, wrist (2, 3, 3, 3), out (2, 6, 2, 3))
//   void split_coefficients_range(shoulder, wrist, out, g_lo, g_hi)
//   double lin(c (3,), s, co)
//   bool in_window(tilt (2, 3), psi)
//   void singular_one(coef, split (2, 6, 2, 3), singular (2, 4) out, degenerate (2, 2) int8 out)
//   void singular_range(coef, split, singular, degenerate, g_lo, g_hi)
//   template <class Lim> bool point_ok(coef, split (6, 2, 3), singular (4,), degenerate (2,) int8,
//                                      g2, g6, psi, lim, tol)
//   struct SeamRun { int first, last; }
//   SeamRun seam_run(roots (6, 8), order (48,) int8, n_real)
//   template <class Lim> int isolated_points(coef, split, sing, deg, g2, g6, roots (6, 8),
//                                      order (48,) int8, tot, lim, psi_joints (6,) int64,
//                                      points (4,) out, joints (4, 2) int64 out)
//     Lim: any struct with the LimitArgs fields used here as views: start, width, margin (6,)
//     and split_start, split_width (2, 2) (the sweep's LimitArgs).
//   void arm_plane(pose (n, 4, 4), args, x_sw (n, 3), dist (n,), theta4 (n, 2),
//                  shoulder, wrist (n, 2, 3, 3, 3), coef, split (n, 2, 6, 2, 3),
//                  singular (n, 2, 4), degenerate (n, 2, 2) int8, status (n,) int8)   all out
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "common.hpp"
#include "plane.hpp"
#include "view.hpp"

namespace armangle::singular {

using V1 = View<const double, 1>;
using V2 = View<const double, 2>;
using V3 = View<const double, 3>;
using V4 = View<const double, 4>;
using W1 = View<double, 1>;
using W2 = View<double, 2>;
using W4 = View<double, 4>;

// Tilt |sin theta_2| (|sin theta_6|) below which a point is singular.
constexpr double SINGULAR_TOL = 1e-12;
// Below this amplitude of cos theta's first harmonic (|(f0, f1)| = sin a sin phi, a the angle
// of u from the side's axis and phi the upper arm's (forearm's) angle from u) the singular
// points' phase is taken from the tilt, (f0, f1) being round-off there. A singular point needs
// a = phi, so h = phi^2 <= t^2 <= 2 STRETCH_TOL in the stretched-elbow window (docs/singular.md);
// 3e-12 is that with room, and leaves the poses above the window as they were.
constexpr double PHASE_TOL = 3e-12;
// A side whose tilt is below this at every arm angle is degenerate.
constexpr double DEGENERATE_TOL = 2e-12;
// Arm angles within this [rad] of a singular point are that point in IK.
constexpr double SNAP_TOL = 1e-14;
// Slack [rad] of the limit tests at an isolated member.
constexpr double LIMIT_TOL = 1e-10;
// Boundaries at most this far apart [rad] are one candidate point of the isolated-member test.
constexpr double RUN_TOL = 1e-9;
// Within this [rad] of 0 or pi a cosine cannot resolve an angle to the midpoint test's slack.
constexpr double FLAT = 1e-7;
// Which psi joints are cos type (theta_2, theta_6).
constexpr bool COS_TYPE[6] = {false, true, false, false, true, false};

struct Flags {
    bool plus;
    bool minus;
};

// |a - b| on the circle [rad], in [0, pi].
inline double circle_distance(double a, double b) { return std::abs(wrap_mod(a - b + PI, TWO_PI) - PI); }

// theta within the arc [start, start + width] [rad] on the circle, to tol.
inline bool in_arc(double theta, double start, double width, double tol) {
    if (width >= TWO_PI) return true;
    const double d = wrap_mod(theta - start, TWO_PI);
    return d <= width + tol || d >= TWO_PI - tol;
}

// theta within the arc [start, start + width] (plain: the arc lies in [-pi, pi]).
inline bool in_limits(double theta, double start, double width, bool plain, double tol) {
    if (plain) return theta >= start - tol && theta <= start + width + tol;
    return in_arc(theta, start, width, tol);
}

// |t| at least margin from 0 and from pi (no margin: always).
inline bool off_singular(double t, double margin, double tol) {
    if (margin <= 0.0) return true;
    const double a = std::abs(t);
    return a >= margin - tol && a <= PI - margin + tol;
}

// What the midpoint test compares with, per psi joint, into out (6, 4): a tan-type joint's arc
// widened by tol as (cos, sin) of its start and end; a cos-type joint's ranges of v = cos t in
// which +t (first two) and -t (last two) pass (2, -2 where none), NaN where the arcs are not
// plain or a bound lies within FLAT of 0 or pi.
inline void midpoint_bounds(V1 start, V1 width, V1 margin, bool plain, double tol, W2 out) {
    for (int j = 0; j < 6; ++j) {
        if (!COS_TYPE[j]) {
            const double lo = start(j) - tol, hi = start(j) + width(j) + tol;
            out(j, 0) = std::cos(lo);
            out(j, 1) = std::sin(lo);
            out(j, 2) = std::cos(hi);
            out(j, 3) = std::sin(hi);
            continue;
        }
        if (!plain) {
            for (int k = 0; k < 4; ++k) out(j, k) = NAN;
            continue;
        }
        for (int s = 0; s < 2; ++s) {
            const double sign = s == 0 ? 1.0 : -1.0;
            // sign * t in [start - tol, start + width + tol] for t in [0, pi]
            const double e0 = sign * (start(j) - tol), e1 = sign * (start(j) + width(j) + tol);
            double a = std::max(0.0, std::min(e0, e1)), b = std::min(PI, std::max(e0, e1));
            if (margin(j) > 0.0) {
                const double na = std::max(a, margin(j) - tol), nb = std::min(b, PI - margin(j) + tol);
                a = na;
                b = nb;
            }
            if ((0.0 < a && a < FLAT) || (PI - FLAT < b && b < PI)) {
                for (int k = 0; k < 4; ++k) out(j, k) = NAN;  // cos too flat to tell the angle
                break;
            }
            if (a <= b) {
                out(j, 2 * s) = std::cos(b);
                out(j, 2 * s + 1) = std::cos(a);
            } else {
                out(j, 2 * s) = 2.0;
                out(j, 2 * s + 1) = -2.0;
            }
        }
    }
}

// Whether +theta and -theta of a psi joint pass its limit (and margin) tests, from its
// midpoint_bounds row, without the angle: a cos-type joint by v_n against its ranges, a
// tan-type joint by the signs of the cross products of (v_d, v_n) with its arc's ends.
inline Flags midpoint_flags(V1 bounds, bool cos_type, double v_n, double v_d, double width, double tol) {
    if (cos_type) {
        const double v = std::min(std::max(v_n, -1.0), 1.0);
        return {bounds(0) <= v && v <= bounds(1), bounds(2) <= v && v <= bounds(3)};
    }
    const double w = width + 2.0 * tol;
    if (w >= TWO_PI) return {true, true};
    const double cs = bounds(0) * v_n - bounds(1) * v_d;
    const double ce = v_d * bounds(3) - v_n * bounds(2);
    if (w <= PI) return {cs >= 0.0 && ce >= 0.0, cs <= 0.0 && ce <= 0.0};
    return {cs >= 0.0 || ce >= 0.0, cs <= 0.0 || ce <= 0.0};
}

// Coefficients (2, 6, 2, 3) of the sum, difference and tilt per GC4 from the shoulder and
// wrist matrices (2, 3, 3, 3): rows shoulder sum, difference, tilt, then the wrist's.
inline void split_coefficients_range(V4 shoulder, V4 wrist, W4 out, int g_lo, int g_hi) {
    for (int g = g_lo; g < g_hi; ++g) {
        for (int k = 0; k < 3; ++k) {
            const V2 s = shoulder[g][k], w = wrist[g][k];
            // The shoulder's M = R_s Rx(pi/2) has columns (R_s[:, 0], R_s[:, 2], -R_s[:, 1]).
            double m00 = s(0, 0), m01 = s(0, 2), m02 = -s(0, 1), m10 = s(1, 0), m11 = s(1, 2), m12 = -s(1, 1);
            out(g, 0, 0, k) = m10 - m01;
            out(g, 0, 1, k) = m00 + m11;
            out(g, 1, 0, k) = -(m10 + m01);
            out(g, 1, 1, k) = -(m00 - m11);
            out(g, 2, 0, k) = m02;
            out(g, 2, 1, k) = m12;
            m00 = w(0, 0);
            m01 = w(0, 1);
            m02 = w(0, 2);
            m10 = w(1, 0);
            m11 = w(1, 1);
            m12 = w(1, 2);
            out(g, 3, 0, k) = m10 - m01;
            out(g, 3, 1, k) = m00 + m11;
            out(g, 4, 0, k) = -(m10 + m01);
            out(g, 4, 1, k) = -(m00 - m11);
            out(g, 5, 0, k) = m02;
            out(g, 5, 1, k) = m12;
        }
    }
}

inline void split_coefficients_one(V4 shoulder, V4 wrist, W4 out) { split_coefficients_range(shoulder, wrist, out, 0, 2); }

// c[0] s + c[1] co + c[2]: coefficients (3,) at s = sin(psi), co = cos(psi).
inline double lin(V1 c, double s, double co) { return c(0) * s + c(1) * co + c(2); }

// Whether psi lies in a singular window: the side's tilt (2, 3) is at most SINGULAR_TOL there.
inline bool in_window(V2 tilt, double psi) {
    const double s = std::sin(psi), c = std::cos(psi);
    return std::hypot(lin(tilt[0], s, c), lin(tilt[1], s, c)) <= SINGULAR_TOL;
}

// Both sides of GC4 indices g_lo..g_hi-1 of one pose classified from its joint coefficients
// and split coefficients (2, 6, 2, 3): singular (2, 4) the singular points [rad] (shoulder at
// 0, at pi, wrist at 0, at pi; NaN where none), degenerate (2, 2) 0 for a regular side, 1
// where theta is 0 at every arm angle, 2 where it is pi.
inline void singular_range(V4 coef, V4 split, W2 singular, View<std::int8_t, 2> degenerate, int g_lo, int g_hi) {
    for (int g = g_lo; g < g_hi; ++g) {
        for (int side = 0; side < 2; ++side) {
            const V2 tilt = split[g][3 * side + 2];
            const double bound = (std::hypot(tilt(0, 2), tilt(1, 2)) + std::hypot(tilt(0, 0), tilt(0, 1)) +
                                  std::hypot(tilt(1, 0), tilt(1, 1)));
            const V1 f = coef[g][1 + 3 * side][0];  // the cos-type joint's argument
            singular(g, 2 * side) = NAN;
            singular(g, 2 * side + 1) = NAN;
            if (bound <= DEGENERATE_TOL) {
                degenerate(g, side) = f(2) >= 0.0 ? 1 : 2;
                continue;
            }
            degenerate(g, side) = 0;
            double phi = std::atan2(f(0), f(1));
            if (std::hypot(f(0), f(1)) <= PHASE_TOL) {
                // cos theta's first harmonic is below the round-off of its terms (~1e-16): its
                // phase from the tilt T = A s + B c + C instead, whose |T|^2 = 1 - cos^2 has the
                // first harmonic 2 (A.C s + B.C c) = -2 f2 (f0 s + f1 c).
                const double ac = tilt(0, 0) * tilt(0, 2) + tilt(1, 0) * tilt(1, 2);
                const double bc = tilt(0, 1) * tilt(0, 2) + tilt(1, 1) * tilt(1, 2);
                const double sg = f(2) >= 0.0 ? -1.0 : 1.0;
                if (ac != 0.0 || bc != 0.0) phi = std::atan2(sg * ac, sg * bc);
            }
            for (int t = 0; t < 2; ++t) {
                double p = t == 0 ? phi : phi + PI;
                if (p > PI) p -= TWO_PI;
                const double s = std::sin(p), c = std::cos(p);
                const bool right_side = t == 0 ? lin(f, s, c) > 0.0 : lin(f, s, c) < 0.0;
                if (right_side && std::hypot(lin(tilt[0], s, c), lin(tilt[1], s, c)) <= SINGULAR_TOL) {
                    if (PI - std::abs(p) <= 1e-9 && in_window(tilt, -PI)) p = -PI;
                    singular(g, 2 * side + t) = p;
                }
            }
        }
        // A shoulder point within the wrist's singular window is the wrist's point too.
        for (int t = 0; t < 2; ++t) {
            const double ps = singular(g, t);
            if (std::isnan(ps)) continue;
            for (int u = 0; u < 2; ++u)
                if (!std::isnan(singular(g, 2 + u)) && in_window(split[g][5], ps)) singular(g, 2 + u) = ps;
        }
    }
}

inline void singular_one(V4 coef, V4 split, W2 singular, View<std::int8_t, 2> degenerate) {
    singular_range(coef, split, singular, degenerate, 0, 2);
}

// Whether the GC with signs g2, g6 of one GC4 (coef, split (6, 2, 3), singular (4,),
// degenerate (2,)) has its joints within the limits lim (theta_4 aside) at psi: on a singular
// or degenerate side some split of the sum (difference) must lie in both joints' arcs, i.e.
// the sum in the arcs' sum; elsewhere each joint is evaluated.
template <class Lim>
bool point_ok(V3 coef, V3 split, V1 singular, View<const std::int8_t, 1> degenerate, std::int64_t g2,
              std::int64_t g6, double psi, const Lim& lim, double tol) {
    (void)singular;
    const double s = std::sin(psi), c = std::cos(psi);
    for (int side = 0; side < 2; ++side) {
        const double sign = static_cast<double>(side == 0 ? g2 : g6);
        int kind = static_cast<int>(degenerate(side));
        const int j0 = 3 * side;
        if (kind == 0 && in_window(split[3 * side + 2], psi)) kind = lin(coef[j0 + 1][0], s, c) > 0.0 ? 1 : 2;
        if (kind > 0) {
            const double value = kind == 1 ? 0.0 : PI;
            if (!(in_arc(sign * value, lim.start(j0 + 1), lim.width(j0 + 1), tol) &&
                  off_singular(value, lim.margin(j0 + 1), tol)))
                return false;
            const V2 row = split[3 * side + kind - 1];
            const double total = std::atan2(lin(row[0], s, c), lin(row[1], s, c));
            if (!in_arc(total, lim.split_start(side, kind - 1), lim.split_width(side, kind - 1), tol)) return false;
            continue;
        }
        for (int j = j0; j < j0 + 3; ++j) {
            const double v_n = lin(coef[j][0], s, c);
            double t_j;
            if (j == j0 + 1) {
                t_j = sign * std::acos(std::min(std::max(v_n, -1.0), 1.0));
                if (!off_singular(t_j, lim.margin(j), tol)) return false;
            } else {
                const double v_d = lin(coef[j][1], s, c);
                t_j = std::atan2(sign * v_n, sign * v_d);
            }
            if (!in_arc(t_j, lim.start(j), lim.width(j), tol)) return false;
        }
    }
    return true;
}

// The run of boundaries through the seam of the arm angle, where -pi and pi are one angle:
// of the merged order (48,) int8 of roots (6, 8), with n_real boundaries before the padding,
// the start run 0..first and the end run last..n_real-1 when the gap from the last real
// boundary up to pi plus that from -pi up to the first is at most RUN_TOL (then they are
// one run on the circle); {-1, n_real} where they are not.
struct SeamRun {
    int first;  // last index of the run that starts at the first boundary (-1: no seam run)
    int last;   // first index of the run that ends at the last real boundary
};

inline SeamRun seam_run(V2 roots, View<const std::int8_t, 1> order, int n_real) {
    auto at = [&](int m) {
        const int o = order(m);
        return roots(o / 8, o % 8);
    };
    if (n_real < 2 || !((at(0) + PI) + (PI - at(n_real - 1)) <= RUN_TOL)) return {-1, n_real};
    int first = 0;
    while (first + 1 < n_real && at(first + 1) - at(first) <= RUN_TOL) first += 1;
    int last = n_real - 1;
    while (last - 1 > first && at(last) - at(last - 1) <= RUN_TOL) last -= 1;
    if (last <= first + 1 && at(last) - at(first) <= RUN_TOL) return {-1, n_real};  // one run all round
    return {first, last};
}

// Isolated members of one GC of one GC4 into points (4,) [rad] and the 1-based joints of
// their boundaries joints (4, 2); returns how many. A candidate is a run of boundaries at
// most RUN_TOL apart that no interval of tot reaches; it is a member where point_ok holds
// (tried at the run's middle, then at each of its boundaries). Then the run through the
// seam (seam_run: boundaries just below pi and at or just above -pi, one run on the circle
// whose halves the first pass saw as two), where neither half gave a member and no interval
// reaches the whole: tried at its boundaries from -pi up, then from pi down, its member goes
// first (a value below 0) or last among the points so that they stay in order.
template <class Lim>
int isolated_points(V3 coef, V3 split, V1 sing, View<const std::int8_t, 1> deg, std::int64_t g2, std::int64_t g6,
                    V2 roots, View<const std::int8_t, 1> order, std::int64_t tot, const Lim& lim,
                    View<const std::int64_t, 1> psi_joints, W1 points, View<std::int64_t, 2> joints) {
    auto at = [&](int m) {
        const int o = order(m);
        return roots(o / 8, o % 8);
    };
    int found = 0;
    int m0 = 0;
    while (m0 < 47 && found < 4) {
        const double v0 = at(m0);
        if (v0 >= PI) break;  // the padding at pi
        int m1 = m0;
        while (m1 < 47) {
            const double v = at(m1 + 1);
            if (v >= PI || v - at(m1) > RUN_TOL) break;
            m1 += 1;
        }
        if (m1 > m0) {
            const double v1 = at(m1);
            const int left = v0 > -PI ? m0 : 48;  // the piece that ends at the run (through the wrap)
            std::int64_t reached = (tot >> left) & 1;
            for (int p = m0 + 1; p < m1 + 2; ++p) reached |= (tot >> p) & 1;
            if (!reached) {
                for (int k = m0 - 1; k < m1 + 1; ++k) {
                    const double psi = k < m0 ? 0.5 * (v0 + v1) : at(k);
                    if (point_ok(coef, split, sing, deg, g2, g6, psi, lim, LIMIT_TOL)) {
                        points(found) = psi;
                        joints(found, 0) = psi_joints(order(m0) / 8) + 1;
                        joints(found, 1) = psi_joints(order(m1) / 8) + 1;
                        found += 1;
                        break;
                    }
                }
            }
        }
        m0 = m1 + 1;
    }
    if (found >= 4) return found;
    int n_real = 0;
    while (n_real < 48 && at(n_real) < PI) n_real += 1;
    const SeamRun seam = seam_run(roots, order, n_real);
    if (seam.first < 0) return found;
    const double lo = at(seam.first), hi = at(seam.last);
    for (int q = 0; q < found; ++q)
        if (points(q) <= lo || points(q) >= hi) return found;  // a half gave its member
    // The pieces it spans: from boundary seam.last - 1 up to pi (the padding's included) and
    // from -pi up to boundary seam.first + 1.
    if ((tot >> seam.last) | (tot & ((std::int64_t(1) << (seam.first + 2)) - 1))) return found;
    double psi = NAN;
    for (int k = 0; k <= seam.first && std::isnan(psi); ++k)
        if (point_ok(coef, split, sing, deg, g2, g6, at(k), lim, LIMIT_TOL)) psi = at(k);
    for (int k = n_real - 1; k >= seam.last && std::isnan(psi); --k)
        if (point_ok(coef, split, sing, deg, g2, g6, at(k), lim, LIMIT_TOL)) psi = at(k);
    if (std::isnan(psi)) return found;
    int slot = found;
    if (psi < 0.0) {  // before every other point
        for (int q = found; q > 0; --q) {
            points(q) = points(q - 1);
            joints(q, 0) = joints(q - 1, 0);
            joints(q, 1) = joints(q - 1, 1);
        }
        slot = 0;
    }
    points(slot) = psi;
    joints(slot, 0) = psi_joints(order(seam.last) / 8) + 1;
    joints(slot, 1) = psi_joints(order(seam.first) / 8) + 1;
    return found + 1;
}

// The arm plane of poses (n, 4, 4) with its coefficients, split coefficients and singular
// set, into the outputs (armangle.arm_plane.arm_plane).
// With bend (n,) (bend.data not null), a pose in a window takes bend(i) there (NaN: 0) and
// window (n,) gets the plane's window flag.
inline void arm_plane(V3 pose, const plane::PlaneArgs& args, W2 x_sw, W1 dist, W2 theta4, View<double, 5> shoulder,
                      View<double, 5> wrist, View<double, 5> coef, View<double, 5> split, View<double, 3> singular,
                      View<std::int8_t, 3> degenerate, View<std::int8_t, 1> status, V1 bend = V1(),
                      View<std::int8_t, 1> window = View<std::int8_t, 1>()) {
    const idx n = pose.shape[0];
    plane::PlaneWork work;
    for (idx i = 0; i < n; ++i) {
        const double b = bend.data ? bend(i) : NAN;
        const plane::PlaneResult r =
            plane::plane_one(pose[i], args, x_sw[i], theta4[i], shoulder[i], wrist[i], work, b);
        status(i) = static_cast<std::int8_t>(r.status);
        if (window.data) window(i) = static_cast<std::int8_t>(r.window);
        dist(i) = r.distance;
        plane::coefficients_one(shoulder[i], wrist[i], coef[i]);
        split_coefficients_one(shoulder[i], wrist[i], split[i]);
        singular_one(coef[i], split[i], singular[i], degenerate[i]);
    }
}

}  // namespace armangle::singular
