r"""Following a sequence of poses with one global configuration and a bounded joint step.

:func:`track` walks a path of tool poses. At pose k it admits only the arm angles whose
joints lie within the limits **and** within ``max_step`` of the previous joints. Both
are joint-interval constraints, so the admissible set is computed exactly by the same
closed form as the feasible set (:mod:`armangle.feasible`), with each joint's limits
narrowed to ``[q_prev - max_step, q_prev + max_step]``. Within it the arm angle is
chosen by a cost:

* ``"nearest"``: the smallest joint change :math:`\|q(\psi) - q_{prev}\|^2`;
* ``"limits"``: the closed-form limit-avoiding arm angle of DESIGN.md section 3,
  moved to the nearest admissible psi;
* ``"disturbance"``: the smallest base disturbance of the step q_prev -> q(psi)
  (needs a :class:`~armangle.robots.SpaceRobot`).

Where the admissible set is empty the walk stops and says why: which joints leave
their limits (and which limit), or which joints cannot follow within the step bound,
and what would let it go on: the other GCs that are feasible at that pose, and the
smallest step bound that would admit the pose in the current GC.

:func:`interpolate_poses` makes straight-line Cartesian paths for examples and tests.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .arm_plane import ArmPlane, arm_plane
from .configurations import GC, GCS, gc_index
from .disturbance import ArmAngleObjective
from .exceptions import IKStatus, InvalidArgumentError, ShapeError
from .feasible import FeasibleBatch, feasible_from_plane
from .intervals import IntervalSet
from .kinematics import arm_angles_from_joints, ik_from_plane
from .limit_avoidance import limit_avoidance_from_plane
from .robots import JointLimits, SpaceRobot, SRSArm
from .search import grid_minimize, minimize_over_sets
from .validation import check_joints, check_pose, rotation_from_matrix

__all__ = ["COSTS", "TrackBreak", "TrackResult", "interpolate_poses", "track"]

#: The costs :func:`track` can choose each pose's arm angle by (module docstring).
COSTS = ("nearest", "limits", "disturbance")
#: Default bound on any joint's change between consecutive poses [rad].
MAX_STEP = 0.1
#: Grid spacing inside an admissible set before the bounded refinement [rad].
_CHOICE_GRID = np.radians(0.5)


class TrackBreak(NamedTuple):
    """Why and where a tracked path stops.

    Attributes:
        index: The first pose that could not be reached.
        kind: "unreachable", "joint_limits" or "step_bound".
        joints: The 1-based joints that block.
        limits: For "joint_limits", "lower"/"upper" per blocking joint (the limit its
            values lie beyond); empty otherwise.
        message: The reason as text.
        other_gcs: GCs whose feasible set at this pose is not empty (switching GC
            means a jump in joint space).
        min_step: The smallest step bound [rad] with which this pose is admissible in
            the current GC (inf where the joint limits alone exclude it); for a per-joint
            ``max_step``, the bounds scaled by the smallest common factor that admits
            it, shape (7,).
    """

    index: int  # type: ignore[assignment]  # the field shadows tuple.index by design
    kind: str
    joints: tuple[int, ...]
    limits: tuple[str, ...]
    message: str
    other_gcs: tuple[GC, ...]
    min_step: float | NDArray[np.float64]


class TrackResult(NamedTuple):
    """Result of :func:`track`.

    Attributes:
        q: Joints for the poses reached [rad], shape (n_reached, 7).
        arm_angle: psi per pose reached [rad], shape (n_reached,).
        gc: The global configuration kept.
        complete: Whether every pose was reached.
        stop: Where and why the path stopped (None when complete).
        max_joint_step: Largest joint change between consecutive reached poses
            (including from q_start) [rad].
    """

    q: NDArray[np.float64]
    arm_angle: NDArray[np.float64]
    gc: GC
    complete: bool
    stop: TrackBreak | None
    max_joint_step: float


def interpolate_poses(start: ArrayLike, end: ArrayLike, n: int) -> NDArray[np.float64]:
    """Poses along the geodesic from ``start`` to ``end`` (positions on the straight
    line, rotations on the shortest great arc of SO(3)), endpoints included.

    Args:
        start: First pose, shape (4, 4) (translation [m]).
        end: Last pose, shape (4, 4) (translation [m]).
        n: Number of poses (>= 2).

    Returns:
        Shape (n, 4, 4) (translations [m]).
    """
    a, b = check_pose(start, "start"), check_pose(end, "end")
    if a.shape != (4, 4) or b.shape != (4, 4):
        raise ShapeError("start/end", a.shape if a.shape != (4, 4) else b.shape, "(4, 4)")
    if int(n) < 2:
        raise InvalidArgumentError("n", n, "an integer of at least 2")
    s = np.linspace(0.0, 1.0, int(n))
    rel = a[:3, :3].T @ b[:3, :3]
    angle = np.arccos(np.clip(0.5 * (np.trace(rel) - 1.0), -1.0, 1.0))
    if angle < 1e-12:
        axis = np.zeros(3)
    elif np.pi - angle < 1e-6:
        # Near a half turn the skew part vanishes: take the axis from R + I.
        m = rel + np.eye(3)
        axis = m[:, np.argmax(np.linalg.norm(m, axis=0))]
        axis /= np.linalg.norm(axis)
    else:
        skew = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
        axis = skew / (2 * np.sin(angle))
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    th = (angle * s)[:, None, None]
    rot = np.eye(3) + np.sin(th) * k + (1 - np.cos(th)) * (k @ k)  # Rodrigues
    out = np.zeros((int(n), 4, 4))
    out[:, :3, :3] = rotation_from_matrix(a[:3, :3] @ rot)
    out[:, :3, 3] = a[:3, 3] + s[:, None] * (b[:3, 3] - a[:3, 3])
    out[:, 3, 3] = 1.0
    return out


def _joints(arm: SRSArm, plane: ArmPlane, psi: ArrayLike, gc: GC,
            limits: JointLimits | None = None) -> NDArray[np.float64]:
    """IK joints of one pose's plane at psi (scalar or (n,)) in one GC, shape (..., 7)."""
    return ik_from_plane(arm, plane, psi, [gc_index(gc)], limits).q[..., 0, :]


