// The feasible-set kernels of one call with the arm's constants and limits packed in one
// float64 array: the one-pose feasible sets as two flat arrays (feasible_flat), the
// closed-form limit-avoiding arm angle of the same sweep (avoiding_range, avoiding_one) and
// the per-pose values of a capability map (capability_range). The math is in the Python
// docs: armangle.feasible (the sets), armangle.limit_avoidance (the trace objective).
//
// namespace armangle::packed
//   constants   LIMIT_PACK_SIZE, FLAT_FIXED, INT_FIXED, MID_PACK_SIZE, MAX_INTERVALS, ONE_SIZES
//   sweep::LimitArgs unpack_limits(p (84,))           views into the pack
//   struct PoseWork                                   one pose's plane and sweep arrays
//   struct OneRow                                     a one-row FeasibleArrays
//   struct Flat                                       feasible_flat's two arrays (fixed size)
//   void feasible_flat(pose (4, 4), pack, g_lo, g_hi, Flat& out)
//   std::array<double, 3> avoidance_coefficients(shoulder, wrist, mid (18,), g)
//   double nearest_member(iv (K, 2), k, psi)
//   void avoiding_range(pose (n, 4, 4), pack, gcs (n,), psi_star, psi_feasible (n, 8), status (n,))
//   AvoidOne avoiding_one(pose (4, 4), pack, gc)
//   void capability_range(pose (n, 4, 4), pack, count, measure, largest, value (n, 8))
// pack_limits stays in Python (armangle.feasible.pack_limits).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "bounds.hpp"
#include "common.hpp"
#include "ik.hpp"
#include "plane.hpp"
#include "singular.hpp"
#include "sweep.hpp"
#include "view.hpp"

namespace armangle::packed {

using V1 = View<const double, 1>;
using V2 = View<const double, 2>;
using V3 = View<const double, 3>;
using V4 = View<const double, 4>;
using W1 = View<double, 1>;
using W2 = View<double, 2>;
using W4 = View<double, 4>;

// Entries of the packed LimitArgs after the plane's.
constexpr idx LIMIT_PACK_SIZE = 84;
// Fixed leading entries of feasible_flat's float array (roots 96, singular 8) and of its
// integer array (status, K, count 8, theta4_ok 8, bits 24, degenerate 4).
constexpr idx FLAT_FIXED = 104;
constexpr idx INT_FIXED = 46;
// Entries after those of an avoidance pack: the mid-range shoulder and wrist rotations.
constexpr idx MID_PACK_SIZE = 18;
// Most intervals of one GC's set: 25 from the 49 pieces between 48 boundaries, and 4
// isolated members.
constexpr idx MAX_INTERVALS = 29;
// The work-buffer sizes (float64, int8, bool, int64) of one pose's plane and sweep in the
// compiled kernels this replaced; kept for the constants' parity test (here the work lives
// in PoseWork and OneRow).
constexpr idx ONE_SIZES[4] = {496, 105, 224, 112};

// The GC table (armangle.configurations.GC_SIGNS): signs of (GC2, GC4, GC6) per GC index.
using bounds::GC_SIGNS;

// The GC4 index (0: elbow +, 1: elbow -) of GC index gc.
inline int gc4_of(int gc) { return GC_SIGNS[gc][1] > 0 ? 0 : 1; }

// The LimitArgs of a pack_limits array p (84 entries, contiguous): views into it.
inline sweep::LimitArgs unpack_limits(const double* p) {
    sweep::LimitArgs l;
    l.start = V1(p + 0, {6});
    l.width = V1(p + 6, {6});
    l.cos_end = V2(p + 12, {6, 2});
    l.sin_end = V2(p + 24, {6, 2});
    l.plain = p[36] != 0.0;
    l.start4 = p[37];
    l.width4 = p[38];
    l.margin = V1(p + 39, {6});
    l.cos_margin = V1(p + 45, {6});
    l.margin4 = p[51];
    l.split_start = V2(p + 52, {2, 2});
    l.split_width = V2(p + 56, {2, 2});
    l.mid_bounds = V2(p + 60, {6, 4});
    return l;
}

// One pose's arm plane and sweep: the unpacked arguments and every work array, on the stack.
struct PoseWork {
    plane::PlaneArgs args;
    sweep::LimitArgs lim;
    plane::PlaneWork work;
    double x_sw[3];
    double theta4[2];
    double shoulder[54];
    double wrist[54];
    double coef[72];
    double split[72];
    double sing[8];
    std::int8_t deg[4];
    bool ok[216];

