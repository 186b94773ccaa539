// Nearest-solution IK (armangle.nearest.ik_nearest): per pose the exact feasible sets of the
// GCs, then per GC the arm angle of its set whose joints are nearest a seed, by a grid over
// the set's measure, its interval ends, and Brent refinement of the best two; GCs are visited
// in the order of a lower bound of their distance (theta_4 is fixed per GC4; theta_2 and
// theta_6 keep to an arc that the GC's sign and the pose fix in closed form) and skipped once
// the bound exceeds the best. The reasoning behind each candidate is in the Python docs of
// armangle.nearest.
//
// namespace armangle::nearest
//   constants   GRID, REFINE_XTOL, REFINE_RTOL, REFINE_STEPS, REFINE_SHARE, NEAR_TILT,
//               MAX_CAND, MAX_GRID, EDGE_STEPS
//   double distance(coef, split, sing, deg, theta4, g2, g6, psi, ja, seed, sdh, wide, theta, q)
//   Refined refine(...), edge(...)                    Brent's minimization, edge bisection
//   bool isolated(sn (4,), psi)
//   double split_target(coef (6, 2, 3), split (6, 2, 3), side, sdh (7,))
//   double arc_distance(t, lo, hi)
//   double lower_bound(gc, theta4 (2,), coef (2, 6, 2, 3), seed_dh (7,), wide (7,))
//   void nearest_range(pose (n, 4, 4), seed_q (n, 7), seed_dh (n, 7), args, lim, ja, max_d2,
//                      q_out (n, 7), gc_out (n,), psi_out (n,), d2_out (n,), first, stop)
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "bounds.hpp"
#include "common.hpp"
#include "ik.hpp"
#include "packed.hpp"
#include "plane.hpp"
#include "roots.hpp"
#include "singular.hpp"
#include "sweep.hpp"
#include "view.hpp"

