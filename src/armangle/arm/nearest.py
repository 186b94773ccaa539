"""The in-limit IK solution nearest a seed, over every GC and every feasible arm angle: the
call a sampling-based planner makes most (:func:`ik_nearest`)."""

from __future__ import annotations

import math
from typing import NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._validation import check_joints, check_pose, raise_for_pose
from armangle.arm.configurations import GC_SIGNS
from armangle.arm.feasible import feasible_arm_angles_all, limits_pack
from armangle.arm.kinematics import in_threads, joint_args
from armangle.arm.plane import arm_plane, pose_stack
from armangle.arm.window import WINDOW_BIT, window_poses
from armangle.arm.window_nearest import window_nearest
from armangle.exceptions import (
    EmptyFeasibleSetError,
    IKStatus,
    InvalidArgumentError,
    ShapeError,
    UnreachablePoseError,
)
from armangle.robots import JointLimits, SRSArm

__all__ = ["NearestSolution", "ik_nearest"]


class NearestSolution(NamedTuple):
    """The nearest in-limit solutions of a batch of poses.

    Attributes:
        q: Joints [rad], shape (..., 7); NaN where none was found.
        gc: Their GC as signs (GC2, GC4, GC6), shape (..., 3); 0 where none.
        arm_angle: Their arm angle [rad], shape (...); NaN where none.
        distance: Euclidean joint distance from the seed [rad], shape (...); inf where none.
        found: Whether a solution within the limits (and ``max_distance``) exists, (...).
        status: :class:`~armangle.exceptions.IKStatus` of each pose, shape (...).
        gap: A proven bound [rad] of ``distance`` minus the least distance of any in-limit
            solution, shape (...) (at most the ``gap`` asked; 0 for a seed that is its own
            answer; inf where none was found).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> near = armangle.ik_nearest(arm, pose, q)
        >>> print(np.abs(near.q - q).max() < 1e-9, float(near.gap) <= 1e-9)
        True True
    """

    q: NDArray[np.float64]
    gc: NDArray[np.int64]
    arm_angle: NDArray[np.float64]
    distance: NDArray[np.float64]
    found: NDArray[np.bool_]
    status: NDArray[np.int8]
    gap: NDArray[np.float64]


#: The default ``gap`` of :func:`ik_nearest` [rad].
DEFAULT_GAP = float(_core.CERTIFIED_GAP)


def _gap(gap: float) -> float:
    try:
        g = float(gap)
    except (TypeError, ValueError):
        raise InvalidArgumentError("gap", gap, "a positive number [rad]") from None
    if not g > 0.0 or math.isinf(g):
        raise InvalidArgumentError("gap", gap, "a positive number [rad]")
    return g


def _max_distance(max_distance: ArrayLike | None) -> tuple[float, NDArray[np.float64] | None]:
    """(bound of the squared Euclidean distance, per-joint bounds or None)."""
    if max_distance is None:
        return np.inf, None
    raw = np.asarray(max_distance)
    expected = "one positive number [rad] (Euclidean) or 7 (per joint)"
    if raw.dtype.kind not in "biuf" or raw.shape not in ((), (7,)):
        raise InvalidArgumentError("max_distance", max_distance, expected)
    m = raw.astype(float)
    if not (m > 0).all() or np.isnan(m).any():
        raise InvalidArgumentError("max_distance", max_distance, expected)
    if m.ndim == 0:
        return float(m) ** 2, None
    return float(np.sum(m ** 2)), m


