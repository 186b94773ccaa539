// Relaxation of one step of the path planner's dynamic programme (armangle.paths): for
// costs whose step part is the joint distance (or zero) and whose node part is given per
// target, the least cost of each target over the sources within the step bound, without
// materializing the pairs. The sources are sorted by one joint (the key), so that each
// target scans only those within the step bound of that joint.
#pragma once

#include <cmath>
#include <cstdint>

#include "view.hpp"

namespace armangle::relax {

// numpy's order of floats: NaN after every number.
inline bool np_less(double a, double b) { return a < b || (b != b && a == a); }

// np.searchsorted(keys, v, side="left") (right: false) on the sorted keys.
inline idx searchsorted(const View<const double, 1>& keys, double v, bool left) {
    idx lo = 0, hi = keys.shape[0];
    while (lo < hi) {
        const idx mid = lo + (hi - lo) / 2;
        const bool go_right = left ? np_less(keys(mid), v) : !np_less(v, keys(mid));
        if (go_right) lo = mid + 1;
        else hi = mid;
    }
    return lo;
}

// best[j] = min over sources i with |q_to[j] - q_from[i]| <= step (every joint) of
// c_from[i] + length_weight * |q_to[j] - q_from[i]| + node_to[j]; back[j] the source (-1:
// none, best inf). order sorts the sources by joint key, keys are those sorted values.
inline void relax(const View<const double, 2>& q_from, const View<const double, 1>& c_from,
                  const View<const std::int64_t, 1>& order, const View<const double, 1>& keys, idx key,
                  const View<const double, 2>& q_to, const View<const double, 1>& node_to,
                  const View<const double, 1>& step, double length_weight, const View<double, 1>& best,
                  const View<std::int64_t, 1>& back) {
    const idx n_to = q_to.shape[0];
    for (idx j = 0; j < n_to; ++j) {
        const idx lo = searchsorted(keys, q_to(j, key) - step(key), true);
        const idx hi = searchsorted(keys, q_to(j, key) + step(key), false);
        double bj = INFINITY;
        std::int64_t ij = -1;
        for (idx t = lo; t < hi; ++t) {
            const std::int64_t i = order(t);
            const double ci = c_from(i);
            if (!(ci < bj)) continue;  // inf sources and no-better ones (costs only grow)
            bool ok = true;
            double d2 = 0.0;
            for (int m = 0; m < 7; ++m) {
                const double d = q_to(j, m) - q_from(i, m);
                if (std::abs(d) > step(m)) {
                    ok = false;
                    break;
                }
                d2 += d * d;
            }
            if (ok) {
                const double c = length_weight != 0.0 ? ci + length_weight * std::sqrt(d2) : ci;
                if (c < bj) {
                    bj = c;
                    ij = i;
                }
            }
        }
        best(j) = ij >= 0 ? bj + node_to(j) : INFINITY;
        back(j) = ij;
    }
}

}  // namespace armangle::relax
