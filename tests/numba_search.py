"""The numba search the native one replaced (armangle.compiled_search before the port, kept
as the reference of tests/test_native_search.py while armangle.kernels exists): the kernels
of armangle.kernels.cheb_resolve and cheb_select driven from Python, the objectives' C
functions called by address (armangle.kernels.ccall). Importing it needs numba."""

from __future__ import annotations

import functools
import threading
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armangle import disturbance_search as dsearch
from armangle.arm_plane import ArmPlane
from armangle.chebyshev import START_DEGREE, ChebyshevResult
from armangle.chebyshev_poly import coefficients, curvature_matrix, dense_points, new_points, sample_points
from armangle.configurations import GC, gc_index
from armangle.intervals import IntervalSet
from armangle.kernels.ccall import set_inputs
from armangle.kernels.cheb_resolve import LEVELS, resolve_pieces, search_pieces
from armangle.kernels.cheb_select import select_candidates
from armangle.native import compiling_enabled
from armangle.objective import ArmAngleObjective, raw_objective
from armangle.search import GRID_STEPS, REFINE_STEPS, SINGULAR_GAP

__all__ = ["compiled_disturbance_search"]

#: Capacity of the kernels' piece arrays (a task needs some tens).
MAX_PIECES = 4096
#: Capacity of their candidate arrays.
MAX_CANDIDATES = 8192


class _Work(threading.local):
    """Per thread: the kernels' pointer, work and output arrays, reused from call to call (a
    solve's pieces and candidates fit in a small part of them; allocating them, 2 MB, each
    call showed in the timings), and the C functions per integrator step count."""

    def __init__(self) -> None:
        self.size: tuple[int, int, int] = (0, 0, 0)
        self.arrays: tuple[NDArray[Any], ...] = ()
        self.calls: dict[int, tuple[NDArray[Any], ...] | None] = {}

    def get(self, pieces: int, candidates: int, width: int) -> tuple[NDArray[Any], ...]:
        """(d_lo, d_hi, d_g, d_deg, d_c, d_unres, cand_x, cand_v, cand_g, info) of these sizes."""
        if self.size != (pieces, candidates, width):
            self.arrays = (np.empty(pieces), np.empty(pieces), np.empty(pieces, np.int64),
                           np.empty(pieces, np.int64), np.empty((pieces, width)), np.empty(pieces, np.bool_),
                           np.empty(candidates), np.empty(candidates), np.empty(candidates, np.int64),
                           np.zeros(10))
            self.size = (pieces, candidates, width)
        return self.arrays

    def functions(self, n_steps: int) -> tuple[NDArray[Any], ...] | None:
        """(addresses of the model, derivative and full objective, argp, resp, iw, w, scal): the
        C functions and the arrays of their calls (outputs into scal[1:]), None where one
        is not compiled."""
        if n_steps not in self.calls:
            raw = [raw_objective(GRID_STEPS, False), raw_objective(REFINE_STEPS, True),
                   raw_objective(n_steps, False)]
            if any(r is None for r in raw):
                self.calls[n_steps] = None
            else:
                fns = np.array([r.address for r in raw if r is not None], dtype=np.int64)
                sz = np.max([r.sizes for r in raw if r is not None], axis=0)
                scal = np.zeros(3)
                argp, resp = np.zeros(max(int(sz[0]), 7), np.int64), np.zeros(max(int(sz[1]), 2), np.int64)
                resp[0], resp[1] = scal.ctypes.data + 8, scal.ctypes.data + 16
                self.calls[n_steps] = (fns, argp, resp, np.zeros(max(int(sz[2]), 1), np.int64),
                                       np.zeros(max(int(sz[3]), 1)), scal, np.zeros(7))
        return self.calls[n_steps]


_WORK = _Work()


@functools.cache
def tables() -> tuple[NDArray[np.float64], ...]:
    """The kernels' tables from numpy, per level (degree 16, 32, 64): the sample points
    (level 0's 17, then the new ones of levels 1 and 2), the map of values to
    coefficients, the dense points' Vandermonde matrices, the bounds of ``|T_k''|``, the
    second-derivative matrices and the dense points."""
    degrees = [START_DEGREE * 2**k for k in range(LEVELS)]
    nodes = np.concatenate([sample_points(degrees[0])] + [new_points(n) for n in degrees[1:]])
    size, dense = degrees[-1] + 1, 4 * degrees[-1] + 1
    cmap, vander = np.zeros((LEVELS, size, size)), np.zeros((LEVELS, size, dense))
    markov, curvm = np.zeros((LEVELS, size)), np.zeros((LEVELS, size, dense))
    dense_t = np.zeros((LEVELS, dense))
    for lv, n in enumerate(degrees):
        cmap[lv, : n + 1, : n + 1] = coefficients(np.eye(n + 1))  # row j: the coefficients of value j
        t, v, mk = dense_points(n)
        vander[lv, : n + 1, : 4 * n + 1], markov[lv, : n + 1], dense_t[lv, : 4 * n + 1] = v, mk, t
        curvm[lv, : n + 1, : 4 * n + 1] = curvature_matrix(n)
    return nodes, cmap, vander, markov, curvm, dense_t