def ik_nearest(arm: SRSArm, pose: ArrayLike, q_seed: ArrayLike, max_distance: ArrayLike | None = None,
               limits: JointLimits | None = None, gap: float = DEFAULT_GAP) -> NearestSolution:
    """The in-limit solution of each pose nearest its seed, over all 8 GCs and every arm
    angle of their exact feasible sets, certified: its ``gap`` field bounds (returned
    distance - global minimum), at most ``gap`` [rad].

    Distance is the Euclidean norm of ``q - q_seed`` [rad]; a joint whose range exceeds 2 pi
    counts its representative nearest the seed. The minimum is found by branch and bound
    over arcs of arm angle of every GC's exact set (cut at its singular points, which are
    evaluated with the split of theta_1 +- theta_3 nearest the seed, as are isolated
    members): an arc is dropped only by a proven lower bound of the squared distance over
    it, from each joint's exact range over the arc (closed forms of the joints' stationary
    points), the sum or difference of theta_1, theta_3 (theta_5, theta_7) near a singular
    point, and a first-order (mean-value) bound of the distance's derivative; the bounds
    are widened for round-off as cpp/certified.hpp states. Joints land on their limits,
    never past them. One compiled call per batch (threads above 1,000).

    A seed within the limits that reaches its pose to :data:`~armangle.kernels.seeds.SEED_TOL`
    is its own nearest solution, at distance 0 (gap 0), with its own arm angle and GC (the
    search would find a solution within the gap of it; near theta_2 = 0 the pose fixes
    theta_1 and theta_3 only to ~1e-16 / ``|sin theta_2|`` rad, so the seed itself is the
    better answer).

    Args:
        arm: The arm.
        pose: Tool poses in the arm's world frame, shape (..., 4, 4) (translation [m]).
        q_seed: Seeds [rad], shape (..., 7), broadcasting against the poses.
        max_distance: Accept only solutions this close [rad]: one number (Euclidean) or 7
            (per joint; the nearest solution must satisfy each). None: any.
        limits: Joint limits (default the arm's).
        gap: The bound asked of (distance - global minimum) [rad]; larger is faster.

    Returns:
        A :class:`NearestSolution`; for one pose (4, 4) its fields are 0-d or (7,).

    Raises:
        EmptyFeasibleSetError: One pose with no in-limit solution (names the blocking joints
            per GC), or none within ``max_distance`` (says how far the nearest is).
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError: One pose IK cannot
            take; a batch reports these in ``status``.
        ShapeError, InvalidArgumentError: Shapes, ``max_distance`` or ``gap``.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> near = armangle.ik_nearest(arm, pose, q + 0.05)
        >>> print(armangle.gc_label(near.gc), f'{float(near.distance):.6f}', bool(near.found))
        (+,+,-) 0.130110 True
    """
    if limits is None and max_distance is None and _one_pose_and_seed(pose, q_seed):
        fast = _one(arm, cast("NDArray[np.float64]", pose), cast("NDArray[np.float64]", q_seed),
                    gap if gap == DEFAULT_GAP else _gap(gap))
        if fast is not None:
            return fast
    gap = _gap(gap)
    pose_arr = check_pose(pose)
    seed = check_joints(q_seed, "q_seed")
    try:
        batch = np.broadcast_shapes(pose_arr.shape[:-2], seed.shape[:-1])
    except ValueError:
        raise ShapeError("q_seed", seed.shape,
                         f"(..., 7) broadcasting against the poses {pose_arr.shape[:-2]}") from None
    max_d2, per_joint = _max_distance(max_distance)
    poses = pose_stack(np.broadcast_to(pose_arr, batch + (4, 4)))
    seeds = np.ascontiguousarray(np.broadcast_to(seed, batch + (7,)).reshape(-1, 7))
    n = len(poses)
    q = np.empty((n, 7))
    gc = np.empty(n, dtype=np.int64)
    psi, d2, gaps = np.empty(n), np.empty(n), np.empty(n)
    status = np.empty(n, dtype=np.int8)
    pack = _pack(arm, limits)
    def run(a: int, b: int) -> None:
        _core.nearest_certified(poses, seeds, pack, max_d2, gap, q, gc, psi, d2, gaps, status, a, b)

    in_threads(n, run, 500)
    for i in window_poses(arm, poses):  # the elbow window's poses: armangle.arm.window
        q[i], gc[i], psi[i], d2[i], gaps[i] = window_nearest(arm, poses[i], seeds[i], pack, max_d2, gap,
                                                             limits_pack(arm, limits),
                                                             tuple(joint_args(arm, limits)))[:5]
    found = gc >= 0
    if per_joint is not None:
        found &= (np.abs(q - seeds) <= per_joint).all(axis=-1)
    signs = np.where(found[:, None], GC_SIGNS[np.maximum(gc, 0)], 0)
    out = NearestSolution(np.where(found[:, None], q, np.nan).reshape(batch + (7,)),
                          signs.reshape(batch + (3,)), np.where(found, psi, np.nan).reshape(batch),
                          np.where(found, np.sqrt(d2), np.inf).reshape(batch), found.reshape(batch),
                          status.reshape(batch), np.where(found, gaps, np.inf).reshape(batch))
    if pose_arr.ndim == 2 and seed.ndim == 1 and not found[0]:
        _raise_none(arm, pose_arr, seed, limits, int(status[0]), max_distance)
    return out


