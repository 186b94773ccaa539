r"""Following a sequence of poses one step at a time: the online form of
:func:`armangle.paths.plan.plan_path`.

At pose k :func:`track` admits exactly the arm angles, over all 8 GCs, whose joints lie
within the limits **and** within ``max_step`` of the previous joints: the feasible set with
each joint's limits narrowed to ``q_prev +- max_step`` (:mod:`armangle.paths.graph`). Within
it the state is chosen by a cost (:mod:`armangle.paths.costs`):

* ``"nearest"`` (or ``"length"``): the smallest joint change, found by
  :func:`armangle.ik_nearest` on the narrowed limits (exact sets, compiled);
* ``"joint_limits"``, ``"disturbance"`` (any registered objective's path cost,
  :mod:`armangle.objectives`), a :class:`~armangle.paths.costs.PathCost` or a callable
  ``(q_from, q_to) -> (M,)``: the least step cost over samples of the admissible set,
  polished by a bounded scalar search.

Because every GC is admitted, the walk continues through the singular joins, where theta_2
or theta_6 passes 0 and the GC label changes with continuous joints. A step is taken only when
its computed joints are within the limits and within the bound of the previous ones (no
tolerance on the bound); the whole walk is verified again (forward kinematics to 1e-9, limits
to the IK's 1e-10) before it is returned. With ``lookahead=L`` each step is the first step of
the best profile over the next L poses (:func:`~armangle.paths.plan.plan_path` on that window), so
the walk steers away from dead ends the band shows ahead.

Where nothing is admissible the walk stops with a :class:`~armangle.paths.plan.PathBreak`: which
joints, which limits, and the smallest step bound that would admit the pose from the last
joints (bisection on exact sets, verified).

:func:`interpolate_poses` makes straight-line Cartesian paths for examples and tests.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._validation import check_pose, rotation_from_matrix
from armangle.arm.configurations import GC, gc_index
from armangle.arm.kinematics import arm_pack
from armangle.arm.plane import pose_stack
from armangle.exceptions import InvalidArgumentError, ShapeError
from armangle.objectives import path_cost
from armangle.paths.band import feasible_band
from armangle.paths.costs import LengthCost, PathCost
from armangle.paths.local import greedy_step
from armangle.paths.plan import PathBreak, check_path, finish_path, path_break, plan_path
from armangle.robots import JointLimits, SpaceRobot, SRSArm

__all__ = ["LOOKAHEAD_RESOLUTION", "MAX_STEP", "TrackBreak", "TrackResult", "interpolate_poses", "track"]

#: Default bound on any joint's change between consecutive poses [rad].
MAX_STEP = 0.1
#: psi spacing of the lookahead's plans [rad]: only their first step is taken, and the exact
#: continuation (``armangle.paths.plan``) fills in where the coarser states break.
LOOKAHEAD_RESOLUTION = np.radians(2.0)
#: The stop of a track is a :class:`~armangle.paths.plan.PathBreak`.
TrackBreak = PathBreak


class TrackResult(NamedTuple):
    """Result of :func:`track`.

    Attributes:
        q: Joints for the poses reached [rad], shape (n, 7).
        arm_angle: psi per pose reached [rad], shape (n,).
        gc: GC signs per pose reached, shape (n, 3).
        complete: Whether every pose was reached.
        stop: Where and why the walk stopped (None when complete).
        steps: ``|q_k - q_{k-1}|`` per pose reached [rad], shape (n, 7), each within the bound.
        switches: (pose index, GC before, GC after) wherever the GC label changes.
        cost: The path's cost over the poses reached.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> poses = armangle.fk(arm, q + np.linspace(0, 0.3, 7)[:, None])
        >>> res = armangle.track(arm, poses, q, max_step=0.2)
        >>> print(type(res).__name__, res.stop, np.abs(armangle.fk(arm, res.q) - poses).max() < 1e-9)
        TrackResult None True
    """

    q: NDArray[np.float64]
    arm_angle: NDArray[np.float64]
    gc: NDArray[np.int64]
    complete: bool
    stop: PathBreak | None
    steps: NDArray[np.float64]
    switches: tuple[tuple[int, GC, GC], ...]
    cost: float

    @property
    def max_joint_step(self) -> float:
        """Largest joint change of any step, from ``q_start`` on [rad]."""
        return float(self.steps.max(initial=0.0))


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



def _f(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.ascontiguousarray(a, dtype=float)


def track(
    robot: SRSArm | SpaceRobot,
    poses: ArrayLike,
    q_start: ArrayLike,
    *,
    cost: str | PathCost | Callable[[NDArray[np.float64], NDArray[np.float64]], object] = "nearest",
    max_step: float | ArrayLike = MAX_STEP,
    lookahead: int = 0,
    limits: JointLimits | None = None,
) -> TrackResult:
    """Follow ``poses`` from ``q_start`` one step at a time, each joint's change at most
    ``max_step``, through any GC the bound admits (module docstring).

    Args:
        robot: The arm, or a SpaceRobot (needed for ``cost="disturbance"``).
        poses: Tool poses in the arm's world frame, shape (N, 4, 4) (translations [m]).
        q_start: Current joints [rad], shape (7,); the first step goes from here to ``poses[0]``.
        cost: "nearest" (= "length"), "joint_limits", "disturbance" (a registered objective's
            name), a PathCost or a callable
            (:mod:`armangle.paths.costs`).
        max_step: Bound on each joint's change between consecutive poses [rad]: one for all
            joints, or 7. A joint whose range exceeds 2 pi takes the representative nearer.
        lookahead: Plan each step over this many poses ahead (0: greedy).
        limits: Joint limits (default the arm's).

    Returns:
        A :class:`TrackResult`; where the walk cannot continue, ``stop`` says where, why,
        and what bound would let it continue.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> poses = armangle.fk(arm, q + np.linspace(0, 0.3, 7)[:, None])
        >>> res = armangle.track(arm, poses, q, max_step=0.2)
        >>> print(res.complete, res.q.shape)
        True (7, 7)
    """
    p, q0, step = check_path(poses, q_start, max_step)
    if not isinstance(lookahead, (int, np.integer)) or isinstance(lookahead, bool) or lookahead < 0:
        raise InvalidArgumentError("lookahead", lookahead, "a non-negative integer number of poses")
    arm = robot.arm if isinstance(robot, SpaceRobot) else robot
    pc = path_cost("length" if cost == "nearest" else cost, robot)
    lim = limits or arm.joint_limits
    compiled = isinstance(pc, LengthCost) and not lookahead
    band = None if compiled else feasible_band(arm, p, lim)  # the stops' diagnosis reads it
    stack = pose_stack(p)
    q_all, psi_all, g_all = np.empty((len(p), 7)), np.empty(len(p)), np.empty(len(p), dtype=np.int64)
    stop: PathBreak | None = None
    q_prev, k = q0, 0
    while k < len(p):
        if compiled:  # as many poses as the compiled walk takes, then one step here
            k += _core.walk_nearest(stack[k:], _f(q_prev), step, _f(arm.joint_sign), _f(arm.joint_offset),
                                    _f(lim.lower), _f(lim.upper), arm_pack(arm), q_all[k:], psi_all[k:],
                                    g_all[k:])
            q_prev = q_all[k - 1] if k else q0
            if k == len(p):
                break
        if band is None:
            band = feasible_band(arm, p, lim)
        choice = None
        if band.feasible[k]:
            if lookahead:
                window = plan_path(robot, p[k:k + int(lookahead) + 1], q_prev, max_step=step, cost=pc,
                                   resolution=LOOKAHEAD_RESOLUTION, refine=0, limits=lim)
                if len(window.q):
                    choice = (window.q[0], float(window.arm_angle[0]), gc_index(tuple(window.gc[0].tolist())))
            if choice is None:
                choice = greedy_step(arm, band, k, q_prev, step, lim, pc)
        if choice is None:
            stop = path_break(arm, band, k, q_prev, step, lim, np.ndim(max_step) == 0)
            break
        q_prev = q_all[k] = choice[0]
        psi_all[k], g_all[k] = choice[1], choice[2]
        k += 1
    q, psis, gcs = q_all[:k], psi_all[:k], g_all[:k]
    done = finish_path(arm, p, q0, q, gcs, step, lim, pc)
    return TrackResult(q, psis, done.gc, stop is None, stop, done.steps, done.switches, done.cost)
