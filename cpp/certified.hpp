// Certified nearest-solution IK (armangle.nearest.ik_nearest): per pose the global minimum of
// the squared joint distance D(psi) = |q(psi) - seed|^2 over all 8 GCs and their exact
// feasible sets (cpp/sweep.hpp), by branch and bound over arcs of arm angle ("pieces"), with
// a proven bound `gap` on (returned distance - minimum).
//
// What is minimized: the joints that IK returns at psi with the seed (ik::joints_at with the
// seed's split at singular arm angles, ik::to_joints, a joint wider than 2 pi at its
// representative nearest the seed), over the arm angles of the sweep's intervals and
// isolated members. The proof is about the closed forms of the arm plane's computed
// coefficients: theta_j = atan2(g N_j, g D_j) (tan type, N and D sinusoids plus constants in
// psi), theta_2 = g atan2(tilt, f) = g acos(f) (cos type), theta_4 fixed, with the IK's own
// exceptions (the seed's split in a singular window) treated as below.
//
// Pieces. Every GC's intervals are cut at the singular points inside them; the cut points,
// the interval ends and the isolated members are evaluated (upper bounds). A piece [a, b]
// carries its ends' evaluations; its lower bound is the larger of:
//  (a) zeroth order: each joint's range over the piece in closed form. Tan type: theta' is
//      (N'D - ND') / (N^2 + D^2) and N'D - ND' = A + B cos psi + C sin psi, whose <= 2 roots
//      (the joint's stationary points, fixed per GC4, with theta there) are computed once per
//      pose; between ends and stationary points theta is monotone, so its range is the hull
//      of those values (unwrapped on the circle; where max|theta'| h >= pi the direction of
//      each monotone run is taken from the sign of A + B cos + C sin inside it). Cos type:
//      theta_2 is monotone between the extremes of f (its stationary points). The DH range
//      maps into joint coordinates by sign, offset and every 2 pi representative within the
//      limits (widened by ik::LIMIT_TOL, as IK accepts); the term is the squared distance
//      from the seed's joint to that set. Shoulder and wrist pairs also get the distance from
//      the seed to {(q_1, q_3) in their boxes : theta_1 +- theta_3 in the range of the
//      sum (difference) rows}: the sum is well conditioned where the joints are not.
//  (b) first order, where every theta_j' is finite on the piece (no singular window, no
//      2 pi representative switching at a limit): D' = sum_j 2 (q_j - s_j) q_j' enclosed by
//      interval arithmetic (the sinusoids' exact ranges over the arc), and the lower envelope
//      max(D(a) + D'_lo (psi - a), D(b) + D'_hi (psi - b)), whose minimum is D(a) where
//      D'_lo >= 0, D(b) where D'_hi <= 0 and the lines' crossing otherwise; it converges
//      quadratically at a minimum (D'_lo, D'_hi = O(h)).
//  (c) second order, where D is twice differentiable on the piece: from each end,
//      D(a + x) >= D(a) + D'(a) x + K x^2 / 2 with K a lower bound of D'' = sum_j 2 (q_j'^2 +
//      (q_j - s_j) q_j'') from closed forms of theta'' (tan type: (num' den - num den') /
//      den^2; cos type: -g (f'' / t + f'^2 f / t^3), t = tilt); the piece is then cut at the
//      vertex of that quadratic (the model's minimum) rather than at its middle.
// In a singular window (tilt <= SINGULAR_TOL: IK takes the split of the sum nearest the
// seed) and on a degenerate side the pair's joints have no closed form: the pair bound (a)
// with the joints' limit boxes holds, and (b), (c) apply to a lower function whose pair term
// is the squared distance from the seed's (q_1, q_3) to the line theta_1 +- theta_3 = sum
// (difference), V = w^2 / 2 with w the line's offset, V' = w T', V'' = T'^2 + w T''. Within
// theta_2 = 0 (pi) of ~1e-6 the closed forms of theta_1, theta_3 themselves are known only to
// ~1e-16 / |sin theta_2| rad (their rows are differences of that size): the widenings below
// say so, and the answer's gap then exceeds the asked one by about that much.
//
// Interval products, quotients and sums are widened by 8-16 ulp of their magnitude (each is
// a few roundings). GCs that are the same function of psi (a degenerate side at theta = 0,
// both GC4 of a stretched elbow with identical planes) are searched once.
//
// Search: best first over one heap of GC nodes (bounded by theta_4 and the theta_2, theta_6
// arcs of the whole circle) and pieces; a piece whose lower bound L has sqrt(L) >= sqrt(best)
// - gap_tol is dropped, else bisected at its midpoint (evaluated). The answer's gap is its
// distance minus the square root of the least bound of what was dropped.
//
// Lazy (certified_packed's default; `lazy=False` keeps the search that sweeps every GC it
// reaches, the reference tests/test_nearest_lazy.py compares with): before any set is
// computed, the seed's own arm angle (seeds::seed_arm_angle_from) is evaluated in every GC
// whose node bound is below the incumbent, in order of bound, so that the nodes that cannot
// hold anything nearer are dropped unswept. A node popped while the incumbent is within
// CIRCLE_NEAR of the seed runs a local search (secant steps on D' = 0 from the seed's arm
// angle, d_deriv) and, where it converges inside the limits, becomes arcs of the whole circle
// cut at that local minimum, CIRCLE_STEPS either side and the singular points: the bounds
// above hold over any arc (a term of a joint whose range misses its limits is infinite), and
// every point within the limits is a solution, so the GC's set is not needed while its arcs
// drop. On a circle's arc whose ends are not both within the limits only the zeroth order
// serves (IK's joints may sit at another 2 pi representative there). An arc that is not
// dropped at a width of SWEEP_WIDTH with an end outside the limits, or any arc of a GC whose
// GC4 is already swept, hands its GC over to its set's pieces (its circle's arcs are then
// skipped, their bounds no longer counted). A zeroth-order sum that reaches the drop
// threshold returns before the costlier terms.
//
// Round-off. Each sinusoid value a s + b c + c is within 8 ulp (|a| + |b| + |c|) of exact
// (three products, two sums, sin and cos to 1 ulp each: ~3 ulp, doubled); an angle
// atan2(N, D) moves by at most (dN + dD) / |(N, D)|, and N, D are evaluated to ~2 ulp S, so
// each tan-type range is widened by 4 ulp (S_N + S_D) / m (m a lower bound of |(N, D)| over
// the piece, S the sums of |coefficients|) plus 4 ulp pi; theta_3 where IK takes it from
// the sum (|theta_2| < NEAR_SINGULAR) is bounded as that remainder, so it is the same formula
// as IK's and needs no allowance for the rows' disagreement; theta_2 by 1e-12
// (its acos and atan2(tilt, f) forms agree to 1e-13 where IK uses acos, |theta_2| >= 0.01);
// sums by the same plus 1e-12 (theta_1 + theta_3 from their own rows against the sum rows,
// the same bound); the final squared bound by 16 ulp relative and every value used by
// first order by its joints' widenings. The bounds are then proofs for these closed forms
// up to these stated widenings.
//
// namespace armangle::certified
//   constants   DEFAULT_GAP, MAX_PIECES, MAX_POINTS, CIRCLE_STEPS, CIRCLE_NEAR, SWEEP_WIDTH, LOCAL_*
//   struct Stats { pieces, evals }
//   Answer certified_one(pose (4, 4), seed (7,), seed_dh (7,), args, lim, ja, max_d2, gap_tol, search,
//                        stats, given (or null), dh_d (the DH offsets (7,): lazy; null: the reference))
//   Answer certified_packed(pose, seed, seed_dh, pack, max_d2, gap_tol, search, stats, lazy)
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "bounds.hpp"
#include "common.hpp"
#include "ik.hpp"
#include "nearest.hpp"
#include "packed.hpp"
#include "plane.hpp"
#include "seeds.hpp"
#include "singular.hpp"
#include "sweep.hpp"
#include "view.hpp"

