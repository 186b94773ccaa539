// The sweep's bit masks turned into interval endpoints (Python: armangle.kernels.bounds).
// Each GC's pieces 0..48 (piece p runs from boundary p - 1 to boundary p of its GC4's merged
// order, -pi and pi at the ends) that start and end an interval are bits of two int64 masks.
//
// namespace armangle::bounds
//   constants   GAP_TOL; GC_SIGNS[8][3], PSI_JOINTS[6] (armangle.configurations)
//   int lowest_bit(low)                          index of the one set bit of low
//   template <class Out> std::int64_t row_intervals(out, i, gc, intervals (K, 2) out,
//                                                   binding (K, 2) int64 out)
//   std::int64_t merge_gaps(intervals (K, 2), binding (K, 2) int64, k)     in place
//   template <class Out> std::int64_t intervals_width(out)            K = max(1, max count)
//   template <class Out> std::int64_t feasible_intervals(out, intervals (n, 8, K, 2) out,
//                              binding (n, 8, K, 2) int64 out, merged (n, 8) int64 out)
//     returns the kept width (the Python kernel's [:, :, :kept] slice is the caller's).
//   Out: any struct with the FeasibleArrays fields used here as views: roots (n, 2, 6, 8),
//   order (n, 2, 48) int8, starts, ends, count (n, 8) int64, points (n, 8, 4),
//   point_joints (n, 8, 4, 2) int64 (the sweep's FeasibleArrays).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "common.hpp"
#include "view.hpp"

