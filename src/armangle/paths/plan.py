r"""Globally planned arm-angle profiles along a path of poses (:func:`plan_path`).

The joints must stay within their limits and change by at most ``max_step`` per joint
between consecutive poses (the first step from ``q_start``). :func:`plan_path` chooses the
whole profile at once:

1. **Band.** The exact feasible sets of every pose and GC, one batched call
   (:func:`armangle.paths.band.feasible_band`).
2. **Dynamic programming** over the band's states (:mod:`armangle.paths.graph`): the least
   cost of reaching each state of pose k within the bound, over all states of pose k - 1,
   for an additive :class:`~armangle.paths.costs.PathCost`. GCs change only by steps within
   the bound, i.e. through the singular joins where the joints stay continuous.
3. **Exact continuation.** Where no sampled state of pose k follows a reached state of pose
   k - 1, every reached state (up to :data:`RESCUE_STATES`, cheapest first) gets its exact
   admissible set at pose k (limits narrowed to ``q +- max_step``), whose samples join the
   graph; the path stops only when all of those are empty.
4. **Refinement.** Sweeps over the poses move each psi within its exact admissible set
   between its neighbours (narrowed to both) to the least local cost, on a 4x finer grid and
   a bounded scalar search; a move is kept only when it lowers the cost and its step is
   within the bound on its computed joints.

Every returned step is verified: joints within the limits (to the IK's limit tolerance,
1e-10 rad), the pose reached (forward kinematics, 1e-9), and each joint's change at most its
bound, with no tolerance. Where no profile
exists, :class:`PathBreak` says at which pose, why, and the smallest bound that admits that
pose from the best reached state (bisection on exact sets, verified on its joints).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.arm.configurations import GC, GC_SIGNS, GCS
from armangle.arm.kinematics import fk
from armangle.collision.band import Refusal, collision_free_band, first_colliding_step, refusal
from armangle.collision.scene import CollisionScene
from armangle.exceptions import ArmAngleError, IKStatus, InvalidArgumentError
from armangle.objectives import path_cost
from armangle.paths.band import FeasibleBand, feasible_band
from armangle.paths.checks import check_path, check_step, joint_path
from armangle.paths.costs import PathCost
from armangle.paths.graph import (
    DEPTH,
    RESOLUTION,
    States,
    clear_of_singular,
    joints_at,
    min_step_factor,
    sample_band,
)
from armangle.paths.layers import (
    RESCUE_PER_STATE,
    RESCUE_STATES,
    Layer,
    advance,
    chain,
    forbid,
    refuse_steps,
    rescue,
)
from armangle.paths.local import Margin, refine_path, walk
from armangle.paths.start import start_motion
from armangle.robots import JointLimits, SpaceRobot, SRSArm
from armangle.space.disturbance import AttitudeHistory, attitude_history

__all__ = [
    "MAX_REPAIRS", "RESCUE_PER_STATE", "RESCUE_STATES", "Finished", "PathBreak", "PathPlan", "band_at",
    "check_path", "check_step", "finish_path", "path_break", "plan_path", "start_state", "verify_path",
]

#: Steps whose joint segment collides taken out of the graph, and the graph searched again,
#: before ``plan_path(collision=)`` stops at a colliding step.
MAX_REPAIRS = 32
#: Forward-kinematics tolerance of the verification [m, rad]: closed-form IK reaches its
#: pose to ~1e-15 relative; 1e-9 leaves room for poses near singular points.
POSE_TOL = 1e-9
#: Reached states whose smallest admitting bound is bisected exactly in a certificate (the
#: best by the sampled estimate).
_CERTIFY = 8
CostLike = str | PathCost | Callable[[NDArray[np.float64], NDArray[np.float64]], object]


class PathBreak(NamedTuple):
    """Where and why no profile continues.

    Attributes:
        index: The first pose that no reached state can follow.
        kind: "unreachable" (outside the workspace or malformed), "joint_limits" (no in-limit
            solution in any GC), "step_bound" or "collision" (no certified collision-free
            state, or the step's joint segment not certified free).
        joints: 1-based joints that block: beyond a limit in every GC ("joint_limits"), or
            unable to stay within their bound from any reached state ("step_bound").
        limits: For "joint_limits", "lower"/"upper" per blocking joint; empty otherwise.
        message: The reason as text.
        min_step: The smallest step bound [rad] that admits pose ``index`` from the best
            reached state of pose ``index - 1`` (``q_start`` for pose 0): exact to 1e-9
            relative and verified, over the band's sets (the collision-free ones with
            ``collision=``); per joint (7,) for a per-joint ``max_step`` (the bounds scaled by
            one common factor); inf for the other kinds.
        states: How many reached states of pose ``index - 1`` were checked exactly.
    """

    index: int  # type: ignore[assignment]  # the field shadows tuple.index by design
    kind: str
    joints: tuple[int, ...]
    limits: tuple[str, ...]
    message: str
    min_step: float | NDArray[np.float64]
    states: int


class PathPlan(NamedTuple):
    """Result of :func:`plan_path`.

    Attributes:
        q: Joints per pose reached [rad], shape (n, 7); all N poses when ``complete``.
        arm_angle: psi per pose reached [rad], shape (n,).
        gc: GC signs per pose reached, shape (n, 3).
        cost: The path's cost (:mod:`armangle.paths.costs`) over the poses reached.
        complete: Whether every pose was reached.
        stop: Where and why the path stops (None when complete); the partial path ends at
            the reached state that ``stop.min_step`` starts from.
        steps: ``|q_k - q_{k-1}|`` per pose reached [rad], shape (n, 7).
        switches: (pose index, GC before, GC after) wherever the GC label changes.
        band: The feasible band of the poses.
        states: Number of states of the graph.
        start_motion: The joints [rad] from ``q_start`` (first row) to where the first step
            leaves (last row), the tool at the start pose: ``q_start`` alone for a regular
            start, the self-motion of :mod:`armangle.paths.start` for a singular one; its cost
            is part of ``cost``, shape (m, 7).
        repairs: With ``collision=``: graph steps whose joint segment collided, taken out of
            the graph before it was searched again (:data:`MAX_REPAIRS` at most).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> poses = armangle.fk(arm, q + np.linspace(0, 0.3, 7)[:, None])
        >>> plan = armangle.plan_path(arm, poses, q, max_step=0.2, cost='joint_limits')
        >>> print(type(plan).__name__, plan.complete, plan.stop, np.abs(plan.steps).max() <= 0.2)
        PathPlan True None True
    """

    q: NDArray[np.float64]
    arm_angle: NDArray[np.float64]
    gc: NDArray[np.int64]
    cost: float
    complete: bool
    stop: PathBreak | None
    steps: NDArray[np.float64]
    switches: tuple[tuple[int, GC, GC], ...]
    band: FeasibleBand
    states: int
    start_motion: NDArray[np.float64] | None = None
    repairs: int = 0

    @property
    def max_joint_step(self) -> float:
        """Largest joint change of any step [rad]."""
        return float(self.steps.max(initial=0.0))

    @property
    def joint_path(self) -> NDArray[np.float64]:
        """The whole joint path [rad]: ``start_motion`` then ``q``, shape (m + n, 7)."""
        return joint_path(self.start_motion, self.q)

    def attitude(self, robot: SpaceRobot, times: ArrayLike | None = None) -> AttitudeHistory:
        """The satellite's attitude along :attr:`joint_path` (the joints linear between its rows,
        :func:`armangle.space.disturbance.attitude_history`; ``times`` [s] per row, default the
        row index)."""
        return attitude_history(robot, self.joint_path, times)


def _limit_sides(arm: SRSArm, band: FeasibleBand, k: int, joints: tuple[int, ...],
                 gcs: NDArray[np.int64], limits: JointLimits) -> tuple[str, ...]:
    """For each blocking joint, the limit its values lie beyond (psi sampled) in the GCs
    ``gcs`` (those of the reached states; all 8 when there are none)."""
    g = np.unique(gcs[gcs >= 0]) if np.any(gcs >= 0) else np.arange(8)
    psi = np.tile(np.linspace(-np.pi, np.pi, 361), len(g))
    q, _ = joints_at(arm, band.plane, np.full(psi.size, k, np.int64), psi, np.repeat(g, 361))
    above = (q > limits.upper).mean(axis=0)
    below = (q < limits.lower).mean(axis=0)
    return tuple("upper" if above[j - 1] >= below[j - 1] else "lower" for j in joints)


def _break(arm: SRSArm, band: FeasibleBand, k: int, prev: Layer, step: NDArray[np.float64],
           limits: JointLimits, scalar: bool, checked: int, margin: Margin = None) -> tuple[PathBreak, int]:
    """The certificate at pose k, and the reached state of pose k - 1 it starts from."""
    status = int(band.sets.status[k])
    if status != IKStatus.OK:
        text = f"pose {k}: {IKStatus(status).reason}"
        return PathBreak(k, "unreachable", (), (), text, np.inf, checked), -1
    if band.restricted and not band.feasible[k]:
        return PathBreak(k, "collision", (), (), f"pose {k}: no collision-free in-limit solution in any GC",
                         np.inf, checked), -1
    if not band.feasible[k]:
        joints = tuple(sorted(set().union(*(band.select(k, g).blocking_joints() for g in GCS))))
        reached_gc = prev.states.gc[np.isfinite(prev.cost)]
        sides = _limit_sides(arm, band, k, joints, reached_gc, limits)
        desc = ", ".join(f"joint {j} beyond its {s} limit" for j, s in zip(joints, sides, strict=True))
        desc += " in the GCs of the joints before it" if (prev.states.gc >= 0).any() else ""
        return PathBreak(k, "joint_limits", joints, sides,
                         f"pose {k}: no in-limit solution in any GC ({desc})", np.inf, checked), -1
    reached = np.flatnonzero(np.isfinite(prev.cost))
    every = sample_band(arm, band_at(band, k), RESOLUTION, np.inf, 0, limits)
    q_from = prev.states.q[reached]
    ratio = np.full(len(reached), np.inf)
    blocked = np.ones(7, dtype=bool)
    for lo in range(0, len(reached), 256):  # the largest relative change, least over pose k's samples
        d = np.abs(every.q[None, :, :] - q_from[lo:lo + 256, None, :]) / step
        ratio[lo:lo + 256] = d.max(axis=2).min(axis=1)
        blocked &= (d > 1).all(axis=(0, 1))
    factor, witness, best = np.inf, States.concat([]), -1
    within = [band.select(k, g) for g in GCS] if band.restricted else None  # e.g. collision-free
    for i in np.argsort(ratio, kind="stable")[:_CERTIFY]:  # exact for the best few by the samples
        f, w = min_step_factor(arm, band.plane, k, prev.states.q[reached[i]], step, limits,
                               float(ratio[i]) * (1 + 1e-9), margin=margin, within=within)
        if f < factor:
            factor, witness, best = f, w, int(reached[i])
    need = factor * step
    joints = tuple(int(j) + 1 for j in np.flatnonzero(blocked))
    text = f"{need[0]:.6g} rad" if scalar else f"{np.round(need, 6).tolist()} rad"
    bound = f"{step[0]:.6g} rad" if scalar else f"{np.round(step, 6).tolist()} rad"
    message = (f"pose {k}: no continuation within {bound} from any of the {checked} reached states "
               f"(joints {', '.join(map(str, joints)) or 'together'}); {text} would admit it from the best "
               "one"
               f"{'' if witness.size else ' (not verified)'}")
    return PathBreak(k, "step_bound", joints, (), message, float(need[0]) if scalar else need, checked), best


def _gc_of(arm: SRSArm, q: NDArray[np.float64]) -> int:
    """The GC index of joints q (the signs of theta_2, theta_4, theta_6), -1 where one is 0."""
    signs = np.sign(np.sin(arm.dh_from_joints(q)[[1, 3, 5]]))
    return GCS.index(tuple(int(v) for v in signs)) if (signs != 0).all() else -1


def path_break(arm: SRSArm, band: FeasibleBand, k: int, q_prev: NDArray[np.float64],
               step: NDArray[np.float64], limits: JointLimits, scalar: bool,
               margin: Margin = None) -> PathBreak:
    """The certificate of pose k of ``band`` following the one joint vector ``q_prev``."""
    one = Layer(start_state(arm, q_prev), None, np.zeros(1), np.zeros(1, np.int64))
    return _break(arm, band, k, one, step, limits, scalar, 1, margin)[0]


def band_at(band: FeasibleBand, k: int) -> FeasibleBand:
    """The band of pose k alone (its pose index 0 refers to pose k)."""
    sl = slice(k, k + 1)
    return FeasibleBand(band.poses[sl], band.plane.at(sl), type(band.sets)._make(f[sl] for f in band.sets),
                        band.near_arm_angle[sl], band.near_angle[sl], band.restricted)


def verify_path(arm: SRSArm, poses: NDArray[np.float64], q_start: NDArray[np.float64], q: NDArray[np.float64],
                step: NDArray[np.float64], limits: JointLimits, margin: Margin = None) -> NDArray[np.float64]:
    """Raise when a joint path breaks its limits, its step bound, its singularity margin or its
    poses (internal check); return its steps ``|q_k - q_{k-1}|`` (n, 7)."""
    if not len(q):
        return np.zeros((0, 7))
    err = np.abs(fk(arm, q) - poses[: len(q)]).max()
    steps = np.abs(np.diff(np.vstack([q_start, q]), axis=0))
    inside = bool(((q >= limits.lower - 1e-10) & (q <= limits.upper + 1e-10)).all())
    inside = inside and bool(clear_of_singular(arm, q, margin).all())
    if not (err <= POSE_TOL and inside and (steps <= step).all()):
        raise ArmAngleError(f"internal error: a planned path failed its verification (pose error {err:.3g}, "
                            f"within limits {inside}, largest step ratio {(steps / step).max():.6g})")
    return steps


def _total(cost: PathCost, q0: NDArray[np.float64], q: NDArray[np.float64]) -> float:
    return float(cost.total(np.vstack([q0, q])[:-1], q).sum()) if len(q) else 0.0


class Finished(NamedTuple):
    """A verified joint path's summary: GC signs (n, 3), steps (n, 7), GC switches, cost."""

    gc: NDArray[np.int64]
    steps: NDArray[np.float64]
    switches: tuple[tuple[int, GC, GC], ...]
    cost: float


