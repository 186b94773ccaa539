// Steps 4-5 of the Chebyshev search of one task (the numpy search of tests/oracles:
// chebyshev.chebyshev_minimize_tasks, search.derivative_roots and search.refine_roots,
// followed decision for decision): the pieces' bounds, the incumbent, the live and (with a
// model) the close pieces, their candidates, the refinement of the interior ones (on the
// derivative, or a golden-section polish of the objective), and the objective (and the model)
// at every candidate. The values come from an Evaluator (search_eval.hpp) in the oracle's
// batches.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "cheb_resolve.hpp"
#include "search_eval.hpp"
#include "view.hpp"

namespace armangle::cheb_select {

// The secant steps of the refinement before it falls back to bracketing, and the most rounds of
// the bracketed search (the Python side reads them from _core.search_constants).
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

// The bracketed root search of the oracle's refine_roots on every bracket at once: bracket e
// is [a[e], b[e]] with fa[e] < 0 < fb[e] and a first iterate x[e] (fx[e]); each round, inverse
// quadratic interpolation or a secant step where it falls inside and the bracket shrinks fast
// enough, else bisection; steps of at least xtol / 2; one call of fun(elements, points, n, out)
// per round for the brackets still open. The roots into x.
template <class Fun>
int bracketed_all(Fun&& fun, idx n, double* a, double* b, double* da, double* db, double* x, double* dx,
                  double xtol) {
    std::vector<double> x_prev(n), d_prev(n), x_prev2(n), d_prev2(n), width1(n), width2(n), nw(n), d_new(n);
    std::vector<idx> act, next;
    for (idx e = 0; e < n; ++e) {
        const bool neg0 = dx[e] < 0;
        x_prev[e] = neg0 ? b[e] : a[e];
        d_prev[e] = neg0 ? db[e] : da[e];
        x_prev2[e] = neg0 ? a[e] : b[e];
        d_prev2[e] = neg0 ? da[e] : db[e];
        width1[e] = width2[e] = b[e] - a[e];
        act.push_back(e);
    }
    std::vector<double> px;
    for (int it = 0; it < MAX_ITER && !act.empty(); ++it) {
        next.clear();
        px.clear();
        for (const idx e : act) {
            if (dx[e] < 0) {
                a[e] = x[e];
                da[e] = dx[e];
            } else {
                b[e] = x[e];
                db[e] = dx[e];
            }
            if ((b[e] - a[e] <= xtol) || dx[e] == 0) continue;
            const double xe = x[e], de = dx[e], xp = x_prev[e], dp = d_prev[e], xp2 = x_prev2[e], dp2 = d_prev2[e];
            double sec = xe - de * (xe - xp) / (de - dp);
            const double iqi = (xe * dp * dp2 / ((de - dp) * (de - dp2)) + xp * de * dp2 / ((dp - de) * (dp - dp2)) +
                                xp2 * de * dp / ((dp2 - de) * (dp2 - dp)));
            if ((de != dp) && (de != dp2) && (dp != dp2) && std::isfinite(iqi)) sec = iqi;
            const double mid = 0.5 * (a[e] + b[e]);
            const bool slow = (b[e] - a[e]) > 0.5 * width2[e];
            double w = (std::isfinite(sec) && sec > a[e] && sec < b[e] && !slow) ? sec : mid;
            if (std::abs(w - xe) < 0.5 * xtol) w = clip(xe + std::copysign(0.5 * xtol, mid - xe), a[e], b[e]);
            width2[e] = width1[e];
            width1[e] = b[e] - a[e];
            nw[e] = w;
            next.push_back(e);
            px.push_back(w);
        }
        act.swap(next);
        if (act.empty()) break;
        std::vector<double> out(act.size());
        if (const int s = fun(act.data(), px.data(), static_cast<idx>(act.size()), out.data())) return s;
        for (std::size_t k = 0; k < act.size(); ++k) {
            const idx e = act[k];
            x_prev2[e] = x_prev[e];
            d_prev2[e] = d_prev[e];
            x_prev[e] = x[e];
            d_prev[e] = dx[e];
            x[e] = nw[e];
            dx[e] = out[k];
        }
    }
    return 0;
}

// The oracle's derivative_roots of the candidates x in [a, b] (columns g, curvature estimates
// curv), all at once: secant steps on the derivative from the interpolant's curvature, then
// the bracketed search where they do not settle and the ends bracket a root; the minima into
// out.
inline int refined_all(search_eval::Evaluator& ev, idx n, const double* x0, const double* a, const double* b,
                       const std::int64_t* g, const double* curv, double xtol, double* out) {
    using search_eval::DERIV;
    std::vector<double> x(x0, x0 + n), x_prev(n), d_prev(n), bx, bd;
    std::vector<std::int64_t> bg;
    std::vector<idx> act(n), next;
    for (idx e = 0; e < n; ++e) {
        act[e] = e;
        out[e] = x0[e];
    }
    for (int k = 0; k < SECANT_STEPS && !act.empty(); ++k) {
        const idx na = static_cast<idx>(act.size());
        bx.resize(na);
        bg.resize(na);
        bd.resize(na);
        for (idx i = 0; i < na; ++i) {
            bx[i] = x[act[i]];
            bg[i] = g[act[i]];
        }
        if (const int s = ev.eval(DERIV, bx.data(), bg.data(), na, bd.data())) return s;
        next.clear();
        for (idx i = 0; i < na; ++i) {
            const idx e = act[i];
            const double d = bd[i];
            double slope = k == 0 ? curv[e] : (d - d_prev[e]) / (x[e] - x_prev[e]);
            if (!(std::isfinite(slope) && slope > 0)) slope = std::abs(curv[e]) + 1e-300;
            const double nw = clip(x[e] - d / slope, a[e], b[e]);
            const bool stop = (d == 0) || !std::isfinite(nw);
            const bool done = (std::abs(nw - x[e]) <= xtol) || stop;
            out[e] = stop ? x[e] : nw;
            if (!done) {
                x_prev[e] = x[e];
                d_prev[e] = d;
                next.push_back(e);
            }
            x[e] = nw;
        }
        act.swap(next);
    }
    if (act.empty()) return 0;
    // The slow ones: the derivative at their brackets' ends and iterates, in one batch.
    const idx na = static_cast<idx>(act.size());
    bx.resize(3 * na);
    bg.resize(3 * na);
    bd.resize(3 * na);
    for (idx i = 0; i < na; ++i) {
        const idx e = act[i];
        bx[i] = a[e];
        bx[na + i] = b[e];
        bx[2 * na + i] = x[e];
        bg[i] = bg[na + i] = bg[2 * na + i] = g[e];
    }
    if (const int s = ev.eval(DERIV, bx.data(), bg.data(), 3 * na, bd.data())) return s;
    std::vector<idx> sel;
    std::vector<double> sa, sb, sda, sdb, sx, sdx;
    std::vector<std::int64_t> sg;
    for (idx i = 0; i < na; ++i) {
        const double da = bd[i], db = bd[na + i], dx = bd[2 * na + i];
        if (da < 0 && db > 0 && std::isfinite(dx)) {
            const idx e = act[i];
            sel.push_back(e);
            sa.push_back(a[e]);
            sb.push_back(b[e]);
            sda.push_back(da);
            sdb.push_back(db);
            sx.push_back(x[e]);
            sdx.push_back(dx);
            sg.push_back(g[e]);
        }
    }
    if (sel.empty()) return 0;
    std::vector<std::int64_t> cols;
    auto fun = [&](const idx* which, const double* p, idx m, double* v) {
        cols.resize(m);
        for (idx i = 0; i < m; ++i) cols[i] = sg[which[i]];
        return ev.eval(DERIV, p, cols.data(), m, v);
    };
    const idx ns = static_cast<idx>(sel.size());
    if (const int s = bracketed_all(fun, ns, sa.data(), sb.data(), sda.data(), sdb.data(), sx.data(), sdx.data(), xtol))
        return s;
    for (idx i = 0; i < ns; ++i) out[sel[i]] = sx[i];
    return 0;
}

// The golden-section steps of the polish (the oracle's POLISH_STEPS).
constexpr int POLISH_STEPS = 40;

// The oracle's polish: golden-section minima of the objective on [a, b] (columns g), every
// bracket at once (two batches, then one per step); the minima into out.
inline int polished_all(search_eval::Evaluator& ev, idx n, const double* a0, const double* b0, const std::int64_t* g,
                        double* out) {
    using search_eval::FULL;
    const double inv_phi = (std::sqrt(5.0) - 1.0) / 2.0;
    std::vector<double> a(a0, a0 + n), b(b0, b0 + n), c(n), d(n), fc(n), fd(n), probe(n), fp(n);
    for (idx e = 0; e < n; ++e) {
        c[e] = b[e] - inv_phi * (b[e] - a[e]);
        d[e] = a[e] + inv_phi * (b[e] - a[e]);
    }
    if (const int s = ev.eval(FULL, c.data(), g, n, fc.data())) return s;
    if (const int s = ev.eval(FULL, d.data(), g, n, fd.data())) return s;
    std::vector<char> left(n);
    for (int k = 0; k < POLISH_STEPS; ++k) {
        for (idx e = 0; e < n; ++e) {
            left[e] = fc[e] <= fd[e];
            if (left[e]) {
                b[e] = d[e];
            } else {
                a[e] = c[e];
            }
            const double d_new = left[e] ? c[e] : a[e] + inv_phi * (b[e] - a[e]);
            const double c_new = left[e] ? b[e] - inv_phi * (b[e] - a[e]) : d[e];
            probe[e] = left[e] ? c_new : d_new;
            c[e] = c_new;
            d[e] = d_new;
        }
        if (const int s = ev.eval(FULL, probe.data(), g, n, fp.data())) return s;
        for (idx e = 0; e < n; ++e) {
            const double known = left[e] ? fc[e] : fd[e];
            fc[e] = left[e] ? fp[e] : known;
            fd[e] = left[e] ? known : fp[e];
        }
    }
    for (idx e = 0; e < n; ++e) out[e] = fc[e] <= fd[e] ? c[e] : d[e];
    return 0;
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

// How the interior candidates are refined.
enum Refine : int { POLISH = 0, DERIVATIVE = 1 };

// Steps 4-5 (top comment) over the resolved pieces d and the point pieces z_lo (columns z_g,
// nz of them): the candidates in the numpy search's order into cand. With a model (model
// true: the pieces interpolate the model, within rho of the objective) the close pieces are
// candidates too and the model's deviation is measured; without, the candidates' basins are
// one Chebyshev spacing. Returns 0 or ev's status.
inline int select_candidates(search_eval::Evaluator& ev, bool model, int refine, const cheb_resolve::Pieces& d,
                             const double* z_lo, const std::int64_t* z_g, idx nz, double rho, double xtol,
                             const View<const double, 3>& vander, const View<const double, 2>& markov,
                             const View<const double, 3>& curvm, const View<const double, 2>& dense_t,
                             Candidates& cand, Info& info) {
    using search_eval::FULL;
    using search_eval::MODEL;
    const int sample = model ? MODEL : FULL;
    if (!model) rho = 0.0;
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
    if (const int s = ev.eval(sample, z_lo, z_g, nz, point.data())) return s;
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
                double curv = 0.0;
                for (int k = 0; k < n + 1; ++k) curv += c[k] * curvm(lv, k, m - 1 - j);
                const double xt = mid + half * t;
                double b_lo = mid + half * std::min(dense_t(lv, m - 1 - before), t);
                double b_hi = mid + half * std::max(dense_t(lv, m - 1 - after), t);
                if (!model) {  // the basin within one Chebyshev spacing
                    const double reach = half * PI / static_cast<double>(n);
                    b_lo = std::max(b_lo, xt - reach);
                    b_hi = std::min(b_hi, xt + reach);
                }
                add(xt, d.g[i], b_lo, b_hi, inner, curv / (half * half), i);
            }
            if (top) before = j;
        }
    }
    for (idx i = 0; i < nd; ++i) {
        if (rho > 0 && !live[i] && lower(bound[i] - err[i], rho4) <= inc4) {
            add(0.5 * (d.lo[i] + d.hi[i]) + 0.5 * (d.hi[i] - d.lo[i]) * where[i], d.g[i], d.lo[i], d.hi[i], false,
                0.0, i);
        }
    }
    const idx nc = static_cast<idx>(cx.size());
    {  // the interior candidates refined, all at once
        std::vector<idx> ii;
        std::vector<double> ix, ia, ib, icurv, iout;
        std::vector<std::int64_t> ig;
        for (idx k = 0; k < nc; ++k) {
            if (!c_in[k]) continue;
            ii.push_back(k);
            ix.push_back(cx[k]);
            ia.push_back(c_lo[k]);
            ib.push_back(c_hi[k]);
            icurv.push_back(c_curv[k]);
            ig.push_back(cg[k]);
        }
        const idx ni = static_cast<idx>(ii.size());
        iout.resize(ni);
        if (ni) {
            const int s = refine == DERIVATIVE
                              ? refined_all(ev, ni, ix.data(), ia.data(), ib.data(), ig.data(), icurv.data(), xtol,
                                            iout.data())
                              : polished_all(ev, ni, ia.data(), ib.data(), ig.data(), iout.data());
            if (s) return s;
            for (idx r = 0; r < ni; ++r) cx[ii[r]] = refine == DERIVATIVE ? clip(iout[r], ia[r], ib[r]) : iout[r];
        }
    }
    std::vector<double>& cv = cand.v;
    cv.assign(static_cast<std::size_t>(nc), 0.0);
    if (const int s = ev.eval(FULL, cx.data(), cg.data(), nc, cv.data())) return s;
    std::vector<double> mv(model ? nc : 0);
    if (model)
        if (const int s = ev.eval(MODEL, cx.data(), cg.data(), nc, mv.data())) return s;
    idx best = 0;
    double dev = 0.0;
    for (idx k = 0; k < nc; ++k) {
        const double f = cv[k];
        if (model && f != 0) dev = std::max(dev, std::abs(f - mv[k]) / std::abs(f));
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
