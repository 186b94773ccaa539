r"""The 1-D search over exact feasible sets: bracketing on a grid, batched
safeguarded root refinement, and the sets where an objective stays under a bound.

The disturbance search is global over a union of intervals (per GC):

1. every interval is sampled on a grid no coarser than ``grid_step``, endpoints
   included, all GCs in one mapped CasADi call of a cheap (``GRID_STEPS``-step)
   integrator; the grid only brackets, it decides nothing final;
2. every interior local minimum of the samples is refined as a root of
   :math:`d|\delta q|^2/d\psi`, with the derivative taken by CasADi's forward mode
   through the closed-form IK and the integrator, by :func:`refine_roots` (inverse
   quadratic interpolation safeguarded by bisection) run on all brackets at once;
3. the interval endpoints are candidates too (the minimum often sits on a joint
   limit), and each interval's best candidate is evaluated with the full integrator.

A minimum narrower than the grid step can be missed; the grid step is a parameter
(default 5 deg, so at most 73 samples per GC).

:func:`grid_minimize` (from :mod:`armangle.arm.intervals`) is the same grid-argmin-refine for a
plain numpy objective of psi (the tracker's joint-change costs).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle import _core
from armangle.arm.configurations import GC, GC4_INDEX, gc_index
from armangle.arm.feasible import FeasibleArmAngles
from armangle.arm.intervals import IntervalSet, grid_minimize
from armangle.exceptions import InvalidArgumentError
from armangle.space.objective import ArmAngleObjective

__all__ = [
    "CANDIDATE_RTOL",
    "GRID_STEP",
    "GRID_STEPS",
    "REFINE_STEPS",
    "SECANT_STEPS",
    "SINGULAR_GAP",
    "XTOL",
    "BracketFunction",
    "Grid",
    "IntervalBest",
    "attitude_sets",
    "best_points",
    "grid_minimize",
    "local_extrema",
    "minimize_over_sets",
    "refine_roots",
    "sample_sets",
    "value_roots",
]

#: Magnus steps of the grid objective. Its ``|delta_q|^2`` differs from the full one by up
#: to ~2e-3 relative (measured on the paper's pose), less than the ~1e-2 relative
#: differences between grid neighbours 5 deg apart that it compares: it only brackets,
#: and every final value comes from the full integrator.
GRID_STEPS = 2
#: Default grid spacing [rad].
GRID_STEP = np.radians(5.0)
#: Default tolerance on the refined arm angle [rad].
XTOL = 1e-8
_MAX_ITER = int(_core.search_constants()[5])  # (the native loop's)


class IntervalBest(NamedTuple):
    """The best point of one feasible interval.

    Attributes:
        gc: Global configuration.
        interval: (lo, hi) [rad].
        arm_angle: Best psi in the interval [rad].
        objective: Objective value there (dimensionless; |delta_q| for the disturbance).
        at_endpoint: Whether the best point is an endpoint of the interval.
    """

    gc: GC
    interval: tuple[float, float]
    arm_angle: float
    objective: float
    at_endpoint: bool


#: How far samples keep off an exact singular point [rad], where theta_1 and theta_3 are
#: undefined (the objective has one limit from each side, and its split of theta_1 +
#: theta_3 there is not ik's): both searches'.
SINGULAR_GAP = 1e-7
#: Newton and secant steps of the Chebyshev search's refinement before it falls back to
#: bracketing (the native loop's: one source).
SECANT_STEPS = int(_core.search_constants()[4])
#: Magnus steps of the derivative used in the refinement. The argmin of the
#: 6-step and the full objective differ by (change in f') / f'' ~ 1e-12 rad; every
#: reported value comes from the full integrator.
REFINE_STEPS = 6
#: An interval endpoint is evaluated with the full integrator when its grid estimate
#: is within this of the interval's best estimate: five times the grid objective's
#: largest measured relative error (:data:`GRID_STEPS`), so no endpoint that could win
#: is dropped. Refined minima are always evaluated.
CANDIDATE_RTOL = 1e-2


def refine_roots(fun: BracketFunction, a: NDArray[np.float64], b: NDArray[np.float64],
                 da: NDArray[np.float64], db: NDArray[np.float64], x: NDArray[np.float64],
                 dx: NDArray[np.float64], xtol: float) -> tuple[NDArray[np.float64], int]:
    """Roots of a function with da < 0 < db on [a, b], all brackets at once.

    Brent-style: inverse quadratic interpolation through the last three iterates
    (secant where two values coincide), replaced by bisection when the step leaves the
    bracket or the bracket fails to halve in two rounds, and steps no shorter than
    xtol / 2, so that every bracket closes to ``xtol`` (the returned point is within
    ``xtol`` of a root) unless ``_MAX_ITER`` rounds run out. ``x, dx`` is a first iterate
    inside the bracket; the bracket ends are the two before it. ``fun(points, which)``
    is one batched call. Returns the roots and the number of rounds.
    """
    a, b, da, db = a.copy(), b.copy(), da.copy(), db.copy()
    x_prev = np.where(dx < 0, b, a)
    d_prev = np.where(dx < 0, db, da)
    x_prev2 = np.where(dx < 0, a, b)
    d_prev2 = np.where(dx < 0, da, db)
    active = np.ones(a.shape, dtype=bool)
    width1 = width2 = b - a  # the bracket's width one and two rounds ago
    rounds = 0
    for _ in range(_MAX_ITER):
        # Shrink the bracket with the current iterate; the root stays in [a, b], and so
        # does x, so |x - root| <= b - a once the bracket is within xtol.
        neg = dx < 0
        a = np.where(neg, x, a)
        da = np.where(neg, dx, da)
        b = np.where(neg, b, x)
        db = np.where(neg, db, dx)
        active &= ~((b - a <= xtol) | (dx == 0))
        if not active.any():
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            sec = x - dx * (x - x_prev) / (dx - d_prev)
            iqi = (x * d_prev * d_prev2 / ((dx - d_prev) * (dx - d_prev2))
                   + x_prev * dx * d_prev2 / ((d_prev - dx) * (d_prev - d_prev2))
                   + x_prev2 * dx * d_prev / ((d_prev2 - dx) * (d_prev2 - d_prev)))
        distinct = (dx != d_prev) & (dx != d_prev2) & (d_prev != d_prev2)
        sec = np.where(distinct & np.isfinite(iqi), iqi, sec)
        mid = 0.5 * (a + b)
        # Bisect where the step leaves the bracket or the bracket has not halved in two rounds.
        slow = (b - a) > 0.5 * width2
        ok = np.isfinite(sec) & (sec > a) & (sec < b) & ~slow
        new = np.where(ok, sec, mid)
        # Steps below xtol / 2 are lengthened to it, towards the middle: at a multiple
        # root interpolation creeps, and this closes the bracket on the far side.
        short = np.abs(new - x) < 0.5 * xtol
        new = np.where(short, np.clip(x + np.copysign(0.5 * xtol, mid - x), a, b), new)
        width2, width1 = width1, b - a
        idx = np.flatnonzero(active)
        d_new = dx.copy()
        d_new[idx] = fun(new[idx], idx)
        rounds += 1
        x_prev2, d_prev2 = x_prev, d_prev
        x_prev, d_prev, x, dx = x, dx, np.where(active, new, x), np.where(active, d_new, dx)
    return x, rounds


class Grid(NamedTuple):
    """Samples of the grid objective over every interval of every GC's set."""

    psi: NDArray[np.float64]  # sample points [rad]
    gci: NDArray[np.int64]  # GC index of each sample
    ivi: NDArray[np.int64]  # interval index of each sample
    f: NDArray[np.float64]  # |delta_q|^2 with GRID_STEPS steps
    intervals: list[tuple[GC, float, float]]  # (gc, lo, hi) per interval

    @property
    def first(self) -> NDArray[np.bool_]:
        """Whether each sample is the first of its interval."""
        return np.r_[True, self.ivi[1:] != self.ivi[:-1]]

    @property
    def last(self) -> NDArray[np.bool_]:
        """Whether each sample is the last of its interval."""
        return np.r_[self.ivi[:-1] != self.ivi[1:], True]