def finish_path(arm: SRSArm, poses: NDArray[np.float64], q_start: NDArray[np.float64], q: NDArray[np.float64],
                gci: NDArray[np.int64], step: NDArray[np.float64], limits: JointLimits,
                cost: PathCost, margin: Margin = None) -> Finished:
    """:func:`verify_path`, then the path's GC signs, steps, switches and cost (``gci``: GC
    index per pose), for :func:`plan_path` and :func:`armangle.track` alike."""
    steps = verify_path(arm, poses, q_start, q, step, limits, margin)
    switches = tuple((k, GCS[gci[k - 1]], GCS[gci[k]]) for k in range(1, len(gci)) if gci[k] != gci[k - 1])
    signs = GC_SIGNS[gci] if len(gci) else np.zeros((0, 3), np.int64)
    return Finished(signs, steps, switches, _total(cost, q_start, q))


def start_state(arm: SRSArm, q: NDArray[np.float64]) -> States:
    """The one state of joints q before the first pose (pose and psi unset)."""
    return States(np.array([-1]), np.array([_gc_of(arm, q)]), np.array([np.nan]), q[None])


def _forward(arm: SRSArm, band: FeasibleBand, pc: PathCost, states: States, bounds: NDArray[np.int64],
             layers: list[Layer], k0: int, step: NDArray[np.float64], lim: JointLimits, scalar: bool,
             margin: Margin, resolution: float, refusals: dict[int, list[Refusal]]
             ) -> tuple[list[Layer], PathBreak | None, int]:
    """The layers of poses k0 on (``layers`` holds the start's and poses < k0's), the stop if
    one is met, and the state the path ends in (-1: the cheapest of the last layer)."""
    layers = list(layers)
    for k in range(k0, len(bounds) - 1):
        layer = advance(pc, layers[-1], states.take(np.arange(bounds[k], bounds[k + 1])), step)
        checked, taken = 0, 0
        refuse = refuse_steps(refusals.get(k, []))
        if refuse is not None:
            layer, taken = forbid(pc, layers[-1], layer, refuse, step)
        if not np.isfinite(layer.cost).any() and band.feasible[k]:
            extra, back, checked = rescue(arm, band, k, layers[-1], step, lim, resolution / 4, margin)
            if extra.size:
                layer = advance(pc, layers[-1], extra, step, back)
                if refuse is not None:
                    layer, more = forbid(pc, layers[-1], layer, refuse, step)
                    taken += more
        if not np.isfinite(layer.cost).any():
            if taken:  # every step of the graph into pose k collides
                text = (f"pose {k}: every step into it from the graph's reached states is certified to "
                        f"collide ({taken} steps taken out)")
                return layers, PathBreak(k, "collision", (), (), text, np.inf, checked), -1
            stop, end = _break(arm, band, k, layers[-1], step, lim, scalar, checked, margin)
            return layers, stop, end
        layers.append(layer)
    return layers, None, -1


