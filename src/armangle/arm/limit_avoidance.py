r"""The closed-form joint-limit-avoiding arm angle (docs/space-robot.md, the paper's
eqs. 3.5-3.7).

With the mid-range joints' shoulder and wrist rotations :math:`R_s^d, R_w^d`,
:math:`\mathrm{tr}(R_s(\psi) R_s^{dT}) = a_s \sin\psi + b_s \cos\psi + c_s` (Eqn. 3.5)
and the same for the wrist; their mean is :math:`a \sin\psi + b \cos\psi + c` with
:math:`a = (a_s + a_w)/2` etc. (Eqn. 3.7). It is at most 3, reached when both are at
mid-range, and largest over psi at :math:`\psi^* = \mathrm{atan2}(a, b)` (the
half-angle form 3.6 has the same maximizer).
"""

from __future__ import annotations

import weakref

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._deprecation import deprecated_alias
from armangle._parallel import check_threads
from armangle._validation import check_pose, raise_for_pose
from armangle.arm.configurations import GC, GC4_INDEX, gc_index
from armangle.arm.feasible import FeasibleBatch, feasible_arm_angles, limits_pack
from armangle.arm.intervals import TWO_PI
from armangle.arm.kinematics import dh_rotations
from armangle.arm.plane import ArmPlane, arm_plane, pose_stack
from armangle.exceptions import EmptyFeasibleSetError, IKStatus, UnreachablePoseError
from armangle.robots import JointLimits, SRSArm

__all__ = [
    "avoidance_pack",
    "limit_avoidance_coefficients",
    "limit_avoidance_from_plane",
    "limit_avoiding_arm_angle",
    "limit_avoiding_arm_angle_batch",
    "limit_avoiding_arm_angles",
    "mid_rotations",
    "nearest_in",
]

_PACKS: weakref.WeakKeyDictionary[SRSArm, NDArray[np.float64]] = weakref.WeakKeyDictionary()
_ALL = np.full(1, -1, dtype=np.int64)


def mid_rotations(arm: SRSArm) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The shoulder's and wrist's rotations at mid-range joints, R_s^d and R_w^d, (3, 3) each."""
    r = dh_rotations(arm.dh_from_joints(arm.mid_range), range(7))
    return r[0] @ r[1] @ r[2], r[4] @ r[5] @ r[6]


def avoidance_pack(arm: SRSArm, limits: JointLimits | None = None) -> NDArray[np.float64]:
    """The arm's plane constants, the limits (default the arm's, then cached per arm) and the
    mid-range rotations packed for the native avoidance kernels (``armangle._core``)."""
    pack = _PACKS.get(arm) if limits is None else None
    if pack is None:
        rs_d, rw_d = mid_rotations(arm)
        base = limits_pack(arm, limits)
        pack = np.concatenate([base, rs_d.ravel(), rw_d.ravel()])
        if limits is None:
            _PACKS[arm] = pack
    return pack


def limit_avoidance_from_plane(arm: SRSArm, plane: ArmPlane) -> NDArray[np.float64]:
    """:func:`limit_avoidance_coefficients` from a computed arm plane: (a, b, c) per
    pose and GC, shape (..., 8, 3)."""
    rs_d, rw_d = mid_rotations(arm)
    # trace(X Y^T) = sum(X * Y); shoulder/wrist arrays (..., 2[GC4], 3[ABC], 3, 3).
    t = 0.5 * ((plane.shoulder * rs_d).sum(axis=(-1, -2)) + (plane.wrist * rw_d).sum(axis=(-1, -2)))
    return t[..., GC4_INDEX, :]


def limit_avoidance_coefficients(arm: SRSArm, pose: ArrayLike) -> NDArray[np.float64]:
    """The mean of the shoulder's and wrist's trace objectives as a sinusoid in psi
    (module docstring), for poses of shape (..., 4, 4).

    Returns:
        (a, b, c) per pose and GC, shape (..., 8, 3).
    """
    return limit_avoidance_from_plane(arm, arm_plane(arm, np.asarray(pose, dtype=float)))


def nearest_in(intervals: NDArray[np.float64], psi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Nearest member (circular distance) of NaN-padded intervals (..., K, 2) to psi
    (...) [rad]; NaN where the intervals are all empty."""
    p = psi[..., None]
    inside = ((p >= intervals[..., 0]) & (p <= intervals[..., 1])).any(axis=-1)
    ends = intervals.reshape(intervals.shape[:-2] + (-1,))
    dist = np.abs(np.mod(ends - p + np.pi, TWO_PI) - np.pi)
    dist = np.where(np.isnan(dist), np.inf, dist)
    k = np.argmin(dist, axis=-1)
    best = np.take_along_axis(ends, k[..., None], -1)[..., 0]
    return np.where(inside, psi, best)