def _pieces(plane: ArmPlane, coef: NDArray[np.float64], live: Mapping[GC, IntervalSet],
            task: int) -> tuple[NDArray[np.float64], ...]:
    """(lo, hi, column) of the pieces of one task (``coef``: its plane's (2, 6, 2, 3)
    coefficients): search_intervals then split_at, in one compiled call."""
    ivs, cols, lens, excluded = [], [], [], []
    for g, s in live.items():
        ivs.append(s.intervals)
        cols.append(gc_index(g))
        lens.append(len(ivs[-1]))
        if s.excluded.size:
            excluded.append((cols[-1], s.excluded))
    iv = np.concatenate(ivs) if ivs else np.zeros((0, 2))
    col = np.repeat(np.array(cols, dtype=np.int64), lens)
    excl = np.full((8, max((e.size for _, e in excluded), default=0)), np.nan)
    for k, e in excluded:
        excl[k, : e.size] = e
    width = excl.shape[1]
    n = 4 * (iv.shape[0] * (5 + 2 * width) + 1)  # at most 5 + 2 E parts per interval, 4 ways each
    out = np.empty(n), np.empty(n), np.empty(n, np.int64)
    sing = np.ascontiguousarray(np.asarray(plane.singular, dtype=float).reshape(-1, 2, 4)[task])
    m = search_pieces(np.ascontiguousarray(iv, dtype=float), col, excl, sing, coef, SINGULAR_GAP, *out)
    m = max(m, 0)  # -1: more than the arrays hold
    return out[0][:m], out[1][:m], out[2][:m]


def compiled_disturbance_search(ev: ArmAngleObjective, plane: ArmPlane, live: Mapping[GC, IntervalSet],
                                resolution: tuple[float, float], n_steps: int, xtol: float,
                                task: int = 0) -> ChebyshevResult | None:
    """The least ``|delta_q|^2`` over the sets ``live`` of task ``task`` of ``ev`` and
    ``plane`` (module docstring), as :func:`armangle.disturbance_search.disturbance_search`
    finds it alone (its ``gc_index`` the GC index, not the column), or None."""
    if not (ev.plain and 0 <= task < ev.tasks and compiling_enabled()):
        return None
    calls = _WORK.functions(int(n_steps))
    if calls is None:
        return None
    fns, argp, resp, iw, w, scal, qoff = calls
    if not all(np.isfinite(r) and r > 0 for r in resolution):
        return None  # (the numpy search raises)
    coefficients = np.asarray(plane.coefficients, dtype=float).reshape(-1, 2, 6, 2, 3)
    rcoef = np.ascontiguousarray(coefficients[task:task + 1])  # the task's plane, as joint_rates takes it
    p_lo, p_hi, p_g = _pieces(plane, rcoef[0], live, task)
    if not p_lo.size:  # (none, or more than the arrays hold)
        return None
    wide = p_hi - p_lo > 0
    start = np.ascontiguousarray(ev.q_start_flat if ev.shared_start else ev.q_start_flat[task], dtype=float)
    params = np.ascontiguousarray(ev.params, dtype=float)
    set_inputs(argp, qoff, start, params)  # (the arrays stay alive to the end)
    cols = slice(8 * task, 8 * task + 8)
    coef = np.ascontiguousarray(ev.coef_flat[cols])
    cos26 = np.ascontiguousarray(ev.cos_sign_26[cols], dtype=float)
    theta4 = np.ascontiguousarray(ev.theta4[cols], dtype=float)
    nodes, cmap, vander, markov, curvm, dense_t = tables()
    d_lo, d_hi, d_g, d_deg, d_c, d_unres, cand_x, cand_v, cand_g, info = _WORK.get(MAX_PIECES, MAX_CANDIDATES,
                                                                                  cmap.shape[1])
    counts = np.zeros(2, np.int64)
    evaluation = (argp, resp, iw, w, scal, coef, cos26, theta4)
    status = resolve_pieces(fns[0], *evaluation, rcoef, p_lo[wide], p_hi[wide], p_g[wide], dsearch.MODEL_TOL,
                            resolution[0], resolution[1], nodes, cmap, d_lo, d_hi, d_g, d_deg, d_c, d_unres,
                            counts)
    if status:
        ev.count += int(counts[1])  # every column evaluated, as the numpy search counts them
        return None
    tally = np.zeros(3, np.int64)
    status = select_candidates(fns, *evaluation, d_lo, d_hi, d_g, d_deg, d_c, d_unres, int(counts[0]),
                               np.ascontiguousarray(p_lo[~wide]), np.ascontiguousarray(p_g[~wide]),
                               dsearch.MODEL_RTOL, xtol, vander, markov, curvm, dense_t, cand_x, cand_g,
                               cand_v, info, tally)
    ev.count += int(counts[1] + tally.sum())
    if status or info[7] > dsearch.MODEL_RTOL:  # (read here: the numpy search's constants)
        return None
    nc, best = int(info[0]), int(info[1])
    # The result's evaluations are the model's and the full objective's, as the numpy search
    # counts them (its derivative columns are not).
    return ChebyshevResult(float(cand_x[best]), int(cand_g[best]), float(cand_v[best]),
                           (float(info[8]), float(info[9])), int(info[2]), float(info[3]), int(info[4]),
                           int(counts[1] + tally[0] + tally[1]), int(info[5]),
                           (cand_x[:nc].copy(), cand_g[:nc].copy(), cand_v[:nc].copy()), int(info[6]),
                           float(info[7]))
