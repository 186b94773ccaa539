"""Local moves on a joint path within exact admissible sets: the online step of
:func:`armangle.track` (:func:`greedy_step`, :func:`walk`) and the refinement sweeps of
:func:`armangle.paths.plan.plan_path` (:func:`refine_path`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armangle.arm.configurations import gc_index
from armangle.arm.intervals import wrap_angle
from armangle.arm.nearest import ik_nearest
from armangle.paths.band import FeasibleBand
from armangle.paths.costs import LengthCost, PathCost
from armangle.paths.graph import RESOLUTION, States, admissible_states, clear_of_singular, joints_at
from armangle.robots import JointLimits, SRSArm

__all__ = ["greedy_step", "local_cost", "refine_path", "walk"]

#: A singularity margin (:func:`armangle.paths.graph.clear_of_singular`).
Margin = NDArray[np.float64] | float | None
#: The value a bounded search sees outside the admissible set (finite, so that its
#: parabolic steps stay defined).
_PENALTY = 1e100
def local_cost(cost: PathCost, q_prev: NDArray[np.float64], q: NDArray[np.float64],
               q_next: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """Cost of the steps into and out of candidate states q (M, 7)."""
    out = cost.total(np.broadcast_to(q_prev, q.shape), q)
    if q_next is not None:
        out = out + cost.total(q, np.broadcast_to(q_next, q.shape))
    return out


def _polish(arm: SRSArm, band: FeasibleBand, k: int, g: int, psi0: float, width: float, box: JointLimits,
            q_prev: NDArray[np.float64], q_next: NDArray[np.float64] | None, cost: PathCost,
            step: NDArray[np.float64], limits: JointLimits,
            margin: Margin = None) -> tuple[NDArray[np.float64], float, float]:
    """A bounded scalar search of the local cost in GC g on [psi0 - width, psi0 + width]; a
    point counts only where its computed joints are within the limits, both steps' bounds and
    the singularity margin.
    Returns (joints, psi, local cost) of the result (inf cost where it is not admissible)."""

    def at(p: float) -> tuple[NDArray[np.float64], float]:
        qq, within = joints_at(arm, band.plane, np.array([k]), np.array([p]), np.array([g]), box, q_prev)
        q = qq[0]
        good = (bool(within[0]) and bool((np.abs(q - q_prev) <= step).all())
                and (q_next is None or bool((np.abs(q - q_next) <= step).all()))
                and bool(((q >= limits.lower) & (q <= limits.upper)).all())
                and bool(clear_of_singular(arm, q[None], margin)[0])
                and bool(band.keep(np.array([k]), np.array([wrap_angle(p)]), np.array([g]))[0]))
        return q, float(local_cost(cost, q_prev, q[None], q_next)[0]) if good else np.inf

    from scipy.optimize import minimize_scalar  # here: importing scipy.optimize costs 0.3 s

    res = minimize_scalar(lambda p: min(at(p)[1], _PENALTY), bounds=(psi0 - width, psi0 + width),
                          method="bounded", options={"xatol": 1e-10})
    q, f = at(float(res.x))
    return q, float(wrap_angle(float(res.x))), f


def refine_path(arm: SRSArm, band: FeasibleBand, path: States, q_start: NDArray[np.float64], cost: PathCost,
                step: NDArray[np.float64], limits: JointLimits, resolution: float, sweeps: int,
                margin: Margin = None) -> States:
    """Coordinate sweeps over the poses: each state moves to the least local cost within its
    exact admissible set between its neighbours (samples at ``resolution``, then a bounded
    search), when that is lower than its own."""
    q, psi, gc = path.q.copy(), path.psi.copy(), path.gc.copy()
    n = len(q)
    for _ in range(sweeps):
        moved = False
        for k in range(n):
            q_prev = q_start if k == 0 else q[k - 1]
            q_next = q[k + 1] if k + 1 < n else None
            box = limits.around(q_prev, step)
            box = box if box is None or q_next is None else box.around(q_next, step)
            if box is None:
                continue
            cand = admissible_states(arm, band.plane, k, q_prev, step, box, resolution, margin)
            cand = cand.take(band.keep(cand.pose, cand.psi, cand.gc))
            if q_next is not None:
                cand = cand.take((np.abs(cand.q - q_next) <= step).all(axis=1))
            if not cand.size:
                continue
            f = local_cost(cost, q_prev, cand.q, q_next)
            i = int(np.argmin(f))
            best_q, best_psi, best_f, g = cand.q[i], float(cand.psi[i]), float(f[i]), int(cand.gc[i])
            pq, pp, pf = _polish(arm, band, k, g, best_psi, resolution, box, q_prev, q_next, cost, step,
                                 limits, margin)
            if pf < best_f:
                best_q, best_psi, best_f = pq, pp, pf
            current = float(local_cost(cost, q_prev, q[k][None], q_next)[0])
            if best_f < current - 1e-12 * max(1.0, abs(current)):
                q[k], psi[k], gc[k], moved = best_q, best_psi, g, True
        if not moved:
            break
    return States(path.pose, gc, psi, q)


def greedy_step(arm: SRSArm, band: FeasibleBand, k: int, q_prev: NDArray[np.float64],
                step: NDArray[np.float64], limits: JointLimits,
                cost: PathCost, margin: Margin = None) -> tuple[NDArray[np.float64], float, int] | None:
    """The admissible state (joints, psi, GC index) of pose k that the cost prefers after
    q_prev, or None: for the length cost :func:`armangle.ik_nearest` on the narrowed limits,
    otherwise the best sample of the exact admissible sets, polished by a bounded search."""
    narrowed = limits.around(q_prev, step)
    if narrowed is None:
        return None
    if isinstance(cost, LengthCost):
        near = ik_nearest(arm, band.poses[k][None], q_prev[None], limits=narrowed)
        q = near.q[0]
        inside = bool(((q >= limits.lower) & (q <= limits.upper)).all())
        clear = bool(clear_of_singular(arm, q[None], margin)[0])
        clear = clear and bool(near.found[0]) and bool(band.keep(np.array([k]), near.arm_angle[:1], np.array(
            [gc_index(tuple(int(v) for v in near.gc[0]))]))[0])
        if near.found[0] and (np.abs(q - q_prev) <= step).all() and inside and clear:
            return q, float(near.arm_angle[0]), gc_index(tuple(int(v) for v in near.gc[0]))
    cand = admissible_states(arm, band.plane, k, q_prev, step, limits, RESOLUTION, margin)
    cand = cand.take(band.keep(cand.pose, cand.psi, cand.gc))
    if not cand.size:
        return None
    f = cost.total(np.broadcast_to(q_prev, cand.q.shape), cand.q)
    i = int(np.argmin(f))
    g = int(cand.gc[i])
    pq, pp, pf = _polish(arm, band, k, g, float(cand.psi[i]), RESOLUTION, narrowed, q_prev, None, cost, step,
                         limits, margin)
    return (pq, pp, g) if pf < f[i] else (cand.q[i], float(cand.psi[i]), g)


def walk(arm: SRSArm, band: FeasibleBand, q0: NDArray[np.float64], step: NDArray[np.float64],
         limits: JointLimits, cost: PathCost, margin: Margin = None, n: int | None = None) -> States | None:
    """The online walk (:func:`greedy_step` pose by pose) over the first ``n`` poses (default
    all), or None where it stops."""
    q_prev, parts = q0, []
    for k in range(len(band) if n is None else n):
        choice = greedy_step(arm, band, k, q_prev, step, limits, cost, margin) if band.feasible[k] else None
        if choice is None:
            return None
        q_prev = choice[0]
        parts.append(States(np.array([k]), np.array([choice[2]]), np.array([choice[1]]), q_prev[None]))
    return States.concat(parts)
