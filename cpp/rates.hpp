// Joint rates in the arm angle: the largest |d theta_i / d psi| over the psi joints of a
// pose's arm plane at many arm angles (Python: armangle.kernels.rates; used by the
// Chebyshev search for its local resolution).
//
// namespace armangle::rates
//   constant    COS_TYPE[6] (configurations.COS_TYPE)
//   void joint_rates(coef (poses, 2, 6, 2, 3), psi (n,), pose (n,) int64, gc4 (n,) int64,
//                    out (n,))
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "view.hpp"

namespace armangle::rates {

constexpr bool COS_TYPE[6] = {false, true, false, false, true, false};

// out[k] = the largest |d theta / d psi| over the psi joints at psi[k] for pose pose[k] and
// elbow gc4[k]: tan type |u' v - u v'| / (u^2 + v^2), cos type |w'| / sqrt(1 - w^2); NaN
// where one is 0 / 0 (an exact singular point), inf where a rate is x / 0 with x != 0.
inline void joint_rates(View<const double, 5> coef, View<const double, 1> psi, View<const std::int64_t, 1> pose,
                        View<const std::int64_t, 1> gc4, View<double, 1> out) {
    const idx n = psi.shape[0];
    for (idx k = 0; k < n; ++k) {
        const double s = std::sin(psi(k)), c = std::cos(psi(k));
        const std::int64_t g = gc4(k), p = pose(k);
        double best = 0.0;
        for (int j = 0; j < 6; ++j) {
            const double u = coef(p, g, j, 0, 0) * s + coef(p, g, j, 0, 1) * c + coef(p, g, j, 0, 2);
            const double du = coef(p, g, j, 0, 0) * c - coef(p, g, j, 0, 1) * s;
            double num, den;
            if (COS_TYPE[j]) {
                den = std::sqrt(std::max(1.0 - u * u, 0.0));
                num = std::abs(du);
            } else {
                const double v = coef(p, g, j, 1, 0) * s + coef(p, g, j, 1, 1) * c + coef(p, g, j, 1, 2);
                const double dv = coef(p, g, j, 1, 0) * c - coef(p, g, j, 1, 1) * s;
                num = std::abs(du * v - u * dv);
                den = u * u + v * v;
            }
            if (den == 0.0) {
                if (num == 0.0) {
                    best = std::numeric_limits<double>::quiet_NaN();
                    break;
                }
                best = std::numeric_limits<double>::infinity();
            } else if (num / den > best) {
                best = num / den;
            }
        }
        out(k) = best;
    }
}

}  // namespace armangle::rates