def plan_path(robot: SRSArm | SpaceRobot, poses: ArrayLike, q_start: ArrayLike, *,
              max_step: float | ArrayLike = 0.1, cost: CostLike = "length", resolution: float = RESOLUTION,
              joint_resolution: float | None = None, refine: int = 2,
              limits: JointLimits | None = None, singularity_margin: ArrayLike | None = None,
              collision: CollisionScene | None = None, clearance: float = 0.0) -> PathPlan:
    """The globally best arm-angle profile along ``poses`` within the limits and the step bound.

    Args:
        robot: The arm, or a SpaceRobot (for ``cost="disturbance"``).
        poses: Tool poses in the arm's world frame, shape (N, 4, 4) (translation [m]).
        q_start: Current joints [rad], shape (7,); the first step goes from here to ``poses[0]``
            (from a singular start, after the self-motion of :mod:`armangle.paths.start`).
        max_step: Bound on each joint's change between consecutive poses [rad]: one, or 7.
            A joint whose range exceeds 2 pi moves to whichever representative is nearer.
        cost: A registered objective's name ("length", "joint_limits", "disturbance" or
            one added; :mod:`armangle.objectives`), a :class:`~armangle.paths.costs.PathCost`,
            or a callable ``(q_from (M, 7), q_to (M, 7)) -> (M,)`` (:mod:`armangle.paths.costs`).
        resolution: psi spacing of the graph's states [rad].
        joint_resolution: Largest joint change between neighbouring states [rad]; default a
            quarter of the smallest bound.
        refine: Refinement sweeps; with refine > 0 the online walk (:func:`armangle.track`
            with the same cost) is a candidate too, so the plan is never worse than it (for the
            length cost, to the certified nearest's gap per step) when it is complete or stops
            where no joints reach the pose ("unreachable", "joint_limits"); at a "step_bound"
            stop the partial path ends at the certificate's state and is not refined. 0: the
            graph's optimum as is.
        limits: Joint limits (default the arm's).
        singularity_margin: Keep theta_2, theta_4 and theta_6 this far [rad] from 0 and +-pi
            at every pose (:func:`armangle.feasible_arm_angles`); None: no margin.
        collision: A scene: states only in the certified collision-free sets, each step's joint
            segment certified free (:mod:`armangle.collision.band`); a colliding step and those
            certified to collide with it are taken out of the graph and the graph searched
            again (:data:`MAX_REPAIRS` times at most), else a "collision" stop.
        clearance: The least distance every checked pair keeps [m].

    Returns:
        A :class:`PathPlan`; where no profile exists, ``stop`` is the certificate.

    Raises:
        ShapeError, InvalidArgumentError, NonFiniteInputError: Shapes, bounds, costs, joints.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> poses = armangle.fk(arm, q + np.linspace(0, 0.3, 7)[:, None])
        >>> plan = armangle.plan_path(arm, poses, q, max_step=0.2)
        >>> print(plan.complete, plan.q.shape, f'{plan.cost:.4f}')
        True (7, 7) 0.7785
    """
    arm = robot.arm if isinstance(robot, SpaceRobot) else robot
    p, q0, step = check_path(poses, q_start, max_step)
    if not (np.isfinite(resolution) and 0 < resolution <= 0.5):
        raise InvalidArgumentError("resolution", resolution, "a psi spacing in (0, 0.5] rad")
    jres = 0.25 * float(step.min()) if joint_resolution is None else float(joint_resolution)
    if not (np.isfinite(jres) and jres > 0):
        raise InvalidArgumentError("joint_resolution", joint_resolution, "a positive number of radians")
    pc = path_cost(cost, robot)
    lim = limits or arm.joint_limits
    band = feasible_band(arm, p, lim, singularity_margin)
    if collision is not None:
        band = collision_free_band(arm, band, collision, clearance, limits=lim)
    margin = None if singularity_margin is None else np.asarray(singularity_margin, dtype=float)
    start = start_motion(arm, q0, step, lim, pc, resolution, jres)
    if start is None:
        states = sample_band(arm, band, resolution, jres, DEPTH, lim, (q0, step))
        layers = [Layer(start_state(arm, q0), pc.prepare(q0[None]), np.zeros(1), np.zeros(1, np.int64))]
    else:  # every start of the self-motion, at the cost of the motion to it
        slack = np.ptp(start.states.q, axis=0)
        states = sample_band(arm, band, resolution, jres, DEPTH, lim, (q0, step), slack)
        layers = [Layer(start.states, pc.prepare(start.states.q), start.cost, np.zeros(1, np.int64))]
    bounds = np.searchsorted(states.pose, np.arange(len(p) + 1))
    scalar = np.ndim(max_step) == 0
    refusals: dict[int, list[Refusal]] = {}
    k0, repairs, hit = 0, 0, None
    while True:
        layers, stop, end = _forward(arm, band, pc, states, bounds, layers[: k0 + 1], k0, step, lim, scalar,
                                     margin, resolution, refusals)
        graph, s0, motion, first = chain(layers, end, q0, start)
        path = graph
        free = stop is None or stop.kind != "step_bound"  # a step_bound stop's end state stays
        if refine and free and len(graph.q):
            path = refine_path(arm, band, graph, s0, pc, step, lim, resolution / 4, int(refine), margin)
            online = walk(arm, band, s0, step, lim, pc, margin, len(graph.q))  # never worse than the walk
            if online is not None and _total(pc, s0, online.q) < _total(pc, s0, path.q):
                path = online
        if collision is None:
            break
        hit = first_colliding_step(arm, s0, path.q, collision, clearance)
        if hit is not None and path is not graph:  # refined into a collision: the graph's own path
            path, hit = graph, first_colliding_step(arm, s0, graph.q, collision, clearance)
        if hit is None or repairs >= MAX_REPAIRS:
            break
        k0 = hit[0]  # take the graph's step into pose k0, and those near it, out; search again
        qa = s0 if k0 == 0 else graph.q[k0 - 1]
        refusals.setdefault(k0, []).append(refusal(arm, collision, qa, graph.q[k0], hit[2], clearance))
        repairs += 1
    if hit is not None:
        text = hit[1] + (f"; {repairs} colliding steps were taken out of the graph first" if repairs else "")
        path, stop = path.take(np.arange(hit[0])), PathBreak(hit[0], "collision", (), (), text, np.inf, 0)
    done = finish_path(arm, p, s0, path.q, path.gc, step, lim, pc, margin)
    lead = 0.0 if start is None else float(start.cost[first])
    return PathPlan(path.q, path.psi, done.gc, done.cost + lead, stop is None, stop, done.steps,
                    done.switches, band, len(states.q), motion, repairs)
