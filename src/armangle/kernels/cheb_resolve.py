"""Compiled steps 1-4 of the Chebyshev search of one task (:mod:`armangle.chebyshev`, whose
numpy code they follow decision for decision): pieces chopped to the start width, sampled
at nested second-kind points through the compiled model, coefficients, the plateau and
spacing tests, doubling and halving; then every piece's lower bound.

The objective is a C function called column by column (:mod:`armangle.kernels.ccall`); the
tables (points, the coefficient map, the dense Vandermonde matrices) come from numpy, so
that the points and coefficients are those of the numpy search. Level L is degree
``16 * 2**L``.
"""

from __future__ import annotations

import math

import numpy as np

from ..configurations import GC4_INDEX
from .ccall import column_value
from .plane import inline_jit, jit, wrap_mod
from .rates import joint_rates

__all__ = ["LEVELS", "MAX_DEGREE", "MAX_DEPTH", "START_DEGREE", "level_of", "piece_bounds_one",
           "resolve_pieces", "search_pieces"]

#: Degrees 16, 32, 64.
LEVELS = 3
#: :data:`armangle.chebyshev.START_DEGREE` and :data:`~armangle.chebyshev.MAX_DEPTH` (kernels
#: import no layer above them; a test checks they are equal).
START_DEGREE, MAX_DEPTH = 16, 14
#: :data:`armangle.chebyshev.MAX_DEGREE`: the last level's degree.
MAX_DEGREE = START_DEGREE << (LEVELS - 1)
_GC4 = GC4_INDEX.astype(np.int64)  # a global array: numba freezes it into the kernels


@inline_jit
def level_of(n):  # pragma: no cover
    """The level of degree n (START_DEGREE * 2**level)."""
    level = 0
    while START_DEGREE << level < n:
        level += 1
    return level


@jit
def _row_ok(vals, pts, n, level, g, scale, tol, resolution, joint_res, cmap, rcoef, c_out, rate, gc4,
            pose):  # pragma: no cover
    """The coefficients of one row into ``c_out`` and whether they pass the plateau test and
    the samples the spacing test."""
    for k in range(n + 1):
        acc = 0.0
        for j in range(n + 1):
            acc += vals[j] * cmap[level, j, k]
        c_out[k] = acc
    tail = max(abs(c_out[n - 2]), abs(c_out[n - 1]), abs(c_out[n]))
    ok = tail <= tol * max(scale, 1e-300)
    gc4[: n + 1] = _GC4[g % 8]
    pose[: n + 1] = 0
    joint_rates(rcoef, pts[: n + 1], pose[: n + 1], gc4[: n + 1], rate[: n + 1])
    top = 0.0
    has_nan = False
    for j in range(n + 1):
        if math.isnan(rate[j]):
            has_nan = True
        elif rate[j] > top:
            top = rate[j]
    prev = 0.0
    for j in range(n + 1):
        r = top if (has_nan and math.isnan(rate[j])) else rate[j]
        need = min(resolution, joint_res / max(r, 1e-9))
        if j > 0 and not (abs(pts[j] - pts[j - 1]) <= min(need, prev)):
            ok = False
        prev = need
    return ok