def sample_sets(ev: ArmAngleObjective, sets: Mapping[GC, IntervalSet] | Sequence[Mapping[GC, IntervalSet]],
                grid_step: float) -> Grid:
    """Every interval sampled no coarser than ``grid_step``, endpoints included, in one
    batched call of the grid objective. ``sets`` is one task's sets per GC (column index =
    GC index), or a sequence of tasks' (task t's columns 8 t + GC index; the task of each
    interval is then ``grid.gci[grid.first] // 8``)."""
    tasks = [sets] if isinstance(sets, Mapping) else list(sets)
    pts, gcs_col, iv_col = [], [], []
    intervals: list[tuple[GC, float, float]] = []
    for t, task in enumerate(tasks):
        for gc, s in task.items():
            k = 8 * t + gc_index(gc)
            for lo, hi in s:
                n = max(int(np.ceil((hi - lo) / grid_step)), 2)
                g = np.linspace(lo, hi, n + 1)
                # Step just off a singular point (excluded inside, or the GC4's at an end):
                # there the objective's split of theta_1 + theta_3 is not ik's.
                sing = np.concatenate((s.excluded, ev.singular[t, GC4_INDEX[k % 8]]))
                sing = sing[np.isfinite(sing)]
                if sing.size:
                    near = np.abs(g[:, None] - sing).min(axis=1) < 1e-9
                    g[near] += np.where(g[near] < hi, SINGULAR_GAP, -SINGULAR_GAP)
                pts.append(g)
                gcs_col.append(np.full(g.size, k))
                iv_col.append(np.full(g.size, len(intervals)))
                intervals.append((gc, lo, hi))
    psi, gci = np.concatenate(pts), np.concatenate(gcs_col)
    (f,) = ev(psi, gci, GRID_STEPS, False)
    return Grid(psi, gci, np.concatenate(iv_col), f, intervals)