    // The arguments of a feasible pack (the plane's PLANE_PACK_SIZE entries, then the limits).
    explicit PoseWork(const double* pack)
        : args(ik::unpack_plane(pack)), lim(unpack_limits(pack + ik::PLANE_PACK_SIZE)) {}
    PoseWork(const plane::PlaneArgs& a, const sweep::LimitArgs& l) : args(a), lim(l) {}
    W1 x_sw_v() { return W1(x_sw, {3}); }
    W1 theta4_v() { return W1(theta4, {2}); }
    W4 shoulder_v() { return W4(shoulder, {2, 3, 3, 3}); }
    W4 wrist_v() { return W4(wrist, {2, 3, 3, 3}); }
    W4 coef_v() { return W4(coef, {2, 6, 2, 3}); }
    W4 split_v() { return W4(split, {2, 6, 2, 3}); }
    W2 sing_v() { return W2(sing, {2, 4}); }
    View<std::int8_t, 2> deg_v() { return View<std::int8_t, 2>(deg, {2, 2}); }
    View<bool, 4> ok_v() { return View<bool, 4>(ok, {2, 2, 6, 9}); }
};

// A FeasibleArrays of one row, its arrays on the stack (point_joints zeros, as
// sweep.feasible_arrays makes them).
struct OneRow {
    std::int8_t status[1];
    double roots[96];
    std::int64_t bits[24];
    double singular[8];
    std::int8_t degenerate[4];
    bool theta4_ok[8];
    std::int8_t order[96];
    std::int64_t starts[8];
    std::int64_t ends[8];
    std::int64_t count[8];
    double points[32];
    std::int64_t point_joints[64] = {};

