// Small helpers shared by every kernel topic.
#pragma once

#include <cmath>

namespace armangle {

constexpr double PI = 3.141592653589793;
constexpr double TWO_PI = 2.0 * PI;

// x mod m (m > 0) with numpy's sign convention, in [0, m]; fmod only outside (-m, m), where
// the result is x itself otherwise (and a library call saved). -0.0 comes out as 0.0.
inline double wrap_mod(double x, double m) {
    double r = (-m < x && x < m) ? x : std::fmod(x, m);
    if (r < 0.0) {
        r += m;
    } else if (r == 0.0) {
        r = 0.0;
    }
    return r;
}

}  // namespace armangle