def local_extrema(ev: ArmAngleObjective, grid: Grid, xtol: float,
                  sign: float = 1.0) -> tuple[NDArray[np.intp], NDArray[np.float64], int]:
    """Local minima (``sign`` = 1) or maxima (-1) of the objective bracketed by the
    samples, refined as roots of the derivative to ``xtol``.

    Brackets are the two cells around every interior sample below both neighbours, and
    the first (last) cell of an interval whose end sample is below its neighbour: there
    the objective may dip between the end and the next sample, which the samples cannot
    show; the derivative's signs at the cell's ends decide.

    Returns:
        The index of the sample that stands for each bracket (its middle sample, or the
        interval's end for an end cell), the refined arm angles (for an interior bracket
        whose derivative does not change sign, its middle sample; end cells without a
        sign change are left out), and the rounds of the refinement.
    """
    f = sign * grid.f
    first, last = grid.first, grid.last
    inner = ~first & ~last
    left = np.r_[np.inf, f[:-1]]
    right = np.r_[f[1:], np.inf]
    i = np.flatnonzero(inner & (f < left) & (f <= right))
    head = np.flatnonzero(first & ~last & (f < right))  # f rises from the interval's start
    tail = np.flatnonzero(last & ~first & (f < left))  # f rises into the interval's end
    psi = grid.psi
    # Derivatives at the interior brackets' ends and first iterates (the vertex of the
    # parabola through the three samples), and at the end of every end cell, in one call.
    fa, fm, fb = f[i - 1], f[i], f[i + 1]
    den = fa - 2 * fm + fb
    h = psi[i] - psi[i - 1]
    shift = np.where(den > 0, 0.5 * h * (fa - fb) / np.where(den > 0, den, 1.0), 0.0)
    x_in = np.clip(psi[i] + shift, psi[i - 1] + 0.25 * h, psi[i + 1] - 0.25 * h)
    ends = np.concatenate([head, tail])
    k_in, k_end = grid.gci[i], grid.gci[ends]
    deriv = sign * ev(np.concatenate([psi[i - 1], psi[i + 1], x_in, psi[ends]]),
                      np.concatenate([k_in, k_in, k_in, k_end]), REFINE_STEPS, True)[1]
    da_in, db_in, dx_in, d_end = np.split(deriv, np.cumsum([i.size, i.size, i.size]))
    # An end cell can hold an extremum only where the slope at the end points into the
    # interval; only those cells get their other side and a first iterate evaluated.
    inward = np.r_[d_end[:head.size] < 0, d_end[head.size:] > 0]
    cells = ends[inward]
    is_head = np.r_[np.ones(head.size, bool), np.zeros(tail.size, bool)][inward]
    a_c = np.where(is_head, psi[cells], psi[cells - 1])
    b_c = np.where(is_head, psi[np.minimum(cells + 1, psi.size - 1)], psi[cells])
    x_c = 0.5 * (a_c + b_c)
    other = np.where(is_head, b_c, a_c)
    k_c = grid.gci[cells]
    d2 = sign * ev(np.concatenate([other, x_c]), np.concatenate([k_c, k_c]), REFINE_STEPS, True)[1]
    d_other, dx_c = np.split(d2, 2)
    d_at_end = d_end[inward]
    m = np.concatenate([i, cells])
    k = np.concatenate([k_in, k_c])
    a = np.concatenate([psi[i - 1], a_c])
    b = np.concatenate([psi[i + 1], b_c])
    x0 = np.concatenate([x_in, x_c])
    da = np.concatenate([da_in, np.where(is_head, d_at_end, d_other)])
    db = np.concatenate([db_in, np.where(is_head, d_other, d_at_end)])
    dx = np.concatenate([dx_in, dx_c])
    if not m.size:
        return m, np.empty(0), 0
    bracketed = (da < 0) & (db > 0)
    # Without a sign change an interior extremum sits at its grid sample (keep the
    # sample), and an end cell holds none (its end is a candidate of its own).
    roots = np.where(bracketed, x0, psi[m])
    rounds = 0
    if bracketed.any():
        sel = np.flatnonzero(bracketed)
        fun = BracketFunction(ev, k[sel], REFINE_STEPS, scale=sign)
        roots[sel], rounds = refine_roots(fun, a[sel], b[sel], da[sel], db[sel], x0[sel], dx[sel], xtol)
    keep = bracketed | (np.arange(m.size) < i.size)
    return m[keep], roots[keep], rounds