    sweep::FeasibleArrays view() {
        sweep::FeasibleArrays o;
        o.status = View<std::int8_t, 1>(status, {1});
        o.roots = View<double, 4>(roots, {1, 2, 6, 8});
        o.bits = View<std::int64_t, 4>(bits, {1, 2, 2, 6});
        o.singular = View<double, 3>(singular, {1, 2, 4});
        o.degenerate = View<std::int8_t, 3>(degenerate, {1, 2, 2});
        o.theta4_ok = View<bool, 2>(theta4_ok, {1, 8});
        o.order = View<std::int8_t, 3>(order, {1, 2, 48});
        o.starts = View<std::int64_t, 2>(starts, {1, 8});
        o.ends = View<std::int64_t, 2>(ends, {1, 8});
        o.count = View<std::int64_t, 2>(count, {1, 8});
        o.points = View<double, 3>(points, {1, 8, 4});
        o.point_joints = View<std::int64_t, 4>(point_joints, {1, 8, 4, 2});
        return o;
    }
};

// The arm plane of one pose (4, 4) for GC4 g_lo..g_hi-1 into w; returns its status.
inline int plane_pose(V2 pose, PoseWork& w, int g_lo, int g_hi) {
    return plane::plane_range(pose, w.args, w.x_sw_v(), w.theta4_v(), w.shoulder_v(), w.wrist_v(), w.work, g_lo,
                              g_hi)
        .status;
}

// The sweep of the plane in w of a pose of status st into row 0 of out for GC4 g_lo..g_hi-1.
inline void sweep_plane(int st, PoseWork& w, const sweep::FeasibleArrays& out, int g_lo, int g_hi) {
    W2 sing = w.sing_v();
    View<std::int8_t, 2> deg = w.deg_v();
    sing.fill(NAN);
    deg.fill(0);
    W4 coef = w.coef_v(), split = w.split_v();
    plane::coefficients_range(w.shoulder_v(), w.wrist_v(), coef, g_lo, g_hi);
    singular::split_coefficients_range(w.shoulder_v(), w.wrist_v(), split, g_lo, g_hi);
    singular::singular_range(coef, split, sing, deg, g_lo, g_hi);
    sweep::sweep_gc4(coef, split, sing, deg, w.theta4_v(), st, w.lim, out, 0, w.ok_v(), g_lo, g_hi);
    sweep::clear_gcs(out, 0, g_lo, g_hi);
}

// feasible_flat's result: the float array (FLAT_FIXED + 16 k entries) and the integer array
// (INT_FIXED + 16 k), k = n[1]; sized for the largest k.
struct Flat {
    double f[FLAT_FIXED + 16 * MAX_INTERVALS];
    std::int64_t n[INT_FIXED + 16 * MAX_INTERVALS];
    idx k() const { return static_cast<idx>(n[1]); }
    idx f_size() const { return FLAT_FIXED + 16 * k(); }
    idx n_size() const { return INT_FIXED + 16 * k(); }
};

// The feasible sets of one pose (4, 4) for the GC4 indices g_lo..g_hi-1 (the arithmetic of
// sweep.feasible_sets), as two flat arrays: float64 roots (2, 6, 8), singular (2, 4), then
// intervals (8, K, 2) from FLAT_FIXED; int64 status, K, merged count (8), theta4_ok (8),
// bits (2, 2, 6), degenerate (2, 2), then binding (8, K, 2) from INT_FIXED. K is the largest
// merged count, at least 1. The GCs of a GC4 outside the range have empty sets, its roots
// and singular points are NaN and its bits 0. ``pack``: the plane's PLANE_PACK_SIZE entries,
// then pack_limits (contiguous).
inline void feasible_flat(V2 pose, const double* pack, int g_lo, int g_hi, Flat& res, double bend = NAN) {
    PoseWork w(pack);
    OneRow row;
    const sweep::FeasibleArrays out = row.view();
    for (double& r : row.roots) r = NAN;
    for (std::int64_t& b : row.bits) b = 0;
    const plane::PlaneResult pr =
        plane::plane_range(pose, w.args, w.x_sw_v(), w.theta4_v(), w.shoulder_v(), w.wrist_v(), w.work, g_lo, g_hi, bend);
    const int st = pr.status;
    sweep_plane(st, w, out, g_lo, g_hi);
    // Each GC's intervals into its row of (8, MAX_INTERVALS, 2), merged; then the rows
    // compacted to the largest merged count (what is beyond a row's count is NaN / 0).
    double iv[8 * MAX_INTERVALS * 2];
    std::int64_t binding[8 * MAX_INTERVALS * 2];
    for (double& v : iv) v = NAN;
    std::memset(binding, 0, sizeof binding);
    idx kept = 1;
    for (int gc = 0; gc < 8; ++gc) {
        W2 ivg(iv + gc * MAX_INTERVALS * 2, {MAX_INTERVALS, 2});
        View<std::int64_t, 2> bg(binding + gc * MAX_INTERVALS * 2, {MAX_INTERVALS, 2});
        const idx k = bounds::row_intervals(out, 0, gc, ivg, bg);
        res.n[2 + gc] = bounds::merge_gaps(ivg, bg, k);
        kept = std::max<idx>(kept, res.n[2 + gc]);
    }
    for (int gc = 0; gc < 8; ++gc) {
        std::memcpy(res.f + FLAT_FIXED + gc * kept * 2, iv + gc * MAX_INTERVALS * 2, sizeof(double) * kept * 2);
        std::memcpy(res.n + INT_FIXED + gc * kept * 2, binding + gc * MAX_INTERVALS * 2,
                    sizeof(std::int64_t) * kept * 2);
    }
    std::memcpy(res.f, row.roots, sizeof(double) * 96);
    std::memcpy(res.f + 96, row.singular, sizeof(double) * 8);
    res.n[0] = st | (pr.window != 0 && st == plane::OK && std::isnan(bend) ? plane::WINDOW_BIT : 0);
    res.n[1] = kept;
    for (int gc = 0; gc < 8; ++gc) res.n[10 + gc] = row.theta4_ok[gc] ? 1 : 0;
    for (int j = 0; j < 24; ++j) res.n[18 + j] = row.bits[j];
    for (int j = 0; j < 4; ++j) res.n[42 + j] = row.degenerate[j];
}

// (a, b, c) of the mean trace objective of GC4 index g (armangle.limit_avoidance) from the
// shoulder and wrist matrices (2, 3, 3, 3) and the mid-range rotations mid (18,: shoulder then
// wrist, row-major), summed in one fixed order.
inline std::array<double, 3> avoidance_coefficients(V4 shoulder, V4 wrist, V1 mid, int g) {
    std::array<double, 3> out{};
    for (int k = 0; k < 3; ++k) {
        double t = 0.0;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) t += shoulder(g, k, r, c) * mid(3 * r + c);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) t += wrist(g, k, r, c) * mid(9 + 3 * r + c);
        out[k] = 0.5 * t;
    }
    return out;
}