def limit_avoiding_arm_angle_batch(
    arm: SRSArm, pose: ArrayLike, feasible: FeasibleBatch | None = None, threads: int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Closed-form joint-limit-avoiding arm angle of every pose and GC:
    :math:`\psi^*` of :func:`limit_avoidance_coefficients`, and, when it is not feasible,
    the nearest feasible arm angle (along the circle, -pi and pi identified).

    Without ``feasible`` the plane, the sets and the choice are one compiled loop over the
    poses (``armangle._core.avoiding_range``), the arithmetic of
    :func:`limit_avoiding_arm_angle`, so that a batch equals its poses one by one, split
    over ``threads`` threads (the same result, bit for bit, for any count).

    Args:
        arm: The arm.
        pose: Tool poses in the arm's world frame, shape (..., 4, 4) (translation [m]).
        feasible: The poses' feasible sets, if already computed (under other limits, say).
        threads: Threads of the native loop (None or 0: :data:`~armangle._parallel.THREADS`);
            unused with ``feasible``, which leaves only numpy work.

    Returns:
        (psi_star, psi_feasible), each of shape (..., 8) [rad]; psi_feasible is NaN
        where the GC has no feasible arm angle, both are NaN for a pose IK cannot take.

    Raises:
        InvalidArgumentError: ``threads`` not None or a whole number >= 0.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> star, feasible = armangle.limit_avoiding_arm_angle_batch(arm, np.stack([pose, pose]))
        >>> print(star.shape, f'{np.degrees(feasible[0, 0]):.4f}')
        (2, 8) -19.3742
    """
    nt = check_threads(threads)
    if feasible is not None:
        plane = arm_plane(arm, np.asarray(pose, dtype=float))
        coef = limit_avoidance_from_plane(arm, plane)
        psi_star = np.arctan2(coef[..., 0], coef[..., 1])
        psi_feas = nearest_in(feasible.intervals, psi_star)
        return psi_star, np.where(feasible.count > 0, psi_feas, np.nan)
    poses = check_pose(pose)
    stack = np.ascontiguousarray(pose_stack(poses))
    n = len(stack)
    psi_star, psi_feas = np.empty((n, 8)), np.empty((n, 8))
    status = np.empty(n, dtype=np.int64)
    _core.avoiding_range(stack, avoidance_pack(arm), np.broadcast_to(_ALL, (n,)), psi_star, psi_feas, status,
                         nt)
    bad = status != IKStatus.OK
    psi_star[bad] = psi_feas[bad] = np.nan
    shape = poses.shape[:-2] + (8,)
    return psi_star.reshape(shape), psi_feas.reshape(shape)


def limit_avoiding_arm_angle(arm: SRSArm, pose: ArrayLike, gc: GC | str = (1, 1, 1)) -> float:
    """The limit-avoiding arm angle of one pose and GC [rad], moved to the nearest
    feasible psi when needed (see :func:`limit_avoiding_arm_angle_batch`): one compiled call
    for a float64 (4, 4) pose.

    Raises:
        EmptyFeasibleSetError: The GC has no feasible arm angle (names the joints).
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError, ShapeError: A
            pose IK cannot take, or not one (4, 4) pose.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> psi = armangle.limit_avoiding_arm_angle(arm, pose, (1, 1, 1))
        >>> print(f'{np.degrees(psi):.4f}')
        -19.3742
        >>> print(psi in armangle.feasible_arm_angles(arm, pose, (1, 1, 1)))
        True
    """
    k = gc_index(gc)
    if not (type(pose) is np.ndarray and pose.shape == (4, 4) and pose.dtype == np.float64):
        pose = check_pose(pose)
        if pose.shape != (4, 4):
            return float(feasible_arm_angles(arm, pose, gc).nearest(0.0))  # raises the ShapeError
    status, psi = _core.avoiding_one(pose, avoidance_pack(arm), k)
    if status != 0:
        raise_for_pose(check_pose(pose))
        raise UnreachablePoseError(float(arm_plane(arm, pose).distance), arm.reach)
    if psi != psi:  # NaN: the GC's set is empty
        fs = feasible_arm_angles(arm, pose, gc)
        raise EmptyFeasibleSetError([fs.gc], [fs.blocking_joints()])
    return psi


#: The 0.2 name of :func:`limit_avoiding_arm_angle_batch`.
limit_avoiding_arm_angles = deprecated_alias(limit_avoiding_arm_angle_batch, "limit_avoiding_arm_angles",
                                             "limit_avoiding_arm_angle_batch")