@jit
def resolve_pieces(fn, argp, resp, iw, w, scal, coef, cos26, theta4, rcoef, lo0, hi0, g0, tol, resolution,
                   joint_res, nodes, cmap, d_lo, d_hi, d_g, d_deg, d_c, d_unres, counts):  # pragma: no cover
    """Step 1-3 of the search (module docstring) into the ``d_`` arrays (piece ends, column,
    degree, coefficients, whether unresolved); ``counts`` = [pieces, model evaluations].
    ``nodes``: the points of level 0 (START_DEGREE + 1), then the new points of each
    level after it (those of degree 2 n at offset n + 1). Returns 0, 1 where the pieces
    overflow the arrays, 2 where a value is not finite."""
    cap = d_lo.size
    width = 2.0 * START_DEGREE * resolution / math.pi
    parts = np.maximum(np.ceil((hi0 - lo0) / width).astype(np.int64), 1)
    m = int(parts.sum())
    lo = np.empty(max(m, 1))
    hi = np.empty(max(m, 1))
    gg = np.empty(max(m, 1), np.int64)
    q = 0
    for i in range(lo0.size):
        step = (hi0[i] - lo0[i]) / parts[i]
        for k in range(parts[i]):
            a = lo0[i] + k * step
            lo[q] = a
            hi[q] = hi0[i] if k == parts[i] - 1 else a + step
            gg[q] = g0[i]
            q += 1
    nd = 0
    scale = 0.0
    depth = 0
    c_row = np.empty(MAX_DEGREE + 1)
    rate = np.empty(MAX_DEGREE + 1)
    gc4 = np.empty(MAX_DEGREE + 1, np.int64)
    pose = np.empty(MAX_DEGREE + 1, np.int64)
    while m > 0:
        vals = np.empty((m, MAX_DEGREE + 1))
        pts = np.empty((m, MAX_DEGREE + 1))
        for i in range(m):
            mid, half = 0.5 * (lo[i] + hi[i]), 0.5 * (hi[i] - lo[i])
            for j in range(START_DEGREE + 1):
                p = mid + half * nodes[j]
                pts[i, j] = p
                vals[i, j] = column_value(fn, argp, resp, iw, w, scal, p, gg[i], coef, cos26, theta4)
                counts[1] += 1
                if not math.isfinite(vals[i, j]):
                    return 2
        pend = np.arange(m)
        n_p = m
        n, level = START_DEGREE, 0
        halve = np.empty(m, np.int64)
        n_h = 0
        while n_p > 0:
            for r in range(n_p):
                for j in range(n + 1):
                    scale = max(scale, abs(vals[r, j]))
            keep = np.zeros(n_p, np.bool_)
            c_all = np.empty((n_p, n + 1))
            for r in range(n_p):  # the pieces that pass, in order
                i = pend[r]
                if _row_ok(vals[r], pts[r], n, level, gg[i], scale, tol, resolution, joint_res, cmap, rcoef,
                           c_row, rate, gc4, pose):
                    if nd >= cap:
                        return 1
                    d_lo[nd], d_hi[nd], d_g[nd], d_deg[nd] = lo[i], hi[i], gg[i], n
                    d_c[nd, : n + 1] = c_row[: n + 1]
                    d_unres[nd] = False
                    nd += 1
                else:
                    keep[r] = True
                    c_all[r] = c_row[: n + 1]
            if n >= MAX_DEGREE:  # then those kept unresolved, or halved
                for rk in np.flatnonzero(keep):
                    i = pend[rk]
                    if depth >= MAX_DEPTH or hi[i] - lo[i] < 1e-9:
                        if nd >= cap:
                            return 1
                        d_lo[nd], d_hi[nd], d_g[nd], d_deg[nd] = lo[i], hi[i], gg[i], n
                        d_c[nd, : n + 1] = c_all[rk]
                        d_unres[nd] = True
                        nd += 1
                    else:
                        halve[n_h] = i
                        n_h += 1
                break
            idx = np.flatnonzero(keep)
            n_p = int(idx.size)
            if n_p == 0:
                break
            off = n + 1  # the new points of degree 2 n follow the n + 1 before them in ``nodes``
            n2 = 2 * n
            v2 = np.empty((n_p, MAX_DEGREE + 1))
            p2 = np.empty((n_p, MAX_DEGREE + 1))
            for r in range(n_p):
                i = pend[idx[r]]
                mid, half = 0.5 * (lo[i] + hi[i]), 0.5 * (hi[i] - lo[i])
                for j in range(n + 1):
                    v2[r, 2 * j] = vals[idx[r], j]
                    p2[r, 2 * j] = pts[idx[r], j]
                for j in range(n):
                    p = mid + half * nodes[off + j]
                    p2[r, 2 * j + 1] = p
                    val = column_value(fn, argp, resp, iw, w, scal, p, gg[i], coef, cos26, theta4)
                    counts[1] += 1
                    if not math.isfinite(val):
                        return 2
                    v2[r, 2 * j + 1] = val
            pend = pend[idx]
            vals, pts = v2, p2
            n, level = n2, level + 1
        new_lo = np.empty(max(2 * n_h, 1))
        new_hi = np.empty(max(2 * n_h, 1))
        new_g = np.empty(max(2 * n_h, 1), np.int64)
        for r in range(n_h):
            i = halve[r]
            mm = 0.5 * (lo[i] + hi[i])
            new_lo[r], new_hi[r], new_g[r] = lo[i], mm, gg[i]
            new_lo[n_h + r], new_hi[n_h + r], new_g[n_h + r] = mm, hi[i], gg[i]
        lo, hi, gg, m = new_lo, new_hi, new_g, 2 * n_h
        depth += 1
    counts[0] = nd
    return 0


