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

From a singular start (theta_2 or theta_6 at 0 or pi, the arm angle undefined) the walk
tries its ordinary steps over the first :data:`START_WINDOW` poses; where they stall within
them, it first moves along the start pose's self-motion (:mod:`armangle.paths.start`): the
motion and those poses are :func:`~armangle.paths.plan.plan_path`'s over that window, and the walk
continues from there. ``start_motion`` returns the motion (the start alone otherwise).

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
from armangle.collision.band import collision_free_band, first_colliding_step
from armangle.collision.scene import CollisionScene
from armangle.exceptions import InvalidArgumentError, ShapeError
from armangle.objectives import path_cost
from armangle.paths.band import feasible_band
from armangle.paths.costs import LengthCost, PathCost
from armangle.paths.local import greedy_step, walk
from armangle.paths.plan import PathBreak, check_path, finish_path, joint_path, path_break, plan_path
from armangle.paths.start import singular_sides
from armangle.robots import JointLimits, SpaceRobot, SRSArm

__all__ = [
    "LOOKAHEAD_RESOLUTION", "MAX_STEP", "START_WINDOW", "TrackBreak", "TrackResult", "interpolate_poses",
    "track",
]

#: Default bound on any joint's change between consecutive poses [rad].
MAX_STEP = 0.1
#: psi spacing of the lookahead's plans [rad]: only their first step is taken, and the exact
#: continuation (``armangle.paths.plan``) fills in where the coarser states break.
LOOKAHEAD_RESOLUTION = np.radians(2.0)
#: Poses planned together with a singular start's self-motion: enough to pass the
#: near-singular poses that follow a singular start (the branch is chosen by them).
START_WINDOW = 4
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
        cost: The path's cost over the poses reached (the start motion's included).
        start_motion: The joints [rad] from ``q_start`` to where the first step leaves, the
            tool at the start pose (:attr:`armangle.PathPlan.start_motion`), shape (m, 7).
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
    start_motion: NDArray[np.float64] | None = None

    @property
    def max_joint_step(self) -> float:
        """Largest joint change of any step, from ``q_start`` on [rad]."""
        return float(self.steps.max(initial=0.0))

    @property
    def joint_path(self) -> NDArray[np.float64]:
        """The whole joint path [rad]: ``start_motion`` then ``q``, shape (m + n, 7)."""
        return joint_path(self.start_motion, self.q)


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
    singularity_margin: ArrayLike | None = None,
    collision: CollisionScene | None = None,
    clearance: float = 0.0,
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
        singularity_margin: Keep theta_2, theta_4 and theta_6 this far [rad] from 0 and +-pi
            at every pose (:func:`armangle.feasible_arm_angles`); None: no margin.
        collision: A collision scene: every state is in the certified collision-free sets
            (every checked pair farther apart than ``clearance`` [m]) and each step's straight
            joint segment is certified free; the first that is not stops the walk
            ("collision"), as :func:`~armangle.paths.plan.plan_path`.
        clearance: The least distance of every checked pair [m].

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
    margin = None if singularity_margin is None else np.asarray(singularity_margin, dtype=float)
    compiled = isinstance(pc, LengthCost) and not lookahead and margin is None and collision is None
    band = None if compiled else feasible_band(arm, p, lim, margin)  # the stops' diagnosis reads it
    if band is not None and collision is not None:
        band = collision_free_band(arm, band, collision, clearance, limits=lim)
    stack = pose_stack(p)
    q_all, psi_all, g_all = np.empty((len(p), 7)), np.empty(len(p)), np.empty(len(p), dtype=np.int64)
    stop: PathBreak | None = None
    q_prev, k, motion, lead = q0, 0, q0[None], 0.0
    stalls = False
    if any(singular_sides(arm, q0)):  # do the ordinary steps stall on the first poses?
        band = band if band is not None else feasible_band(arm, p, lim, margin)
        stalls = walk(arm, band, q0, step, lim, pc, margin, min(len(p), START_WINDOW)) is None
    if stalls:  # the self-motion and the first poses, planned together
        window = plan_path(robot, p[:START_WINDOW], q0, max_step=step, cost=pc, refine=0, limits=lim,
                           singularity_margin=margin, collision=collision, clearance=clearance)
        motion, k = window.start_motion if window.start_motion is not None else q0[None], len(window.q)
        lead = float(pc.total(motion[:-1], motion[1:]).sum())
        q_all[:k], psi_all[:k] = window.q, window.arm_angle
        g_all[:k] = [gc_index(tuple(int(v) for v in g)) for g in window.gc]
        q_prev = q_all[k - 1] if k else motion[-1]
        stop = window.stop if window.stop is not None and k < min(len(p), START_WINDOW) else None
    while k < len(p) and stop is None:
        if compiled:  # as many poses as the compiled walk takes, then one step here
            k += _core.walk_nearest(stack[k:], _f(q_prev), step, _f(arm.joint_sign), _f(arm.joint_offset),
                                    _f(lim.lower), _f(lim.upper), arm_pack(arm), q_all[k:], psi_all[k:],
                                    g_all[k:])
            q_prev = q_all[k - 1] if k else motion[-1]
            if k == len(p):
                break
        if band is None:
            band = feasible_band(arm, p, lim, margin)
        choice = None
        if band.feasible[k]:
            if lookahead:
                window = plan_path(robot, p[k:k + int(lookahead) + 1], q_prev, max_step=step, cost=pc,
                                   resolution=LOOKAHEAD_RESOLUTION, refine=0, limits=lim,
                                   singularity_margin=margin, collision=collision, clearance=clearance)
                if len(window.q):
                    choice = (window.q[0], float(window.arm_angle[0]), gc_index(tuple(window.gc[0].tolist())))
            if choice is None:
                choice = greedy_step(arm, band, k, q_prev, step, lim, pc, margin)
        if choice is None:
            stop = path_break(arm, band, k, q_prev, step, lim, np.ndim(max_step) == 0, margin)
            break
        q_prev = q_all[k] = choice[0]
        psi_all[k], g_all[k] = choice[1], choice[2]
        k += 1
    hit = None if collision is None else first_colliding_step(arm, motion[-1], q_all[:k], collision,
                                                               clearance)
    if hit is not None:
        k, stop = hit[0], PathBreak(hit[0], "collision", (), (), hit[1], np.inf, 0)
    q, psis, gcs = q_all[:k], psi_all[:k], g_all[:k]
    done = finish_path(arm, p, motion[-1], q, gcs, step, lim, pc, margin)
    return TrackResult(q, psis, done.gc, stop is None, stop, done.steps, done.switches, done.cost + lead,
                       motion)
