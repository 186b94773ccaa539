r"""The numpy oracle of the native disturbance search (:mod:`armangle.search.native`), kept for the
tests' parity checks: the Chebyshev search of the "disturbance" objective over one task's or many tasks' exact
feasible sets (:func:`armangle.search.solver.solve`, :func:`armangle.search.batch.solve_batch`).

The compiled objective ``|delta_q|^2`` (:class:`~armangle.space.objective.ArmAngleObjective`) costs
~8 us a column with the full integrator. :func:`disturbance_search` therefore interpolates
a model, the same objective with :data:`~armangle.search.grid.GRID_STEPS` Magnus steps (~1.4 us a
column), within ``|f - model| <= MODEL_RTOL f``, and evaluates the full objective only at
the candidates (:func:`armangle.search.chebyshev.chebyshev_minimize_tasks`); every solve measures
the model's deviation there and, for a task where it exceeds the bound, searches again on
interpolants of the objective itself. Interior candidates are refined by
:func:`armangle.search.grid.derivative_roots`.

The pieces are cut at each GC4's algorithmic singular points and where theta_2 and theta_6
come nearest 0 and pi (:func:`armangle.paths.band.near_singular`), where the joints turn fastest;
the samples are at most ``resolution`` apart in psi and at most ``joint_resolution /
max|dq/dpsi|`` (:func:`armangle.arm.plane.joint_rates`) where the joints turn fast.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from armangle.arm.configurations import GC, GC4_INDEX, gc_index
from armangle.arm.intervals import IntervalSet
from armangle.arm.plane import ArmPlane, joint_rates
from armangle.paths.band import near_singular
from armangle.search.disturbance import MODEL_RTOL, MODEL_TOL, RESOLUTIONS, resolutions
from armangle.search.grid import (
    GRID_STEPS,
    REFINE_STEPS,
    SECANT_STEPS,
    SINGULAR_GAP,
    BracketFunction,
    refine_roots,
)
from armangle.space.objective import ArmAngleObjective

from .chebyshev import ChebyshevResult, Spacing, chebyshev_minimize_tasks

__all__ = ["MODEL_RTOL", "MODEL_TOL", "RESOLUTIONS", "derivative_roots", "disturbance_search",
           "joint_spacing",
           "resolutions", "search_intervals"]

def search_intervals(plane: ArmPlane, tasks: Sequence[Mapping[GC, IntervalSet]]) -> tuple[
        NDArray[np.float64], NDArray[np.float64], NDArray[np.int64], list[NDArray[np.float64]]]:
    """(lo, hi, column, cuts) of every interval of every task (column 8 t + GC index): each
    feasible interval split at its GC4's exact singular points, SINGULAR_GAP off them on both
    sides (an interval shorter than that is kept as its middle point), with the points where
    theta_2 and theta_6 come nearest 0 and pi as cuts; ``plane`` of one pose or one per task.
    An interval all within the gaps (shorter than about two, around an excluded point) is kept
    as its end farther from the exact points."""
    sing = np.asarray(plane.singular).reshape(-1, 2, 4)
    near = near_singular(plane)[0].reshape(-1, 2, 4)
    lo, hi, col, cuts = [], [], [], []
    for t, live in enumerate(tasks):
        for gc, s in live.items():
            k = gc_index(gc)
            g4 = GC4_INDEX[k]
            exact = np.concatenate((sing[t, g4][np.isfinite(sing[t, g4])], s.excluded))
            here = near[t, g4]
            iv = s.intervals
            if not ((exact[None, :] >= iv[:, :1] - SINGULAR_GAP)
                    & (exact[None, :] <= iv[:, 1:] + SINGULAR_GAP)).any():
                # No exact point in any interval (the common case): the intervals themselves.
                lo.extend(iv[:, 0].tolist())
                hi.extend(iv[:, 1].tolist())
                col.extend([8 * t + k] * len(iv))
                cuts.extend([here] * len(iv))
                continue
            for a, b in s:
                inner = np.sort(exact[(exact >= a - SINGULAR_GAP) & (exact <= b + SINGULAR_GAP)])
                edges = np.concatenate(([a], np.repeat(inner, 2) + np.tile([-1.0, 1.0], inner.size)
                                        * SINGULAR_GAP, [b])).reshape(-1, 2)
                before = len(lo)
                for e_lo, e_hi in edges:
                    e_lo, e_hi = max(e_lo, a), min(e_hi, b)
                    if e_hi < e_lo:  # shorter than the gaps: its middle point
                        if not (a <= 0.5 * (e_lo + e_hi) <= b):
                            continue
                        e_lo = e_hi = 0.5 * (e_lo + e_hi)
                    lo.append(e_lo)
                    hi.append(e_hi)
                    col.append(8 * t + k)
                    cuts.append(here)
                if len(lo) == before:  # every part within the gaps: the end farther from the points
                    end = a if np.abs(inner - a).min() >= np.abs(inner - b).min() else b
                    lo.append(end)
                    hi.append(end)
                    col.append(8 * t + k)
                    cuts.append(here)
    return np.array(lo), np.array(hi), np.array(col, dtype=np.int64), cuts


def joint_spacing(plane: ArmPlane, resolution: float, joint_resolution: float) -> Spacing:
    """The ``spacing`` of :func:`~armangle.search.chebyshev.chebyshev_minimize` for columns 8 t + GC
    index: at most ``resolution``, and ``joint_resolution`` over the largest joint rate."""

    def spacing(pts: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        rate = joint_rates(plane, pts, GC4_INDEX[gci % 8][:, None], (gci // 8)[:, None])
        # nan at an exact singular point (a piece end): the rate of the samples next to it
        if np.isnan(rate).any():
            rate = np.where(np.isnan(rate), np.nanmax(rate, axis=1, keepdims=True, initial=0.0), rate)
        return np.minimum(resolution, joint_resolution / np.maximum(rate, 1e-9))

    return spacing


def disturbance_search(ev: ArmAngleObjective, plane: ArmPlane, tasks: Sequence[Mapping[GC, IntervalSet]],
                       resolution: tuple[float, float], n_steps: int,
                       xtol: float) -> list[ChebyshevResult | None]:
    """The least ``|delta_q|^2`` of every task (module docstring); ``resolution`` is (psi,
    joint) [rad]. Each task's result is the one it gets alone; None for a task without
    intervals."""
    lo, hi, col, cuts = search_intervals(plane, tasks)
    spacing = joint_spacing(plane, *resolution)

    def fun(psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        return np.asarray(ev(psi, gci, n_steps, False)[0])

    def model(psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        return np.asarray(ev(psi, gci, GRID_STEPS, False)[0])

    def refine(x: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64],
               gci: NDArray[np.int64], curvature: NDArray[np.float64]) -> NDArray[np.float64]:
        return derivative_roots(ev, x, a, b, gci, xtol, curvature)

    out = chebyshev_minimize_tasks(fun, lo, hi, col, cuts, MODEL_TOL, resolution[0], model=model,
                                   model_rtol=MODEL_RTOL, refine=refine, spacing=spacing)
    broke = [t for t, r in enumerate(out) if r is not None and r.model_deviation > MODEL_RTOL]
    if broke:  # the model broke its bound there: interpolate the objective itself
        sel = np.flatnonzero(np.isin(col // 8, broke))
        again = chebyshev_minimize_tasks(fun, lo[sel], hi[sel], col[sel], [cuts[i] for i in sel],
                                         resolution=resolution[0], refine=refine, spacing=spacing)
        for t in broke:
            first, redo = out[t], again[t]
            assert first is not None and redo is not None
            out[t] = redo._replace(model_deviation=first.model_deviation)
    return out


def derivative_roots(ev: ArmAngleObjective, x: NDArray[np.float64], a: NDArray[np.float64],
                     b: NDArray[np.float64], gci: NDArray[np.int64], xtol: float,
                     curvature: NDArray[np.float64]) -> NDArray[np.float64]:
    """Minima of ``|delta_q|^2`` near first iterates x in brackets [a, b] (columns ``gci``):
    roots of the :data:`REFINE_STEPS` derivative, all at once. The first step is Newton's
    with ``curvature``, an estimate of the second derivative [1/rad^2] (an interpolant's);
    then secant steps, each clipped to its bracket, until a step is below ``xtol``. Where
    that takes more than :data:`SECANT_STEPS` steps, :func:`refine_roots` finishes
    (safeguarded, where the derivative changes sign over the bracket) or x stays."""
    x, out = x.copy(), x.copy()
    active = np.arange(x.size)
    x_prev = d_prev = np.zeros(0)
    for k in range(SECANT_STEPS):
        d = ev(x[active], gci[active], REFINE_STEPS, True)[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = curvature[active] if k == 0 else (d - d_prev) / (x[active] - x_prev)
        slope = np.where(np.isfinite(slope) & (slope > 0), slope, np.abs(curvature[active]) + 1e-300)
        new = np.clip(x[active] - d / slope, a[active], b[active])
        # A derivative that is 0 or not finite (through acos at theta_2 ~ 0) ends the steps.
        stop = (d == 0) | ~np.isfinite(new)
        done = (np.abs(new - x[active]) <= xtol) | stop
        out[active] = np.where(stop, x[active], new)
        x_prev, d_prev = x[active][~done], d[~done]
        x[active] = new
        active = active[~done]
        if not active.size:
            return out
    # Slow ones: a safeguarded bracket search where there is a sign change.
    n = active.size
    pts = np.concatenate([a[active], b[active], x[active]])
    dd = ev(pts, np.tile(gci[active], 3), REFINE_STEPS, True)[1]
    da, db, dx = dd[:n], dd[n:2 * n], dd[2 * n:]
    sel = np.flatnonzero((da < 0) & (db > 0) & np.isfinite(dx))
    if sel.size:
        idx = active[sel]
        fun = BracketFunction(ev, gci[idx], REFINE_STEPS)
        out[idx], _ = refine_roots(fun, a[idx], b[idx], da[sel], db[sel], x[idx], dx[sel], xtol)
    return out