namespace armangle::bounds {

// Intervals whose gap is at most this [rad] are one interval (a tangent root computed as two).
constexpr double GAP_TOL = 1e-14;
// The GCs' signs (GC2, GC4, GC6), in the order of configurations.GCS.
constexpr std::int64_t GC_SIGNS[8][3] = {{1, 1, 1},   {1, 1, -1},   {1, -1, 1},   {1, -1, -1},
                                         {-1, 1, 1},  {-1, 1, -1},  {-1, -1, 1},  {-1, -1, -1}};
// The psi joints (0-based joint indices).
constexpr std::int64_t PSI_JOINTS[6] = {0, 1, 2, 4, 5, 6};

// The index of the one set bit of low (a power of two).
inline int lowest_bit(std::int64_t low) { return __builtin_ctzll(static_cast<unsigned long long>(low)); }

// The intervals of pose i and GC index gc into intervals (K, 2) [rad] and binding (K, 2), in
// order; returns how many (isolated members included, as [p, p]). An endpoint at -pi or pi
// has joint 0, any other the 1-based joint of its boundary.
template <class Out>
std::int64_t row_intervals(const Out& out, idx i, int gc, View<double, 2> intervals, View<std::int64_t, 2> binding) {
    const auto& roots = out.roots;
    const auto& order = out.order;
    const int i4 = GC_SIGNS[gc][1] > 0 ? 0 : 1;
    const auto pts = out.points[i][gc];
    std::int64_t k = 0;
    int q = 0;
    const std::int64_t s_bits = out.starts(i, gc), e_bits = out.ends(i, gc);
    std::int64_t rest = s_bits | e_bits;
    while (rest) {  // the set bits in increasing order
        const std::int64_t low = rest & -rest;
        rest ^= low;
        const int p = lowest_bit(low);
        if ((s_bits >> p) & 1) {
            double lo = -PI;
            if (p > 0) {
                const int o = order(i, i4, p - 1);
                lo = roots(i, i4, o / 8, o % 8);
            }
            while (q < 4 && !std::isnan(pts(q)) && pts(q) < lo) {  // isolated points before
                intervals(k, 0) = pts(q);
                intervals(k, 1) = pts(q);
                binding(k, 0) = out.point_joints(i, gc, q, 0);
                binding(k, 1) = out.point_joints(i, gc, q, 1);
                k += 1;
                q += 1;
            }
            intervals(k, 0) = lo;
            binding(k, 0) = lo == -PI ? 0 : PSI_JOINTS[order(i, i4, p - 1) / 8] + 1;
        }
        if ((e_bits >> p) & 1) {
            if (p < 48) {
                const int o = order(i, i4, p);
                const double value = roots(i, i4, o / 8, o % 8);
                intervals(k, 1) = value;
                binding(k, 1) = value == PI ? 0 : PSI_JOINTS[o / 8] + 1;
            } else {
                intervals(k, 1) = PI;
            }
            k += 1;
        }
    }
    while (q < 4 && !std::isnan(pts(q))) {
        intervals(k, 0) = pts(q);
        intervals(k, 1) = pts(q);
        binding(k, 0) = out.point_joints(i, gc, q, 0);
        binding(k, 1) = out.point_joints(i, gc, q, 1);
        k += 1;
        q += 1;
    }
    return k;
}

// Join, in place, consecutive intervals of one row whose gap is at most GAP_TOL (the later
// one's upper end and binding kept); returns the new count and NaN-pads (0-pads the binding
// of) the rows freed.
inline std::int64_t merge_gaps(View<double, 2> intervals, View<std::int64_t, 2> binding, std::int64_t k) {
    std::int64_t m = 0;
    for (std::int64_t j = 1; j < k; ++j) {
        if (intervals(j, 0) - intervals(m, 1) <= GAP_TOL) {
            intervals(m, 1) = std::max(intervals(m, 1), intervals(j, 1));
            binding(m, 1) = binding(j, 1);
        } else {
            m += 1;
            if (m != j) {
                intervals(m, 0) = intervals(j, 0);
                intervals(m, 1) = intervals(j, 1);
                binding(m, 0) = binding(j, 0);
                binding(m, 1) = binding(j, 1);
            }
        }
    }
    m = k > 0 ? m + 1 : 0;
    for (std::int64_t j = m; j < k; ++j) {
        intervals(j, 0) = NAN;
        intervals(j, 1) = NAN;
        binding(j, 0) = 0;
        binding(j, 1) = 0;
    }
    return m;
}

// K of feasible_intervals: the largest count, at least 1.
template <class Out>
std::int64_t intervals_width(const Out& out) {
    const idx n = out.count.shape[0];
    std::int64_t kmax = 1;
    for (idx i = 0; i < n; ++i)
        for (int gc = 0; gc < 8; ++gc) kmax = std::max(kmax, static_cast<std::int64_t>(out.count(i, gc)));
    return kmax;
}

// feasible_intervals (below) of poses first..stop-1 only: their rows of the outputs; returns
// how many of the K columns those rows use (at least 1).
template <class Out>
std::int64_t feasible_intervals_range(const Out& out, View<double, 4> intervals, View<std::int64_t, 4> binding,
                                      View<std::int64_t, 2> merged, idx first, idx stop) {
    std::int64_t kept = 1;
    for (idx i = first; i < stop; ++i) {
        intervals[i].fill(NAN);
        binding[i].fill(0);
        for (int gc = 0; gc < 8; ++gc) {
            const std::int64_t k = row_intervals(out, i, gc, intervals[i][gc], binding[i][gc]);
            merged(i, gc) = merge_gaps(intervals[i][gc], binding[i][gc], k);
            kept = std::max(kept, merged(i, gc));
        }
    }
    return kept;
}

// Intervals (n, 8, K, 2) [rad], NaN-padded, their binding joints (n, 8, K, 2), 0-padded,
// and their count merged (n, 8): row_intervals of every pose and GC with round-off gaps
// merged; K = intervals_width(out). Returns how many of the K columns are used (at least 1).
template <class Out>
std::int64_t feasible_intervals(const Out& out, View<double, 4> intervals, View<std::int64_t, 4> binding,
                                View<std::int64_t, 2> merged) {
    return feasible_intervals_range(out, intervals, binding, merged, 0, out.count.shape[0]);
}

}  // namespace armangle::bounds