// The member of the first k sorted intervals (K, 2) [rad] nearest psi in (-pi, pi] along the
// circle (-pi and pi identified; the first of equally near ends), or NaN when k is 0.
inline double nearest_member(V2 iv, idx k, double psi) {
    if (k == 0) return NAN;
    const double alt = psi > 0 ? psi - TWO_PI : psi + TWO_PI;
    double best = NAN, dist = std::numeric_limits<double>::infinity();
    for (idx j = 0; j < k; ++j) {
        const double lo = iv(j, 0), hi = iv(j, 1);
        if ((lo <= psi && psi <= hi) || (lo <= alt && alt <= hi)) return psi;
        for (int side = 0; side < 2; ++side) {
            const double e = side == 0 ? lo : hi;
            const double d = std::abs(wrap_mod(e - psi + PI, TWO_PI) - PI);
            if (d < dist) {
                best = e;
                dist = d;
            }
        }
    }
    return best;
}

struct PsiStar {
    std::array<double, 3> abc;
    double psi;
};

// (a, b, c) of GC4 index g4 and its maximizer psi* = atan2(a, b) in (-pi, pi] [rad].
inline PsiStar psi_star_of(V4 shoulder, V4 wrist, V1 mid, int g4) {
    const std::array<double, 3> abc = avoidance_coefficients(shoulder, wrist, mid, g4);
    const double p = std::atan2(abc[0], abc[1]);
    return {abc, p == -PI ? PI : p};
}

// The work of avoiding_range and capability_range: the pose work, a one-row FeasibleArrays
// and the intervals of one GC.
struct AvoidWork {
    PoseWork w;
    OneRow row;
    sweep::FeasibleArrays out;
    V1 mid;
    double iv[MAX_INTERVALS * 2];
    std::int64_t binding[MAX_INTERVALS * 2];
    explicit AvoidWork(const double* pack)
        : w(pack), out(row.view()), mid(pack + ik::PLANE_PACK_SIZE + LIMIT_PACK_SIZE, {MID_PACK_SIZE}) {}
    W2 iv_v() { return W2(iv, {MAX_INTERVALS, 2}); }
    View<std::int64_t, 2> binding_v() { return View<std::int64_t, 2>(binding, {MAX_INTERVALS, 2}); }
    // The merged intervals of GC gc (row 0 of out) into iv; returns their count.
    idx intervals(int gc) {
        W2 ivv = iv_v();
        View<std::int64_t, 2> b = binding_v();
        return bounds::merge_gaps(ivv, b, bounds::row_intervals(out, 0, gc, ivv, b));
    }
};

// The limit-avoiding arm angle of poses (n, 4, 4) for GC indices gcs (n,), -1 for all 8:
// psi* (n, 8) [rad] of the mean trace objective and the nearest feasible member (NaN where the
// GC's set is empty), with each pose's status (n,). pack: the feasible pack followed by the
// MID_PACK_SIZE mid-range rotations. GCs not asked for are NaN.
inline void avoiding_range(V3 pose, const double* pack, View<const std::int64_t, 1> gcs, W2 psi_star,
                           W2 psi_feasible, View<std::int64_t, 1> status) {
    AvoidWork a(pack);
    const V4 shoulder = a.w.shoulder_v(), wrist = a.w.wrist_v();
    for (idx i = 0; i < pose.shape[0]; ++i) {
        const int gc = static_cast<int>(gcs(i));
        int g_lo = 0, g_hi = 2;
        if (gc >= 0) {
            g_lo = GC_SIGNS[gc][1] > 0 ? 0 : 1;
            g_hi = g_lo + 1;
        }
        const int st = plane_pose(pose[i], a.w, g_lo, g_hi);
        sweep_plane(st, a.w, a.out, g_lo, g_hi);
        status(i) = st;
        for (int g = 0; g < 8; ++g) {
            psi_star(i, g) = psi_feasible(i, g) = NAN;
            const int g4 = gc4_of(g);
            if ((gc >= 0 && g != gc) || g4 < g_lo || g4 >= g_hi) continue;
            const double p = psi_star_of(shoulder, wrist, a.mid, g4).psi;
            psi_star(i, g) = p;
            const idx k = a.intervals(g);
            psi_feasible(i, g) = nearest_member(a.iv_v(), k, p);
        }
    }
}

