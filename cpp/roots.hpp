// The boundary roots of the sweep: the closed-form roots of a sin(psi) + b cos(psi) = k,
// their sort and merge, and the test of a joint touching a limit (Python:
// armangle.kernels.roots).
//
// namespace armangle::roots
//   std::pair<double, double> trig_roots(a, b, k, tangent_tol, scale = 0)   NaN where none
//   std::pair<double, double> polar_roots(r, phi, k, tangent_tol, scale = 0)
//   void sort8(r (8,))                                                      in place
//   std::pair<double, double> joint_roots(ea, eb, ec, tangent_tol, skip, scale, r = -1, phi = 0)
//                                                                          pi where none
//   bool touching(ok_g (2, 6, 9) bool, roots_g (6, 8), j, k)
//   bool seam_touching(ok_g (2, 6, 9) bool, roots_g (6, 8), j)
//   MergeOrder merge_order(roots_g (6, 8), heads (6,) int64 work, order_g (48,) int8 out)
//     struct MergeOrder { std::int64_t nz; std::int64_t n_real; }
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "common.hpp"
#include "singular.hpp"
#include "view.hpp"

namespace armangle::roots {

using singular::RUN_TOL;

// trig_roots with r = hypot(a, b) and phi = atan2(a, b) given (equations that share (a, b)
// share them). Where |k| exceeds r by at most tangent_tol (r + scale) (round-off; scale is
// the size of the terms whose difference k is) the root is the tangent one.
inline std::pair<double, double> polar_roots(double r, double phi, double k, double tangent_tol,
                                             double scale = 0.0) {
    if (!(r > 0.0 && std::abs(k) <= r + tangent_tol * (r + scale))) return {NAN, NAN};
    double ratio = k / r;
    ratio = std::min(std::max(ratio, -1.0), 1.0);
    const double delta = std::acos(ratio);
    double r1 = phi + delta, r2 = phi - delta;
    // phi +- delta lies in [-2 pi, 2 pi]: one shift wraps it; a root at pi itself is -pi
    // (pi pads the sorted boundary lists, and is the same point).
    if (r1 >= PI) {
        r1 -= TWO_PI;
    } else if (r1 < -PI) {
        r1 += TWO_PI;
    }
    if (r2 >= PI) {
        r2 -= TWO_PI;
    } else if (r2 < -PI) {
        r2 += TWO_PI;
    }
    return {r1, r2};
}

// Both roots of a sin(psi) + b cos(psi) = k in [-pi, pi], NaN where none.
inline std::pair<double, double> trig_roots(double a, double b, double k, double tangent_tol, double scale = 0.0) {
    return polar_roots(std::hypot(a, b), std::atan2(a, b), k, tangent_tol, scale);
}

// Sort the 8 values of r in place (insertion sort: most are pi padding, in order).
inline void sort8(View<double, 1> r) {
    for (int k = 1; k < 8; ++k) {
        const double v = r(k);
        int m = k - 1;
        while (m >= 0 && r(m) > v) {
            r(m + 1) = r(m);
            m -= 1;
        }
        r(m + 1) = v;
    }
}

// Both roots of ea sin + eb cos + ec = 0 (pi where none, or where skip, which computes
// nothing); r and phi: hypot(ea, eb) and atan2(ea, eb) where the caller has them (r < 0:
// computed here).
inline std::pair<double, double> joint_roots(double ea, double eb, double ec, double tangent_tol, bool skip,
                                             double scale, double r = -1.0, double phi = 0.0) {
    if (skip) return {PI, PI};
    if (r < 0.0) {
        r = std::hypot(ea, eb);
        phi = std::atan2(ea, eb);
    }
    const auto [r1, r2] = polar_roots(r, phi, -ec, tangent_tol, scale);
    return {std::isnan(r1) ? PI : r1, std::isnan(r2) ? PI : r2};
}

// Joint j is out of its limits on both sides of its run of boundaries (at most RUN_TOL
// apart) through k and k + 1, for one sign of its GC entry: it touches a limit there.
// ok_g (2, 6, 9) are the pieces' flags, roots_g (6, 8) the boundaries.
inline bool touching(View<const bool, 3> ok_g, View<const double, 2> roots_g, int j, int k) {
    int lo = k, hi = k + 1;
    while (lo > 0 && roots_g(j, lo - 1) >= roots_g(j, lo) - RUN_TOL) lo -= 1;
    while (hi < 7 && roots_g(j, hi + 1) <= roots_g(j, hi) + RUN_TOL && roots_g(j, hi + 1) < PI) hi += 1;
    // At -pi the piece before is the last one (through the wrap; padding pieces repeat it).
    const int before = roots_g(j, lo) <= -PI + RUN_TOL ? 8 : lo;
    for (int s = 0; s < 2; ++s)
        if (!ok_g(s, j, before) && !ok_g(s, j, hi + 1)) return true;
    return false;
}

// Joint j has boundaries on both sides of the seam (its last real one within RUN_TOL below
// pi, its first at or just above -pi) and is out of its limits, for one sign of its GC entry,
// on both sides of that run through pi: it touches a limit at the seam.
inline bool seam_touching(View<const bool, 3> ok_g, View<const double, 2> roots_g, int j) {
    int lo = 7;
    while (lo > 0 && roots_g(j, lo) >= PI) lo -= 1;
    int hi = 0;
    while (hi < lo && roots_g(j, hi + 1) <= roots_g(j, hi) + RUN_TOL) hi += 1;
    while (lo > hi + 1 && roots_g(j, lo - 1) >= roots_g(j, lo) - RUN_TOL) lo -= 1;
    if (lo <= hi) return false;  // every boundary of j in the run
    for (int s = 0; s < 2; ++s)
        if (!ok_g(s, j, lo) && !ok_g(s, j, hi + 1)) return true;
    return false;
}

struct MergeOrder {
    std::int64_t nz;      // bits of the non-zero-width pieces (piece p: boundary p - 1 to p)
    std::int64_t n_real;  // how many boundaries come before the padding at pi
};

// The 48 boundaries of one GC4 (6, 8), each joint's sorted, in increasing order: a stable
// merge (ties in joint order) into order_g (48,) as flat indices j * 8 + k; heads (6,) is
// work space.
inline MergeOrder merge_order(View<const double, 2> roots_g, View<std::int64_t, 1> heads,
                              View<std::int8_t, 1> order_g) {
    heads.fill(0);
    double prev = -PI;
    std::int64_t nz = 0;
    std::int64_t m = 0;
    std::int64_t n_real = 48;
    while (m < 48) {
        int best = -1;
        for (int j = 0; j < 6; ++j)
            if (heads(j) < 8 && (best < 0 || roots_g(j, heads(j)) < roots_g(best, heads(best)))) best = j;
        const double value = roots_g(best, heads(best));
        if (value == PI) {  // only the padding at pi is left: its order among itself is free
            n_real = m;
            for (int j = 0; j < 6; ++j) {
                while (heads(j) < 8) {
                    order_g(m) = static_cast<std::int8_t>(j * 8 + heads(j));
                    heads(j) += 1;
                    if (PI > prev) nz |= std::int64_t(1) << m;
                    prev = PI;
                    m += 1;
                }
            }
            break;
        }
        order_g(m) = static_cast<std::int8_t>(best * 8 + heads(best));
        heads(best) += 1;
        if (value > prev) nz |= std::int64_t(1) << m;
        prev = value;
        m += 1;
    }
    if (PI > prev) nz |= std::int64_t(1) << 48;
    return {nz, n_real};
}

}  // namespace armangle::roots