_OK = np.array(IKStatus.OK, dtype=np.int8)
_OK.setflags(write=False)
_FOUND = np.array(True)
_FOUND.setflags(write=False)
#: Each GC's signs as a read-only array (the fast path's ``gc`` field).
_SIGNS = [np.array(g) for g in GC_SIGNS]
for _s in _SIGNS:
    _s.setflags(write=False)


def _one_pose_and_seed(pose: object, seed: object) -> bool:
    """One float64 (4, 4) pose and one float64 (7,) seed: the one-call fast path."""
    return (type(pose) is np.ndarray and pose.shape == (4, 4) and pose.dtype == np.float64
            and type(seed) is np.ndarray and seed.shape == (7,) and seed.dtype == np.float64)


#: The arm's instance-dict entry holding its nearest-solution pack (its own limits; arms are
#: immutable), as armangle.arm.kinematics caches the IK pack.
_NEAREST_PACK = "_armangle_nearest_pack"
_new_solution = tuple.__new__
_certified_one = _core.nearest_certified_one


def _one(arm: SRSArm, pose: NDArray[np.float64], seed: NDArray[np.float64],
         gap: float) -> NearestSolution | None:
    """ik_nearest of one pose and seed under the arm's limits in one compiled call (the
    batch path's arithmetic); None when nothing was found or the seed is not finite (the
    caller's general path then raises the right error)."""
    pack = arm.__dict__.get(_NEAREST_PACK)
    if pack is None:
        pack = arm.__dict__[_NEAREST_PACK] = _pack(arm)
    q, gc, psi, d2, g, st, _, _ = _certified_one(pose, seed, pack, math.inf, gap)
    if st == WINDOW_BIT:  # the elbow window: the nearest over its bends (armangle.arm.window)
        q, gc, psi, d2, g, st, _, _ = window_nearest(arm, pose, seed, pack, math.inf, gap,
                                                     limits_pack(arm), tuple(joint_args(arm)))
    if gc < 0:
        return None
    return _new_solution(NearestSolution, (q, _SIGNS[gc], np.array(psi), np.array(math.sqrt(d2)), _FOUND, _OK,
                                           np.array(g)))


def _pack(arm: SRSArm, limits: JointLimits | None = None) -> NDArray[np.float64]:
    """The arm's constants and limits packed for the native nearest-solution kernels."""
    return limits_pack(arm, limits, full=True)


def _raise_none(arm: SRSArm, pose: NDArray[np.float64], seed: NDArray[np.float64], limits: JointLimits | None,
                status: int, max_distance: ArrayLike | None) -> None:
    raise_for_pose(pose)
    if status != IKStatus.OK:
        raise UnreachablePoseError(float(arm_plane(arm, pose).distance), arm.reach)
    sets = feasible_arm_angles_all(arm, pose, limits)
    if any(not s.is_empty for s in sets.values()):
        nearest = ik_nearest(arm, pose, seed, None, limits)
        detail = (f"no in-limit solution within max_distance {np.asarray(max_distance).tolist()} rad; "
                  f"the nearest, GC {tuple(nearest.gc.tolist())}, is {float(nearest.distance):.6g} rad away")
        raise EmptyFeasibleSetError(list(sets), [()] * 8, detail)
    raise EmptyFeasibleSetError(list(sets), [s.blocking_joints() for s in sets.values()])