@jit
def piece_bounds_one(c, n, level, vander, markov, dense_t, values):  # pragma: no cover
    """(bound, least sample, its t, the bound's slack) of one interpolant of degree n, as
    :func:`armangle.chebyshev_poly.piece_bounds`; its 4 n + 1 dense samples into ``values``."""
    m = 4 * n + 1
    best, where = np.inf, 0.0
    for j in range(m):
        acc = 0.0
        for k in range(n + 1):
            acc += c[k] * vander[level, k, j]
        values[j] = acc
        if acc < best:
            best, where = acc, dense_t[level, j]
    acc = 0.0
    for k in range(n + 1):
        acc += abs(c[k]) * markov[level, k]
    slack = (math.pi / (4 * n)) ** 2 / 8 * acc
    return best - slack, best, where, slack


@jit
def _wrap(x):  # pragma: no cover
    """:func:`armangle.intervals.wrap_angle` of one angle (numpy's mod, then -pi -> pi)."""
    out = wrap_mod(x + math.pi, 2.0 * math.pi) - math.pi
    return math.pi if out == -math.pi else out


@jit
def search_pieces(iv, col, excl, sing, coef, gap, out_lo, out_hi, out_g):  # pragma: no cover
    """The pieces of :func:`armangle.disturbance_search.search_intervals` and then
    :func:`armangle.chebyshev_poly.split_at` of one task, in their order: the intervals ``iv``
    (K, 2) of columns ``col`` split at their GC4's exact singular points ``sing`` (2, 4,
    nan: none) and their GC's excluded points ``excl`` (8, E, nan-padded), SINGULAR_GAP =
    ``gap`` off them (a part shorter than the gaps is its middle point), then at the points
    where theta_2 and theta_6 come nearest 0 and pi (from ``coef``, the plane's (2, 6, 2,
    3) coefficients, as :func:`armangle.band.near_singular`). Returns the number of pieces,
    or -1 where they overflow the arrays."""
    cap = out_lo.size
    near = np.empty((2, 4))
    for g4 in range(2):
        for j in range(4):
            jt = 1 if j < 2 else 4
            top = math.atan2(coef[g4, jt, 0, 0], coef[g4, jt, 0, 1])
            psi = _wrap(top + math.pi) if j % 2 == 1 else top
            near[g4, j] = sing[g4, j] if math.isfinite(sing[g4, j]) else psi
    exact = np.empty(4 + excl.shape[1])
    edges = np.empty(2 * exact.size + 2)
    cuts = np.empty(4)
    n_out = 0
    for r in range(iv.shape[0]):
        a, b, k = iv[r, 0], iv[r, 1], col[r]
        g4 = _GC4[k]
        ne = 0
        for j in range(4):
            if math.isfinite(sing[g4, j]):
                exact[ne] = sing[g4, j]
                ne += 1
        for j in range(excl.shape[1]):
            if math.isfinite(excl[k, j]):
                exact[ne] = excl[k, j]
                ne += 1
        inner = np.sort(exact[:ne])
        m = 0
        edges[m] = a
        m += 1
        for p in inner:
            if p >= a - gap and p <= b + gap:
                edges[m], edges[m + 1] = p - gap, p + gap
                m += 2
        edges[m] = b
        m += 1
        first = n_out
        for e in range(0, m, 2):
            e_lo, e_hi = max(edges[e], a), min(edges[e + 1], b)
            if e_hi < e_lo:  # shorter than the gaps: its middle point
                mid = 0.5 * (e_lo + e_hi)
                if not (a <= mid <= b):
                    continue
                e_lo = e_hi = mid
            nc = 0  # the cuts strictly inside, ascending
            for j in range(4):
                if near[g4, j] > e_lo + 1e-12 and near[g4, j] < e_hi - 1e-12:
                    cuts[nc] = near[g4, j]
                    nc += 1
            cs = np.sort(cuts[:nc])
            start = e_lo
            for j in range(nc + 1):
                if n_out >= cap:
                    return -1
                out_lo[n_out] = start
                out_hi[n_out] = cs[j] if j < nc else e_hi
                out_g[n_out] = k
                start = out_hi[n_out]
                n_out += 1
        if n_out == first:  # every part within the gaps: the end farther from the exact points
            if n_out >= cap:
                return -1
            da = db = np.inf
            for p in inner:
                if p >= a - gap and p <= b + gap:
                    da, db = min(da, abs(p - a)), min(db, abs(p - b))
            end = a if da >= db else b
            out_lo[n_out], out_hi[n_out], out_g[n_out] = end, end, k
            n_out += 1
    return n_out