struct AvoidOne {
    std::int64_t status;
    double psi;
};

// avoiding_range of one pose (4, 4) and GC index gc: (status, the feasible limit-avoiding arm
// angle [rad], NaN where the set is empty).
inline AvoidOne avoiding_one(V2 pose, const double* pack, int gc) {
    double ps[8], pf[8];
    std::int64_t st[1];
    const std::int64_t g[1] = {gc};
    const idx ext[3] = {1, 4, 4}, str[3] = {0, pose.stride[0], pose.stride[1]};
    const V3 poses(pose.data, ext, str);
    avoiding_range(poses, pack, View<const std::int64_t, 1>(g, {1}), W2(ps, {1, 8}), W2(pf, {1, 8}),
                   View<std::int64_t, 1>(st, {1}));
    return {st[0], pf[gc]};
}

// Per pose of (n, 4, 4) and GC, what a capability map stores (armangle.map_values): the number
// of intervals (n, 8), the feasible measure [rad] (n, 8), the longest arc [rad] (n, 8; an arc
// through +-pi counted whole) and the mean trace objective at the limit-avoiding feasible arm
// angle (n, 8; NaN where the set is empty), from one sweep per pose under the pack's limits
// (the avoiding_range pack). Poses IK cannot take have empty sets.
inline void capability_range(V3 pose, const double* pack, View<std::int64_t, 2> count, W2 measure, W2 largest,
                             W2 value) {
    AvoidWork a(pack);
    const V4 shoulder = a.w.shoulder_v(), wrist = a.w.wrist_v();
    const V2 iv = a.iv_v();
    for (idx i = 0; i < pose.shape[0]; ++i) {
        // A pose IK cannot take has empty sets, what its sweep would find: it is skipped.
        if (plane_pose(pose[i], a.w, 0, 2) != plane::OK) {
            for (int g = 0; g < 8; ++g) {
                count(i, g) = 0;
                measure(i, g) = 0.0;
                largest(i, g) = 0.0;
                value(i, g) = NAN;
            }
            continue;
        }
        sweep_plane(plane::OK, a.w, a.out, 0, 2);
        // The objective and its maximizer depend on the GC4 only: once per GC4.
        const PsiStar s0 = psi_star_of(shoulder, wrist, a.mid, 0);
        const PsiStar s1 = psi_star_of(shoulder, wrist, a.mid, 1);
        for (int g = 0; g < 8; ++g) {
            const idx k = a.intervals(g);
            count(i, g) = k;
            double total = 0.0, longest = 0.0;
            for (idx j = 0; j < k; ++j) {
                const double wd = iv(j, 1) - iv(j, 0);
                total += wd;
                longest = std::max(longest, wd);
            }
            if (k >= 2 && iv(0, 0) <= -PI && iv(k - 1, 1) >= PI)
                longest = std::max(longest, (iv(0, 1) - iv(0, 0)) + (iv(k - 1, 1) - iv(k - 1, 0)));
            measure(i, g) = total;
            largest(i, g) = longest;
            value(i, g) = NAN;
            if (k > 0) {
                const PsiStar& s = GC_SIGNS[g][1] > 0 ? s0 : s1;
                const double p = nearest_member(iv, k, s.psi);
                value(i, g) = s.abc[0] * std::sin(p) + s.abc[1] * std::cos(p) + s.abc[2];
            }
        }
    }
}

}  // namespace armangle::packed
