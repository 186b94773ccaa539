// The exact feasible sets of the arm angle (the sweep): per GC4 the roots of every psi
// joint's boundary equations a sin(psi) + b cos(psi) = k, each joint's pieces between them
// with a midpoint test for both signs of its GC entry, then one merged sweep over the 48
// boundaries of a GC4 that counts the shoulder (wrist) joints within limits, for all 8 GCs.
// The math is in the docstrings of armangle.feasible and armangle.kernels.singular; this file
// follows the compiled kernel it replaced operation for operation, so that the sets are the
// same bit for bit (tests/test_native_sweep.py).
//
// namespace armangle::sweep
//   constants   MIDPOINT_TOL, TANGENT_TOL, PIECES; tables COS_TYPE (singular.hpp),
//               GC_SIGNS, PSI_JOINTS (bounds.hpp)
//   struct LimitArgs        the Python LimitArgs' fields as views (arrays) and scalars
//   struct FeasibleArrays   the Python FeasibleArrays' 12 per-pose arrays as views
//   void sweep_gc4(coef, split (2, 6, 2, 3), sing (2, 4), deg (2, 2) int8, theta4 (2,), status,
//                  lim, out, i, ok (2, 2, 6, 9) bool work, g_lo, g_hi)
//   void sweep_one(coef, split, sing, deg, theta4, status, lim, out, i, ok)    both GC4
//   void clear_gcs(out, i, g_lo, g_hi)          empty sets of the GCs of the other GC4
//   void feasible_range(pose (n, 4, 4), args (plane::PlaneArgs), lim, out, first, stop)
//   void sweep_range(coef, split (n, 2, 6, 2, 3), sing (n, 2, 4), deg (n, 2, 2) int8,
//                    theta4 (n, 2), status (n,) int8, lim, out, first, stop)
// The intervals of a FeasibleArrays: bounds::feasible_intervals (templated on its type).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "bounds.hpp"
#include "common.hpp"
#include "plane.hpp"
#include "roots.hpp"
#include "singular.hpp"
#include "view.hpp"

