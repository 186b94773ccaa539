"""Compiled steps 4-5 of the Chebyshev search of one task with a model (:mod:`armangle.chebyshev`,
:func:`armangle.search.derivative_roots` and :func:`armangle.search.refine_roots`, followed
decision for decision): the pieces' bounds, the incumbent, the live and the close pieces,
their candidates, the refinement of the interior ones on the derivative, and the objective
and the model at every candidate. The functions are C functions called column by column
(:mod:`armangle.kernels.ccall`): ``fns`` = (model, derivative, full objective).
"""

from __future__ import annotations

import math

import numpy as np

from .ccall import column_value
from .cheb_resolve import level_of, piece_bounds_one
from .plane import inline_jit, jit

__all__ = ["MAX_ITER", "SECANT_STEPS", "select_candidates"]

#: :data:`armangle.search.SECANT_STEPS` and the rounds of :func:`armangle.search.refine_roots`
#: (a test checks they are equal).
SECANT_STEPS, MAX_ITER = 8, 80


@inline_jit
def _lower(v, rtol):  # pragma: no cover
    """The least objective value a model value v admits under a relative bound rtol."""
    return v / (1 + rtol) if v >= 0 else v / (1 - rtol)


@inline_jit
def _clip(v, a, b):  # pragma: no cover
    """numpy's clip of one value (NaN stays NaN)."""
    if v < a:
        v = a
    if v > b:
        v = b
    return v


@jit
def _deriv(fn, argp, resp, iw, w, scal, x, g, coef, cos26, theta4, tally):  # pragma: no cover
    """The derivative output of the refinement's function at one column (counted in tally[2])."""
    tally[2] += 1
    column_value(fn, argp, resp, iw, w, scal, x, g, coef, cos26, theta4)
    return scal[2]


@jit
def _bracketed(fn, argp, resp, iw, w, scal, g, coef, cos26, theta4, a, b, da, db, x, dx,
               xtol, tally):  # pragma: no cover
    """:func:`armangle.search.refine_roots` of one bracket of the derivative."""
    neg0 = dx < 0
    x_prev, d_prev = (b, db) if neg0 else (a, da)
    x_prev2, d_prev2 = (a, da) if neg0 else (b, db)
    width1 = width2 = b - a
    for _ in range(MAX_ITER):
        if dx < 0:
            a, da = x, dx
        else:
            b, db = x, dx
        if (b - a <= xtol) or dx == 0:
            break
        sec = x - dx * (x - x_prev) / (dx - d_prev)
        iqi = (x * d_prev * d_prev2 / ((dx - d_prev) * (dx - d_prev2))
               + x_prev * dx * d_prev2 / ((d_prev - dx) * (d_prev - d_prev2))
               + x_prev2 * dx * d_prev / ((d_prev2 - dx) * (d_prev2 - d_prev)))
        if (dx != d_prev) and (dx != d_prev2) and (d_prev != d_prev2) and math.isfinite(iqi):
            sec = iqi
        mid = 0.5 * (a + b)
        slow = (b - a) > 0.5 * width2
        new = sec if (math.isfinite(sec) and sec > a and sec < b and not slow) else mid
        if abs(new - x) < 0.5 * xtol:
            new = _clip(x + math.copysign(0.5 * xtol, mid - x), a, b)
        width2, width1 = width1, b - a
        d_new = _deriv(fn, argp, resp, iw, w, scal, new, g, coef, cos26, theta4, tally)
        x_prev2, d_prev2 = x_prev, d_prev
        x_prev, d_prev, x, dx = x, dx, new, d_new
    return x


@jit
def _refined(fn, argp, resp, iw, w, scal, g, coef, cos26, theta4, x, a, b, curvature,
             xtol, tally):  # pragma: no cover
    """:func:`armangle.search.derivative_roots` of one candidate."""
    out = x
    x_prev = d_prev = 0.0
    for k in range(SECANT_STEPS):
        d = _deriv(fn, argp, resp, iw, w, scal, x, g, coef, cos26, theta4, tally)
        slope = curvature if k == 0 else (d - d_prev) / (x - x_prev)
        if not (math.isfinite(slope) and slope > 0):
            slope = abs(curvature) + 1e-300
        new = _clip(x - d / slope, a, b)
        stop = (d == 0) or not math.isfinite(new)
        out = x if stop else new
        if abs(new - x) <= xtol or stop:
            return out
        x_prev, d_prev = x, d
        x = new
    da = _deriv(fn, argp, resp, iw, w, scal, a, g, coef, cos26, theta4, tally)
    db = _deriv(fn, argp, resp, iw, w, scal, b, g, coef, cos26, theta4, tally)
    dx = _deriv(fn, argp, resp, iw, w, scal, x, g, coef, cos26, theta4, tally)
    if da < 0 and db > 0 and math.isfinite(dx):
        out = _bracketed(fn, argp, resp, iw, w, scal, g, coef, cos26, theta4, a, b, da, db, x, dx, xtol,
                         tally)
    return out


