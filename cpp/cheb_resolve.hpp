// Steps 1-4 of the Chebyshev search of one task (the numpy search of tests/oracles, which this
// follows decision for decision): the pieces of the feasible intervals (search_pieces, or
// split_pieces at given cuts), each chopped to the start width and sampled at nested
// second-kind Chebyshev points through the Evaluator (search_eval.hpp) in one batch per round
// and degree, as the numpy search calls its objective, its coefficients, the plateau test on the last three and the spacing test on
// the joint rates, doubling the degree up to MAX_DEGREE and halving the piece beyond it
// (resolve_pieces); then a piece's lower bound (piece_bounds_one).
//
// The tables (the points, the map of values to coefficients, the dense Vandermonde matrices)
// come from numpy (armangle.chebyshev.tables), so that the points and coefficients are
// those of the numpy search. Level L is degree START_DEGREE * 2**L.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "common.hpp"
#include "rates.hpp"
#include "search_eval.hpp"
#include "view.hpp"

namespace armangle::cheb_resolve {

// Degrees 16, 32, 64.
constexpr int LEVELS = 3;
// The first degree and the most halvings of one interval (armangle.chebyshev reads them from
// _core.search_constants).
constexpr int START_DEGREE = 16;
constexpr int MAX_DEPTH = 14;
// The last level's degree.
constexpr int MAX_DEGREE = START_DEGREE << (LEVELS - 1);
// armangle.configurations.GC4_INDEX: the elbow sign's index (0: +1, 1: -1) of each GC.
constexpr std::int64_t GC4[8] = {0, 0, 1, 1, 0, 0, 1, 1};

// out[j] = sum over k = 0 .. nk - 1 (in that order, from 0.0) of x[k] a[k * lda + j], for j
// < nj (a: rows of contiguous entries, lda apart): each sum as the plain double loop adds it,
// four sums at a time so that they run as independent chains.
inline void matvec(const double* x, const double* a, idx lda, int nk, int nj, double* out) {
    int j = 0;
    for (; j + 4 <= nj; j += 4) {
        double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
        const double* r = a + j;
        for (int k = 0; k < nk; ++k, r += lda) {
            const double xk = x[k];
            s0 += xk * r[0];
            s1 += xk * r[1];
            s2 += xk * r[2];
            s3 += xk * r[3];
        }
        out[j] = s0;
        out[j + 1] = s1;
        out[j + 2] = s2;
        out[j + 3] = s3;
    }
    for (; j < nj; ++j) {
        double s = 0.0;
        const double* r = a + j;
        for (int k = 0; k < nk; ++k, r += lda) s += x[k] * r[0];
        out[j] = s;
    }
}

// The level of degree n (START_DEGREE * 2**level).
inline int level_of(std::int64_t n) {
    int level = 0;
    while ((static_cast<std::int64_t>(START_DEGREE) << level) < n) ++level;
    return level;
}

// The work arrays of row_ok (MAX_DEGREE + 1 each).
struct RowWork {
    double rate[MAX_DEGREE + 1];
    std::int64_t gc4[MAX_DEGREE + 1];
    std::int64_t pose[MAX_DEGREE + 1];
};

// The coefficients of one row (values vals at points pts, degree n) into c_out, and whether
// they pass the plateau test (the last three within tol of the largest value seen) and the
// samples the spacing test (no two neighbours farther apart than the resolution, or than the
// joint resolution over the largest joint rate at either of them); without a plane (rcoef
// null) the plateau test alone, as the numpy search without a spacing.
inline bool row_ok(const double* vals, const double* pts, int n, int level, std::int64_t g, double scale,
                   double tol, double resolution, double joint_res, const View<const double, 3>& cmap,
                   const View<const double, 5>* rcoef, double* c_out, RowWork& wk) {
    // c_out[k] = sum over j (ascending) of vals[j] cmap[level, j, k]: each sum in the kernel's
    // order, four of them at a time (independent chains; the same roundings).
    matvec(vals, &cmap(level, 0, 0), cmap.stride[1], n + 1, n + 1, c_out);
    const double tail = std::max(std::max(std::abs(c_out[n - 2]), std::abs(c_out[n - 1])), std::abs(c_out[n]));
    bool ok = tail <= tol * std::max(scale, 1e-300);
    if (!rcoef) return ok;
    for (int j = 0; j < n + 1; ++j) {
        wk.gc4[j] = GC4[g % 8];
        wk.pose[j] = 0;
    }
    const idx np1[1] = {n + 1}, one[1] = {1};
    rates::joint_rates(*rcoef, View<const double, 1>(pts, np1, one),
                            View<const std::int64_t, 1>(wk.pose, np1, one),
                            View<const std::int64_t, 1>(wk.gc4, np1, one), View<double, 1>(wk.rate, np1, one));
    double top = 0.0;
    bool has_nan = false;
    for (int j = 0; j < n + 1; ++j) {
        if (std::isnan(wk.rate[j])) {
            has_nan = true;
        } else if (wk.rate[j] > top) {
            top = wk.rate[j];
        }
    }
    double prev = 0.0;
    for (int j = 0; j < n + 1; ++j) {
        const double r = (has_nan && std::isnan(wk.rate[j])) ? top : wk.rate[j];
        const double need = std::min(resolution, joint_res / std::max(r, 1e-9));
        if (j > 0 && !(std::abs(pts[j] - pts[j - 1]) <= std::min(need, prev))) ok = false;
        prev = need;
    }
    return ok;
}

// The resolved pieces: ends, column, degree, coefficients (row i, the first deg + 1
// entries), whether unresolved.
struct Pieces {
    std::vector<double> lo, hi;
    std::vector<std::int64_t> g, deg;
    std::vector<double> c;  // (n, MAX_DEGREE + 1)
    std::vector<bool> unres;
    idx size() const { return static_cast<idx>(lo.size()); }
    const double* coef(idx i) const { return c.data() + i * (MAX_DEGREE + 1); }
    void push(double a, double b, std::int64_t gg, std::int64_t n, const double* cc, bool u) {
        lo.push_back(a);
        hi.push_back(b);
        g.push_back(gg);
        deg.push_back(n);
        c.insert(c.end(), cc, cc + n + 1);
        c.insert(c.end(), static_cast<std::size_t>(MAX_DEGREE - n), 0.0);
        unres.push_back(u);
    }
};

// Steps 1-3 (top comment) of the pieces lo0, hi0 (columns g0) into d, their values of kind
// `kind` from ev: all pieces' first points in one batch, then per degree the new points of the
// pieces still pending, as the numpy search asks for them. rcoef: the plane for the spacing
// test (null: none). nodes: the points of level 0 (START_DEGREE + 1), then the new points of
// each level after it (those of degree 2 n at offset n + 1). Returns 0, or ev's status (a
// value not finite, a callable that raised).
inline int resolve_pieces(search_eval::Evaluator& ev, int kind, const View<const double, 5>* rcoef,
                          const double* lo0, const double* hi0, const std::int64_t* g0, idx n0, double tol,
                          double resolution, double joint_res, const View<const double, 1>& nodes,
                          const View<const double, 3>& cmap, Pieces& d) {
    constexpr int W = MAX_DEGREE + 1;
    const double width = 2.0 * START_DEGREE * resolution / PI;
    std::vector<std::int64_t> parts(static_cast<std::size_t>(n0));
    idx m = 0;
    for (idx i = 0; i < n0; ++i) {
        const double p = std::ceil((hi0[i] - lo0[i]) / width);
        parts[i] = std::max(static_cast<std::int64_t>(p), std::int64_t{1});
        m += parts[i];
    }
    std::vector<double> lo(static_cast<std::size_t>(std::max<idx>(m, 1)));
    std::vector<double> hi(lo.size());
    std::vector<std::int64_t> gg(lo.size());
    idx q = 0;
    for (idx i = 0; i < n0; ++i) {
        const double step = (hi0[i] - lo0[i]) / static_cast<double>(parts[i]);
        for (std::int64_t k = 0; k < parts[i]; ++k) {
            const double a = lo0[i] + static_cast<double>(k) * step;
            lo[q] = a;
            hi[q] = k == parts[i] - 1 ? hi0[i] : a + step;
            gg[q] = g0[i];
            ++q;
        }
    }
    double scale = 0.0;
    int depth = 0;
    double c_row[W];
    RowWork wk;
    std::vector<double> vals, pts, v2, p2, c_all;
    std::vector<idx> pend, idxs, halve;
    std::vector<char> keep;
    std::vector<double> new_lo, new_hi;
    std::vector<std::int64_t> new_g;
    std::vector<double> bx, bv;  // one batch: its points and values
    std::vector<std::int64_t> bg;
    while (m > 0) {
        vals.assign(static_cast<std::size_t>(m * W), 0.0);
        pts.assign(static_cast<std::size_t>(m * W), 0.0);
        constexpr int N0 = START_DEGREE + 1;
        bx.resize(static_cast<std::size_t>(m * N0));
        bg.resize(bx.size());
        bv.resize(bx.size());
        for (idx i = 0; i < m; ++i) {
            const double mid = 0.5 * (lo[i] + hi[i]), half = 0.5 * (hi[i] - lo[i]);
            for (int j = 0; j < N0; ++j) {
                const double p = mid + half * nodes(j);
                pts[i * W + j] = p;
                bx[i * N0 + j] = p;
                bg[i * N0 + j] = gg[i];
            }
        }
        if (const int s = ev.eval(kind, bx.data(), bg.data(), m * N0, bv.data())) return s;
        for (idx i = 0; i < m; ++i)
            for (int j = 0; j < N0; ++j) vals[i * W + j] = bv[i * N0 + j];
        pend.resize(static_cast<std::size_t>(m));
        for (idx i = 0; i < m; ++i) pend[i] = i;
        idx n_p = m;
        int n = START_DEGREE, level = 0;
        halve.assign(static_cast<std::size_t>(m), 0);
        idx n_h = 0;
        while (n_p > 0) {
            for (idx r = 0; r < n_p; ++r)
                for (int j = 0; j < n + 1; ++j) scale = std::max(scale, std::abs(vals[r * W + j]));
            keep.assign(static_cast<std::size_t>(n_p), 0);
            c_all.assign(static_cast<std::size_t>(n_p * (n + 1)), 0.0);
            for (idx r = 0; r < n_p; ++r) {  // the pieces that pass, in order
                const idx i = pend[r];
                if (row_ok(&vals[r * W], &pts[r * W], n, level, gg[i], scale, tol, resolution, joint_res, cmap,
                           rcoef, c_row, wk)) {
                    d.push(lo[i], hi[i], gg[i], n, c_row, false);
                } else {
                    keep[r] = 1;
                    std::copy(c_row, c_row + n + 1, &c_all[r * (n + 1)]);
                }
            }
            if (n >= MAX_DEGREE) {  // then those kept unresolved, or halved
                for (idx rk = 0; rk < n_p; ++rk) {
                    if (!keep[rk]) continue;
                    const idx i = pend[rk];
                    if (depth >= MAX_DEPTH || hi[i] - lo[i] < 1e-9) {
                        d.push(lo[i], hi[i], gg[i], n, &c_all[rk * (n + 1)], true);
                    } else {
                        halve[n_h] = i;
                        ++n_h;
                    }
                }
                break;
            }
            idxs.clear();
            for (idx r = 0; r < n_p; ++r)
                if (keep[r]) idxs.push_back(r);
            n_p = static_cast<idx>(idxs.size());
            if (n_p == 0) break;
            const int off = n + 1;  // the new points of degree 2 n follow the n + 1 before them in nodes
            const int n2 = 2 * n;
            v2.assign(static_cast<std::size_t>(n_p * W), 0.0);
            p2.assign(static_cast<std::size_t>(n_p * W), 0.0);
            bx.resize(static_cast<std::size_t>(n_p * n));
            bg.resize(bx.size());
            bv.resize(bx.size());
            for (idx r = 0; r < n_p; ++r) {
                const idx i = pend[idxs[r]];
                const double mid = 0.5 * (lo[i] + hi[i]), half = 0.5 * (hi[i] - lo[i]);
                for (int j = 0; j < n + 1; ++j) {
                    v2[r * W + 2 * j] = vals[idxs[r] * W + j];
                    p2[r * W + 2 * j] = pts[idxs[r] * W + j];
                }
                for (int j = 0; j < n; ++j) {
                    const double p = mid + half * nodes(off + j);
                    p2[r * W + 2 * j + 1] = p;
                    bx[r * n + j] = p;
                    bg[r * n + j] = gg[i];
                }
            }
            if (const int s = ev.eval(kind, bx.data(), bg.data(), n_p * n, bv.data())) return s;
            for (idx r = 0; r < n_p; ++r)
                for (int j = 0; j < n; ++j) v2[r * W + 2 * j + 1] = bv[r * n + j];
            for (idx r = 0; r < n_p; ++r) pend[r] = pend[idxs[r]];
            pend.resize(static_cast<std::size_t>(n_p));
            vals.swap(v2);
            pts.swap(p2);
            n = n2;
            level += 1;
        }
        new_lo.assign(static_cast<std::size_t>(std::max<idx>(2 * n_h, 1)), 0.0);
        new_hi.assign(new_lo.size(), 0.0);
        new_g.assign(new_lo.size(), 0);
        for (idx r = 0; r < n_h; ++r) {
            const idx i = halve[r];
            const double mm = 0.5 * (lo[i] + hi[i]);
            new_lo[r] = lo[i];
            new_hi[r] = mm;
            new_g[r] = gg[i];
            new_lo[n_h + r] = mm;
            new_hi[n_h + r] = hi[i];
            new_g[n_h + r] = gg[i];
        }
        lo.swap(new_lo);
        hi.swap(new_hi);
        gg.swap(new_g);
        m = 2 * n_h;
        depth += 1;
    }
    return 0;
}

// (bound, least sample, its t, the bound's slack) of one interpolant of degree n, as
// armangle.chebyshev_poly.piece_bounds: the least of its 4 n + 1 dense samples (into values,
// in the order of the dense points) less a bound of the interpolant's dip between them, the
// slack (pi / 4 n)^2 / 8 * sum |c_k| max |T_k''|.
struct Bound {
    double bound, least, where, slack;
};

inline Bound piece_bounds_one(const double* c, int n, int level, const View<const double, 3>& vander,
                              const View<const double, 2>& markov, const View<const double, 2>& dense_t,
                              double* values) {
    const int m = 4 * n + 1;
    double best = INFINITY, where = 0.0;
    matvec(c, &vander(level, 0, 0), vander.stride[1], n + 1, m, values);  // values[j] = sum_k c[k] vander[level, k, j]
    for (int j = 0; j < m; ++j) {
        const double acc = values[j];
        if (acc < best) {
            best = acc;
            where = dense_t(level, j);
        }
    }
    double acc = 0.0;
    for (int k = 0; k < n + 1; ++k) acc += std::abs(c[k]) * markov(level, k);
    const double h = PI / static_cast<double>(4 * n);
    const double slack = h * h / 8 * acc;
    return Bound{best - slack, best, where, slack};
}

// armangle.intervals.wrap_angle of one angle (numpy's mod, then -pi -> pi).
inline double wrap(double x) {
    const double out = wrap_mod(x + PI, 2.0 * PI) - PI;
    return out == -PI ? PI : out;
}

// np.sort of a few finite values (insertion sort: numpy's for so few, and stable).
inline void sort_small(double* a, int n) {
    for (int i = 1; i < n; ++i) {
        const double v = a[i];
        int j = i - 1;
        while (j >= 0 && v < a[j]) {
            a[j + 1] = a[j];
            --j;
        }
        a[j + 1] = v;
    }
}

// The pieces of the oracle's disturbance_search.search_intervals and then
// chebyshev_poly.split_at of one task, in their order: the intervals iv (K, 2) of
// columns col split at their GC4's exact singular points sing (2, 4; NaN: none) and their
// GC's excluded points excl (8, E, NaN-padded), gap off them (a part shorter than the gaps
// is its middle point), then at the arm angles where theta_2 and theta_6 come nearest 0 and
// pi (from coef, the plane's (2, 6, 2, 3) coefficients, as armangle.band.near_singular).
// Returns the number of pieces written to out_*, or -1 where they overflow out_lo's size.
inline idx search_pieces(const View<const double, 2>& iv, const View<const std::int64_t, 1>& col,
                         const View<const double, 2>& excl, const View<const double, 2>& sing,
                         const View<const double, 4>& coef, double gap, const View<double, 1>& out_lo,
                         const View<double, 1>& out_hi, const View<std::int64_t, 1>& out_g) {
    const idx cap = out_lo.shape[0];
    double near[2][4];
    for (int g4 = 0; g4 < 2; ++g4) {
        for (int j = 0; j < 4; ++j) {
            const int jt = j < 2 ? 1 : 4;
            const double top = std::atan2(coef(g4, jt, 0, 0), coef(g4, jt, 0, 1));
            const double psi = j % 2 == 1 ? wrap(top + PI) : top;
            near[g4][j] = std::isfinite(sing(g4, j)) ? sing(g4, j) : psi;
        }
    }
    const idx ew = excl.shape[1];
    std::vector<double> exact(static_cast<std::size_t>(4 + ew));
    std::vector<double> edges(2 * exact.size() + 2);
    double cuts[4];
    idx n_out = 0;
    for (idx r = 0; r < iv.shape[0]; ++r) {
        const double a = iv(r, 0), b = iv(r, 1);
        const std::int64_t k = col(r);
        const std::int64_t g4 = GC4[k];
        int ne = 0;
        for (int j = 0; j < 4; ++j) {
            if (std::isfinite(sing(g4, j))) exact[ne++] = sing(g4, j);
        }
        for (idx j = 0; j < ew; ++j) {
            if (std::isfinite(excl(k, j))) exact[ne++] = excl(k, j);
        }
        sort_small(exact.data(), ne);  // (inner: exact[:ne])
        idx m = 0;
        edges[m++] = a;
        for (int t = 0; t < ne; ++t) {
            const double p = exact[t];
            if (p >= a - gap && p <= b + gap) {
                edges[m] = p - gap;
                edges[m + 1] = p + gap;
                m += 2;
            }
        }
        edges[m++] = b;
        const idx first = n_out;
        for (idx e = 0; e < m; e += 2) {
            double e_lo = std::max(edges[e], a), e_hi = std::min(edges[e + 1], b);
            if (e_hi < e_lo) {  // shorter than the gaps: its middle point
                const double mid = 0.5 * (e_lo + e_hi);
                if (!(a <= mid && mid <= b)) continue;
                e_lo = e_hi = mid;
            }
            int nc = 0;  // the cuts strictly inside, ascending
            for (int j = 0; j < 4; ++j) {
                if (near[g4][j] > e_lo + 1e-12 && near[g4][j] < e_hi - 1e-12) cuts[nc++] = near[g4][j];
            }
            sort_small(cuts, nc);
            double start = e_lo;
            for (int j = 0; j < nc + 1; ++j) {
                if (n_out >= cap) return -1;
                out_lo(n_out) = start;
                out_hi(n_out) = j < nc ? cuts[j] : e_hi;
                out_g(n_out) = k;
                start = out_hi(n_out);
                ++n_out;
            }
        }
        if (n_out == first) {  // every part within the gaps: the end farther from the exact points
            if (n_out >= cap) return -1;
            double da = INFINITY, db = INFINITY;
            for (int t = 0; t < ne; ++t) {
                const double p = exact[t];
                if (p >= a - gap && p <= b + gap) {
                    da = std::min(da, std::abs(p - a));
                    db = std::min(db, std::abs(p - b));
                }
            }
            const double end = da >= db ? a : b;
            out_lo(n_out) = end;
            out_hi(n_out) = end;
            out_g(n_out) = k;
            ++n_out;
        }
    }
    return n_out;
}

// The pieces of the intervals [lo[i], hi[i]] (columns g[i]) with every cut of row i of cuts
// (NaN-padded) more than 1e-12 inside as a boundary, in order (the oracle's split_at).
inline void split_pieces(const View<const double, 1>& lo, const View<const double, 1>& hi,
                         const View<const std::int64_t, 1>& g, const View<const double, 2>& cuts,
                         std::vector<double>& out_lo, std::vector<double>& out_hi,
                         std::vector<std::int64_t>& out_g) {
    std::vector<double> inner(static_cast<std::size_t>(cuts.shape[1]) + 1);
    for (idx i = 0; i < lo.shape[0]; ++i) {
        int nc = 0;
        for (idx j = 0; j < cuts.shape[1]; ++j) {
            const double p = cuts(i, j);
            if (p > lo(i) + 1e-12 && p < hi(i) - 1e-12) inner[nc++] = p;
        }
        sort_small(inner.data(), nc);
        double start = lo(i);
        for (int j = 0; j < nc + 1; ++j) {
            out_lo.push_back(start);
            out_hi.push_back(j < nc ? inner[j] : hi(i));
            out_g.push_back(g(i));
            start = out_hi.back();
        }
    }
}

}  // namespace armangle::cheb_resolve
