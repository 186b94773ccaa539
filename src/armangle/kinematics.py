r"""Forward kinematics and the closed-form inverse kinematics of the SRS arm at given
arm angles, for any global configuration (DESIGN.md sections 1-2).

IK evaluates the coefficients of :mod:`armangle.arm_plane` at psi and turns them into
joints with :func:`armangle.arm_plane.joint_angles`; the exact feasible sets
(:mod:`armangle.feasible`) evaluate the same coefficients, so the two cannot disagree.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .arm_plane import ArmPlane, arm_plane, joint_angles, joint_coefficients, plane_args
from .configurations import COS_SIGN, GC4_INDEX, gc_index
from .dh import DH_COS_ALPHA, DH_SIN_ALPHA, dh_rotation
from .exceptions import STATUS_REASONS, IKStatus, ShapeError, UnreachablePoseError
from .kernels.plane import dh_frames as _dh_frames_kernel
from .kernels.plane import fk as _fk_kernel
from .robots import JointLimits, SRSArm
from .validation import check_arm_angle, check_joints, check_pose, raise_for_pose

__all__ = [
    "LIMIT_TOL",
    "NEAR_SINGULAR",
    "SINGULAR_TOL",
    "IKSolutions",
    "arm_angle_batch",
    "arm_angles_from_joints",
    "dh_frames",
    "dh_rotations",
    "fk",
    "ik",
    "ik_all",
    "ik_from_plane",
]

#: Below this ``|(N, D)|`` a tan-type joint is taken as undefined (algorithmic singularity).
SINGULAR_TOL = 1e-12
#: Within this of 0 or pi [rad], theta_2 and theta_6 (and the joints around them) are
#: recomputed by the well-conditioned forms of :func:`ik_from_plane`: acos(cos b) errs by
#: ~sqrt(eps) / abs(b) relative there, 1e-6 rad at b = 1e-2, and the separate atan2s of
#: theta_1 and theta_3 by ~eps / abs(sin b).
NEAR_SINGULAR = 1e-2
#: Tolerance of the limit check on returned joints [rad]: a joint computed exactly at
#: a limit (an interval endpoint) lands within a few ulps of it.
LIMIT_TOL = 1e-10


class IKSolutions(NamedTuple):
    """Joint solutions with their validity.

    Attributes:
        q: Joint vectors in the arm's coordinates [rad], shape (..., 7) or (..., 8, 7);
            NaN where not valid.
        valid: The pose was solvable (reachable, well formed), shape (...) or (..., 8).
        within_limits: Valid and every joint inside its limits.
        status: :class:`~armangle.exceptions.IKStatus` code per pose, shape (...)
            (broadcast over GCs).
    """

    q: NDArray[np.float64]
    valid: NDArray[np.bool_]
    within_limits: NDArray[np.bool_]
    status: NDArray[np.int8]

    def reasons(self) -> NDArray[np.str_]:
        """The status codes as text, same shape as ``status``."""
        return np.array(STATUS_REASONS)[self.status]


def dh_rotations(theta: NDArray[np.float64], joints: Sequence[int]) -> NDArray[np.float64]:
    """``Rz(theta_i) Rx(alpha_i)`` of the given 0-based joints, shape (..., k, 3, 3), for
    DH angles theta of shape (..., k) (numpy form of :func:`armangle.dh.dh_rotation`)."""
    idx = list(joints)
    rows = dh_rotation(np.cos(theta), np.sin(theta), DH_COS_ALPHA[idx], DH_SIN_ALPHA[idx])
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _theta_stack(arm: SRSArm, q: ArrayLike) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    q = check_joints(q)
    return np.ascontiguousarray(arm.dh_from_joints(q).reshape(-1, 7)), q.shape[:-1]


def dh_frames(arm: SRSArm, q: ArrayLike) -> NDArray[np.float64]:
    """Poses of DH frames 0..7 in DH frame 0 (the arm's DH chain), shape (..., 8, 4, 4)
    (translations [m]).

    Args:
        arm: The arm.
        q: Joint coordinates [rad], shape (..., 7).
    """
    theta, batch = _theta_stack(arm, q)
    return _dh_frames_kernel(theta, arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA).reshape(batch + (8, 4, 4))


def fk(arm: SRSArm, q: ArrayLike) -> NDArray[np.float64]:
    """Forward kinematics: ``dh0_transform @ T_07 @ tool_transform``.

    Args:
        arm: The arm.
        q: Joint coordinates [rad], shape (..., 7).

    Returns:
        Tool pose in the arm's world frame, shape (..., 4, 4) (translation [m]).
    """
    theta, batch = _theta_stack(arm, q)
    args = plane_args(arm)  # which of the two transforms are identities, cached per arm
    out = _fk_kernel(theta, arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA, np.ascontiguousarray(arm.dh0_transform),
                     np.ascontiguousarray(arm.tool_transform), args.use_dh0, args.use_tool)
    return out.reshape(batch + (4, 4))


def _values(coef: NDArray[np.float64], psi: NDArray[np.float64],
            batch: tuple[int, ...]) -> NDArray[np.float64]:
    """``a sin(psi) + b cos(psi) + c`` of coefficients (P..., G, 6, 2, 3) at psi (A...)
    as one (batched) matrix product [sin, cos, 1] @ coefficients: shape batch + (G, 6, 2)."""
    tail = coef.shape[-4:-1]
    n = int(np.prod(tail))
    sc1 = np.stack([np.sin(psi), np.cos(psi), np.ones_like(psi)], axis=-1)  # (A..., 3)
    ct = np.swapaxes(coef.reshape(coef.shape[:-4] + (n, 3)), -1, -2)  # (P..., 3, n)
    if ct.ndim == 2:
        out = sc1.reshape(-1, 3) @ ct
        return np.broadcast_to(out.reshape(psi.shape + tail), batch + tail)
    out = sc1[..., None, :] @ ct
    return np.broadcast_to(out.reshape(out.shape[:-2] + tail), batch + tail)


def _acos(x: ArrayLike) -> NDArray[np.float64]:
    return np.arccos(np.clip(x, -1.0, 1.0))


def _fix_singular(theta: NDArray[np.float64], rs: NDArray[np.float64], rw: NDArray[np.float64],
                  mask_s: NDArray[np.bool_], mask_w: NDArray[np.bool_]) -> None:
    """At an algorithmic singularity (sin theta_2 = 0 or sin theta_6 = 0) theta_1 and
    theta_3 (theta_5 and theta_7) are not separately defined: set theta_1 = 0
    (theta_5 = 0) and give the whole rotation to theta_3 (theta_7). In place."""
    for mask, rot, first in ((mask_s, rs, 0), (mask_w, rw, 4)):
        if not mask.any():
            continue
        th = theta[mask]
        pair = dh_rotations(np.stack([np.zeros(len(th)), th[:, first + 1]], -1), (first, first + 1))
        rest = np.swapaxes(pair[:, 0] @ pair[:, 1], -1, -2) @ rot[mask]
        th[:, first] = 0.0
        th[:, first + 2] = np.arctan2(rest[:, 1, 0], rest[:, 0, 0])
        theta[mask] = th


def _rotations_at(plane: ArmPlane, psi: NDArray[np.float64], gcs: list[int],
                  batch: tuple[int, ...]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """R_s(psi) and R_w(psi) per GC for psi of shape (A..., 1), each batch + (G, 3, 3)."""
    i4 = GC4_INDEX[gcs]
    sc = np.stack([np.sin(psi), np.cos(psi), np.ones_like(psi)], -1)[..., None, None]
    rs = (plane.shoulder[..., i4, :, :, :] * sc).sum(axis=-3)
    rw = (plane.wrist[..., i4, :, :, :] * sc).sum(axis=-3)
    shape = batch + (len(gcs), 3, 3)
    return np.broadcast_to(rs, shape), np.broadcast_to(rw, shape)


def arm_angle_batch(pose_batch: tuple[int, ...], psi_shape: tuple[int, ...]) -> tuple[int, ...]:
    """The batch shape of IK at arm angles of shape ``psi_shape`` for poses of batch shape
    ``pose_batch``: numpy broadcasting, where the arm angles may not have more axes than
    the pose batch (one pose excepted, which takes arm angles of any shape).

    So N poses take () (one psi for all), (N,) (one psi per pose) or, as poses (N, 1),
    (M,) for every pose at every arm angle; arm angles (N, 1) with N poses (N,) would
    silently make N x N solutions and are refused.

    Raises:
        ShapeError: The shapes do not broadcast, or the arm angles add axes.
    """
    expected = (f"a shape broadcasting against the pose batch {pose_batch} with at most {len(pose_batch)} "
                "axes (for every pose at every arm angle, give poses of shape (N, 1, 4, 4))")
    if pose_batch and len(psi_shape) > len(pose_batch):
        raise ShapeError("arm_angle", psi_shape, expected)
    try:
        return np.broadcast_shapes(pose_batch, psi_shape)
    except ValueError:
        raise ShapeError("arm_angle", psi_shape, expected) from None


def _sum_coefficients(plane: ArmPlane) -> NDArray[np.float64]:
    r"""Coefficients of the joint-angle sums theta_1 + theta_3 and theta_5 + theta_7 and of
    sin(theta_2), sin(theta_6) up to sign, per GC4: shape (..., 2, 4, 2, 3) (GC4; shoulder
    sum, wrist sum, shoulder sine, wrist sine; the two entries; a b c).

    ``R_s Rx(alpha_3)^T = Rz(theta_1) Ry(theta_2) Rz(theta_3)`` and
    ``R_w = Rz(theta_5) Ry(theta_6) Rz(theta_7)`` (the twists +-pi/2 make each a ZYZ
    product), and for ``M = Rz(a) Ry(b) Rz(c)``:
    :math:`M_{10} - M_{01} = (1 + \cos b) \sin(a + c)`,
    :math:`M_{00} + M_{11} = (1 + \cos b) \cos(a + c)`, so the sum is an atan2 of
    entries linear in (sin psi, cos psi, 1), well conditioned wherever cos b > -1; and
    :math:`|\sin b| = \mathrm{hypot}(M_{02}, M_{12})`, so b = atan2(|sin b|, cos b) keeps its
    full precision near 0 and pi, where acos(cos b) loses half the digits.
    """
    sh, wr = plane.shoulder, plane.wrist  # (..., 2, 3, 3, 3): GC4, (A, B, C), row, column
    # M = R_s Rx(-pi/2)^T = R_s Rx(pi/2): columns (R_s[:, 0], R_s[:, 2], -R_s[:, 1]).
    num_s = sh[..., 1, 0] - sh[..., 0, 2]
    den_s = sh[..., 0, 0] + sh[..., 1, 2]
    num_w = wr[..., 1, 0] - wr[..., 0, 1]
    den_w = wr[..., 0, 0] + wr[..., 1, 1]
    # M_02 and M_12 (= cos a sin b, sin a sin b): |sin b| is their hypot.
    sin_s = np.stack([sh[..., 0, 1], sh[..., 1, 1]], -2)
    sin_w = np.stack([wr[..., 0, 2], wr[..., 1, 2]], -2)
    return np.stack([np.stack([num_s, den_s], -2), np.stack([num_w, den_w], -2), sin_s, sin_w], -3)


def ik_from_plane(arm: SRSArm, plane: ArmPlane, arm_angle: ArrayLike, gcs: Sequence[int],
                  limits: JointLimits | None = None) -> IKSolutions:
    """Closed-form IK of the GCs with indices ``gcs`` at arm angles broadcasting
    against the plane's batch, from a computed :class:`~armangle.arm_plane.ArmPlane`.

    Returns:
        :class:`IKSolutions` with ``q`` of shape (batch..., G, 7); ``within_limits``
        tests ``limits`` (default the arm's), which also pick each joint's 2 pi
        representative.
    """
    psi = check_arm_angle(arm_angle)
    batch = arm_angle_batch(plane.status.shape, psi.shape)
    gcs = list(gcs)
    coef = np.concatenate([joint_coefficients(plane)[..., gcs, :, :, :],
                           _sum_coefficients(plane)[..., GC4_INDEX[gcs], :, :, :]],
                          axis=-3)  # (P..., G, 10, 2, 3)
    val_all = _values(coef, psi, batch)  # (B..., G, 10, 2)
    val = val_all[..., :6, :]
    sign = COS_SIGN[gcs]
    theta4 = np.broadcast_to(plane.theta4[..., GC4_INDEX[gcs]], batch + (len(gcs),))
    num, den = np.moveaxis(val[..., 0], -1, 0), np.moveaxis(val[..., 1], -1, 0)
    theta = np.stack(joint_angles(num, den, sign[:, 1], sign[:, 4], theta4, np.arctan2, _acos), axis=-1)
    # theta_3 (theta_7) as the well-conditioned sum theta_1 + theta_3 (theta_5 + theta_7) less
    # theta_1 (theta_5): near sin(theta_2) = 0 the atan2 of each joint alone divides tiny
    # terms, while the pose fixes the sum to full precision; where cos(theta_2) > 0.
    # Near sin(theta_2) = 0 (sin(theta_6) = 0): theta_2 as atan2(|sin|, cos) with its GC sign,
    # not acos(cos), which loses half the digits there; and theta_3 (theta_7) as the
    # well-conditioned sum theta_1 + theta_3 (theta_5 + theta_7) less theta_1 (theta_5), where
    # the atan2 of each joint alone divides tiny terms. Elsewhere both forms are exact to
    # round-off, and only the few entries near the singular set are recomputed.
    for cos_j, psi_j, sin_k, sum_k, g in ((1, 1, 8, 6, sign[:, 1]), (5, 4, 9, 7, sign[:, 4])):
        t = theta[..., cos_j]
        near = (np.abs(t) < NEAR_SINGULAR) | (np.abs(t) > np.pi - NEAR_SINGULAR)
        if not near.any():
            continue
        idx = np.nonzero(near)
        v = val_all[idx]  # (k, 10, 2)
        gk = np.broadcast_to(g, t.shape)[idx]
        t_new = gk * np.arctan2(np.hypot(v[:, sin_k, 0], v[:, sin_k, 1]), v[:, psi_j, 0])
        theta[(*idx, np.full(len(idx[0]), cos_j))] = t_new
        total = np.arctan2(v[:, sum_k, 0], v[:, sum_k, 1])
        first = theta[(*idx, np.full(len(idx[0]), cos_j - 1))]
        third = np.mod(total - first + np.pi, 2 * np.pi) - np.pi
        old = theta[(*idx, np.full(len(idx[0]), cos_j + 1))]
        theta[(*idx, np.full(len(idx[0]), cos_j + 1))] = np.where(np.cos(t_new) > 0, third, old)

    # Algorithmic singularities: where both N and D of theta_1 (theta_5) vanish.
    mask_s = np.hypot(val[..., 0, 0], val[..., 0, 1]) < SINGULAR_TOL
    mask_w = np.hypot(val[..., 3, 0], val[..., 3, 1]) < SINGULAR_TOL
    if mask_s.any() or mask_w.any():
        rs, rw = _rotations_at(plane, psi[..., None], gcs, batch)
        _fix_singular(theta, rs, rw, mask_s, mask_w)

    lim = arm.joint_limits if limits is None else limits
    status = np.broadcast_to(plane.status, batch)
    valid = np.broadcast_to((status == IKStatus.OK)[..., None], theta.shape[:-1])
    q = arm.joints_from_dh(theta, lim)
    if not valid.all():
        q = np.where(valid[..., None], q, np.nan)
    qv = q if valid.all() else np.where(valid[..., None], q, 0.0)
    within = valid & ((qv >= lim.lower - LIMIT_TOL) & (qv <= lim.upper + LIMIT_TOL)).all(axis=-1)
    return IKSolutions(q, valid, within, status.astype(np.int8))


def _solve(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike, gcs: list[int],
           limits: JointLimits | None) -> IKSolutions:
    pose_arr = check_pose(pose)
    single = pose_arr.ndim == 2 and np.ndim(arm_angle) == 0
    if single:
        raise_for_pose(pose_arr)
    plane = arm_plane(arm, pose_arr)
    if single and plane.status != IKStatus.OK:
        raise UnreachablePoseError(float(plane.distance), arm.reach)
    return ik_from_plane(arm, plane, arm_angle, gcs, limits)


def ik(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike, gc: Sequence[int] = (1, 1, 1),
       limits: JointLimits | None = None) -> IKSolutions:
    """Closed-form IK of one global configuration at given arm angle(s).

    Args:
        arm: The arm.
        pose: Tool pose(s) in the arm's world frame, shape (..., 4, 4) (translation [m]).
        arm_angle: psi [rad]; its shape broadcasts against the pose batch by numpy
            rules without adding axes (:func:`arm_angle_batch`), e.g. pose (4, 4) with
            psi (1000,), pose (N, 4, 4) with psi (N,), or pose (N, 1, 4, 4) with psi
            (M,) for N x M solutions.
        gc: (GC2, GC4, GC6), the signs of theta_2, theta_4, theta_6.
        limits: Limits of the ``within_limits`` test (default the arm's).

    Returns:
        :class:`IKSolutions` with ``q`` of shape (batch..., 7).

    Raises:
        ShapeError: Wrong shapes.
        NonFiniteInputError, InvalidRotationError, UnreachablePoseError: Only for a
            single pose with a scalar arm angle; a batch reports these per pose in
            ``status``.
    """
    res = _solve(arm, pose, arm_angle, [gc_index(gc)], limits)
    return IKSolutions(res.q[..., 0, :], res.valid[..., 0], res.within_limits[..., 0], res.status)


def ik_all(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike,
           limits: JointLimits | None = None) -> IKSolutions:
    """Closed-form IK of all 8 global configurations (order of
    :data:`~armangle.configurations.GCS`).

    Same arguments as :func:`ik`; ``q`` has shape (batch..., 8, 7).
    """
    return _solve(arm, pose, arm_angle, list(range(8)), limits)


def arm_angles_from_joints(arm: SRSArm, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The arm angle and global configuration of joint vectors (inverse of :func:`ik`).

    psi is the rotation about the shoulder-wrist axis u that takes the reference
    shoulder rotation R_s0 of the pose to the joints' own R_s = R1 R2 R3:
    ``R(u, psi) = R_s R_s0^T``.

    Args:
        arm: The arm.
        q: Joint vectors [rad], shape (..., 7).

    Returns:
        (arm_angle, gc): psi [rad] of shape (...), and the GC as signs of
        (theta_2, theta_4, theta_6), shape (..., 3) (a zero angle counts as +).
    """
    q = check_joints(q)
    theta = arm.dh_from_joints(q)
    plane = arm_plane(arm, fk(arm, q))
    wrapped = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    gc = np.where(wrapped[..., [1, 3, 5]] < 0, -1, 1)
    r = dh_rotations(theta[..., :3], (0, 1, 2))
    rs = r[..., 0, :, :] @ r[..., 1, :, :] @ r[..., 2, :, :]
    i4 = (gc[..., 1] < 0).astype(int)
    rs0 = np.take_along_axis(plane.shoulder[..., 1, :, :] + plane.shoulder[..., 2, :, :],
                             i4[..., None, None, None], axis=-3)[..., 0, :, :]
    m = rs @ np.swapaxes(rs0, -1, -2)
    u = plane.x_sw / plane.distance[..., None]
    vee = np.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                    m[..., 1, 0] - m[..., 0, 1]], -1)
    sin_psi = 0.5 * (vee * u).sum(axis=-1)
    cos_psi = 0.5 * (np.trace(m, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin_psi, cos_psi), gc