def best_points(ev: ArmAngleObjective, grid: Grid, minima: tuple[NDArray[np.intp], NDArray[np.float64]],
                 n_steps: int) -> list[IntervalBest]:
    """Best point of every sampled interval (module docstring), from the refined
    minima of :func:`local_extrema`."""
    i, roots = minima
    # Candidates: every refined minimum, and the interval's endpoints whose grid
    # estimate is within CANDIDATE_RTOL of the interval's best estimate (the estimates
    # err by ~2e-3 relative at most); all are evaluated with the full integrator.
    first_i = np.flatnonzero(grid.first)
    last_i = np.flatnonzero(grid.last)
    cand_psi = np.concatenate([roots, grid.psi[first_i], grid.psi[last_i]])
    cand_k = np.concatenate([grid.gci[i], grid.gci[first_i], grid.gci[last_i]])
    cand_iv = np.concatenate([grid.ivi[i], grid.ivi[first_i], grid.ivi[last_i]])
    cand_est = np.concatenate([grid.f[i], grid.f[first_i], grid.f[last_i]])
    # An end cell's refined minimum is interior; an unrefined interior one never is an end.
    cand_end = np.r_[np.zeros(roots.size, bool), np.ones(2 * first_i.size, bool)]
    iv_best = np.full(len(grid.intervals), np.inf)
    np.minimum.at(iv_best, cand_iv, cand_est)
    keep = (cand_est <= iv_best[cand_iv] * (1 + CANDIDATE_RTOL) + 1e-300) | ~cand_end
    cand_psi, cand_k, cand_iv, cand_end = cand_psi[keep], cand_k[keep], cand_iv[keep], cand_end[keep]
    (cand_f,) = ev(cand_psi, cand_k, n_steps, False)
    best: list[IntervalBest] = []
    for j, (gc, lo, hi) in enumerate(grid.intervals):
        sel = np.flatnonzero(cand_iv == j)
        w = sel[np.argmin(cand_f[sel])]
        best.append(IntervalBest(gc, (lo, hi), float(cand_psi[w]), float(np.sqrt(cand_f[w])),
                                 bool(cand_end[w])))
    return best


def minimize_over_sets(
    ev: ArmAngleObjective, sets: Mapping[GC, IntervalSet] | Sequence[Mapping[GC, IntervalSet]],
    grid_step: float, xtol: float, n_steps: int,
) -> tuple[list[IntervalBest], int, int, int]:
    """Best point of every interval of every GC's set (of every task, in order: see
    :func:`sample_sets`), with the grid size, the number of refined brackets and the
    refinement rounds."""
    grid = sample_sets(ev, sets, grid_step)
    i, roots, rounds = local_extrema(ev, grid, xtol)
    return best_points(ev, grid, (i, roots), n_steps), grid.psi.size, int(i.size), rounds


class BracketFunction:
    """One scalar function per bracket, for :func:`refine_roots`: ``scale * (v - shift)``
    with v the objective (``derivative=False``) or its derivative in psi, evaluated
    at ``(points, which)``, ``which`` being the brackets the points belong to."""

    def __init__(self, ev: ArmAngleObjective, gci: NDArray[np.int64], n_steps: int, derivative: bool = True,
                 scale: float | NDArray[np.float64] = 1.0, shift: float = 0.0) -> None:
        self.ev, self.gci, self.n_steps, self.derivative = ev, gci, n_steps, derivative
        self.scale = np.broadcast_to(np.asarray(scale, dtype=float), gci.shape)
        self.shift = shift

    def __call__(self, points: NDArray[np.float64], which: NDArray[np.intp]) -> NDArray[np.float64]:
        """The functions at ``points`` [rad], each that of the bracket ``which`` names."""
        out = self.ev(points, self.gci[which], self.n_steps, self.derivative)
        return self.scale[which] * (out[-1] - self.shift)