@jit
def select_candidates(fns, argp, resp, iw, w, scal, coef, cos26, theta4, d_lo, d_hi, d_g, d_deg, d_c,
                      d_unres, nd, z_lo, z_g, rho, xtol, vander, markov, curvm, dense_t, cand_x, cand_g,
                      cand_v, info, tally):  # pragma: no cover
    """Steps 4-5 (module docstring): the candidates (x, column, objective) in the numpy
    search's order into ``cand_*``; ``info`` = [candidates, best, degree, error, pieces,
    unresolved, excluded, model deviation, piece lo, piece hi]; ``tally`` += the columns
    evaluated as they are (model, full, derivative), also where it stops early. Returns 0,
    1 where the candidates overflow the arrays, 2 where a value is not finite."""
    bound, least, where, err = np.empty(nd), np.empty(nd), np.empty(nd), np.empty(nd)
    slack = np.empty(nd)
    lev = np.empty(nd, np.int64)
    dense = np.empty((nd, vander.shape[2]))  # each piece's dense samples (descending t)
    for i in range(nd):
        n = d_deg[i]
        lev[i] = level_of(n)
        bound[i], least[i], where[i], slack[i] = piece_bounds_one(d_c[i], n, lev[i], vander, markov, dense_t,
                                                                  dense[i])
        err[i] = abs(d_c[i, n - 2]) + abs(d_c[i, n - 1]) + abs(d_c[i, n])
    nz = z_lo.size
    point = np.empty(nz)
    for k in range(nz):
        point[k] = column_value(fns[0], argp, resp, iw, w, scal, z_lo[k], z_g[k], coef, cos26, theta4)
    tally[0] += nz
    rho4 = min(4 * rho, 0.99)
    inc, inc4 = np.inf, np.inf
    for i in range(nd):
        inc = min(inc, _lower(least[i] + err[i], -rho))
        inc4 = min(inc4, _lower(least[i] + err[i], -rho4))
    for k in range(nz):
        inc = min(inc, _lower(point[k], -rho))
        inc4 = min(inc4, _lower(point[k], -rho4))
    cap = cand_x.size
    c_lo, c_hi = np.empty(cap), np.empty(cap)
    c_in, c_curv = np.zeros(cap, np.bool_), np.zeros(cap)
    c_piece = np.empty(cap, np.int64)
    nc = 0
    for k in range(nz):
        if nc >= cap:
            return 1
        cand_x[nc], cand_g[nc], c_lo[nc], c_hi[nc], c_piece[nc] = z_lo[k], z_g[k], z_lo[k], z_lo[k], -1
        nc += 1
    live = np.zeros(nd, np.bool_)
    excluded = 0
    v = np.empty(vander.shape[2])
    for i in range(nd):
        live[i] = _lower(bound[i] - err[i], rho) <= inc
        if not live[i]:
            excluded += 1
            continue
        n, lv = d_deg[i], lev[i]
        m = 4 * n + 1
        mid, half = 0.5 * (d_lo[i] + d_hi[i]), 0.5 * (d_hi[i] - d_lo[i])
        for j in range(m):  # ascending t
            v[j] = dense[i, m - 1 - j]
        before = 0
        for j in range(m):
            top = j == 0 or j == m - 1 or (v[j] >= v[j - 1] and v[j] > v[j + 1])
            inner = 0 < j < m - 1 and v[j] < v[j - 1] and v[j] <= v[j + 1]
            if (inner or j == 0 or j == m - 1) and _lower(v[j] - slack[i] - err[i], rho) <= inc:
                after = j
                while not (after == 0 or after == m - 1
                           or (v[after] >= v[after - 1] and v[after] > v[after + 1])):
                    after += 1
                t = dense_t[lv, m - 1 - j]
                if nc >= cap:
                    return 1
                cand_x[nc], cand_g[nc], c_in[nc], c_piece[nc] = mid + half * t, d_g[i], inner, i
                curv = 0.0
                for k in range(n + 1):
                    curv += d_c[i, k] * curvm[lv, k, m - 1 - j]
                c_curv[nc] = curv / half**2
                c_lo[nc] = mid + half * min(dense_t[lv, m - 1 - before], t)
                c_hi[nc] = mid + half * max(dense_t[lv, m - 1 - after], t)
                nc += 1
            if top:
                before = j
    for i in range(nd):
        if rho > 0 and not live[i] and _lower(bound[i] - err[i], rho4) <= inc4:
            if nc >= cap:
                return 1
            cand_x[nc] = 0.5 * (d_lo[i] + d_hi[i]) + 0.5 * (d_hi[i] - d_lo[i]) * where[i]
            cand_g[nc], c_lo[nc], c_hi[nc], c_piece[nc] = d_g[i], d_lo[i], d_hi[i], i
            nc += 1
    for k in range(nc):
        if c_in[k]:
            r = _refined(fns[1], argp, resp, iw, w, scal, cand_g[k], coef, cos26, theta4, cand_x[k],
                         c_lo[k], c_hi[k], c_curv[k], xtol, tally)
            cand_x[k] = _clip(r, c_lo[k], c_hi[k])
    best, dev = 0, 0.0
    for k in range(nc):
        f = column_value(fns[2], argp, resp, iw, w, scal, cand_x[k], cand_g[k], coef, cos26, theta4)
        mv = column_value(fns[0], argp, resp, iw, w, scal, cand_x[k], cand_g[k], coef, cos26, theta4)
        tally[0] += 1
        tally[1] += 1
        if not (math.isfinite(f) and math.isfinite(mv)):
            return 2
        cand_v[k] = f
        if f != 0:
            dev = max(dev, abs(f - mv) / abs(f))
        if f < cand_v[best]:
            best = k
    deg, e_max, unres = 0, 0.0, 0
    for i in range(nd):
        deg, e_max = max(deg, d_deg[i]), max(e_max, err[i])
        unres += d_unres[i]
    p = c_piece[best]
    info[0], info[1], info[2], info[3], info[4] = nc, best, deg, e_max, nd
    info[5], info[6], info[7] = unres, excluded, dev
    info[8], info[9] = (d_lo[p], d_hi[p]) if p >= 0 else (cand_x[best], cand_x[best])
    return 0
