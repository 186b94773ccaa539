r"""The closed-form joint-limit-avoiding arm angle (DESIGN.md section 3, the paper's
eqs. 3.5-3.7).

With the mid-range joints' shoulder and wrist rotations :math:`R_s^d, R_w^d`,
:math:`\mathrm{tr}(R_s(\psi) R_s^{dT}) = a_s \sin\psi + b_s \cos\psi + c_s` (Eqn. 3.5)
and the same for the wrist; their mean is :math:`a \sin\psi + b \cos\psi + c` with
:math:`a = (a_s + a_w)/2` etc. (Eqn. 3.7). It is at most 3, reached when both are at
mid-range, and largest over psi at :math:`\psi^* = \mathrm{atan2}(a, b)` (the
half-angle form 3.6 has the same maximizer).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .arm_plane import ArmPlane, arm_plane
from .configurations import GC, GC4_INDEX, gc_index
from .exceptions import EmptyFeasibleSetError
from .feasible import FeasibleBatch, feasible_arm_angles, feasible_from_plane
from .intervals import TWO_PI
from .kinematics import dh_rotations
from .robots import SRSArm

__all__ = [
    "limit_avoidance_coefficients",
    "limit_avoidance_from_plane",
    "limit_avoiding_arm_angle",
    "limit_avoiding_arm_angles",
    "nearest_in",
]


def limit_avoidance_from_plane(arm: SRSArm, plane: ArmPlane) -> NDArray[np.float64]:
    """:func:`limit_avoidance_coefficients` from a computed arm plane: (a, b, c) per
    pose and GC, shape (..., 8, 3)."""
    r = dh_rotations(arm.dh_from_joints(arm.mid_range), range(7))
    rs_d, rw_d = r[0] @ r[1] @ r[2], r[4] @ r[5] @ r[6]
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


def limit_avoiding_arm_angles(
    arm: SRSArm, pose: ArrayLike, feasible: FeasibleBatch | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Closed-form joint-limit-avoiding arm angle of every pose and GC:
    :math:`\psi^*` of :func:`limit_avoidance_coefficients`, and, when it is not feasible,
    the nearest feasible arm angle (along the circle).

    Args:
        arm: The arm.
        pose: Tool poses in the arm's world frame, shape (..., 4, 4) (translation [m]).
        feasible: The poses' feasible sets, if already computed.

    Returns:
        (psi_star, psi_feasible), each of shape (..., 8) [rad]; psi_feasible is NaN
        where the GC has no feasible arm angle.
    """
    plane = arm_plane(arm, np.asarray(pose, dtype=float))
    if feasible is None:
        feasible = feasible_from_plane(arm, plane)
    coef = limit_avoidance_from_plane(arm, plane)
    psi_star = np.arctan2(coef[..., 0], coef[..., 1])
    psi_feas = nearest_in(feasible.intervals, psi_star)
    psi_feas = np.where(feasible.count > 0, psi_feas, np.nan)
    return psi_star, psi_feas


def limit_avoiding_arm_angle(arm: SRSArm, pose: ArrayLike, gc: GC = (1, 1, 1)) -> float:
    """The limit-avoiding arm angle of one pose and GC [rad], moved to the nearest
    feasible psi when needed (see :func:`limit_avoiding_arm_angles`).

    Raises:
        EmptyFeasibleSetError: The GC has no feasible arm angle (names the joints).
    """
    fs = feasible_arm_angles(arm, pose, gc)
    if fs.is_empty:
        raise EmptyFeasibleSetError([gc], [fs.blocking_joints()])
    a, b, _ = limit_avoidance_coefficients(arm, pose)[gc_index(gc)]
    return fs.nearest(float(np.arctan2(a, b)))