namespace armangle::certified {

using V1 = View<const double, 1>;
using V2 = View<const double, 2>;
using V3 = View<const double, 3>;
using W1 = View<double, 1>;
using W2 = View<double, 2>;
using packed::GC_SIGNS;

constexpr double INF = std::numeric_limits<double>::infinity();
constexpr double ULP = 2.220446049250313e-16;
// The default bound of (returned distance - global minimum) [rad].
constexpr double DEFAULT_GAP = 1e-9;
// Work caps per pose: pieces bisected and points evaluated. Past them the search stops and
// the gap says how far from proven the answer is (never reached on the test sets).
constexpr int MAX_PIECES = 2000;
constexpr int MAX_POINTS = 4100;
// cos(ik::NEAR_SINGULAR): where |f| exceeds it IK takes theta_2 = g atan2(tilt, f) and
// theta_3 from the sum (difference) with theta_1; elsewhere acos(f) and theta_3's own rows.
inline const double COS_NEAR = std::cos(ik::NEAR_SINGULAR);
// Margin [1] of f about COS_NEAR within which a piece counts as both (its theta_3 unbounded).
constexpr double REGION_TOL = 1e-12;
// Pieces narrower than this [rad] are not cut: a smooth distance has long been resolved at
// this width (first order needs ~1e-5), and where the joints turn at ~1e16 / |sin theta_2|
// rad per rad (theta_2 below ~1e-7) their closed forms are known only to ~1e-16 /
// |sin theta_2| rad, which no narrower piece resolves: the gap then says how near.
constexpr double MIN_WIDTH = 1e-14;
// theta_2 (theta_6) widening [rad]: acos(f) against atan2(tilt, f) (see the header).
constexpr double COS_WIDEN = 1e-12;
// The sum and difference rows against theta_1 +- theta_3 from their own rows [rad].
constexpr double SUM_WIDEN = 1e-12;
// Pairs whose joints' own widenings exceed this [rad] get the sum bound too.
constexpr double PAIR_BELOW = 1e-7;
// Distance widening of the pair polygon [rad] (its vertices' round-off).
constexpr double POLY_WIDEN = 1e-13;
// The lazy search's circle (certified_one with dh_d): a GC is searched over arcs of its whole
// circle only while the incumbent is within CIRCLE_NEAR [rad] of the seed (farther seeds'
// minima lie mostly on limits, where the set's pieces, ending at them, bound better). Besides
// its singular points, the circle is cut at the local minimum found from the seed's arm angle
// and these distances either side of it [rad]; an arc at most SWEEP_WIDTH wide that is not
// dropped and has an end outside the limits makes the GC searched over its set instead.
// (Measured on 200 iiwa14 poses, callgrind, seeds 0.1 rad off / from another pose: one
// step of 0.2 took 138k / 587k instructions per pose, none 188k / 537k, three (0.2, 0.6,
// 1.5) 153k / 600k; CIRCLE_NEAR 1 against none 421k / 478k far.)
constexpr int CIRCLE_STEPS_N = 1;
constexpr double CIRCLE_STEPS[CIRCLE_STEPS_N] = {0.2};
constexpr double CIRCLE_NEAR = 1.0;
constexpr double SWEEP_WIDTH = 0.05;
// The local search's first step, largest step, step at which it stops [rad] and most steps.
constexpr double LOCAL_STEP = 1e-3;
constexpr double LOCAL_MAX_STEP = 0.3;
constexpr double LOCAL_XTOL = 1e-11;
constexpr int LOCAL_ITERS = 12;

// a sin(psi) + b cos(psi) + c, with its polar form (peak r + c at psi = phi).
struct Sinus {
    double a = 0.0, b = 0.0, c = 0.0, r = 0.0, phi = 0.0, err = 0.0;
    void set(double a_, double b_, double c_) {
        a = a_;
        b = b_;
        c = c_;
        r = std::hypot(a, b);
        phi = std::atan2(a, b);
        err = 8.0 * ULP * (std::abs(a) + std::abs(b) + std::abs(c));
    }
    double at(double s, double co) const { return a * s + b * co + c; }
};

struct Rg {
    double lo, hi;
};

// f' of f = a sin + b cos + c: a cos - b sin = r cos(psi - phi + pi / 2).
inline Sinus deriv(const Sinus& f) {
    Sinus d;
    d.a = -f.b;
    d.b = f.a;
    d.c = 0.0;
    d.r = f.r;
    d.phi = f.phi - 0.5 * PI;
    d.err = f.err;
    return d;
}

// Whether some x + 2 pi k lies in [lo, hi].
inline bool hits(double x, double lo, double hi) {
    double d = x - lo;  // x and lo within a few pi of each other here: no fmod
    while (d < 0.0) d += TWO_PI;
    while (d >= TWO_PI) d -= TWO_PI;
    return d <= hi - lo;
}
// sqrt(a^2 + b^2) for values of order 1 (no overflow to guard; hypot costs several times more).
inline double norm2(double a, double b) { return std::sqrt(a * a + b * b); }
inline double wrap_pm(double x) { return x - TWO_PI * std::nearbyint(x / TWO_PI); }

// The range of f over [lo, hi] (ends' sin and cos given), widened by its round-off.
inline Rg range(const Sinus& f, double lo, double hi, double s0, double c0, double s1, double c1) {
    const double v0 = f.at(s0, c0), v1 = f.at(s1, c1);
    double a = std::min(v0, v1), b = std::max(v0, v1);
    if (hits(f.phi, lo, hi)) b = f.c + f.r;
    if (hits(f.phi + PI, lo, hi)) a = f.c - f.r;
    return {a - f.err, b + f.err};
}

inline double dist0(Rg r) { return r.lo > 0.0 ? r.lo : (r.hi < 0.0 ? -r.hi : 0.0); }
inline double maxabs(Rg r) { return std::max(std::abs(r.lo), std::abs(r.hi)); }
inline Rg mul(Rg x, Rg y) {
    const double p[4] = {x.lo * y.lo, x.lo * y.hi, x.hi * y.lo, x.hi * y.hi};
    return {std::min(std::min(p[0], p[1]), std::min(p[2], p[3])), std::max(std::max(p[0], p[1]), std::max(p[2], p[3]))};
}
// x / y, y > 0.
inline Rg divpos(Rg x, Rg y) {
    if (x.lo >= 0.0) return {x.lo / y.hi, x.hi / y.lo};
    if (x.hi <= 0.0) return {x.lo / y.lo, x.hi / y.hi};
    return {x.lo / y.lo, x.hi / y.lo};
}

// A tan-type angle atan2(N, D) (g = +1) as closed forms: N, D, the numerator of its
// derivative, its stationary points and its values there.
struct TanForm {
    Sinus n, d, num, np, dp, nump;  // and their derivatives
    double crit[2] = {NAN, NAN}, tcrit[2] = {NAN, NAN};
    double scale = 0.0;
    void set(View<const double, 2> row) {
        const double an = row(0, 0), bn = row(0, 1), cn = row(0, 2);
        const double ad = row(1, 0), bd = row(1, 1), cd = row(1, 2);
        n.set(an, bn, cn);
        d.set(ad, bd, cd);
        // N'D - ND' = (a_n b_d - b_n a_d) + (a_n c_d - c_n a_d) cos + (c_n b_d - b_n c_d) sin
        num.set(cn * bd - bn * cd, an * cd - cn * ad, an * bd - bn * ad);
        // its error: the products' round-off (the coefficients' own errors are in `scale`)
        num.err = 16.0 * ULP * (std::abs(an) + std::abs(bn) + std::abs(cn)) * (std::abs(ad) + std::abs(bd) + std::abs(cd));
        scale = std::abs(an) + std::abs(bn) + std::abs(cn) + std::abs(ad) + std::abs(bd) + std::abs(cd);
        np = deriv(n);
        dp = deriv(d);
        nump = deriv(num);
        crit[0] = crit[1] = tcrit[0] = tcrit[1] = NAN;
        if (num.r > 0.0 && std::abs(num.c) <= num.r) {
            const double w = std::acos(std::max(-1.0, std::min(1.0, -num.c / num.r)));
            for (int k = 0; k < 2; ++k) {
                const double p = ik::wrap(num.phi + (k == 0 ? -w : w));
                crit[k] = p;
                const double s = std::sin(p), c = std::cos(p);
                tcrit[k] = std::atan2(n.at(s, c), d.at(s, c));
            }
        }
    }
};

// One side's cos-type joint: f = cos theta, its derivative, the tilt rows and theta at f's
// extremes (by atan2(tilt, f), g = +1); the sum and difference rows as TanForms.
struct CosForm {
    Sinus f, fp, t0, t1;
    double t_at_max = 0.0, t_at_min = PI, tscale = 0.0;
    TanForm tot[2];
    void set(View<const double, 2> frow, View<const double, 3> split, int side) {
        f.set(frow(0, 0), frow(0, 1), frow(0, 2));
        fp.set(-f.b, f.a, 0.0);  // f' = a cos - b sin
        fp.err = f.err;
        const View<const double, 2> tilt = split[3 * side + 2];
        t0.set(tilt(0, 0), tilt(0, 1), tilt(0, 2));
        t1.set(tilt(1, 0), tilt(1, 1), tilt(1, 2));
        tscale = t0.err + t1.err;
        for (int k = 0; k < 2; ++k) {
            const double p = f.phi + (k == 0 ? 0.0 : PI);
            const double s = std::sin(p), c = std::cos(p);
            // The form IK uses there: atan2 within NEAR_SINGULAR of 0 or pi, else acos.
            const double v = f.at(s, c);
            const double t = std::abs(v) > COS_NEAR ? std::atan2(std::hypot(t0.at(s, c), t1.at(s, c)), v)
                                                    : std::acos(std::max(-1.0, std::min(1.0, v)));
            if (k == 0) t_at_max = t;
            else t_at_min = t;
        }
        tot[0].set(split[3 * side]);
        tot[1].set(split[3 * side + 1]);
    }
};

struct Gc4Forms {
    TanForm tan[6];  // psi joints 0, 2, 3, 5 (1, 4 unused)
    CosForm cs[2];
    void set(View<const double, 3> coef, View<const double, 3> split) {
        for (int j : {0, 2, 3, 5}) tan[j].set(coef[j]);
        cs[0].set(coef[1], split, 0);
        cs[1].set(coef[4], split, 1);
    }
};

// An evaluated arm angle: IK's DH angles, joints (a wide joint at its representative nearest
// the seed; not clamped), squared distance and whether within the limits (to LIMIT_TOL);
// the sum / difference angles per side when asked.
struct Point {
    double psi, s, c;
    double theta[7], q[7];
    double d2;
    bool feasible;
    double tot[2][2];  // NaN until asked (Search::total)
};

struct Piece {
    double lb, cut;
    int a, b;  // points; a < 0: the GC node of gc
    int gc;
    int depth;
    bool circle = false;  // an arc of the whole circle (the GC's set not computed)
};
inline bool heap_less(const Piece& x, const Piece& y) { return x.lb > y.lb; }  // min-heap by lb

struct Stats {
    std::int64_t pieces = 0, evals = 0;
};

// The psi joints' DH indices and the sides' first DH index.
constexpr int DH_OF[6] = {0, 1, 2, 4, 5, 6};

struct Search {
    // per pose
    const ik::JointArgs* ja = nullptr;
    V1 seed, sdh;
    bool wide[7];
    std::vector<Point> pts;
    std::vector<Piece> heap;
    // per GC4
    Gc4Forms forms[2];
    bool formed[2] = {false, false};

    // GC context
    View<const double, 4> coef, split;
    View<const double, 2> sing;
    View<const std::int8_t, 2> deg;
    const double* theta4 = nullptr;

    int eval(int gc, double psi) {
        const int i4 = packed::gc4_of(gc);
        pts.emplace_back();
        Point& p = pts.back();
        p.psi = psi;
        p.s = std::sin(psi);
        p.c = std::cos(psi);
        p.tot[0][0] = p.tot[0][1] = p.tot[1][0] = p.tot[1][1] = NAN;
        const W1 theta(p.theta, {7}), q(p.q, {7});
        ik::joints_at(coef[i4], split[i4], sing[i4], deg[i4], theta4[i4], static_cast<double>(GC_SIGNS[gc][0]),
                      static_cast<double>(GC_SIGNS[gc][2]), psi, *ja, sdh, true, theta);
        p.feasible = ik::to_joints(theta, *ja, q);
        double d2 = 0.0;
        for (int j = 0; j < 7; ++j) {
            if (wide[j]) {
                double best = p.q[j];
                for (int s = 0; s < 2; ++s) {
                    const double alt = p.q[j] + (s == 0 ? -TWO_PI : TWO_PI);
                    if (ja->lower(j) <= alt && alt <= ja->upper(j) && std::abs(alt - seed(j)) < std::abs(best - seed(j)))
                        best = alt;
                }
                p.q[j] = best;
            }
            const double d = p.q[j] - seed(j);
            d2 += d * d;
        }
        p.d2 = d2;
        return static_cast<int>(pts.size()) - 1;
    }