def attitude_sets(
    ev: ArmAngleObjective, feasible: dict[GC, FeasibleArmAngles], bound: float,
    grid_step: float, xtol: float, n_steps: int,
) -> tuple[dict[GC, IntervalSet], list[IntervalBest]]:
    """The feasible arm angles whose |delta_q| stays within ``bound``, per GC, and the best
    point of every feasible interval.

    On every feasible interval, the samples of the grid and the refined local minima
    and maxima (:func:`local_extrema`) split it into pieces on which |delta_q| is
    monotonic; a piece whose ends lie on opposite sides of the bound holds one root of
    ``|delta_q|^2 - bound^2``, refined to ``xtol`` by :func:`refine_roots`. Roots, the
    kept pieces and the interval ends give a union of closed intervals per GC.
    """
    if not np.isfinite(bound) or bound < 0:
        raise InvalidArgumentError("attitude_bound", bound, "a non-negative number")
    sets = {g: s for g, s in feasible.items() if not s.is_empty}
    grid = sample_sets(ev, sets, grid_step)
    i_min, minima, _ = local_extrema(ev, grid, xtol)
    i_max, maxima, _ = local_extrema(ev, grid, xtol, sign=-1.0)
    best = best_points(ev, grid, (i_min, minima), n_steps)
    # Between consecutive samples, refined extrema and interval ends |delta_q| is monotonic.
    points = np.concatenate([grid.psi, minima, maxima])
    owner = np.concatenate([grid.ivi, grid.ivi[i_min], grid.ivi[i_max]])
    out: dict[GC, IntervalSet] = {g: IntervalSet() for g in feasible}
    b2 = bound**2
    pieces: dict[GC, list[tuple[float, float]]] = {g: [] for g in sets}
    for j, (gc, _, _) in enumerate(grid.intervals):
        k = gc_index(gc)
        pts = np.unique(points[owner == j])
        (f,) = ev(pts, np.full(pts.size, k), n_steps, False)
        g = f - b2
        cross = np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)
        roots = value_roots(ev, k, pts[cross], pts[cross + 1], g[cross], g[cross + 1], b2, xtol, n_steps)
        # Walk the pieces: inside where g <= 0.
        edges = np.sort(np.concatenate([pts, roots]))
        (fe,) = ev(0.5 * (edges[1:] + edges[:-1]), np.full(edges.size - 1, k), n_steps, False)
        # Isolated touching points (a minimum exactly at the bound) are dropped.
        pieces[gc] += [(edges[m], edges[m + 1]) for m in np.flatnonzero(fe <= b2)]
    for gc, s in sets.items():
        out[gc] = IntervalSet(pieces[gc], excluded=s.excluded) if pieces[gc] else IntervalSet()
    return out, best


def value_roots(ev: ArmAngleObjective, k: int | NDArray[np.int64], a: NDArray[np.float64],
                b: NDArray[np.float64], ga: NDArray[np.float64], gb: NDArray[np.float64], b2: float,
                xtol: float, n_steps: int) -> NDArray[np.float64]:
    """Roots of ``|delta_q|^2 - bound^2`` on monotonic pieces [a, b] [rad] with a sign change (column k)."""
    if a.size == 0:
        return np.empty(0)
    cols = np.array(np.broadcast_to(np.asarray(k, dtype=np.int64), a.shape))
    flip = ga > 0  # orient every bracket so that the value rises from a to b
    lo, hi = np.where(flip, b, a), np.where(flip, a, b)
    glo, ghi = np.where(flip, gb, ga), np.where(flip, ga, gb)

    x0 = lo - glo * (hi - lo) / (ghi - glo)
    g0 = BracketFunction(ev, cols, n_steps, derivative=False, shift=b2)(x0, np.arange(a.size))
    # _refine_roots expects a < b with g(a) < 0 < g(b): sort each bracket's ends and
    # flip the sign where the value falls from left to right.
    left, right = np.minimum(lo, hi), np.maximum(lo, hi)
    gl, gr = np.where(lo < hi, glo, ghi), np.where(lo < hi, ghi, glo)
    sign = np.where(gl < 0, 1.0, -1.0)
    fun = BracketFunction(ev, cols, n_steps, derivative=False, scale=sign, shift=b2)
    roots, _ = refine_roots(fun, left, right, sign * gl, sign * gr, x0, sign * g0, xtol)
    return roots