def _choose(arm: SRSArm, plane: ArmPlane, gc: GC, admissible: IntervalSet, q_prev: NDArray[np.float64],
            cost: str, robot: SpaceRobot | None, limits: JointLimits) -> float:
    """The admissible arm angle that the cost prefers."""
    if cost == "limits":
        a, b, _ = limit_avoidance_from_plane(arm, plane)[gc_index(gc)]
        return admissible.nearest(float(np.arctan2(a, b)))
    if cost == "disturbance":
        assert robot is not None
        objective = ArmAngleObjective(robot, plane, q_prev, limits)
        best, *_ = minimize_over_sets(objective, {gc: admissible}, np.radians(2.0), 1e-8, 12)
        return min(best, key=lambda b: b.objective).arm_angle
    psi, _ = grid_minimize(lambda p: ((_joints(arm, plane, p, gc, limits) - q_prev) ** 2).sum(axis=-1),
                           admissible, _CHOICE_GRID)
    return psi


def _step_diagnosis(arm: SRSArm, plane: ArmPlane, gc: GC, fs: IntervalSet, q_prev: NDArray[np.float64],
                    max_step: NDArray[np.float64]) -> tuple[float, tuple[int, ...]]:
    """For a pose whose feasible set ``fs`` is not empty but not admissible within the
    per-joint ``max_step`` (7,): the smallest factor f such that f * max_step admits it
    (the largest joint change relative to its bound, minimized over fs: sampled at
    0.05 deg and refined), and the 1-based joints that alone cannot stay within their
    bound anywhere in fs."""
    def worst(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return (np.abs(_joints(arm, plane, p, gc) - q_prev) / max_step).max(axis=-1)

    change = np.abs(_joints(arm, plane, fs.grid(np.radians(0.05)), gc) - q_prev)
    blocking = tuple(int(j) + 1 for j in np.flatnonzero((change > max_step).all(axis=0)))
    _, factor = grid_minimize(worst, fs, np.radians(0.05))
    return factor, blocking


def _steps_text(step: NDArray[np.float64]) -> str:
    return f"{step[0]:.4g} rad" if (step == step[0]).all() else f"{np.round(step, 4).tolist()} rad"


def _check_step(max_step: ArrayLike) -> NDArray[np.float64]:
    """``max_step`` as a positive finite per-joint bound, shape (7,)."""
    raw = np.asarray(max_step)
    expected = "a positive number of radians, or 7 of them (one per joint)"
    if raw.dtype.kind not in "biuf" or raw.shape not in ((), (7,)):
        raise InvalidArgumentError("max_step", max_step, expected)
    step = np.broadcast_to(raw.astype(float), (7,)).copy()
    if not (np.isfinite(step) & (step > 0)).all():
        raise InvalidArgumentError("max_step", max_step, expected)
    return step


def _limit_sides(arm: SRSArm, plane: ArmPlane, gc: GC, joints: tuple[int, ...]) -> tuple[str, ...]:
    """For each blocking joint, the limit its values lie beyond (sampled over psi)."""
    q = _joints(arm, plane, np.linspace(-np.pi, np.pi, 721), gc)
    sides = []
    for j in joints:
        v = q[:, j - 1]
        above = np.mean(v > arm.upper[j - 1])
        below = np.mean(v < arm.lower[j - 1])
        sides.append("upper" if above >= below else "lower")
    return tuple(sides)


def _stop(k: int, arm: SRSArm, plane: ArmPlane, batch: FeasibleBatch, gc: GC,
          q_prev: NDArray[np.float64], max_step: NDArray[np.float64], scalar: bool) -> TrackBreak:
    """Why pose k admits no arm angle, and what would let the path go on."""
    fs = batch.select(k, gc)
    others = tuple(g for g in GCS if g != gc and batch.count[k, gc_index(g)] > 0)
    if fs.is_empty:
        joints = fs.blocking_joints()
        sides = _limit_sides(arm, plane, gc, joints)
        desc = ", ".join(f"joint {j} beyond its {s} limit" for j, s in zip(joints, sides, strict=True))
        return TrackBreak(k, "joint_limits", joints, sides,
                          f"pose {k}: no arm angle of GC {gc} within the limits ({desc})", others,
                          float("inf"))
    factor, blocking = _step_diagnosis(arm, plane, gc, fs, q_prev, max_step)
    need = factor * max_step
    return TrackBreak(k, "step_bound", blocking, (),
                      f"pose {k}: the joints cannot follow within {_steps_text(max_step)} "
                      f"(joints {', '.join(map(str, blocking)) or 'together'}); "
                      f"a step bound of {_steps_text(need)} would admit it", others,
                      float(need[0]) if scalar else need)


def track(
    robot: SRSArm | SpaceRobot,
    poses: ArrayLike,
    q_start: ArrayLike,
    *,
    cost: str = "nearest",
    max_step: float | ArrayLike = MAX_STEP,
    gc: Sequence[int] | str | None = None,
    singularity_margin: ArrayLike | None = None,
) -> TrackResult:
    """Follow ``poses`` from ``q_start`` in one GC with joint steps of at most ``max_step``.

    Args:
        robot: The arm, or a SpaceRobot (needed for ``cost="disturbance"``).
        poses: Tool poses in the arm's world frame, shape (N, 4, 4) (translations [m]).
        q_start: Current joints [rad], shape (7,); the first step goes from here to
            ``poses[0]``.
        cost: "nearest", "limits" or "disturbance" (module docstring).
        max_step: Bound on each joint's change between consecutive poses [rad]: one for
            all joints, or 7 (one per joint).
        singularity_margin: Keep theta_2, theta_4, theta_6 this far from their singular
            values [rad] (see :func:`armangle.feasible.feasible_arm_angles`).
        gc: The GC to keep; by default the GC of ``q_start``.

    Returns:
        A :class:`TrackResult`; where the path cannot continue, ``stop`` says where,
        why, and what would let it continue.
    """
    if cost not in COSTS:
        raise InvalidArgumentError("cost", cost, f"one of {COSTS}")
    space = robot if isinstance(robot, SpaceRobot) else None
    if cost == "disturbance" and space is None:
        raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot for cost 'disturbance'")
    arm = robot.arm if isinstance(robot, SpaceRobot) else robot
    p = check_pose(poses, "poses")
    if p.ndim != 3:
        raise ShapeError("poses", p.shape, "(N, 4, 4)")
    q_prev = check_joints(q_start, "q_start")
    if q_prev.shape != (7,):
        raise ShapeError("q_start", q_prev.shape, "(7,)")
    scalar = np.ndim(max_step) == 0
    steps = _check_step(max_step)
    if gc is None:
        _, g = arm_angles_from_joints(arm, q_prev)
        gc = tuple(int(v) for v in g)
    gc = GCS[gc_index(gc)]
    planes = arm_plane(arm, p)  # every pose's arm plane, once
    batch = feasible_from_plane(arm, planes, None, singularity_margin)  # and its feasible sets (all GCs)
    limits = arm.joint_limits
    qs, psis = [], []
    stop: TrackBreak | None = None
    for k in range(p.shape[0]):
        if batch.status[k] != IKStatus.OK:
            stop = TrackBreak(k, "unreachable", (), (), f"pose {k}: {IKStatus(batch.status[k]).reason}", (),
                              float("inf"))
            break
        plane = planes.at(k)
        narrowed = limits.around(q_prev, steps)
        admissible: IntervalSet = IntervalSet()
        if narrowed is not None:
            admissible = feasible_from_plane(arm, plane, narrowed, singularity_margin).select((), gc)
        if admissible.is_empty:
            stop = _stop(k, arm, plane, batch, gc, q_prev, steps, scalar)
            break
        psi = _choose(arm, plane, gc, admissible, q_prev, cost, space, limits)
        q = _joints(arm, plane, psi, gc)
        qs.append(q)
        psis.append(psi)
        q_prev = q
    q_arr = np.array(qs).reshape(-1, 7)
    start = check_joints(q_start, "q_start")
    steps = np.abs(np.diff(np.vstack([start[None], q_arr]), axis=0)) if len(qs) else np.zeros((0, 7))
    return TrackResult(q_arr, np.array(psis), gc, stop is None, stop, float(steps.max(initial=0.0)))
