// Steps 4-5 of the Chebyshev search of one task with a model (armangle.chebyshev,
// armangle.search.derivative_roots and armangle.search.refine_roots, followed decision for
// decision): the pieces' bounds, the incumbent, the live and the close pieces, their
// candidates, the refinement of the interior ones on the derivative, and the objective and
// the model at every candidate. fns = (model, derivative, full objective), called column by
// column (ccall.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "ccall.hpp"
#include "cheb_resolve.hpp"
#include "view.hpp"

namespace armangle::cheb_select {

// armangle.search.SECANT_STEPS and the rounds of armangle.search.refine_roots (a test checks
// they are equal).
constexpr int SECANT_STEPS = 8;
constexpr int MAX_ITER = 80;

// The least objective value a model value v admits under a relative bound rtol.
inline double lower(double v, double rtol) { return v >= 0 ? v / (1 + rtol) : v / (1 - rtol); }

// numpy's clip of one value (NaN stays NaN).
inline double clip(double v, double a, double b) {
    if (v < a) v = a;
    if (v > b) v = b;
    return v;
}

// The derivative output of the refinement's function at one column (counted in tally[2]).
inline double deriv(ccall::casadi_fn fn, ccall::Caller& cl, double x, std::int64_t g, std::int64_t* tally) {
    tally[2] += 1;
    ccall::column_value(fn, cl, x, g);
    return cl.scal[2];
}

// armangle.search.refine_roots of one bracket [a, b] of the derivative (da < 0 < db), from x:
// inverse quadratic interpolation or a secant step where it falls inside and the bracket
// shrinks fast enough, else bisection; steps of at least xtol / 2.
inline double bracketed(ccall::casadi_fn fn, ccall::Caller& cl, std::int64_t g, double a, double b, double da,
                        double db, double x, double dx, double xtol, std::int64_t* tally) {
    const bool neg0 = dx < 0;
    double x_prev = neg0 ? b : a, d_prev = neg0 ? db : da;
    double x_prev2 = neg0 ? a : b, d_prev2 = neg0 ? da : db;
    double width1 = b - a, width2 = b - a;
    for (int it = 0; it < MAX_ITER; ++it) {
        if (dx < 0) {
            a = x;
            da = dx;
        } else {
            b = x;
            db = dx;
        }
        if ((b - a <= xtol) || dx == 0) break;
        double sec = x - dx * (x - x_prev) / (dx - d_prev);
        const double iqi = (x * d_prev * d_prev2 / ((dx - d_prev) * (dx - d_prev2)) +
                            x_prev * dx * d_prev2 / ((d_prev - dx) * (d_prev - d_prev2)) +
                            x_prev2 * dx * d_prev / ((d_prev2 - dx) * (d_prev2 - d_prev)));
        if ((dx != d_prev) && (dx != d_prev2) && (d_prev != d_prev2) && std::isfinite(iqi)) sec = iqi;
        const double mid = 0.5 * (a + b);
        const bool slow = (b - a) > 0.5 * width2;
        double nw = (std::isfinite(sec) && sec > a && sec < b && !slow) ? sec : mid;
        if (std::abs(nw - x) < 0.5 * xtol) nw = clip(x + std::copysign(0.5 * xtol, mid - x), a, b);
        width2 = width1;
        width1 = b - a;
        const double d_new = deriv(fn, cl, nw, g, tally);
        x_prev2 = x_prev;
        d_prev2 = d_prev;
        x_prev = x;
        d_prev = dx;
        x = nw;
        dx = d_new;
    }
    return x;
}

// armangle.search.derivative_roots of one candidate x in [a, b]: secant steps on the
// derivative from the interpolant's curvature, then the bracketed refinement where they do
// not settle and the ends bracket a root.
inline double refined(ccall::casadi_fn fn, ccall::Caller& cl, std::int64_t g, double x, double a, double b,
                      double curvature, double xtol, std::int64_t* tally) {
    double out = x;
    double x_prev = 0.0, d_prev = 0.0;
    for (int k = 0; k < SECANT_STEPS; ++k) {
        const double d = deriv(fn, cl, x, g, tally);
        double slope = k == 0 ? curvature : (d - d_prev) / (x - x_prev);
        if (!(std::isfinite(slope) && slope > 0)) slope = std::abs(curvature) + 1e-300;
        const double nw = clip(x - d / slope, a, b);
        const bool stop = (d == 0) || !std::isfinite(nw);
        out = stop ? x : nw;
        if (std::abs(nw - x) <= xtol || stop) return out;
        x_prev = x;
        d_prev = d;
        x = nw;
    }
    const double da = deriv(fn, cl, a, g, tally);
    const double db = deriv(fn, cl, b, g, tally);
    const double dx = deriv(fn, cl, x, g, tally);
    if (da < 0 && db > 0 && std::isfinite(dx)) out = bracketed(fn, cl, g, a, b, da, db, x, dx, xtol, tally);
    return out;
}

// The search's result besides its candidates (info of the numba kernel).
struct Info {
    idx candidates = 0, best = 0;
    std::int64_t degree = 0;
    double error = 0.0;
    idx pieces = 0, unresolved = 0, excluded = 0;
    double deviation = 0.0;
    double piece_lo = 0.0, piece_hi = 0.0;
};

// The candidates: arm angle, column, objective value.
struct Candidates {
    std::vector<double> x, v;
    std::vector<std::int64_t> g;
};

// Steps 4-5 (top comment) over the resolved pieces d and the point pieces z_lo (columns z_g,
// nz of them): the candidates in the numpy search's order into cand (at most cap); tally +=
// the columns evaluated (model, full, derivative), also where it stops early. Returns 0, 1
// where the candidates overflow cap, 2 where a value is not finite.
inline int select_candidates(const ccall::casadi_fn fns[3], ccall::Caller& cl, const cheb_resolve::Pieces& d,
                             const double* z_lo, const std::int64_t* z_g, idx nz, double rho, double xtol,
                             const View<const double, 3>& vander, const View<const double, 2>& markov,
                             const View<const double, 3>& curvm, const View<const double, 2>& dense_t, idx cap,
                             Candidates& cand, Info& info, std::int64_t tally[3]) {
    const idx nd = d.size();
    const idx dw = vander.shape[2];
    std::vector<double> bound(nd), least(nd), where(nd), err(nd), slack(nd);
    std::vector<int> lev(nd);
    std::vector<double> dense(static_cast<std::size_t>(nd * dw));  // each piece's dense samples (descending t)
    for (idx i = 0; i < nd; ++i) {
        const int n = static_cast<int>(d.deg[i]);
        const double* c = d.coef(i);
        lev[i] = cheb_resolve::level_of(n);
        const cheb_resolve::Bound bd =
            cheb_resolve::piece_bounds_one(c, n, lev[i], vander, markov, dense_t, &dense[i * dw]);
        bound[i] = bd.bound;
        least[i] = bd.least;
        where[i] = bd.where;
        slack[i] = bd.slack;
        err[i] = std::abs(c[n - 2]) + std::abs(c[n - 1]) + std::abs(c[n]);
    }
    std::vector<double> point(nz);
    for (idx k = 0; k < nz; ++k) point[k] = ccall::column_value(fns[0], cl, z_lo[k], z_g[k]);
    tally[0] += nz;
    const double rho4 = std::min(4 * rho, 0.99);
    double inc = INFINITY, inc4 = INFINITY;
    for (idx i = 0; i < nd; ++i) {
        inc = std::min(inc, lower(least[i] + err[i], -rho));
        inc4 = std::min(inc4, lower(least[i] + err[i], -rho4));
    }
    for (idx k = 0; k < nz; ++k) {
        inc = std::min(inc, lower(point[k], -rho));
        inc4 = std::min(inc4, lower(point[k], -rho4));
    }
    std::vector<double>& cx = cand.x;
    std::vector<std::int64_t>& cg = cand.g;
    cx.clear();
    cg.clear();
    std::vector<double> c_lo, c_hi, c_curv;
    std::vector<char> c_in;
    std::vector<idx> c_piece;
    auto add = [&](double x, std::int64_t g, double lo, double hi, bool in, double curv, idx piece) {
        cx.push_back(x);
        cg.push_back(g);
        c_lo.push_back(lo);
        c_hi.push_back(hi);
        c_in.push_back(in ? 1 : 0);
        c_curv.push_back(curv);
        c_piece.push_back(piece);
    };
    for (idx k = 0; k < nz; ++k) {
        if (static_cast<idx>(cx.size()) >= cap) return 1;
        add(z_lo[k], z_g[k], z_lo[k], z_lo[k], false, 0.0, -1);
    }
    std::vector<char> live(nd, 0);
    idx excluded = 0;
    std::vector<double> v(dw);
    for (idx i = 0; i < nd; ++i) {
        live[i] = lower(bound[i] - err[i], rho) <= inc;
        if (!live[i]) {
            excluded += 1;
            continue;
        }
        const int n = static_cast<int>(d.deg[i]), lv = lev[i];
        const double* c = d.coef(i);
        const int m = 4 * n + 1;
        const double mid = 0.5 * (d.lo[i] + d.hi[i]), half = 0.5 * (d.hi[i] - d.lo[i]);
        for (int j = 0; j < m; ++j) v[j] = dense[i * dw + (m - 1 - j)];  // ascending t
        int before = 0;
        for (int j = 0; j < m; ++j) {
            const bool top = j == 0 || j == m - 1 || (v[j] >= v[j - 1] && v[j] > v[j + 1]);
            const bool inner = 0 < j && j < m - 1 && v[j] < v[j - 1] && v[j] <= v[j + 1];
            if ((inner || j == 0 || j == m - 1) && lower(v[j] - slack[i] - err[i], rho) <= inc) {
                int after = j;
                while (!(after == 0 || after == m - 1 || (v[after] >= v[after - 1] && v[after] > v[after + 1])))
                    after += 1;
                const double t = dense_t(lv, m - 1 - j);
                if (static_cast<idx>(cx.size()) >= cap) return 1;
                double curv = 0.0;
                for (int k = 0; k < n + 1; ++k) curv += c[k] * curvm(lv, k, m - 1 - j);
                add(mid + half * t, d.g[i], mid + half * std::min(dense_t(lv, m - 1 - before), t),
                    mid + half * std::max(dense_t(lv, m - 1 - after), t), inner, curv / (half * half), i);
            }
            if (top) before = j;
        }
    }
    for (idx i = 0; i < nd; ++i) {
        if (rho > 0 && !live[i] && lower(bound[i] - err[i], rho4) <= inc4) {
            if (static_cast<idx>(cx.size()) >= cap) return 1;
            add(0.5 * (d.lo[i] + d.hi[i]) + 0.5 * (d.hi[i] - d.lo[i]) * where[i], d.g[i], d.lo[i], d.hi[i], false,
                0.0, i);
        }
    }
    const idx nc = static_cast<idx>(cx.size());
    for (idx k = 0; k < nc; ++k) {
        if (c_in[k]) {
            const double r = refined(fns[1], cl, cg[k], cx[k], c_lo[k], c_hi[k], c_curv[k], xtol, tally);
            cx[k] = clip(r, c_lo[k], c_hi[k]);
        }
    }
    std::vector<double>& cv = cand.v;
    cv.assign(static_cast<std::size_t>(nc), 0.0);
    idx best = 0;
    double dev = 0.0;
    for (idx k = 0; k < nc; ++k) {
        const double f = ccall::column_value(fns[2], cl, cx[k], cg[k]);
        const double mv = ccall::column_value(fns[0], cl, cx[k], cg[k]);
        tally[0] += 1;
        tally[1] += 1;
        if (!(std::isfinite(f) && std::isfinite(mv))) return 2;
        cv[k] = f;
        if (f != 0) dev = std::max(dev, std::abs(f - mv) / std::abs(f));
        if (f < cv[best]) best = k;
    }
    std::int64_t deg = 0;
    double e_max = 0.0;
    idx unres = 0;
    for (idx i = 0; i < nd; ++i) {
        deg = std::max(deg, d.deg[i]);
        e_max = std::max(e_max, err[i]);
        unres += d.unres[i] ? 1 : 0;
    }
    const idx p = c_piece[best];
    info.candidates = nc;
    info.best = best;
    info.degree = deg;
    info.error = e_max;
    info.pieces = nd;
    info.unresolved = unres;
    info.excluded = excluded;
    info.deviation = dev;
    info.piece_lo = p >= 0 ? d.lo[p] : cx[best];
    info.piece_hi = p >= 0 ? d.hi[p] : cx[best];
    return 0;
}

}  // namespace armangle::cheb_select