namespace armangle::sweep {

// Slack [rad] of the midpoint membership test: a midpoint sits half a piece from any
// boundary, so only pieces narrower than ~2e-10 rad feel it.
constexpr double MIDPOINT_TOL = 1e-10;
// A tangent root (k = +-sqrt(a^2 + b^2)) moved off by round-off is still a root.
constexpr double TANGENT_TOL = 1e-12;

// The 49 pieces between -pi, the 48 sorted boundaries of one GC4 (8 per psi joint) and pi.
constexpr std::int64_t PIECES = (std::int64_t(1) << 49) - 1;

// armangle.configurations: which psi joints are cos type, the 8 GCs' signs (GC2, GC4, GC6)
// in the order of every GC axis, and the 0-based joint of each psi joint.
using bounds::GC_SIGNS;
using bounds::PSI_JOINTS;
using singular::COS_TYPE;

// Joint limits as arcs of DH angle (armangle.feasible.limit_args builds them; the fields
// are those of the Python LimitArgs, which documents them).
struct LimitArgs {
    View<const double, 1> start;        // (6,)
    View<const double, 1> width;        // (6,)
    View<const double, 2> cos_end;      // (6, 2)
    View<const double, 2> sin_end;      // (6, 2)
    bool plain = false;
    double start4 = 0.0;
    double width4 = 0.0;
    View<const double, 1> margin;       // (6,)
    View<const double, 1> cos_margin;   // (6,)
    double margin4 = 0.0;
    View<const double, 2> split_start;  // (2, 2)
    View<const double, 2> split_width;  // (2, 2)
    View<const double, 2> mid_bounds;   // (6, 4)
};

// Per-pose outputs for n poses (the fields of the Python FeasibleArrays, which documents them).
struct FeasibleArrays {
    View<std::int8_t, 1> status;         // (n,)
    View<double, 4> roots;               // (n, 2, 6, 8)
    View<std::int64_t, 4> bits;          // (n, 2, 2, 6)
    View<double, 3> singular;            // (n, 2, 4)
    View<std::int8_t, 3> degenerate;     // (n, 2, 2)
    View<bool, 2> theta4_ok;             // (n, 8)
    View<std::int8_t, 3> order;          // (n, 2, 48)
    View<std::int64_t, 2> starts;        // (n, 8)
    View<std::int64_t, 2> ends;          // (n, 8)
    View<std::int64_t, 2> count;         // (n, 8)
    View<double, 3> points;              // (n, 8, 4)
    View<std::int64_t, 4> point_joints;  // (n, 8, 4, 2)
};

// Feasible sets of pose i for the GC4 indices g_lo..g_hi-1 (nothing of the other GC4 is
// written: clear_gcs empties its sets) from its coefficients (2, 6, 2, 3), split
// coefficients (2, 6, 2, 3), singular points (2, 4), degenerate sides (2, 2), elbow angles
// (2,) and status, under the limits lim, into row i of out; ok (2, 2, 6, 9) is work space.
//
// Each psi joint's 8 boundaries: the roots of its two limit equations, then for a cos-type
// joint those of its singularity margin (|theta| = margin, pi - margin) and for a tan-type
// joint its side's singular points (its limit roots within the side's singular window moved
// onto them); pi pads. A degenerate side's first tan-type joint stands for the sum
// (difference) of its two, the other two joints being constant. Each joint's pieces are
// tested at their midpoints; the merged sweep then marks the pieces where all three joints
// of the shoulder and of the wrist are within limits (see armangle.feasible.feasible_batch).
inline void sweep_gc4(View<const double, 4> coef, View<const double, 4> split, View<const double, 2> sing,
                      View<const std::int8_t, 2> deg, View<const double, 1> theta4, int status,
                      const LimitArgs& lim, const FeasibleArrays& out, idx i, View<bool, 4> ok, int g_lo,
                      int g_hi) {
    const auto& js = lim.start;
    const auto& jw = lim.width;
    const auto& cos_lim = lim.cos_end;
    const auto& sin_lim = lim.sin_end;
    const bool plain = lim.plain;
    const auto& margins = lim.margin;
    const auto& cos_margins = lim.cos_margin;
    const auto& split_start = lim.split_start;
    const auto& split_width = lim.split_width;
    const auto& mid_bounds = lim.mid_bounds;
    const double start4 = lim.start4, width4 = lim.width4, margin4 = lim.margin4;
    const double midpoint_tol = MIDPOINT_TOL, tangent_tol = TANGENT_TOL;
    const auto roots = out.roots[i];
    const auto bits = out.bits[i];
    const auto theta4_ok = out.theta4_ok[i];
    const auto order = out.order[i];
    const auto points = out.points[i];
    const auto point_joints = out.point_joints[i];
    out.status(i) = static_cast<std::int8_t>(status);
    for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 4; ++b) out.singular(i, a, b) = sing(a, b);
        for (int b = 0; b < 2; ++b) out.degenerate(i, a, b) = deg(a, b);
    }
    // The merge's heads (6), then per GC4 and sign the shoulder's and the wrist's piece masks
    // (2 x 2 each, from 6 and 10), the non-zero pieces (2, from 14) and whether runs of
    // boundaries are candidates of isolated points (2, from 16).
    std::int64_t w[18] = {};
    const View<const std::int64_t, 1> psi_joints(PSI_JOINTS, {6});
    View<std::int64_t, 1> heads(w, {6});
    for (int g = g_lo; g < g_hi; ++g) {
        for (int j = 0; j < 6; ++j) {
            const int side = j < 3 ? 0 : 1;
            const int kind = static_cast<int>(deg(g, side));
            double lo = js(j), width = jw(j);
            double a_n = coef(g, j, 0, 0), b_n = coef(g, j, 0, 1), c_n = coef(g, j, 0, 2);
            double a_d = coef(g, j, 1, 0), b_d = coef(g, j, 1, 1), c_d = coef(g, j, 1, 2);
            bool jplain = plain;
            // Only a side with a singular point has a singular window (its tilt is least there).
            const bool windowed = !(std::isnan(sing(g, 2 * side)) && std::isnan(sing(g, 2 * side + 1)));
            const bool virt = kind > 0 && j == 3 * side;
            const bool constant = kind > 0 && j != 3 * side;
            if (virt) {  // the sum (difference) of the side's tan-type joints
                const auto row = split[g][3 * side + kind - 1];
                a_n = row(0, 0), b_n = row(0, 1), c_n = row(0, 2);
                a_d = row(1, 0), b_d = row(1, 1), c_d = row(1, 2);
                lo = split_start(side, kind - 1), width = split_width(side, kind - 1);
                jplain = false;
            }
            const bool full = width >= TWO_PI || constant;
            const auto rj = roots[g][j];
            const double margin = margins(j);
            // A cos-type joint's four equations share (a_n, b_n): their polar form once.
            double r_n = -1.0, phi_n = 0.0;
            if (COS_TYPE[j]) {
                r_n = std::hypot(a_n, b_n);
                phi_n = std::atan2(a_n, b_n);
            }
            for (int e = 0; e < 2; ++e) {  // the limit equations
                double cl, sl;
                if (virt) {
                    const double end = e == 0 ? lo : lo + width;
                    cl = std::cos(end), sl = std::sin(end);
                } else {
                    cl = cos_lim(j, e), sl = sin_lim(j, e);
                }
                // A cos-type joint's constant term is a difference of terms of this size: its
                // round-off, not the amplitude's, decides whether a tangent root is a root.
                std::pair<double, double> r;
                if (COS_TYPE[j]) {
                    r = roots::joint_roots(a_n, b_n, c_n - cl, tangent_tol, full, std::abs(c_n) + std::abs(cl),
                                           r_n, phi_n);
                } else {
                    r = roots::joint_roots(a_n * cl - a_d * sl, b_n * cl - b_d * sl, c_n * cl - c_d * sl,
                                           tangent_tol, full, 0.0);
                }
                rj(2 * e) = r.first, rj(2 * e + 1) = r.second;
            }
            if (COS_TYPE[j]) {  // the singularity margin: |theta| = margin or pi - margin
                const bool skip = !(margin > 0.0) || constant;
                const double cm = cos_margins(j);
                auto r = roots::joint_roots(a_n, b_n, c_n - cm, tangent_tol, skip, std::abs(c_n) + cm, r_n, phi_n);
                rj(4) = r.first, rj(5) = r.second;
                r = roots::joint_roots(a_n, b_n, c_n + cm, tangent_tol, skip, std::abs(c_n) + cm, r_n, phi_n);
                rj(6) = r.first, rj(7) = r.second;
            } else {  // the side's singular points, and the roots that belong to them
                for (int tp = 0; tp < 2; ++tp) {
                    const double p = sing(g, 2 * side + tp);
                    rj(4 + tp) = (std::isnan(p) || kind > 0) ? PI : p;
                    rj(6 + tp) = PI;
                    if (std::isnan(p) || kind > 0) continue;
                    for (int k = 0; k < 4; ++k) {
                        if (rj(k) != PI && singular::circle_distance(rj(k), p) < 1e-6 &&
                            singular::in_window(split[g][3 * side + 2], rj(k)))
                            rj(k) = p;
                    }
                }
            }
            roots::sort8(rj);
            // Each joint's own pieces: theta at the midpoints, for both signs of its GC entry.
            const auto ok_plus = ok[g][0][j], ok_minus = ok[g][1][j];
            std::int64_t b_plus = 0, b_minus = 0;
            for (int p = 0; p < 9; ++p) {
                const double e0 = p == 0 ? -PI : rj(p - 1);
                const double e1 = p == 8 ? PI : rj(p);
                if (p > 0 && e0 == PI) {  // padding at pi: a zero-width piece like the one before
                    ok_plus(p) = ok_plus(p - 1);
                    ok_minus(p) = ok_minus(p - 1);
                    b_plus |= static_cast<std::int64_t>(ok_plus(p)) << p;
                    b_minus |= static_cast<std::int64_t>(ok_minus(p)) << p;
                    continue;
                }
                if (constant) {
                    if (COS_TYPE[j]) {
                        const double value = kind == 1 ? 0.0 : PI;
                        const bool off = singular::off_singular(value, margin, midpoint_tol);
                        ok_plus(p) = singular::in_limits(value, lo, width, plain, midpoint_tol) && off;
                        ok_minus(p) = singular::in_limits(-value, lo, width, plain, midpoint_tol) && off;
                    } else {
                        ok_plus(p) = true;
                        ok_minus(p) = true;
                    }
                } else if (windowed && !COS_TYPE[j] && singular::in_window(split[g][3 * side + 2], 0.5 * (e1 + e0))) {
                    // In the side's singular window IK splits the sum (difference): the pair
                    // is within limits where some split is.
                    const double mid = 0.5 * (e1 + e0);
                    const double sm = std::sin(mid), cm = std::cos(mid);
                    const int w_kind = singular::lin(coef[g][3 * side + 1][0], sm, cm) > 0.0 ? 1 : 2;
                    const auto row = split[g][3 * side + w_kind - 1];
                    const double total = std::atan2(singular::lin(row[0], sm, cm), singular::lin(row[1], sm, cm));
                    const bool ok_w = singular::in_arc(total, split_start(side, w_kind - 1),
                                                       split_width(side, w_kind - 1), midpoint_tol);
                    ok_plus(p) = ok_w;
                    ok_minus(p) = ok_w;
                } else {
                    const double mid = 0.5 * (e1 + e0);
                    const double sm = std::sin(mid), cm = std::cos(mid);
                    const double v_n = a_n * sm + b_n * cm + c_n;
                    const double v_d = a_d * sm + b_d * cm + c_d;
                    if (!(virt || std::isnan(mid_bounds(j, 0)) || (v_n == 0.0 && v_d == 0.0))) {
                        // Without the angle: the bounds of midpoint_bounds against v_n, v_d.
                        const auto f = singular::midpoint_flags(mid_bounds[j], COS_TYPE[j], v_n, v_d, width,
                                                                midpoint_tol);
                        ok_plus(p) = f.plus;
                        ok_minus(p) = f.minus;
                    } else {
                        double t_plus, t_minus;
                        if (COS_TYPE[j]) {
                            const double t = std::acos(std::min(std::max(v_n, -1.0), 1.0));
                            t_plus = t, t_minus = -t;
                        } else {
                            const double t = std::atan2(v_n, v_d);
                            t_plus = t, t_minus = virt ? t : (t > 0 ? t - PI : t + PI);
                        }
                        ok_plus(p) = singular::in_limits(t_plus, lo, width, jplain, midpoint_tol) &&
                                         singular::off_singular(t_plus, margin, midpoint_tol);
                        ok_minus(p) = singular::in_limits(t_minus, lo, width, jplain, midpoint_tol) &&
                                         singular::off_singular(t_minus, margin, midpoint_tol);
                    }
                }
                b_plus |= static_cast<std::int64_t>(ok_plus(p)) << p;
                b_minus |= static_cast<std::int64_t>(ok_minus(p)) << p;
            }
            bits(g, 0, j) = b_plus, bits(g, 1, j) = b_minus;
        }

        // All boundaries of one GC4 in order (a stable merge of the six sorted runs)...
        const auto order_g = order[g];
        const auto roots_g = roots[g];
        const auto ok_g = ok[g];
        const auto merged = roots::merge_order(roots_g, heads, order_g);
        const std::int64_t n_real = merged.n_real;
        w[14 + g] = merged.nz;
        // Whether boundaries of two joints are within RUN_TOL, or two of one joint out of its
        // limits on both sides (touching them): candidates of isolated members (not the equal
        // roots of one joint's two equations where it crosses a limit).
        w[16 + g] = 0;
        double v_prev = roots_g(order_g(0) / 8, order_g(0) % 8);
        for (int m = 1; m < 48; ++m) {
            const double v = roots_g(order_g(m) / 8, order_g(m) % 8);
            if (v >= PI) break;
            const int a = order_g(m), b = order_g(m - 1);
            if (v - v_prev <= singular::RUN_TOL && (a / 8 != b / 8 || roots::touching(ok_g, roots_g, a / 8, b % 8))) {
                w[16 + g] = 1;
                break;
            }
            v_prev = v;
        }
        // The same across the seam of psi: the last real boundary just below pi and the
        // first at or just above -pi (one angle) are neighbours too.
        if (!w[16 + g] && singular::seam_run(roots_g, order_g, static_cast<int>(n_real)).first >= 0) {
            const int a = order_g(0), b = order_g(n_real - 1);
            if (a / 8 != b / 8 || roots::seam_touching(ok_g, roots_g, a / 8)) w[16 + g] = 1;
        }
        // ... swept: the number of shoulder (wrist) joints within limits changes by
        // ok[k+1] - ok[k] at each joint's k-th boundary; by nothing at the padding (a padding
        // piece repeats the one before), so the counts after n_real hold to pi.
        const std::int64_t tail = PIECES & ~((std::int64_t(1) << (n_real + 1)) - 1);
        for (int s = 0; s < 2; ++s) {
            const auto ok_s = ok_g[s];
            int csh = 0, cwr = 0;
            for (int j = 0; j < 6; ++j) {
                if (ok_s(j, 0)) {
                    if (j < 3) ++csh;
                    else ++cwr;
                }
            }
            std::int64_t msh = csh == 3 ? 1 : 0;
            std::int64_t mwr = cwr == 3 ? 1 : 0;
            for (std::int64_t m = 0; m < n_real; ++m) {
                const int j = order_g(m) / 8, k = order_g(m) % 8;
                const int d = static_cast<int>(ok_s(j, k + 1)) - static_cast<int>(ok_s(j, k));
                if (j < 3) csh += d;
                else cwr += d;
                if (csh == 3) msh |= std::int64_t(1) << (m + 1);
                if (cwr == 3) mwr |= std::int64_t(1) << (m + 1);
            }
            if (csh == 3) msh |= tail;
            if (cwr == 3) mwr |= tail;
            w[6 + 2 * g + s] = msh, w[10 + 2 * g + s] = mwr;
        }
    }

    for (int gc = 0; gc < 8; ++gc) {
        const int i2 = GC_SIGNS[gc][0] > 0 ? 0 : 1;
        const int i4 = GC_SIGNS[gc][1] > 0 ? 0 : 1;
        const int i6 = GC_SIGNS[gc][2] > 0 ? 0 : 1;
        if (i4 < g_lo || i4 >= g_hi) continue;  // left as they are (clear_gcs empties them)
        const bool ok4 = status == plane::OK && singular::in_limits(theta4(i4), start4, width4, false, midpoint_tol) &&
                         singular::off_singular(theta4(i4), margin4, 0.0);
        theta4_ok(gc) = ok4;
        // Piece p is bit p; a zero-width piece never stands alone but does not split a run.
        const std::int64_t nz = w[14 + i4];
        const std::int64_t raw = ok4 ? (w[6 + 2 * i4 + i2] & w[10 + 2 * i4 + i6] & nz) : 0;
        const std::int64_t tot = raw | (~nz & (raw << 1) & (raw >> 1) & PIECES);
        const auto pts = points[gc];
        pts.fill(NAN);
        std::int64_t n_pts = 0;
        if (ok4 && w[16 + i4]) {
            n_pts = singular::isolated_points(coef[i4], split[i4], sing[i4], deg[i4], GC_SIGNS[gc][0],
                                              GC_SIGNS[gc][2], roots[i4], order[i4], tot, lim, psi_joints, pts,
                                              point_joints[gc]);
        }
        const std::int64_t st = tot & ~(tot << 1);
        out.starts(i, gc) = st;
        out.ends(i, gc) = tot & ~(tot >> 1);
        out.count(i, gc) = static_cast<std::int64_t>(__builtin_popcountll(static_cast<unsigned long long>(st))) + n_pts;
    }
}

