"""The Chebyshev search of one task's ``|delta_q|^2`` in the native core: the numpy search
(:func:`armangle.chebyshev.chebyshev_minimize_tasks` with the model, the joint-rate spacing
and the derivative refinement of :mod:`armangle.disturbance_search`) followed step by step in
C++ (``cpp/cheb_resolve.hpp``, ``cpp/cheb_select.hpp``: ``_core.chebyshev_search``), which
calls the generated objectives' C functions column by column. For an arm whose joints are not
its DH angles (``ArmAngleObjective.plain`` false: joint signs, offsets, limits beyond
[-pi, pi]) it computes each column's joint offsets as :class:`~armangle.objective.ArmAngleObjective`
does (from the raw DH angles at psi and their 2 pi representatives).

A solve spends most of the numpy search's time between its batched calls (about twenty per
task); here there are none, and one call does it all: the pieces of the feasible intervals,
their interpolants, bounds and candidates, the refinement and the final evaluations. The
decisions are the numpy search's: the same points, the same tests in the same order, the same
candidates and refinement steps. The one difference is in rounding: the coefficients and the
dense samples are sums in another order than numpy's FFT and matrix products (differences of
~1e-16 of the values), which a test at its threshold could see; the results are checked equal
to the numpy search's to 1e-12 (tested).

:func:`compiled_disturbance_search` returns None where it does not apply (compiling off, an
objective variant not compiled in, the native arrays too small, a non-finite value, a model
that breaks its bound); :func:`disturbance_minimum`, which ``solve`` and ``solve_batch`` call,
then runs the numpy search, which also raises the errors.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from . import _core
from . import disturbance_search as dsearch
from .arm_plane import ArmPlane
from .chebyshev import START_DEGREE, ChebyshevResult
from .chebyshev_poly import coefficients, curvature_matrix, dense_points, new_points, sample_points
from .configurations import GC, gc_index
from .intervals import IntervalSet
from .native import compiling_enabled
from .objective import ArmAngleObjective
from .search import SINGULAR_GAP

__all__ = ["LEVELS", "MAX_CANDIDATES", "MAX_PIECES", "compiled_disturbance_search", "disturbance_minimum",
           "tables"]

#: Capacity of the native search's resolved pieces (a task needs some tens).
MAX_PIECES = 4096
#: Capacity of its candidates.
MAX_CANDIDATES = 8192
#: The native search's levels of degree (16, 32, 64: ``_core.search_constants()[0]``).
LEVELS = 3
_NO_EXCLUDED = np.full((8, 0), np.nan)
_PLAIN, _NO_COEF = np.zeros((0, 7)), np.zeros((0, 6, 2, 3))


def _arm_offsets(ev: ArmAngleObjective) -> NDArray[np.float64]:
    """The (4, 7) joint signs, offsets, lower and upper limits from which the native search
    computes each column's joint offsets (an arm whose joints are not its DH angles)."""
    arm = ev.robot.arm
    lim = arm.joint_limits if ev.limits is None else ev.limits
    return np.array([arm.joint_sign, arm.joint_offset, lim.lower, lim.upper], dtype=float)


@functools.cache
def tables() -> tuple[NDArray[np.float64], ...]:
    """The native search's tables from numpy, per level (degree 16, 32, 64): the sample
    points (level 0's 17, then the new ones of levels 1 and 2), the map of values to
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
    for a in (nodes, cmap, vander, markov, curvm, dense_t):
        a.setflags(write=False)
    return nodes, cmap, vander, markov, curvm, dense_t


def _intervals(live: Mapping[GC, IntervalSet]) -> tuple[NDArray[np.float64], NDArray[np.int64],
                                                         NDArray[np.float64]]:
    """(intervals (K, 2), their GC indices (K,), the excluded points per GC (8, E), NaN-padded)
    of one task's sets."""
    ivs, cols, excluded = [], [], []
    for g, s in live.items():
        k = gc_index(g)
        iv = s.intervals
        ivs.append(iv)
        cols += [k] * iv.shape[0]
        if s.excluded.size:
            excluded.append((k, s.excluded))
    iv = np.concatenate(ivs) if len(ivs) > 1 else ivs[0] if ivs else np.zeros((0, 2))
    excl = _NO_EXCLUDED
    if excluded:
        excl = np.full((8, max(e.size for _, e in excluded)), np.nan)
        for k, e in excluded:
            excl[k, : e.size] = e
    return iv, np.array(cols, dtype=np.int64), excl


def compiled_disturbance_search(ev: ArmAngleObjective, plane: ArmPlane, live: Mapping[GC, IntervalSet],
                                resolution: tuple[float, float], n_steps: int, xtol: float,
                                task: int = 0) -> ChebyshevResult | None:
    """The least ``|delta_q|^2`` over the sets ``live`` of task ``task`` of ``ev`` and
    ``plane`` (module docstring), as :func:`armangle.disturbance_search.disturbance_search`
    finds it alone (its ``gc_index`` the GC index, not the column), or None."""
    if not (0 <= task < ev.tasks and compiling_enabled()):
        return None
    iv, col, excl = _intervals(live)
    coef = plane.coefficients
    sing = plane.singular
    if coef.ndim != 4 or task:  # (planes of several poses)
        coef, sing = coef.reshape(-1, 2, 6, 2, 3)[task], sing.reshape(-1, 2, 4)[task]
    cols = slice(8 * task, 8 * task + 8)
    offsets, joint_coef = (_PLAIN, _NO_COEF) if ev.plain else (_arm_offsets(ev), ev.coef[cols])
    start = ev.q_start_flat if ev.shared_start else ev.q_start_flat[task]
    out = _core.chebyshev_search(
        iv, col, excl, sing, coef, ev.coef_flat[cols], ev.cos_sign_26[cols], ev.theta4[cols], start,
        ev.params, float(resolution[0]), float(resolution[1]), dsearch.MODEL_TOL, dsearch.MODEL_RTOL, xtol,
        SINGULAR_GAP, int(n_steps), *tables(), MAX_PIECES, MAX_CANDIDATES, offsets, joint_coef)
    ev.count += out[1]  # every column evaluated, as the numpy search counts them
    if out[0]:
        return None
    # The result's evaluations are the model's and the full objective's, as the numpy search
    # counts them (its derivative columns are not).
    return ChebyshevResult(out[2], out[3], out[4], (out[5], out[6]), out[7], out[8], out[9], out[10], out[11],
                           (out[12], out[13], out[14]), out[15], out[16])


def disturbance_minimum(ev: ArmAngleObjective, plane: ArmPlane, live: Mapping[GC, IntervalSet],
                        resolution: tuple[float, float], n_steps: int, xtol: float,
                        task: int = 0) -> ChebyshevResult | None:
    """The least ``|delta_q|^2`` of task ``task``: :func:`compiled_disturbance_search` where
    it applies, else the numpy search of that task alone (which also raises the errors);
    ``gc_index`` the GC index. None for a task without intervals."""
    found = compiled_disturbance_search(ev, plane, live, resolution, n_steps, xtol, task)
    if found is None:
        alone = dsearch.disturbance_search(ev, plane, [{}] * task + [live], resolution, n_steps, xtol)
        found = alone[task] if task < len(alone) else None
        if found is not None:
            found = found._replace(gc_index=found.gc_index % 8)
    return found