    // The sum (k = 0) or difference (k = 1) angle of a side at p, computed once.
    double total(int gc, Point& p, int side, int k) {
        double& v = p.tot[side][k];
        if (std::isnan(v)) {
            const TanForm& t = forms[packed::gc4_of(gc)].cs[side].tot[k];
            v = std::atan2(t.n.at(p.s, p.c), t.d.at(p.s, p.c));
        }
        return v;
    }
};

// An angle's range over a piece: unwrapped [lo, hi] (full: the whole circle), its widening e
// (included) and its derivative's enclosure [dlo, dhi] (dok: finite).
struct Enc {
    double lo = 0.0, hi = 0.0, e = 0.0, dlo = 0.0, dhi = 0.0;
    bool full = true, dok = false;
};

// The value of f at point P, widened by its round-off.
inline Rg at_pt(const Sinus& f, const Point& P) {
    const double v = f.at(P.s, P.c);
    return {v - f.err, v + f.err};
}
inline Rg sub(Rg x, Rg y) { return {x.lo - y.hi, x.hi - y.lo}; }
inline Rg add(Rg x, Rg y) { return {x.lo + y.lo, x.hi + y.hi}; }
inline Rg sq(Rg x) {
    const double m = maxabs(x), d = dist0(x);
    return {d * d, m * m};
}
inline Rg widen_rel(Rg x, double k) {
    const double e = k * ULP * maxabs(x);
    return {x.lo - e, x.hi + e};
}

// theta' = (N'D - ND') / (N^2 + D^2) of a tan form (g does not matter) at a point, and
// theta'' = (num' den - num den') / den^2 (den = N^2 + D^2, den' = 2 (N N' + D D')) over a
// piece: enclosures by interval arithmetic (empty flag: not finite).
inline Rg tan_d1_at(const TanForm& J, const Point& P) {
    const Rg N = at_pt(J.n, P), D = at_pt(J.d, P);
    Rg num = at_pt(J.num, P);
    num.lo -= J.num.err;
    num.hi += J.num.err;
    const double dlo = sq(N).lo + sq(D).lo, dhi = sq(N).hi + sq(D).hi;
    return widen_rel(divpos(num, {dlo * (1.0 - 4.0 * ULP), dhi * (1.0 + 4.0 * ULP)}), 8.0);
}
inline Rg tan_d2(const TanForm& J, const Point& A, const Point& B) {
    const double a = A.psi, b = B.psi;
    const Rg N = range(J.n, a, b, A.s, A.c, B.s, B.c), D = range(J.d, a, b, A.s, A.c, B.s, B.c);
    const Rg Np = range(J.np, a, b, A.s, A.c, B.s, B.c), Dp = range(J.dp, a, b, A.s, A.c, B.s, B.c);
    Rg num = range(J.num, a, b, A.s, A.c, B.s, B.c), nump = range(J.nump, a, b, A.s, A.c, B.s, B.c);
    num = {num.lo - J.num.err, num.hi + J.num.err};
    nump = {nump.lo - J.num.err, nump.hi + J.num.err};
    const Rg den = add(sq(N), sq(D));
    if (!(den.lo > 0.0)) return {-INF, INF};
    const Rg denp = add(mul(N, Np), mul(D, Dp));
    const Rg top = widen_rel(sub(mul(nump, den), mul(num, {2.0 * denp.lo, 2.0 * denp.hi})), 16.0);
    const Rg den2 = {den.lo * den.lo * (1.0 - 8.0 * ULP), den.hi * den.hi * (1.0 + 8.0 * ULP)};
    return widen_rel(divpos(top, den2), 8.0);
}

// atan2(g N, g D) over [a, b] (points A, B with the angle thA, thB there).
inline Enc tan_enc(const TanForm& J, int g, const Point& A, const Point& B, double thA, double thB, double widen) {
    Enc r;
    const double a = A.psi, b = B.psi;
    const Rg N = range(J.n, a, b, A.s, A.c, B.s, B.c), D = range(J.d, a, b, A.s, A.c, B.s, B.c);
    const double dn = dist0(N), dd = dist0(D);
    const double m2 = dn * dn + dd * dd;
    if (!(m2 > 0.0) || !std::isfinite(thA) || !std::isfinite(thB)) return r;
    const double m = std::sqrt(m2);
    r.e = 4.0 * ULP * J.scale / m + 4.0 * ULP * PI + widen;
    if (!(r.e < 1.0)) return r;
    const double nmax = maxabs(N), dmax = maxabs(D);
    Rg num = range(J.num, a, b, A.s, A.c, B.s, B.c);
    num.lo -= J.num.err;
    num.hi += J.num.err;
    const Rg der = divpos(num, {m2 * (1.0 - 4.0 * ULP), (nmax * nmax + dmax * dmax) * (1.0 + 4.0 * ULP)});
    r.dlo = der.lo;
    r.dhi = der.hi;
    r.dok = std::isfinite(der.lo) && std::isfinite(der.hi);
    const double slope = std::max(std::abs(der.lo), std::abs(der.hi));
    // The stationary points inside, in order.
    double cp[2], ct[2];
    int nc = 0;
    for (int k = 0; k < 2; ++k) {
        if (std::isnan(J.crit[k])) continue;
        double p = J.crit[k];
        p = a + wrap_mod(p - a, TWO_PI);
        if (p > a && p < b) {
            cp[nc] = p;
            ct[nc] = g > 0 ? J.tcrit[k] : ik::wrap(J.tcrit[k] + PI);
            ++nc;
        }
    }
    if (nc == 2 && cp[1] < cp[0]) {
        std::swap(cp[0], cp[1]);
        std::swap(ct[0], ct[1]);
    }
    double prev_p = a, prev_t = thA, cur = thA, lo = thA, hi = thA;
    for (int k = 0; k <= nc; ++k) {
        const double np = k < nc ? cp[k] : b, nt = k < nc ? ct[k] : thB;
        double d = wrap_pm(nt - prev_t);
        if (!(r.dok && slope * (np - prev_p) < PI)) {
            // The direction of this monotone run from the derivative's sign inside it.
            const double mid = 0.5 * (prev_p + np);
            const double sgn = J.num.at(std::sin(mid), std::cos(mid));
            if (std::abs(sgn) <= J.num.err) return r;  // undecided: the whole circle
            const double dir = sgn > 0.0 ? 1.0 : -1.0;
            if (dir * d < 2.0 * r.e) {
                // A run that turns backwards by round-off or a whole turn: not told apart.
                if (dir * d > -2.0 * r.e) return r;
                d += dir * TWO_PI;
            }
        }
        cur += d;
        lo = std::min(lo, cur);
        hi = std::max(hi, cur);
        prev_p = np;
        prev_t = nt;
    }
    r.lo = lo - r.e;
    r.hi = hi + r.e;
    r.full = r.hi - r.lo >= TWO_PI;
    return r;
}

// A joint's DH range mapped into joint coordinates: the squared distance from the seed's
// joint to every representative within the limits (widened by LIMIT_TOL), the hull of the
// unclipped representatives (for the derivative) and whether first order may use them.
struct Reach {
    double term = 0.0, hlo = 0.0, hhi = 0.0;
    bool smooth = false;
    bool empty = false;
    int comps = 0;
};

inline Reach reach(int j, const Enc& e, double s, const ik::JointArgs& ja, bool wide) {
    Reach r;
    const double L = ja.lower(j) - ik::LIMIT_TOL, U = ja.upper(j) + ik::LIMIT_TOL;
    if (e.full) {
        r.term = (s < L ? L - s : (s > U ? s - U : 0.0));
        r.term *= r.term;
        r.hlo = L;
        r.hhi = U;
        return r;
    }
    const double sg = ja.sign(j), o = ja.offset(j);
    double u = sg * (e.lo - o), v = sg * (e.hi - o);
    if (u > v) std::swap(u, v);
    const double w = 4.0 * ULP * (std::abs(e.lo) + std::abs(e.hi) + std::abs(o) + 1.0);
    u -= w;
    v += w;
    const double k0 = std::ceil((L - v) / TWO_PI), k1 = std::floor((U - u) / TWO_PI);
    double best = INF, hlo = INF, hhi = -INF;
    int comps = 0;
    bool clipped = false;
    for (double k = k0; k <= k1; k += 1.0) {
        const double cu = u + TWO_PI * k, cv = v + TWO_PI * k;
        const double lo = std::max(cu, L), hi = std::min(cv, U);
        if (lo > hi) continue;
        ++comps;
        clipped = clipped || cu < L || cv > U;
        const double d = s < lo ? lo - s : (s > hi ? s - hi : 0.0);
        best = std::min(best, d * d);
        hlo = std::min(hlo, cu);
        hhi = std::max(hhi, cv);
    }
    if (comps == 0) {
        r.empty = true;
        r.term = INF;
        return r;
    }
    r.term = best;
    r.hlo = hlo;
    r.hhi = hhi;
    r.comps = comps;
    if (wide && comps > 1) {
        // IK takes the representative nearest the seed: within pi of it while two serve.
        double nlo = INF, nhi = -INF;
        for (double k = k0; k <= k1; k += 1.0) {
            const double lo = std::max(u + TWO_PI * k, s - PI), hi = std::min(v + TWO_PI * k, s + PI);
            if (lo <= hi) {
                nlo = std::min(nlo, lo);
                nhi = std::max(nhi, hi);
            }
        }
        if (nlo <= nhi) {
            r.hlo = nlo;
            r.hhi = nhi;
        }
    }
    // Raw IK joints are continuous where one representative serves (a narrow joint's
    // representative is clamped continuously by its own limit test); a wide joint switches
    // representative where one leaves the limits.
    r.smooth = wide ? !clipped : comps == 1;
    return r;
}

// Squared distance from (sx, sy) to the polygon box [x0, x1] x [y0, y1] cut to
// c0 <= ax x + ay y <= c1; INF where empty.
inline double poly_d2(double sx, double sy, double x0, double x1, double y0, double y1, double ax, double ay,
                      double c0, double c1) {
    double px[12], py[12], qx[12], qy[12];
    int n = 4;
    px[0] = x0; py[0] = y0;
    px[1] = x1; py[1] = y0;
    px[2] = x1; py[2] = y1;
    px[3] = x0; py[3] = y1;
    for (int h = 0; h < 2; ++h) {
        // keep sg * (ax x + ay y - c) >= 0
        const double sg = h == 0 ? 1.0 : -1.0, c = h == 0 ? c0 : c1;
        int m = 0;
        for (int i = 0; i < n; ++i) {
            const int k = (i + 1) % n;
            const double vi = sg * (ax * px[i] + ay * py[i] - c), vk = sg * (ax * px[k] + ay * py[k] - c);
            if (vi >= 0.0) {
                qx[m] = px[i];
                qy[m] = py[i];
                ++m;
            }
            if ((vi >= 0.0) != (vk >= 0.0)) {
                const double t = vi / (vi - vk);
                qx[m] = px[i] + t * (px[k] - px[i]);
                qy[m] = py[i] + t * (py[k] - py[i]);
                ++m;
            }
        }
        n = m;
        for (int i = 0; i < n; ++i) {
            px[i] = qx[i];
            py[i] = qy[i];
        }
        if (n == 0) return INF;
    }
    // Inside (counter-clockwise polygon: every edge's cross product >= 0)?
    bool inside = true;
    double best = INF;
    for (int i = 0; i < n; ++i) {
        const int k = (i + 1) % n;
        const double ex = px[k] - px[i], ey = py[k] - py[i];
        const double wx = sx - px[i], wy = sy - py[i];
        if (ex * wy - ey * wx < 0.0) inside = false;
        const double l2 = ex * ex + ey * ey;
        double t = l2 > 0.0 ? (wx * ex + wy * ey) / l2 : 0.0;
        t = std::min(1.0, std::max(0.0, t));
        const double dx = wx - t * ex, dy = wy - t * ey;
        best = std::min(best, dx * dx + dy * dy);
    }
    return inside ? 0.0 : best;
}

// The pair bound: squared distance from the seed's (q_a, q_b) to the points of the boxes
// X x Y whose DH angles satisfy theta_a + kappa theta_b in tot (+ 2 pi k), kappa = +-1.
inline double pair_d2(int ja_, int jb_, const Enc& tot, double kappa, double xa0, double xa1, double yb0, double yb1,
                      const ik::JointArgs& ja, double sa, double sb) {
    if (tot.full) return 0.0;
    // theta = sign q + offset: sign_a q_a + kappa sign_b q_b = tot - o_a - kappa o_b
    const double ax = ja.sign(ja_), ay = kappa * ja.sign(jb_);
    const double shift = ja.offset(ja_) + kappa * ja.offset(jb_);
    const double c0 = tot.lo - shift, c1 = tot.hi - shift;
    const double umin = std::min(ax * xa0, ax * xa1) + std::min(ay * yb0, ay * yb1);
    const double umax = std::max(ax * xa0, ax * xa1) + std::max(ay * yb0, ay * yb1);
    const double k0 = std::ceil((umin - c1) / TWO_PI), k1 = std::floor((umax - c0) / TWO_PI);
    double best = INF;
    for (double k = k0; k <= k1; k += 1.0)
        best = std::min(best, poly_d2(sa, sb, xa0, xa1, yb0, yb1, ax, ay, c0 + TWO_PI * k, c1 + TWO_PI * k));
    if (best == INF) return INF;
    const double d = std::max(0.0, std::sqrt(best) - POLY_WIDEN * (1.0 + std::abs(sa) + std::abs(sb)));
    return d * d;
}

// The lower bound of D over the piece [A, B] of GC gc (DEFAULT: squared distance).
inline double piece_bound(Search& S, int gc, int ia, int ib, double* cut = nullptr, double enough = INF,
                          bool circle = false) {
    // (enough: a bound at least this drops the piece; the finer orders are then skipped.
    // circle: an arc of the whole circle, whose ends may be outside the limits, where IK's
    // joints may sit at another 2 pi representative than the arc's continuous ones: the
    // finer orders, which start from the ends' distances, only where both are within them.)
    if (cut) *cut = NAN;
    const int i4 = packed::gc4_of(gc);
    const Gc4Forms& F = S.forms[i4];
    const ik::JointArgs& ja = *S.ja;
    const Point& A = S.pts[ia];  // S.pts does not grow in here (totals writes in place)
    const Point& B = S.pts[ib];
    const double h = B.psi - A.psi;
    const int gs[2] = {static_cast<int>(GC_SIGNS[gc][0]), static_cast<int>(GC_SIGNS[gc][2])};
    Enc enc[7];
    Reach rc[7];
    struct VirtualPair {
        bool windowed = false, ok = false;
        double va = 0.0, vb = 0.0, ea = 0.0, eb = 0.0, wa = 0.0, wb = 0.0;
        Rg dv{0.0, 0.0}, w{0.0, 0.0};
        int kind = 0;
        Enc te;
    } vp[2];
    double lb0 = 0.0;
    bool first = std::isfinite(A.d2) && std::isfinite(B.d2) && (!circle || (A.feasible && B.feasible));
    // What second order needs: each side's f and tilt ranges, the form of theta_3 (0: own
    // rows, 1 / 2: the sum's / difference's remainder) and the sum (difference) enclosure.
    Rg side_f[2], side_tilt[2];
    int third_form[2] = {0, 0};
    Enc side_tot[2];
    // Joint 4: fixed.
    {
        Enc e4;
        e4.full = false;
        e4.lo = e4.hi = S.theta4[i4];
        e4.e = 0.0;
        e4.dok = true;
        rc[3] = reach(3, e4, S.seed(3), ja, S.wide[3]);
        enc[3] = e4;
        lb0 += rc[3].term;
    }
    for (int side = 0; side < 2; ++side) {
        const int g = gs[side];
        const CosForm& C = F.cs[side];
        const int d0 = 4 * side;  // DH index of the side's first joint
        // theta_2 (theta_6): monotone between f's extremes.
        const Rg fr = range(C.f, A.psi, B.psi, A.s, A.c, B.s, B.c);
        const Rg T0 = range(C.t0, A.psi, B.psi, A.s, A.c, B.s, B.c), T1 = range(C.t1, A.psi, B.psi, A.s, A.c, B.s, B.c);
        // (sqrt rounds to 1/2 ulp, the squares and sum to 3/2: widened by 4 ulp each way)
        const double tilt_lo = norm2(dist0(T0), dist0(T1)) * (1.0 - 4.0 * ULP);
        const double tilt_hi = norm2(maxabs(T0), maxabs(T1)) * (1.0 + 4.0 * ULP);
        side_f[side] = fr;
        side_tilt[side] = {tilt_lo, tilt_hi};
        {
            const double ta = g * A.theta[d0 + 1], tb = g * B.theta[d0 + 1];
            double lo = std::min(ta, tb), hi = std::max(ta, tb);
            if (hits(C.f.phi, A.psi, B.psi)) lo = std::min(lo, C.t_at_max);
            if (hits(C.f.phi + PI, A.psi, B.psi)) hi = std::max(hi, C.t_at_min);
            Enc e;
            e.full = false;
            e.e = COS_WIDEN + 8.0 * ULP * PI;
            lo = std::max(0.0, lo - e.e);
            hi = std::min(PI, hi + e.e);
            e.lo = g > 0 ? lo : -hi;
            e.hi = g > 0 ? hi : -lo;
            if (tilt_lo > 0.0) {
                Rg fp = range(C.fp, A.psi, B.psi, A.s, A.c, B.s, B.c);
                // theta' = -g f' / sin(theta), sin(theta) = tilt
                const Rg der = divpos({-fp.hi, -fp.lo}, {tilt_lo, tilt_hi * (1.0 + 4.0 * ULP) + 4.0 * ULP});
                e.dlo = g > 0 ? der.lo : -der.hi;
                e.dhi = g > 0 ? der.hi : -der.lo;
                e.dok = std::isfinite(e.dlo) && std::isfinite(e.dhi);
            } else if (dist0(fr) > 0.5) {
                // Through a singular point: theta = atan2(tilt, f) with |tilt'| at most the
                // tilt rows' amplitudes, so |theta'| <= (|tilt'| |f| + tilt |f'|) / f^2.
                const Rg fp = range(C.fp, A.psi, B.psi, A.s, A.c, B.s, B.c);
                const double lt = std::hypot(C.t0.r, C.t1.r) * (1.0 + 8.0 * ULP);
                const double fm = dist0(fr);
                const double m = (lt * maxabs(fr) + tilt_hi * maxabs(fp)) / (fm * fm) * (1.0 + 16.0 * ULP);
                e.dlo = -m;
                e.dhi = m;
                e.dok = std::isfinite(m);
            }
            enc[d0 + 1] = e;
            rc[d0 + 1] = reach(d0 + 1, e, S.seed(d0 + 1), ja, S.wide[d0 + 1]);
            lb0 += rc[d0 + 1].term;
        }
    }
    // (A partial sum of the terms that reaches `enough` drops the piece: the costlier tan-type
    // joints and pair bounds are then not computed.)
    if (lb0 >= enough) return std::max(0.0, lb0 * (1.0 - 16.0 * ULP));
    for (int side = 0; side < 2; ++side) {
        const int g = gs[side];
        const CosForm& C = F.cs[side];
        const int d0 = 4 * side;
        const Rg fr = side_f[side];
        const double tilt_lo = side_tilt[side].lo;
        // Windowed: IK takes the seed's split somewhere on the piece.
        bool windowed = S.deg(i4, side) > 0 || tilt_lo <= singular::SINGULAR_TOL + 2.0 * C.tscale;
        for (int u = 0; u < 2 && !windowed; ++u) {
            const double p = S.sing(i4, 2 * side + u);
            if (!std::isnan(p) && p >= A.psi - 2.0 * singular::SNAP_TOL && p <= B.psi + 2.0 * singular::SNAP_TOL)
                windowed = true;
        }
        const int kind = fr.lo > 0.0 ? 1 : (fr.hi < 0.0 ? 2 : 0);
        double pair = 0.0, wid = 0.0;
        double xa0 = ja.lower(d0) - ik::LIMIT_TOL, xa1 = ja.upper(d0) + ik::LIMIT_TOL;
        double yb0 = ja.lower(d0 + 2) - ik::LIMIT_TOL, yb1 = ja.upper(d0 + 2) + ik::LIMIT_TOL;
        vp[side].ok = false;
        if (windowed) {
            enc[d0] = Enc();
            enc[d0 + 2] = Enc();
            rc[d0] = reach(d0, enc[d0], S.seed(d0), ja, S.wide[d0]);
            rc[d0 + 2] = reach(d0 + 2, enc[d0 + 2], S.seed(d0 + 2), ja, S.wide[d0 + 2]);
            wid = INF;
        } else {
            // Where IK takes theta_3 (theta_7): from its own rows (region A), as the sum's or
            // difference's remainder (B, kind 1 or 2), or either (a piece across: unbounded).
            const bool region_a = fr.hi < COS_NEAR - REGION_TOL && fr.lo > -COS_NEAR + REGION_TOL;
            const int region_b = fr.lo > COS_NEAR + REGION_TOL ? 1 : (fr.hi < -COS_NEAR - REGION_TOL ? 2 : 0);
            for (int t = 0; t < 2; ++t) {
                const int dj = d0 + 2 * t, pj = 3 * side + 2 * t;
                if (t == 0 || region_a) {
                    enc[dj] = tan_enc(F.tan[pj], g, A, B, A.theta[dj], B.theta[dj], 0.0);
                } else if (region_b > 0 && !enc[d0].full) {
                    const double ta = S.total(gc, S.pts[ia], side, region_b - 1);
                    const double tb = S.total(gc, S.pts[ib], side, region_b - 1);
                    const Enc te = tan_enc(F.cs[side].tot[region_b - 1], 1, A, B, ta, tb, 0.0);
                    Enc e3;
                    if (!te.full) {
                        // theta_3 = total - theta_1 (kind 1) or theta_1 - difference (kind 2)
                        const Enc& e1 = enc[d0];
                        e3.full = false;
                        e3.lo = region_b == 1 ? te.lo - e1.hi : e1.lo - te.hi;
                        e3.hi = region_b == 1 ? te.hi - e1.lo : e1.hi - te.lo;
                        e3.e = te.e + e1.e + 4.0 * ULP * (std::abs(te.lo) + std::abs(te.hi) + std::abs(e1.lo) + std::abs(e1.hi));
                        e3.lo -= 4.0 * ULP * (std::abs(te.lo) + std::abs(e1.hi));
                        e3.hi += 4.0 * ULP * (std::abs(te.hi) + std::abs(e1.lo));
                        e3.full = e3.hi - e3.lo >= TWO_PI;
                        e3.dok = te.dok && e1.dok;
                        e3.dlo = region_b == 1 ? te.dlo - e1.dhi : e1.dlo - te.dhi;
                        e3.dhi = region_b == 1 ? te.dhi - e1.dlo : e1.dhi - te.dlo;
                    }
                    enc[dj] = e3;
                    third_form[side] = region_b;
                    side_tot[side] = te;
                } else {
                    enc[dj] = Enc();
                }
                rc[dj] = reach(dj, enc[dj], S.seed(dj), ja, S.wide[dj]);
                pair += rc[dj].term;
                wid += enc[dj].full ? INF : enc[dj].e;
                if (!rc[dj].empty && !enc[dj].full) {
                    if (t == 0) {
                        xa0 = std::max(xa0, rc[dj].hlo);
                        xa1 = std::min(xa1, rc[dj].hhi);
                    } else {
                        yb0 = std::max(yb0, rc[dj].hlo);
                        yb1 = std::min(yb1, rc[dj].hhi);
                    }
                }
            }
        }
        if (kind > 0 && wid > PAIR_BELOW) {
            const double ta = S.total(gc, S.pts[ia], side, kind - 1), tb = S.total(gc, S.pts[ib], side, kind - 1);
            const Enc te = tan_enc(F.cs[side].tot[kind - 1], 1, A, B, ta, tb, SUM_WIDEN);
            const double kappa = kind == 1 ? 1.0 : -1.0;
            if (xa0 <= xa1 && yb0 <= yb1)
                pair = std::max(pair, pair_d2(d0, d0 + 2, te, kappa, xa0, xa1, yb0, yb1, ja, S.seed(d0),
                                              S.seed(d0 + 2)));
            if (windowed && !te.full && te.dok) {
                // First order of a lower function: the pair's squared distance to its line
                // without the boxes, V = (c - u)^2 / 2, c = sign_a q_a + kappa sign_b q_b the
                // line's constant (the sum or difference less the offsets), u the seed's.
                const double shift = ja.offset(d0) + kappa * ja.offset(d0 + 2);
                const double u = ja.sign(d0) * S.seed(d0) + kappa * ja.sign(d0 + 2) * S.seed(d0 + 2);
                const double mid = 0.5 * (te.lo + te.hi) - shift - u;
                const double k = TWO_PI * std::nearbyint(mid / TWO_PI);
                const Rg w = {te.lo - shift - u - k, te.hi - shift - u - k};
                if (w.lo > -PI && w.hi < PI) {
                    const double wa = wrap_pm(ta - shift - u - k);
                    const double wb = wrap_pm(tb - shift - u - k);
                    vp[side].ok = true;
                    vp[side].va = 0.5 * wa * wa;
                    vp[side].vb = 0.5 * wb * wb;
                    vp[side].ea = std::abs(wa) * te.e + te.e * te.e;
                    vp[side].eb = std::abs(wb) * te.e + te.e * te.e;
                    vp[side].dv = mul(w, {te.dlo, te.dhi});
                    vp[side].kind = kind;
                    vp[side].w = w;
                    vp[side].wa = wa;
                    vp[side].wb = wb;
                    vp[side].te = te;
                }
            }
        }
        vp[side].windowed = windowed;
        lb0 += pair;
        if (side == 0 && lb0 >= enough) return std::max(0.0, lb0 * (1.0 - 16.0 * ULP));
    }
    if (!(lb0 < INF)) return INF;
    double lb = lb0;
    if (lb >= enough) return std::max(0.0, lb * (1.0 - 16.0 * ULP));
    // First order (of a lower function where a side is windowed: its pair by VirtualPair).
    for (int j = 0; j < 7 && first; ++j) {
        const int side = j < 3 ? 0 : 1;
        if (j == 3) continue;
        if (vp[side].windowed && j != 1 && j != 5) {
            first = vp[side].ok;
            continue;
        }
        first = enc[j].dok && !enc[j].full && rc[j].smooth;
    }
    if (first) {
        Rg dd{0.0, 0.0};
        double mag = 0.0, err_a = 0.0, err_b = 0.0;
        double ga = 0.0, gb = 0.0;  // the lower function at the ends
        for (int side = 0; side < 2; ++side) {
            if (!vp[side].windowed) continue;
            const Rg p = vp[side].dv;
            dd.lo += p.lo;
            dd.hi += p.hi;
            mag += maxabs(p);
            ga += vp[side].va;
            gb += vp[side].vb;
            err_a += vp[side].ea;
            err_b += vp[side].eb;
        }
        for (int j = 0; j < 7; ++j) {
            const int side = j < 3 ? 0 : 1;
            {
                const double da_j = A.q[j] - S.seed(j), db_j = B.q[j] - S.seed(j);
                if (j == 3 || !vp[side].windowed || j == 1 || j == 5) {
                    ga += da_j * da_j;
                    gb += db_j * db_j;
                }
            }
            if (j == 3 || (vp[side].windowed && j != 1 && j != 5)) continue;
            const double sg = ja.sign(j);
            const Rg qd = sg > 0 ? Rg{enc[j].dlo, enc[j].dhi} : Rg{-enc[j].dhi, -enc[j].dlo};
            const Rg dq = {rc[j].hlo - S.seed(j), rc[j].hhi - S.seed(j)};
            const Rg p = mul(dq, qd);
            dd.lo += 2.0 * p.lo;
            dd.hi += 2.0 * p.hi;
            mag += 2.0 * maxabs(p);
            const double e = enc[j].e;
            err_a += 2.0 * std::abs(A.q[j] - S.seed(j)) * e + e * e;
            err_b += 2.0 * std::abs(B.q[j] - S.seed(j)) * e + e * e;
        }
        dd.lo -= 16.0 * ULP * mag;
        dd.hi += 16.0 * ULP * mag;
        const double da = ga * (1.0 - 16.0 * ULP) - err_a, db = gb * (1.0 - 16.0 * ULP) - err_b;
        double lb1;
        if (dd.lo >= 0.0) {
            lb1 = da;
        } else if (dd.hi <= 0.0) {
            lb1 = db;
        } else {
            // max(da + dd.lo x, db + dd.hi (x - h)), x in [0, h]
            double x = (da - db + dd.hi * h) / (dd.hi - dd.lo);
            x = std::min(h, std::max(0.0, x));
            lb1 = std::max(da + dd.lo * x, db + dd.hi * (x - h));
        }
        lb = std::max(lb, lb1);
        if (lb >= enough) return std::max(0.0, lb * (1.0 - 16.0 * ULP));
        // Second order: D(a + x) >= D(a) + D'(a) x + K x^2 / 2, K <= D'' on the piece (a
        // wide joint switching representative has a kink: not there).
        bool second = true;
        for (int j = 0; j < 7; ++j) second = second && !(S.wide[j] && rc[j].comps > 1);
        Rg k2{0.0, 0.0}, pa{0.0, 0.0}, pb{0.0, 0.0};
        for (int side = 0; side < 2 && second; ++side) {
            const int g = gs[side], d0 = 4 * side;
            const CosForm& C = F.cs[side];
            // theta_2 (theta_6) = g acos f: theta' = -g f' / t, theta'' = -g (f'' / t + f'^2 f / t^3)
            {
                const Rg tr = side_tilt[side];
                auto d1 = [&](const Point& P) {
                    const Rg T0p = at_pt(C.t0, P), T1p = at_pt(C.t1, P);
                    const Rg tp = {norm2(dist0(T0p), dist0(T1p)) * (1.0 - 4.0 * ULP),
                                   norm2(maxabs(T0p), maxabs(T1p)) * (1.0 + 4.0 * ULP)};
                    const Rg fp = at_pt(C.fp, P);
                    const Rg d = widen_rel(divpos({-fp.hi, -fp.lo}, tp), 8.0);
                    return g > 0 ? d : Rg{-d.hi, -d.lo};
                };
                if (!(tr.lo > 0.0) || !(dist0(side_tilt[side]) > 0.0)) {
                    second = false;
                    break;
                }
                const Rg fr = side_f[side];
                const Rg fp = range(C.fp, A.psi, B.psi, A.s, A.c, B.s, B.c);
                const Rg fpp = {C.f.c - fr.hi - C.f.err, C.f.c - fr.lo + C.f.err};
                const Rg t3 = {tr.lo * tr.lo * tr.lo, tr.hi * tr.hi * tr.hi};
                const Rg x = widen_rel(add(divpos(fpp, tr), divpos(mul(sq(fp), fr), t3)), 16.0);
                const Rg dd = g > 0 ? Rg{-x.hi, -x.lo} : x;
                const int j = d0 + 1;
                const double sg = ja.sign(j);
                const Rg qd = sg > 0 ? Rg{enc[j].dlo, enc[j].dhi} : Rg{-enc[j].dhi, -enc[j].dlo};
                const Rg qdd = sg > 0 ? dd : Rg{-dd.hi, -dd.lo};
                const Rg dq = {rc[j].hlo - S.seed(j), rc[j].hhi - S.seed(j)};
                k2 = add(k2, add(sq(qd), mul(dq, qdd)));
                const Rg qa = d1(A), qb = d1(B);
                const double e = enc[j].e;
                pa = add(pa, mul({A.q[j] - S.seed(j) - e, A.q[j] - S.seed(j) + e}, sg > 0 ? qa : Rg{-qa.hi, -qa.lo}));
                pb = add(pb, mul({B.q[j] - S.seed(j) - e, B.q[j] - S.seed(j) + e}, sg > 0 ? qb : Rg{-qb.hi, -qb.lo}));
            }
            if (vp[side].windowed) {
                // V = w^2 / 2: V' = w T', V'' = T'^2 + w T'' (halved here: the sums are doubled below)
                const VirtualPair& v = vp[side];
                const TanForm& T = C.tot[v.kind - 1];
                const Rg t2 = tan_d2(T, A, B);
                const Rg kv = add(sq({v.te.dlo, v.te.dhi}), mul(v.w, t2));
                k2 = add(k2, {0.5 * kv.lo, 0.5 * kv.hi});
                const double e = v.te.e;
                const Rg va = mul({v.wa - e, v.wa + e}, tan_d1_at(T, A)), vb = mul({v.wb - e, v.wb + e}, tan_d1_at(T, B));
                pa = add(pa, {0.5 * va.lo, 0.5 * va.hi});
                pb = add(pb, {0.5 * vb.lo, 0.5 * vb.hi});
                continue;
            }
            for (int t = 0; t < 2; ++t) {
                const int j = d0 + 2 * t;
                Rg da, db, dd;
                if (t == 0 || third_form[side] == 0) {
                    const TanForm& J = F.tan[3 * side + 2 * t];
                    da = tan_d1_at(J, A);
                    db = tan_d1_at(J, B);
                    dd = tan_d2(J, A, B);
                } else {
                    // theta_3 = total - theta_1 (1) or theta_1 - difference (2)
                    const TanForm& T = C.tot[third_form[side] - 1];
                    const TanForm& J1 = F.tan[3 * side];
                    const Rg ta = tan_d1_at(T, A), tb = tan_d1_at(T, B), tt = tan_d2(T, A, B);
                    const Rg ua = tan_d1_at(J1, A), ub = tan_d1_at(J1, B), uu = tan_d2(J1, A, B);
                    const bool sum = third_form[side] == 1;
                    da = sum ? sub(ta, ua) : sub(ua, ta);
                    db = sum ? sub(tb, ub) : sub(ub, tb);
                    dd = sum ? sub(tt, uu) : sub(uu, tt);
                }
                const double sg = ja.sign(j);
                auto flip = [&](Rg r) { return sg > 0 ? r : Rg{-r.hi, -r.lo}; };
                const Rg qd = flip({enc[j].dlo, enc[j].dhi});
                const Rg dq = {rc[j].hlo - S.seed(j), rc[j].hhi - S.seed(j)};
                k2 = add(k2, add(sq(qd), mul(dq, flip(dd))));
                const double e = enc[j].e;
                pa = add(pa, mul({A.q[j] - S.seed(j) - e, A.q[j] - S.seed(j) + e}, flip(da)));
                pb = add(pb, mul({B.q[j] - S.seed(j) - e, B.q[j] - S.seed(j) + e}, flip(db)));
            }
        }
        if (second && std::isfinite(k2.lo) && std::isfinite(pa.lo) && std::isfinite(pb.hi)) {
            // (the sums above are of 2 (q - s) q' and 2 (q'^2 + (q - s) q''); the factor 2 here)
            const double K = 2.0 * k2.lo - 16.0 * ULP * (std::abs(k2.lo) + std::abs(k2.hi));
            const double p_a = 2.0 * pa.lo - 16.0 * ULP * maxabs(pa), p_b = 2.0 * pb.hi + 16.0 * ULP * maxabs(pb);
            auto qmin = [&](double d, double p) {  // min of d + p x + K x^2 / 2 over [0, h]
                double m = std::min(d, d + p * h + 0.5 * K * h * h);
                if (K > 0.0) {
                    const double x = -p / K;
                    if (x > 0.0 && x < h) m = std::min(m, d - 0.5 * p * p / K);
                }
                return m;
            };
            lb = std::max(lb, std::max(qmin(da, p_a), qmin(db, -p_b)));
            // Where to cut the piece (any point would do; the model's minimum ends the search
            // sooner): the vertex of the quadratic from the better end.
            if (cut && K > 0.0) {
                const double x = da <= db ? A.psi - (pa.lo + pa.hi) / K : B.psi - (pb.lo + pb.hi) / K;
                if (x > A.psi + 1e-3 * h && x < B.psi - 1e-3 * h) *cut = x;
            }
        }
    }
    return std::max(0.0, lb * (1.0 - 16.0 * ULP));
}

// The GC node's bound: theta_4 and the theta_2, theta_6 arcs over the whole circle
// (nearest::lower_bound with f widened by its round-off and the arcs by COS_WIDEN).
inline double gc_bound(int gc, V1 theta4, View<const double, 4> coef, V1 seed_dh, const bool* wide) {
    const int i4 = packed::gc4_of(gc);
    double lb = 0.0;
    {
        // |q - s| of any representative is at least the circular distance of the DH angles.
        const double d = std::max(0.0, nearest::arc_distance(theta4(i4), seed_dh(3), seed_dh(3)) - 8.0 * ULP * PI);
        lb += d * d;
    }
    for (int s = 0; s < 2; ++s) {
        const int j = s == 0 ? 1 : 5, row = s == 0 ? 1 : 4;
        const std::int64_t g = s == 0 ? GC_SIGNS[gc][0] : GC_SIGNS[gc][2];
        const double f0 = coef(i4, row, 0, 0), f1 = coef(i4, row, 0, 1), f2 = coef(i4, row, 0, 2);
        const double amp = std::hypot(f0, f1), err = 8.0 * ULP * (std::abs(f0) + std::abs(f1) + std::abs(f2));
        const double a_lo = std::max(0.0, std::acos(std::min(std::max(f2 + amp + err, -1.0), 1.0)) - COS_WIDEN);
        const double a_hi = std::min(PI, std::acos(std::min(std::max(f2 - amp - err, -1.0), 1.0)) + COS_WIDEN);
        const double lo = g > 0 ? a_lo : -a_hi, hi = g > 0 ? a_hi : -a_lo;
        const double d = std::max(0.0, nearest::arc_distance(seed_dh(j), lo, hi) - 8.0 * ULP * PI);
        lb += d * d;
    }
    return lb * (1.0 - 16.0 * ULP);
}

// D'(psi) at an evaluated point P of GC gc, from the closed forms (S.forms of its GC4 set):
// sum_j 2 (q_j - s_j) q_j'; NaN where they do not give IK's joints' derivative (a side within
// NEAR_SINGULAR of its singularity, where IK takes theta_3 from the sum, or degenerate).
// Only steers the local search; nothing is proven with it.
inline double d_deriv(const Search& S, int gc, const Point& P) {
    const int i4 = packed::gc4_of(gc);
    const Gc4Forms& F = S.forms[i4];
    const ik::JointArgs& ja = *S.ja;
    double d = 0.0;
    for (int side = 0; side < 2; ++side) {
        if (S.deg(i4, side) > 0) return NAN;
        const double g = side == 0 ? GC_SIGNS[gc][0] : GC_SIGNS[gc][2];
        const CosForm& C = F.cs[side];
        const double f = C.f.at(P.s, P.c);
        if (!(std::abs(f) < COS_NEAR)) return NAN;
        const double tilt = norm2(C.t0.at(P.s, P.c), C.t1.at(P.s, P.c));
        const int d0 = 4 * side;
        double rate[3];
        rate[1] = -g * C.fp.at(P.s, P.c) / tilt;
        for (int t = 0; t < 2; ++t) {
            const TanForm& J = F.tan[3 * side + 2 * t];
            const double n = J.n.at(P.s, P.c), dd = J.d.at(P.s, P.c);
            rate[2 * t] = J.num.at(P.s, P.c) / (n * n + dd * dd);
        }
        for (int k = 0; k < 3; ++k) d += 2.0 * (P.q[d0 + k] - S.seed(d0 + k)) * ja.sign(d0 + k) * rate[k];
    }
    return d;
}

struct Answer {
    double q[7];
    std::int64_t gc;
    double psi, d2, gap;
    int status;
    int window = 0;  // the plane's window flag (plane::PlaneResult; 0 on the seed's own path)
};

// The certified nearest solution of one pose (4, 4) to one seed (its DH angles sdh) under
// the limits lim and ja (the plane's args), the search's work in S; gap_tol the bound asked
// of (distance - minimum) [rad], max_d2 a bound of the squared distance.
// The pieces of intervals iv (k, 2) of GC gc: every end, singular cut and isolated member
// evaluated and offered first, then the pieces between them pushed (as a swept GC's are).
template <class Offer, class Push>
inline void given_pieces(Search& S, int gc, int i4, View<const double, 2> iv, Offer& offer, Push& push) {
    std::vector<int> pts;
    std::vector<bool> cut_after;  // whether a piece follows each point
    for (idx m = 0; m < iv.shape[0]; ++m) {
        const double lo = iv(m, 0), hi = iv(m, 1);
        pts.push_back(S.eval(gc, lo));
        offer(gc, pts.back());
        if (!(hi > lo)) {
            cut_after.push_back(false);
            continue;
        }
        double cuts[4];
        int nc = 0;
        for (int tp = 0; tp < 4; ++tp) {
            const double p = S.sing(i4, tp);
            if (!std::isnan(p) && p > lo && p < hi) {
                bool dup = false;
                for (int c = 0; c < nc; ++c) dup = dup || cuts[c] == p;
                if (!dup) cuts[nc++] = p;
            }
        }
        for (int c = 1; c < nc; ++c)
            for (int e = c; e > 0 && cuts[e] < cuts[e - 1]; --e) std::swap(cuts[e], cuts[e - 1]);
        for (int c = 0; c <= nc; ++c) {
            cut_after.push_back(true);
            pts.push_back(S.eval(gc, c < nc ? cuts[c] : hi));
            offer(gc, pts.back());
        }
        cut_after.push_back(false);
    }
    for (std::size_t k = 0; k + 1 < pts.size(); ++k)
        if (cut_after[k]) push(gc, pts[k], pts[k + 1], 0);
}

//
// Given sets: where `given` is not null, the search runs over the given arm-angle sets in
// place of the sweep's: GC g's intervals are rows given->start[g] .. given->start[g + 1] - 1
// of given->iv ((K, 2) flat, sorted, disjoint, each inside the GC's joint-limit set, e.g. its
// collision-free part). The bounds hold over any subset of the circle, so the certificate is
// unchanged; GCs are not merged as identical, and no grid fallback (which knows only the
// limits) is taken.
struct Given {
    const double* iv;
    const std::int64_t* start;  // (9,)
};

// Whether the limits carry no singularity margin (the sets are then the arm angles where IK's
// joints are within the limits, which the circle's arcs test point by point).
inline bool no_margins(const sweep::LimitArgs& lim) {
    bool none = lim.margin4 == 0.0;
    for (int j = 0; j < 6; ++j) none = none && lim.margin(j) == 0.0;
    return none;
}

inline Answer certified_one(V2 pose, V1 seed, V1 sdh, const plane::PlaneArgs& args, const sweep::LimitArgs& lim,
                            const ik::JointArgs& ja, double max_d2, double gap_tol, Search& S, Stats& stats,
                            const Given* given = nullptr, const double* dh_d = nullptr, double bend = NAN) {
    Answer ans;
    for (double& v : ans.q) v = NAN;
    ans.gc = -1;
    ans.psi = NAN;
    ans.d2 = INF;
    ans.gap = INF;
    packed::PoseWork w(args, lim);
    packed::OneRow row;
    const sweep::FeasibleArrays out = row.view();
    const plane::PlaneResult pr =
        plane::plane_one(pose, w.args, w.x_sw_v(), w.theta4_v(), w.shoulder_v(), w.wrist_v(), w.work, bend);
    const int st = pr.status;
    ans.status = st;
    ans.window = pr.window;
    if (st != plane::OK) return ans;
    plane::coefficients_one(w.shoulder_v(), w.wrist_v(), w.coef_v());
    singular::split_coefficients_one(w.shoulder_v(), w.wrist_v(), w.split_v());
    singular::singular_one(w.coef_v(), w.split_v(), w.sing_v(), w.deg_v());
    S.ja = &ja;
    S.seed = seed;
    S.sdh = sdh;
    for (int j = 0; j < 7; ++j) S.wide[j] = ja.upper(j) - ja.lower(j) > TWO_PI;
    S.coef = w.coef_v();
    S.split = w.split_v();
    S.sing = w.sing_v();
    S.deg = w.deg_v();
    S.theta4 = w.theta4;
    S.formed[0] = S.formed[1] = false;
    S.pts.clear();
    S.heap.clear();
    double intervals_m[packed::MAX_INTERVALS * 2];
    std::int64_t binding_m[packed::MAX_INTERVALS * 2];
    const W2 intervals(intervals_m, {packed::MAX_INTERVALS, 2});
    const View<std::int64_t, 2> binding(binding_m, {packed::MAX_INTERVALS, 2});
    // GCs that are the same functions of psi are searched once: a degenerate side at theta = 0
    // (IK's joints do not depend on its GC sign there), and both GC4 where the elbow is
    // stretched to the same arm plane.
    const bool same4 = w.theta4[0] == w.theta4[1] && std::memcmp(w.coef, w.coef + 36, sizeof(double) * 36) == 0 &&
                       std::memcmp(w.split, w.split + 36, sizeof(double) * 36) == 0 &&
                       std::memcmp(w.deg, w.deg + 2, 2) == 0 &&
                       std::memcmp(w.sing, w.sing + 4, sizeof(double) * 4) == 0 && given == nullptr;
    for (int gc = 0; gc < 8; ++gc) {
        const int i4 = packed::gc4_of(gc);
        if ((w.deg[2 * i4] == 1 && GC_SIGNS[gc][0] < 0) || (w.deg[2 * i4 + 1] == 1 && GC_SIGNS[gc][2] < 0) ||
            (same4 && i4 == 1))
            continue;
        S.heap.push_back({gc_bound(gc, w.theta4_v(), w.coef_v(), sdh, S.wide), NAN, -1, -1, gc, 0});
    }
    std::make_heap(S.heap.begin(), S.heap.end(), heap_less);
    bool swept[2] = {false, false};
    double best = INF;
    int best_pt = -1, best_gc = -1;
    double dropped = INF;  // the least bound of what was dropped
    int pieces = 0;
    auto threshold = [&]() {
        const double r = std::sqrt(best) - gap_tol;
        const double t = best < INF ? (r > 0.0 ? r * r : 0.0) : INF;
        return std::min(t, max_d2);
    };
    auto offer = [&](int gc, int ip) {
        const Point& p = S.pts[ip];
        if (p.feasible && p.d2 < best) {
            best = p.d2;
            best_pt = ip;
            best_gc = gc;
        }
    };
    auto push = [&](int gc, int ia, int ib, int depth, bool circle = false) {
        double cut;
        const double thr = threshold();
        // (its bound widened back by the final 16 ulp: what passes `enough` drops below)
        const double lb = piece_bound(S, gc, ia, ib, &cut, thr < INF ? thr * (1.0 + 64.0 * ULP) : INF, circle);
        if (lb >= thr) {
            dropped = std::min(dropped, lb);
            return;
        }
        S.heap.push_back({lb, cut, ia, ib, gc, depth, circle});
        std::push_heap(S.heap.begin(), S.heap.end(), heap_less);
    };
    auto form = [&](int i4) {
        if (!S.formed[i4]) {
            S.forms[i4].set(w.coef_v()[i4], w.split_v()[i4]);
            S.formed[i4] = true;
        }
    };
    // The pieces of GC gc's set (its GC4 swept first): every end, singular cut and isolated
    // member evaluated first (a better bound to drop by), then the pieces between them bounded.
    auto expand_set = [&](int gc) {
        const int i4 = packed::gc4_of(gc);
        if (!swept[i4]) {
            sweep::sweep_gc4(w.coef_v(), w.split_v(), w.sing_v(), w.deg_v(), w.theta4_v(), st, lim, out, 0, w.ok_v(),
                             i4, i4 + 1);
            swept[i4] = true;
        }
        if (out.count(0, gc) == 0) return;
        form(i4);
        const idx k = bounds::row_intervals(out, 0, gc, intervals, binding);
        const int first_pt = static_cast<int>(S.pts.size());
        for (int pass = 0; pass < 2; ++pass) {
            int at = first_pt;
            for (idx m = 0; m < k; ++m) {
                const double lo = intervals(m, 0), hi = intervals(m, 1);
                int prev = pass == 0 ? S.eval(gc, lo) : at++;
                if (pass == 0) offer(gc, prev);
                if (hi == lo) continue;
                double cuts[4];
                int nc = 0;
                for (int tp = 0; tp < 4; ++tp) {
                    const double p = S.sing(i4, tp);
                    if (!std::isnan(p) && p > lo && p < hi) {
                        bool dup = false;
                        for (int c = 0; c < nc; ++c) dup = dup || cuts[c] == p;
                        if (!dup) cuts[nc++] = p;
                    }
                }
                for (int c = 1; c < nc; ++c)  // in order (at most 4)
                    for (int e = c; e > 0 && cuts[e] < cuts[e - 1]; --e) std::swap(cuts[e], cuts[e - 1]);
                for (int c = 0; c <= nc; ++c) {
                    int next;
                    if (pass == 0) {
                        next = S.eval(gc, c < nc ? cuts[c] : hi);
                        offer(gc, next);
                    } else {
                        next = at++;
                        push(gc, prev, next, 0);
                    }
                    prev = next;
                }
            }
        }
    };
    // The lazy search (dh_d given, the sweep's sets; no margins): before any set is computed,
    // every GC whose node bound is below the incumbent evaluated at the seed's own arm angle,
    // in order of bound (upper bounds), and a GC's node expanded into arcs of the whole
    // circle, cut at its singular points and around that arm angle. The bounds hold over any
    // arc, and a point within the limits is a solution, so no set is needed while the arcs
    // drop; an arc that still cannot be dropped at a width of SWEEP_WIDTH with an end outside
    // the limits (the minimum may be on the set's boundary) makes its GC4 swept and the GC
    // searched over its set's pieces instead (the circle's arcs of that GC are then skipped).
    const bool lazy = dh_d != nullptr && given == nullptr && no_margins(lim);
    int mode[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // 1: searched over the circle, 2: over its set
    double psi_s = 0.0;
    if (lazy) {
        psi_s = seeds::seed_arm_angle_from(w.x_sw_v(), pr.distance, w.shoulder_v(), sdh, args, V1(dh_d, {7})).psi;
        if (!std::isfinite(psi_s)) psi_s = 0.0;
        Piece order[8];
        const int n = static_cast<int>(S.heap.size());
        for (int k = 0; k < n; ++k) order[k] = S.heap[k];
        for (int k = 1; k < n; ++k)  // in order of bound (at most 8)
            for (int e = k; e > 0 && order[e].lb < order[e - 1].lb; --e) std::swap(order[e], order[e - 1]);
        for (int k = 0; k < n && order[k].lb < threshold(); ++k) offer(order[k].gc, S.eval(order[k].gc, psi_s));
    }
    // Whether the GC was expanded into arcs of its circle (else its set is to be searched).
    auto expand_circle = [&](int gc) -> bool {
        const int i4 = packed::gc4_of(gc);
        form(i4);
        // The cuts: arm angle and its point (-1: to evaluate).
        double cuts[6 + 2 * CIRCLE_STEPS_N];
        int cut_pt[6 + 2 * CIRCLE_STEPS_N];
        int nc = 0;
        auto add_cut = [&](double p, int ip) {
            if (!(p > -PI && p < PI)) return;
            for (int c = 0; c < nc; ++c)
                if (cuts[c] == p) return;
            cut_pt[nc] = ip;
            cuts[nc++] = p;
        };
        for (int tp = 0; tp < 4; ++tp) add_cut(S.sing(i4, tp), -1);
        // A local minimum of D near the seed's arm angle (secant steps on D' = 0), cut at:
        // the arcs either side of it then start from an end where D' ~ 0, whose second-order
        // bound drops an arc as wide as D'' stays provably positive over.
        int best_local = -1;
        bool converged = false;
        {
            const int p0 = S.eval(gc, psi_s);
            offer(gc, p0);
            double x0 = psi_s, g0 = d_deriv(S, gc, S.pts[p0]);
            double x1 = psi_s + LOCAL_STEP;
            int p1 = S.eval(gc, x1);
            double g1 = d_deriv(S, gc, S.pts[p1]);
            if (S.pts[p0].feasible) best_local = p0;
            for (int it = 0; it < LOCAL_ITERS && std::isfinite(g0) && std::isfinite(g1) && S.pts[p1].feasible; ++it) {
                if (best_local < 0 || S.pts[p1].d2 < S.pts[best_local].d2) best_local = p1;
                offer(gc, p1);
                if (g1 == g0) break;
                double step = -g1 * (x1 - x0) / (g1 - g0);
                step = std::max(-LOCAL_MAX_STEP, std::min(LOCAL_MAX_STEP, step));
                if (!(std::abs(step) > LOCAL_XTOL)) {
                    converged = true;
                    break;
                }
                x0 = x1;
                g0 = g1;
                x1 = ik::wrap(x1 + step);
                p1 = S.eval(gc, x1);
                g1 = d_deriv(S, gc, S.pts[p1]);
            }
        }
        // A seed whose nearest arm angles are not an interior minimum within the limits (a far
        // seed, the minimum on a limit): the set's pieces, whose ends are the limits, serve better.
        if (!converged) return false;
        const double centre = best_local >= 0 ? S.pts[best_local].psi : psi_s;
        if (best_local >= 0) add_cut(centre, best_local);
        for (double h : CIRCLE_STEPS) {
            add_cut(ik::wrap(centre - h), -1);
            add_cut(ik::wrap(centre + h), -1);
        }
        for (int c = 1; c < nc; ++c)
            for (int e = c; e > 0 && cuts[e] < cuts[e - 1]; --e) {
                std::swap(cuts[e], cuts[e - 1]);
                std::swap(cut_pt[e], cut_pt[e - 1]);
            }
        int ends[8 + 2 * CIRCLE_STEPS_N];
        ends[0] = S.eval(gc, -PI);
        offer(gc, ends[0]);
        for (int c = 0; c < nc; ++c) {
            ends[c + 1] = cut_pt[c] >= 0 ? cut_pt[c] : S.eval(gc, cuts[c]);
            offer(gc, ends[c + 1]);
        }
        ends[nc + 1] = S.eval(gc, PI);
        offer(gc, ends[nc + 1]);
        for (int c = 0; c <= nc; ++c) push(gc, ends[c], ends[c + 1], 0, true);
        return true;
    };
    while (!S.heap.empty()) {
        std::pop_heap(S.heap.begin(), S.heap.end(), heap_less);
        const Piece top = S.heap.back();
        S.heap.pop_back();
        if (top.circle && mode[top.gc] == 2) continue;  // its set's pieces stand for it
        if (top.lb >= threshold()) {
            dropped = std::min(dropped, top.lb);
            break;  // every other is at least as far
        }
        const int gc = top.gc, i4 = packed::gc4_of(gc);
        if (top.a < 0 && given != nullptr) {  // a GC node over a given set
            const idx g0 = static_cast<idx>(given->start[gc]), g1 = static_cast<idx>(given->start[gc + 1]);
            if (g1 <= g0) continue;
            form(i4);
            const View<const double, 2> giv(given->iv + 2 * g0, {g1 - g0, 2});
            given_pieces(S, gc, i4, giv, offer, push);
            continue;
        }
        if (top.a < 0) {  // a GC node: arcs of its circle, or its set's pieces
            if (lazy && !swept[i4] && best <= CIRCLE_NEAR * CIRCLE_NEAR && expand_circle(gc)) {
                mode[gc] = 1;
            } else {
                mode[gc] = 2;
                expand_set(gc);
            }
            continue;
        }
        const Point& A = S.pts[top.a];
        const Point& B = S.pts[top.b];
        if (top.circle && (swept[i4] || ((!A.feasible || !B.feasible) && B.psi - A.psi <= SWEEP_WIDTH))) {
            mode[gc] = 2;
            expand_set(gc);
            continue;
        }
        const double half = 0.5 * (A.psi + B.psi);
        if (!(half > A.psi && half < B.psi) || B.psi - A.psi < MIN_WIDTH || pieces >= MAX_PIECES ||
            static_cast<int>(S.pts.size()) >= MAX_POINTS) {
            dropped = std::min(dropped, top.lb);  // cannot be cut further: counted as it is
            continue;
        }
        ++pieces;
        const double mid = std::isnan(top.cut) ? half : top.cut;
        const int ia = top.a, ib = top.b;
        const int im = S.eval(gc, mid);
        offer(gc, im);
        push(gc, ia, im, top.depth + 1, top.circle);
        push(gc, im, ib, top.depth + 1, top.circle);
    }
    for (const Piece& p : S.heap)
        if (!(p.circle && mode[p.gc] == 2)) dropped = std::min(dropped, p.lb);
    stats.pieces += pieces;
    stats.evals += static_cast<std::int64_t>(S.pts.size());
    if (best_pt < 0 || !(best <= max_d2)) {
        ans.gap = INF;
        return ans;
    }
    const Point& p = S.pts[best_pt];
    double d2 = 0.0;
    for (int j = 0; j < 7; ++j) {
        // Onto the limits: a joint at a set's end that is a limit lands within LIMIT_TOL of it.
        ans.q[j] = std::min(std::max(p.q[j], ja.lower(j)), ja.upper(j));
        const double d = ans.q[j] - seed(j);
        d2 += d * d;
    }
    ans.gc = best_gc;
    ans.psi = p.psi;
    ans.d2 = d2;
    const double low = std::min(dropped, best);
    auto gap_of = [&](double dd2) {
        const double dist = std::sqrt(dd2);
        return std::max(0.0, dist - std::sqrt(std::max(0.0, low))) + 4.0 * ULP * dist;
    };
    ans.gap = gap_of(d2);
    if (ans.gap > gap_tol && given == nullptr) {
        // Not proven to the gap asked (the singular set: the pose fixes the split joints worse
        // than that, or the work caps): the grid search's answer too, where nearer (any
        // in-limit solution is an upper bound; the bound `low` stays what was proven).
        double gq[7], gpsi, gd2;
        std::int64_t ggc;
        const idx ext[3] = {1, 4, 4}, str[3] = {0, pose.stride[0], pose.stride[1]};
        const double sq_m[7] = {seed(0), seed(1), seed(2), seed(3), seed(4), seed(5), seed(6)};
        const double sd_m[7] = {sdh(0), sdh(1), sdh(2), sdh(3), sdh(4), sdh(5), sdh(6)};
        nearest::nearest_range(V3(pose.data, ext, str), V2(sq_m, {1, 7}), V2(sd_m, {1, 7}), args, lim, ja, max_d2,
                               W2(gq, {1, 7}), View<std::int64_t, 1>(&ggc, {1}), W1(&gpsi, {1}), W1(&gd2, {1}), 0, 1);
        if (ggc >= 0) {
            double c2 = 0.0, cq[7];
            for (int j = 0; j < 7; ++j) {
                cq[j] = std::min(std::max(gq[j], ja.lower(j)), ja.upper(j));
                c2 += (cq[j] - seed(j)) * (cq[j] - seed(j));
            }
            if (c2 < ans.d2) {
                for (int j = 0; j < 7; ++j) ans.q[j] = cq[j];
                ans.gc = ggc;
                ans.psi = gpsi;
                ans.d2 = c2;
                ans.gap = gap_of(c2);
            }
        }
    }
    return ans;
}

// One pose (4, 4) and seed (7,) [rad] (its DH angles sdh), the arm's constants packed (the
// arm pack, then pack_limits): the seed itself (gap 0, its own arm angle and GC) when it is
// within the limits and reaches a pose the plane checks accept (seeds::seed_solves), else
// certified_one.
inline Answer certified_packed(V2 pose, V1 seed, V1 sdh, const double* pack, double max_d2, double gap_tol, Search& S,
                               Stats& stats, bool lazy = true, double bend = NAN) {
    const auto [args, ja] = ik::unpack_args(pack);
    if (plane::pose_check(pose, args.orth_tol).status == plane::OK &&
        seeds::seed_solves(pose, seed, pack, ja.lower, ja.upper)) {
        const seeds::SeedAngle s = seeds::seed_arm_angle(pose, sdh, args, V1(pack + ik::D_AT, {7}));
        Answer a;
        for (int j = 0; j < 7; ++j) a.q[j] = seed(j);
        a.gc = s.gc;
        a.psi = s.psi;
        a.d2 = 0.0;
        a.gap = 0.0;
        a.status = plane::OK;
        return a;
    }
    const sweep::LimitArgs lim = packed::unpack_limits(pack + ik::PACK_SIZE);
    return certified_one(pose, seed, sdh, args, lim, ja, max_d2, gap_tol, S, stats, nullptr,
                         lazy ? pack + ik::D_AT : nullptr, bend);
}

}  // namespace armangle::certified