namespace armangle::nearest {

using V1 = View<const double, 1>;
using V2 = View<const double, 2>;
using V3 = View<const double, 3>;
using V4 = View<const double, 4>;
using W1 = View<double, 1>;
using W2 = View<double, 2>;
using B1 = View<const bool, 1>;
using packed::GC_SIGNS;

constexpr double INF = std::numeric_limits<double>::infinity();

// Grid points per GC over the measure of its feasible set (besides every interval end and the
// arm angles where one joint equals the seed's).
constexpr idx GRID = 12;
// Brent's method refines the best two candidates, each over one grid step around it, to
// REFINE_XTOL + REFINE_RTOL |psi| [rad] in at most REFINE_STEPS evaluations, and to at most
// REFINE_SHARE of its bracket.
constexpr double REFINE_XTOL = 1e-9;
constexpr double REFINE_RTOL = 1.5e-8;
constexpr int REFINE_STEPS = 40;
constexpr double REFINE_SHARE = 1e-6;
// A side whose least tilt (|sin theta_2|, |sin theta_6|) is below this gets the split
// candidates (split_target).
constexpr double NEAR_TILT = 1e-3;

constexpr double ULP4 = 4.0 * 2.220446049250313e-16;
// Candidates kept per GC for the refinement's brackets: 16 roots and 4 singular points, the
// grid and the interval ends (GRID + 3 per interval, MAX_INTERVALS intervals).
constexpr idx MAX_CAND = 20 + GRID + 3 * 29;
// Grid points of one interval at most (GRID + 1 inside and its ends).
constexpr idx MAX_GRID = GRID + 3;
// Bisection steps of an interval end out of limits.
constexpr int EDGE_STEPS = 64;
// (3 - sqrt 5) / 2, the golden-section step, as Python computes it.
inline const double GOLD = (3.0 - std::sqrt(5.0)) / 2.0;
// DH index of each psi joint.
constexpr int PSI_DH[6] = {0, 1, 2, 4, 5, 6};

// Squared distance [rad^2] from the seed (joints seed, DH angles sdh) of the joints at psi
// (into q; at a singular point the split nearest the seed), each joint of a range wider than
// 2 pi taken as its representative nearest the seed; inf outside the limits.
inline double distance(V3 coef, V3 split, V1 sing, View<const std::int8_t, 1> deg, double theta4, int g2,
                       int g6, double psi, const ik::JointArgs& ja, V1 seed, V1 sdh, B1 wide, W1 theta, W1 q) {
    ik::joints_at(coef, split, sing, deg, theta4, g2, g6, psi, ja, sdh, true, theta);
    if (!ik::to_joints(theta, ja, q)) return INF;
    double d2 = 0.0;
    for (int j = 0; j < 7; ++j) {
        if (wide(j)) {
            double best = q(j);
            for (int s = 0; s < 2; ++s) {
                const double alt = q(j) + (s == 0 ? -TWO_PI : TWO_PI);
                if (ja.lower(j) <= alt && alt <= ja.upper(j) && std::abs(alt - seed(j)) < std::abs(best - seed(j)))
                    best = alt;
            }
            q(j) = best;
        }
        const double d = q(j) - seed(j);
        d2 += d * d;
    }
    return d2;
}

// What a GC's distance evaluations share: its GC4's plane arrays, signs, the seed and work.
struct GcArgs {
    V3 coef, split;
    V1 sing;
    View<const std::int8_t, 1> deg;
    double theta4;
    int g2, g6;
    const ik::JointArgs* ja;
    V1 seed, sdh;
    B1 wide;
    W1 theta, q;
    double operator()(double psi) const {
        return distance(coef, split, sing, deg, theta4, g2, g6, psi, *ja, seed, sdh, wide, theta, q);
    }
};

struct Refined {
    double psi;
    double d2;
};

// Brent's minimization of the distance on [lo, hi] from the candidate x0 (distance f0) in it,
// the bracket's ends being candidates too (distances f_lo, f_hi): parabolic steps through the
// best three points, golden-section steps where a parabola would leave the bracket or shrink
// it too slowly, to REFINE_XTOL + REFINE_RTOL |psi|: (psi, squared distance), never worse
// than (x0, f0).
inline Refined refine(const GcArgs& dist, double lo, double f_lo, double hi, double f_hi, double x0, double f0) {
    double a = lo, b = hi;
    double x = x0, fx = f0;
    double w, fw, v, fv;
    // The second and third best points: the better end, then the other.
    if (f_lo <= f_hi) {
        w = lo; fw = f_lo; v = hi; fv = f_hi;
    } else {
        w = hi; fw = f_hi; v = lo; fv = f_lo;
    }
    if (!(fw < INF && fv < INF && w != x && v != x)) {
        w = v = x;
        fw = fv = fx;
    }
    // A bracket between two close candidates is resolved to a share of itself.
    const double share = REFINE_SHARE * (hi - lo);
    const double xtol = std::min(REFINE_XTOL, share);
    double d = 0.0;
    double e = w != x ? b - a : 0.0;  // a parabola may step at once
    for (int step = 0; step < REFINE_STEPS; ++step) {
        const double m = 0.5 * (a + b);
        const double tol1 = std::max(std::min(xtol + REFINE_RTOL * std::abs(x), share), ULP4 * std::abs(x));
        const double tol2 = 2.0 * tol1;
        if (std::abs(x - m) <= tol2 - 0.5 * (b - a)) break;
        bool parabolic = false;
        if (std::abs(e) > tol1) {
            const double r = (x - w) * (fx - fv);
            double t = (x - v) * (fx - fw);
            double p = (x - v) * t - (x - w) * r;
            t = 2.0 * (t - r);
            if (t > 0.0) p = -p;
            t = std::abs(t);
            if (std::abs(p) < std::abs(0.5 * t * e) && p > t * (a - x) && p < t * (b - x)) {  // NaN: false
                e = d;
                d = p / t;
                parabolic = true;
                const double u = x + d;
                if (u - a < tol2 || b - u < tol2) d = x < m ? tol1 : -tol1;
            }
        }
        if (!parabolic) {
            e = x < m ? (b - x) : (a - x);
            d = GOLD * e;
        }
        const double u = x + (std::abs(d) >= tol1 ? d : (d > 0.0 ? tol1 : -tol1));
        const double fu = dist(u);
        if (fu <= fx) {
            if (u < x) b = x;
            else a = x;
            v = w; fv = fw;
            w = x; fw = fx;
            x = u; fx = fu;
        } else {
            if (u < x) a = u;
            else b = u;
            if (fu <= fw || w == x) {
                v = w; fv = fw;
                w = u; fw = fu;
            } else if (fu <= fv || v == x || v == w) {
                v = u; fv = fu;
            }
        }
    }
    return {x, fx};
}

// Whether IK at psi takes a singular point's split (within SNAP_TOL of one of sn (4,)).
inline bool isolated(V1 sn, double psi) {
    for (int tp = 0; tp < 4; ++tp) {
        const double d = std::abs(psi - sn(tp));  // NaN where none: no match
        if (std::min(d, TWO_PI - d) <= singular::SNAP_TOL) return true;
    }
    return false;
}

// The feasible point nearest bad (out of limits) towards good (within, at squared distance
// f_good), by bisection to adjacent floats: (psi, squared distance).
inline Refined edge(const GcArgs& dist, double bad, double good, double f_good) {
    for (int step = 0; step < EDGE_STEPS; ++step) {
        const double mid = 0.5 * (bad + good);
        if (mid == bad || mid == good) break;
        const double f = dist(mid);
        if (f < INF) {
            good = mid;
            f_good = f;
        } else {
            bad = mid;
        }
    }
    return {good, f_good};
}

// Near a singular point of the side (the tilt below NEAR_TILT at the argmax of cos theta_2,
// resp. theta_6), the theta_1 (theta_5) of the split of the joint sum there nearest the seed;
// NaN elsewhere.
inline double split_target(V3 coef, V3 split, int side, V1 sdh) {
    const double f0 = coef(3 * side + 1, 0, 0), f1 = coef(3 * side + 1, 0, 1);
    const double p = std::atan2(f0, f1);
    const double s = std::sin(p), c = std::cos(p);
    const int tr = 3 * side + 2;
    const double tx = split(tr, 0, 0) * s + split(tr, 0, 1) * c + split(tr, 0, 2);
    if (std::hypot(tx, split(tr, 1, 0) * s + split(tr, 1, 1) * c + split(tr, 1, 2)) > NEAR_TILT) return NAN;
    const int rr = 3 * side;
    const double total = std::atan2(split(rr, 0, 0) * s + split(rr, 0, 1) * c + split(rr, 0, 2),
                                    split(rr, 1, 0) * s + split(rr, 1, 1) * c + split(rr, 1, 2));
    const double a = sdh(4 * side), b = sdh(4 * side + 2);
    double d = total - b - a;
    d = d - TWO_PI * std::floor((d + PI) / TWO_PI);
    return a + 0.5 * d;
}

// The best two (arm angle, squared distance, interval) so far.
struct BestTwo {
    double b1 = 0.0, f1 = INF;
    idx i1 = -1;
    double b2 = 0.0, f2 = INF;
    idx i2 = -1;
    // With the candidate (psi, f, m).
    void keep(double psi, double f, idx m) {
        if (f < f1) {
            b2 = b1; f2 = f1; i2 = i1;
            b1 = psi; f1 = f; i1 = m;
        } else if (f < f2) {
            b2 = psi; f2 = f; i2 = m;
        }
    }
};

// Distance along the circle [rad] from t to the arc [lo, hi] (hi - lo < 2 pi).
inline double arc_distance(double t, double lo, double hi) {
    const double d = wrap_mod(t - lo, TWO_PI);
    if (d <= hi - lo) return 0.0;
    return std::min(d - (hi - lo), TWO_PI - d);
}

// A lower bound of the squared distance of any solution of GC index gc from the seed: theta_4
// is fixed per GC4; theta_2 = g2 acos(f(psi)) (theta_6 likewise) with f a sinusoid in psi, so
// it stays in g2 [acos(max f), acos(min f)], and every 2 pi representative of the joint is at
// least the circular distance from the seed to that arc.
inline double lower_bound(int gc, V1 theta4, V4 coef, V1 seed_dh, B1 wide) {
    const int i4 = packed::gc4_of(gc);
    double lb = 0.0;
    if (!wide(3)) {
        // On the circle: joint 4's arc of DH angle may cross +-pi (a joint offset).
        const double d = arc_distance(theta4(i4), seed_dh(3), seed_dh(3));
        lb += d * d;
    }
    for (int s = 0; s < 2; ++s) {
        const int j = s == 0 ? 1 : 5, row = s == 0 ? 1 : 4;
        const std::int64_t g = s == 0 ? GC_SIGNS[gc][0] : GC_SIGNS[gc][2];
        const double f0 = coef(i4, row, 0, 0), f1 = coef(i4, row, 0, 1), f2 = coef(i4, row, 0, 2);
        const double amp = std::hypot(f0, f1);
        const double a_lo = std::acos(std::min(std::max(f2 + amp, -1.0), 1.0));
        const double a_hi = std::acos(std::min(std::max(f2 - amp, -1.0), 1.0));
        const double lo = g > 0 ? a_lo : -a_hi, hi = g > 0 ? a_hi : -a_lo;
        const double d = arc_distance(seed_dh(j), lo, hi);
        lb += d * d;
    }
    return lb;
}

// numpy's argmin of n doubles: the first NaN, else the first least.
inline int argmin(const double* x, int n) {
    int best = 0;
    for (int k = 0; k < n; ++k) {
        if (std::isnan(x[k])) return k;
        if (x[k] < x[best]) best = k;
    }
    return best;
}

// Nearest in-limit solutions of poses first..stop-1 (n, 4, 4) to the seeds seed_q (n, 7) [rad]
// (seed_dh: their DH angles), under the limits lim and ja: joints into q_out (n, 7), the GC
// index into gc_out (-1: none within max_d2, the squared distance bound), the arm angle [rad]
// into psi_out and the squared distance into d2_out (inf when none).
inline void nearest_range(V3 pose, V2 seed_q, V2 seed_dh, const plane::PlaneArgs& args,
                          const sweep::LimitArgs& lim, const ik::JointArgs& ja, double max_d2, W2 q_out,
                          View<std::int64_t, 1> gc_out, W1 psi_out, W1 d2_out, idx first, idx stop) {
    packed::PoseWork w(args, lim);
    packed::OneRow row;
    const sweep::FeasibleArrays out = row.view();
    double intervals_m[packed::MAX_INTERVALS * 2];
    std::int64_t binding_m[packed::MAX_INTERVALS * 2];
    double theta_m[7], q_m[7], lbs[8], cand[MAX_CAND], cand_f[MAX_CAND], grid_psi[MAX_GRID], grid_f[MAX_GRID];
    double points[20];
    idx cand_m[MAX_CAND];
    bool wide_m[7];
    const W2 intervals(intervals_m, {packed::MAX_INTERVALS, 2});
    const View<std::int64_t, 2> binding(binding_m, {packed::MAX_INTERVALS, 2});
    const W1 theta(theta_m, {7}), q(q_m, {7});
    const B1 wide(wide_m, {7});
    for (int j = 0; j < 7; ++j) wide_m[j] = ja.upper(j) - ja.lower(j) > TWO_PI;
    const View<double, 4> coef = w.coef_v(), split = w.split_v();
    const W2 sing = w.sing_v();
    const View<std::int8_t, 2> deg = w.deg_v();
    for (idx i = first; i < stop; ++i) {
        const V1 seed = seed_q[i], sdh = seed_dh[i];
        gc_out(i) = -1;
        psi_out(i) = NAN;
        d2_out(i) = INF;
        for (int j = 0; j < 7; ++j) q_out(i, j) = NAN;
        const int st = plane::plane_one(pose[i], w.args, w.x_sw_v(), w.theta4_v(), w.shoulder_v(), w.wrist_v(),
                                        w.work)
                           .status;
        plane::coefficients_one(w.shoulder_v(), w.wrist_v(), coef);
        singular::split_coefficients_one(w.shoulder_v(), w.wrist_v(), split);
        singular::singular_one(coef, split, sing, deg);
        if (st != 0) continue;
        for (int gc = 0; gc < 8; ++gc) lbs[gc] = lower_bound(gc, w.theta4_v(), coef, sdh, wide);
        double best = max_d2;
        bool swept[2] = {false, false};
        for (int visit = 0; visit < 8; ++visit) {
            const int gc = argmin(lbs, 8);
            const double lb = lbs[gc];
            lbs[gc] = INF;
            if (lb >= best) continue;
            const int i4 = packed::gc4_of(gc);
            // Each GC4's sets are swept when its first GC is visited: a GC4 whose bound exceeds
            // the best found is never swept.
            if (!swept[i4]) {
                sweep::sweep_gc4(coef, split, sing, deg, w.theta4_v(), st, lim, out, 0, w.ok_v(), i4, i4 + 1);
                swept[i4] = true;
            }
            if (out.count(0, gc) == 0) continue;
            const int g2 = static_cast<int>(GC_SIGNS[gc][0]), g6 = static_cast<int>(GC_SIGNS[gc][2]);
            const V3 cf = coef[i4], sp = split[i4];
            const V1 sn = sing[i4];
            const View<const std::int8_t, 1> dg = deg[i4];
            const GcArgs dist{cf, sp, sn, dg, w.theta4[i4], g2, g6, &ja, seed, sdh, wide, theta, q};
            const idx k = bounds::row_intervals(out, 0, gc, intervals, binding);
            double measure = 0.0;
            for (idx m = 0; m < k; ++m) measure += intervals(m, 1) - intervals(m, 0);
            const double step = measure / static_cast<double>(GRID);
            // Candidates: where one joint equals the seed's (the same closed form as a limit's
            // boundary), the grid over the measure and every interval end; the best two refined.
            BestTwo bt;
            idx nc = 0;
            double bs = 0.0, fs = INF;  // the best isolated value: at a singular point (below)
            int n_pt = 0;
            for (int j = 0; j < 8; ++j) {
                // j < 6: psi joint j equals the seed's; j = 6, 7: near a singular point of the
                // shoulder (wrist), the arm angle where theta_1 (theta_5) takes the seed-optimal
                // split of the sum.
                const int rj = j < 6 ? j : 3 * (j - 6);
                const int dj = j < 6 ? PSI_DH[j] : 4 * (j - 6);
                const int sg = (j < 3 || j == 6) ? g2 : g6;
                const double target = j < 6 ? sdh(dj) : split_target(cf, sp, j - 6, sdh);
                if (std::isnan(target)) continue;
                double r1, r2;
                if (j == 1 || j == 4) {
                    auto [a1, a2] = roots::trig_roots(cf(rj, 0, 0), cf(rj, 0, 1), std::cos(target) - cf(rj, 0, 2),
                                                      sweep::TANGENT_TOL);
                    r1 = a1;
                    r2 = a2;
                } else {
                    const double cs = std::cos(target), ss = std::sin(target);
                    auto [a1, a2] = roots::trig_roots(sg * (cf(rj, 0, 0) * cs - cf(rj, 1, 0) * ss),
                                                      sg * (cf(rj, 0, 1) * cs - cf(rj, 1, 1) * ss),
                                                      -sg * (cf(rj, 0, 2) * cs - cf(rj, 1, 2) * ss),
                                                      sweep::TANGENT_TOL);
                    r1 = a1;
                    r2 = a2;
                }
                points[n_pt] = r1;
                points[n_pt + 1] = r2;
                n_pt += 2;
            }
            // The algorithmic singular points: there IK splits the joint sum nearest the seed, a
            // value that the arm angles around them need not come near. It is kept apart
            // (bs, fs): no refinement starts from it, and as a bracket end it has no distance.
            for (int tp = 0; tp < 4; ++tp) points[n_pt++] = sn(tp);
            for (int c = 0; c < n_pt; ++c) {
                const double psi = points[c];
                if (std::isnan(psi)) continue;
                for (idx m = 0; m < k; ++m) {
                    if (intervals(m, 0) <= psi && psi <= intervals(m, 1)) {
                        double f = dist(psi);
                        if (isolated(sn, psi)) {
                            if (f < fs) {
                                bs = psi;
                                fs = f;
                            }
                            f = INF;
                        }
                        cand[nc] = psi;
                        cand_m[nc] = m;
                        cand_f[nc] = f;
                        ++nc;
                        bt.keep(psi, f, m);
                        break;
                    }
                }
            }
            for (idx m = 0; m < k; ++m) {
                const double lo = intervals(m, 0), hi = intervals(m, 1);
                // At least the midpoint: both ends of a narrow interval can be out of limits by
                // round-off (an end is a limit's root, its joint there on the limit).
                const idx n_in = step > 0.0 ? std::max<idx>(1, static_cast<idx>((hi - lo) / step)) : 0;
                const idx n_pts = std::min<idx>(n_in + 2, MAX_GRID);
                for (idx t = 0; t < n_pts; ++t) {
                    const double psi =
                        t == 0 ? lo
                               : (t == n_pts - 1 ? hi
                                                 : lo + (hi - lo) * static_cast<double>(t) /
                                                            static_cast<double>(n_pts - 1));
                    grid_psi[t] = psi;
                    grid_f[t] = dist(psi);
                }
                // An end out of limits (round-off of the root near a singular point) is replaced
                // by the feasible edge next to it, found by bisection.
                for (int e = 0; e < 2; ++e) {
                    const idx t = e == 0 ? 0 : n_pts - 1;
                    const idx inner = t == 0 ? 1 : n_pts - 2;
                    if (n_pts > 1 && !(grid_f[t] < INF) && grid_f[inner] < INF) {
                        const Refined r = edge(dist, grid_psi[t], grid_psi[inner], grid_f[inner]);
                        grid_psi[t] = r.psi;
                        grid_f[t] = r.d2;
                    }
                }
                for (idx t = 0; t < n_pts; ++t) {
                    if (isolated(sn, grid_psi[t])) {
                        if (grid_f[t] < fs) {
                            bs = grid_psi[t];
                            fs = grid_f[t];
                        }
                        grid_f[t] = INF;
                    }
                    if (nc < MAX_CAND) {
                        cand[nc] = grid_psi[t];
                        cand_m[nc] = m;
                        cand_f[nc] = grid_f[t];
                        ++nc;
                    }
                    bt.keep(grid_psi[t], grid_f[t], m);
                }
            }
            double lo1 = 0.0, hi1 = 0.0;
            for (int r = 0; r < 2; ++r) {
                double psi0 = r == 0 ? bt.b1 : bt.b2;
                double f0 = r == 0 ? bt.f1 : bt.f2;
                const idx m = r == 0 ? bt.i1 : bt.i2;
                // The second best is refined unless it bounds the best one's bracket (then both
                // are in one valley, which the first refinement searched).
                if (m < 0 || !(f0 < INF) || (r == 1 && (bt.i2 == bt.i1 && lo1 <= bt.b2 && bt.b2 <= hi1))) continue;
                // Brent between the candidates next to it.
                double lo = intervals(m, 0), hi = intervals(m, 1);
                double f_lo = INF, f_hi = INF;
                for (idx c = 0; c < nc; ++c) {
                    if (cand_m[c] == m) {
                        if ((lo < cand[c] && cand[c] < psi0) || (cand[c] == lo && cand_f[c] < f_lo)) {
                            lo = cand[c];
                            f_lo = cand_f[c];
                        } else if ((psi0 < cand[c] && cand[c] < hi) || (cand[c] == hi && cand_f[c] < f_hi)) {
                            hi = cand[c];
                            f_hi = cand_f[c];
                        }
                    }
                }
                if (r == 0) {
                    lo1 = lo;
                    hi1 = hi;
                }
                if (hi > lo) {
                    const Refined rf = refine(dist, lo, f_lo, hi, f_hi, psi0, f0);
                    if (rf.d2 < f0) {
                        psi0 = rf.psi;
                        f0 = rf.d2;
                    }
                }
                if (f0 <= max_d2 && f0 < d2_out(i)) {
                    dist(psi0);
                    for (int j = 0; j < 7; ++j) q_out(i, j) = q(j);
                    gc_out(i) = gc;
                    psi_out(i) = psi0;
                    d2_out(i) = f0;
                    best = std::min(best, f0);
                }
            }
            if (fs <= max_d2 && fs < d2_out(i)) {
                dist(bs);
                for (int j = 0; j < 7; ++j) q_out(i, j) = q(j);
                gc_out(i) = gc;
                psi_out(i) = bs;
                d2_out(i) = fs;
                best = std::min(best, fs);
            }
        }
    }
}

}  // namespace armangle::nearest