// sweep_gc4 of both GC4.
inline void sweep_one(View<const double, 4> coef, View<const double, 4> split, View<const double, 2> sing,
                      View<const std::int8_t, 2> deg, View<const double, 1> theta4, int status,
                      const LimitArgs& lim, const FeasibleArrays& out, idx i, View<bool, 4> ok) {
    sweep_gc4(coef, split, sing, deg, theta4, status, lim, out, i, ok, 0, 2);
}

// Empty sets, in row i of out, for the GCs whose GC4 index is outside g_lo..g_hi-1.
inline void clear_gcs(const FeasibleArrays& out, idx i, int g_lo, int g_hi) {
    for (int gc = 0; gc < 8; ++gc) {
        const int i4 = GC_SIGNS[gc][1] > 0 ? 0 : 1;
        if (i4 < g_lo || i4 >= g_hi) {
            out.theta4_ok(i, gc) = false;
            out.points[i][gc].fill(NAN);
            out.starts(i, gc) = out.ends(i, gc) = out.count(i, gc) = 0;
        }
    }
}

// Feasible sets of poses first..stop-1 of pose (n, 4, 4): the arm plane (args) and the sweep
// under the limits lim, pose by pose, into the rows of out. Disjoint ranges may run in
// parallel threads.
inline void feasible_range(View<const double, 3> pose, const plane::PlaneArgs& args, const LimitArgs& lim,
                           const FeasibleArrays& out, idx first, idx stop) {
    plane::PlaneWork work;
    Small<double, 3> x_sw;
    Small<double, 2> theta4;
    Small<double, 2, 3, 3, 3> shoulder, wrist;
    Small<double, 2, 6, 2, 3> coef, split;
    Small<double, 2, 4> sing;
    Small<std::int8_t, 2, 2> deg;
    Small<bool, 2, 2, 6, 9> ok;
    for (idx i = first; i < stop; ++i) {
        const auto st = plane::plane_one(pose[i], args, x_sw.view(), theta4.view(), shoulder.view(), wrist.view(),
                                         work);
        plane::coefficients_one(shoulder.view(), wrist.view(), coef.view());
        singular::split_coefficients_one(shoulder.view(), wrist.view(), split.view());
        singular::singular_one(coef.view(), split.view(), sing.view(), deg.view());
        sweep_one(coef.view(), split.view(), sing.view(), deg.view(), theta4.view(), st.status, lim,
                  out, i, ok.view());
    }
}

// Feasible sets of poses first..stop-1 from their arm planes (coefficients and split
// coefficients (n, 2, 6, 2, 3), singular points (n, 2, 4), degenerate sides (n, 2, 2), theta4
// (n, 2), status (n,)) under the limits lim, into out.
inline void sweep_range(View<const double, 5> coef, View<const double, 5> split, View<const double, 3> sing,
                        View<const std::int8_t, 3> deg, View<const double, 2> theta4,
                        View<const std::int8_t, 1> status, const LimitArgs& lim, const FeasibleArrays& out,
                        idx first, idx stop) {
    Small<bool, 2, 2, 6, 9> ok;
    for (idx i = first; i < stop; ++i)
        sweep_one(coef[i], split[i], sing[i], deg[i], theta4[i], static_cast<int>(status(i)), lim, out, i,
                  ok.view());
}

}  // namespace armangle::sweep
