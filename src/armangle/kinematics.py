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
from .kernels.singular import SINGULAR_TOL, SNAP_TOL
from .robots import JointLimits, SRSArm
from .validation import check_arm_angle, check_joints, check_pose, raise_for_pose

__all__ = [
    "LIMIT_TOL",
    "NEAR_SINGULAR",
    "SPLIT_TOL",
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

#: Slack [rad] of the arc tests that pick a split at a singular point.
SPLIT_TOL = 1e-12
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


def ik_from_plane(arm: SRSArm, plane: ArmPlane, arm_angle: ArrayLike, gcs: Sequence[int],
                  limits: JointLimits | None = None, seed: ArrayLike | None = None) -> IKSolutions:
    """Closed-form IK of the GCs with indices ``gcs`` at arm angles broadcasting
    against the plane's batch, from a computed :class:`~armangle.arm_plane.ArmPlane`.

    Where theta_2 (theta_6) is 0 or pi (an algorithmic singular point, or a degenerate
    side: :mod:`armangle.kernels.singular`) only theta_1 + theta_3 or theta_1 - theta_3
    (theta_5 +- theta_7) is fixed, and the split is chosen within ``limits`` when one
    exists: the one nearest ``seed`` if given; else the one continuous with the lower
    arm angles (theta_1 there is the limit from below), else with the higher, else the
    in-limit split nearest the one from below; on a degenerate side (no side to come
    from) the one nearest theta_1 = 0 (theta_5 = 0), DH angles.

    Args:
        arm: The arm.
        plane: :func:`armangle.arm_plane.arm_plane` of the poses.
        arm_angle: psi [rad], broadcasting against the plane's batch (:func:`arm_angle_batch`).
        gcs: Indices of the GCs into :data:`~armangle.configurations.GCS`.
        limits: Joint limits of the test and of the split (default the arm's).
        seed: Joint vectors [rad] broadcasting against the batch, shape (..., 7), that
            pick the split at singular points (None: the rule above).

    Returns:
        :class:`IKSolutions` with ``q`` of shape (batch..., G, 7); ``within_limits``
        tests ``limits`` (default the arm's), which also pick each joint's 2 pi
        representative.
    """
    psi = check_arm_angle(arm_angle)
    batch = arm_angle_batch(plane.status.shape, psi.shape)
    gcs = list(gcs)
    i4 = GC4_INDEX[gcs]
    coef = np.concatenate([joint_coefficients(plane)[..., gcs, :, :, :],
                           plane.split_coefficients[..., i4, :, :, :]], axis=-3)  # (P..., G, 12, 2, 3)
    val_all = _values(coef, psi, batch)  # (B..., G, 12, 2)
    val = val_all[..., :6, :]
    sign = COS_SIGN[gcs]
    theta4 = np.broadcast_to(plane.theta4[..., i4], batch + (len(gcs),))
    num, den = np.moveaxis(val[..., 0], -1, 0), np.moveaxis(val[..., 1], -1, 0)
    theta = np.stack(joint_angles(num, den, sign[:, 1], sign[:, 4], theta4, np.arctan2, _acos), axis=-1)
    # Near sin(theta_2) = 0 (sin(theta_6) = 0): theta_2 as atan2(|sin|, cos) with its GC sign,
    # not acos(cos), which loses half the digits there; and theta_3 (theta_7) from the
    # well-conditioned sum (near 0) or difference (near pi) with theta_1 (theta_5), where
    # the atan2 of each joint alone divides tiny terms. Elsewhere both forms are exact to
    # round-off, and only the few entries near the singular set are recomputed.
    for side, (cos_j, g) in enumerate(((1, sign[:, 1]), (5, sign[:, 4]))):
        t = theta[..., cos_j]
        near = (np.abs(t) < NEAR_SINGULAR) | (np.abs(t) > np.pi - NEAR_SINGULAR)
        if not near.any():
            continue
        idx = np.nonzero(near)
        v = val_all[idx]  # (k, 12, 2)
        gk = np.broadcast_to(g, t.shape)[idx]
        t_new = gk * np.arctan2(np.hypot(v[:, 8 + 3 * side, 0], v[:, 8 + 3 * side, 1]), v[:, 1 + 3 * side, 0])
        theta[(*idx, np.full(len(idx[0]), cos_j))] = t_new
        total = np.arctan2(v[:, 6 + 3 * side, 0], v[:, 6 + 3 * side, 1])
        diff = np.arctan2(v[:, 7 + 3 * side, 0], v[:, 7 + 3 * side, 1])
        first = theta[(*idx, np.full(len(idx[0]), cos_j - 1))]
        third = np.where(np.cos(t_new) > 0, total - first, first - diff)
        theta[(*idx, np.full(len(idx[0]), cos_j + 1))] = np.mod(third + np.pi, 2 * np.pi) - np.pi

    lim = arm.joint_limits if limits is None else limits
    _split_singular(arm, plane, lim, coef, val_all, psi, gcs, batch, theta, seed)
    status = np.broadcast_to(plane.status, batch)
    valid = np.broadcast_to((status == IKStatus.OK)[..., None], theta.shape[:-1])
    q = arm.joints_from_dh(theta, lim)
    if not valid.all():
        q = np.where(valid[..., None], q, np.nan)
    qv = q if valid.all() else np.where(valid[..., None], q, 0.0)
    within = valid & ((qv >= lim.lower - LIMIT_TOL) & (qv <= lim.upper + LIMIT_TOL)).all(axis=-1)
    return IKSolutions(q, valid, within, status.astype(np.int8))


def _wrap(x: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.mod(x + np.pi, 2 * np.pi) - np.pi


def _in_arc(x: NDArray[np.float64], start: NDArray[np.float64],
            width: NDArray[np.float64]) -> NDArray[np.bool_]:
    d = np.mod(x - start, 2 * np.pi)
    return (width >= 2 * np.pi) | (d <= width + SPLIT_TOL) | (d >= 2 * np.pi - SPLIT_TOL)


def _nearest_split(target: NDArray[np.float64], a0: NDArray[np.float64], aw: NDArray[np.float64],
                   c0: NDArray[np.float64],
                   cw: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The point of arc A = [a0, a0 + aw] within arc C = [c0, c0 + cw] nearest ``target``
    on the circle (the target itself, or an end of one arc: the nearest point of a union
    of arcs), and whether A and C meet at all."""
    cand = np.stack([target, a0, a0 + aw, c0, c0 + cw], -1)
    ok = _in_arc(cand, a0[..., None], aw[..., None]) & _in_arc(cand, c0[..., None], cw[..., None])
    dist = np.where(ok, np.abs(_wrap(cand - target[..., None])), np.inf)
    best = np.argmin(dist, axis=-1)
    nearest: NDArray[np.float64] = np.take_along_axis(cand, best[..., None], -1)[..., 0]
    return nearest, np.asarray(ok.any(axis=-1))


def _split_singular(arm: SRSArm, plane: ArmPlane, lim: JointLimits, coef: NDArray[np.float64],
                    val_all: NDArray[np.float64], psi: NDArray[np.float64], gcs: list[int],
                    batch: tuple[int, ...], theta: NDArray[np.float64], seed: ArrayLike | None) -> None:
    """The split of theta_1 + theta_3 (theta_1 - theta_3; likewise theta_5, theta_7) at
    singular arm angles and on degenerate sides, in place (see :func:`ik_from_plane`)."""
    i4 = GC4_INDEX[gcs]
    shape = batch + (len(gcs),)
    lo = arm.joint_sign * lim.lower + arm.joint_offset
    hi = arm.joint_sign * lim.upper + arm.joint_offset
    start, width = np.minimum(lo, hi), lim.upper - lim.lower
    seed_dh = None
    for side in range(2):
        j0 = 4 * side
        deg = np.broadcast_to(plane.degenerate[..., i4, side], shape)
        tilt = np.hypot(val_all[..., 8 + 3 * side, 0], val_all[..., 8 + 3 * side, 1])
        kind = np.where(deg > 0, deg, 0).astype(np.int8)
        for t in range(2):
            p = np.broadcast_to(plane.singular[..., i4, 2 * side + t], shape)
            at = (kind == 0) & (np.abs(_wrap(psi[..., None] - p)) <= SNAP_TOL)
            kind = np.where(at, t + 1, kind)
        cos_t = np.cos(theta[..., j0 + 1])
        kind = np.where((kind == 0) & (tilt < SINGULAR_TOL), np.where(cos_t > 0, 1, 2), kind)
        if not kind.any():
            continue
        idx = np.nonzero(kind)
        k = kind[idx]
        v = val_all[idx]  # (m, 12, 2)
        row = 6 + 3 * side + (k - 1)
        total = np.arctan2(v[np.arange(len(k)), row, 0], v[np.arange(len(k)), row, 1])
        a0, aw = start[j0], width[j0]
        b0, bw = start[j0 + 2], width[j0 + 2]
        # theta_b = total - theta_a (sum) or theta_a - total (difference): the arc of theta_a
        # that keeps theta_b within its own arc.
        c0 = np.where(k == 1, total - b0 - bw, total + b0)
        a0v, awv = np.full(len(k), a0), np.full(len(k), aw)
        cwv = np.full(len(k), bw)
        if seed is not None:
            if seed_dh is None:
                seed_dh = np.broadcast_to(arm.dh_from_joints(check_joints(seed))[..., None, :], shape + (7,))
            sa, sb = seed_dh[(*idx, np.full(len(k), j0))], seed_dh[(*idx, np.full(len(k), j0 + 2))]
            other = np.where(k == 1, total - sb, total + sb)
            target = sa + _wrap(other - sa) / 2
            first, _ = _nearest_split(target, a0v, awv, c0, cwv)
        else:
            # theta_a just below psi: atan2 of minus the derivatives of its numerator and denominator.
            d = coef[..., 3 * side, :, :]  # (P..., G, 2, 3): the side's first joint
            dcoef = np.stack([-d[..., 1], d[..., 0], np.zeros_like(d[..., 0])], -1)[..., None, :, :]
            dv = _values(dcoef, psi, batch)[..., 0, :][idx]  # (m, 2)
            below = np.arctan2(-dv[:, 0], -dv[:, 1])
            none = (np.hypot(dv[:, 0], dv[:, 1]) < SINGULAR_TOL) | (np.broadcast_to(deg, shape)[idx] > 0)
            below = np.where(none, 0.0, below)
            first, _ = _nearest_split(below, a0v, awv, c0, cwv)
            above = below + np.pi
            above_ok = (~none & (np.abs(_wrap(first - below)) > SPLIT_TOL)
                        & _in_arc(above, a0v, awv) & _in_arc(above, c0, cwv))
            first = np.where(above_ok, above, first)
        second = np.where(k == 1, total - first, first - total)
        theta[(*idx, np.full(len(k), j0))] = _wrap(first)
        theta[(*idx, np.full(len(k), j0 + 2))] = _wrap(second)


def _solve(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike, gcs: list[int],
           limits: JointLimits | None, seed: ArrayLike | None) -> IKSolutions:
    pose_arr = check_pose(pose)
    single = pose_arr.ndim == 2 and np.ndim(arm_angle) == 0
    if single:
        raise_for_pose(pose_arr)
    plane = arm_plane(arm, pose_arr)
    if single and plane.status != IKStatus.OK:
        raise UnreachablePoseError(float(plane.distance), arm.reach)
    return ik_from_plane(arm, plane, arm_angle, gcs, limits, seed)


def ik(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike, gc: Sequence[int] = (1, 1, 1),
       limits: JointLimits | None = None, seed: ArrayLike | None = None) -> IKSolutions:
    """Closed-form IK of one global configuration at given arm angle(s).

    Args:
        arm: The arm.
        pose: Tool pose(s) in the arm's world frame, shape (..., 4, 4) (translation [m]).
        arm_angle: psi [rad]; its shape broadcasts against the pose batch by numpy
            rules without adding axes (:func:`arm_angle_batch`), e.g. pose (4, 4) with
            psi (1000,), pose (N, 4, 4) with psi (N,), or pose (N, 1, 4, 4) with psi
            (M,) for N x M solutions.
        gc: (GC2, GC4, GC6), the signs of theta_2, theta_4, theta_6.
        limits: Limits of the ``within_limits`` test (default the arm's), which also
            bound the split at a singular arm angle.
        seed: Joints [rad] (..., 7) broadcasting against the batch: at a singular arm
            angle (theta_2 or theta_6 is 0 or pi, where only theta_1 +- theta_3 or
            theta_5 +- theta_7 is fixed), the in-limit split nearest the seed is taken
            (see :func:`ik_from_plane` for the rule without one). No effect elsewhere.

    Returns:
        :class:`IKSolutions` with ``q`` of shape (batch..., 7).

    Raises:
        ShapeError: Wrong shapes.
        NonFiniteInputError, InvalidRotationError, UnreachablePoseError: Only for a
            single pose with a scalar arm angle; a batch reports these per pose in
            ``status``.
    """
    res = _solve(arm, pose, arm_angle, [gc_index(gc)], limits, seed)
    return IKSolutions(res.q[..., 0, :], res.valid[..., 0], res.within_limits[..., 0], res.status)


def ik_all(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike,
           limits: JointLimits | None = None, seed: ArrayLike | None = None) -> IKSolutions:
    """Closed-form IK of all 8 global configurations (order of
    :data:`~armangle.configurations.GCS`).

    Same arguments as :func:`ik`; ``q`` has shape (batch..., 8, 7).
    """
    return _solve(arm, pose, arm_angle, list(range(8)), limits, seed)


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
    # The wrist on the shoulder (distance 0): u is the joint-1 axis, as in the plane.
    on_shoulder = (plane.distance == 0)[..., None]
    safe = np.where(on_shoulder, 1.0, plane.distance[..., None])
    u = np.where(on_shoulder, np.array([0.0, 0.0, 1.0]), plane.x_sw / safe)
    vee = np.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                    m[..., 1, 0] - m[..., 0, 1]], -1)
    sin_psi = 0.5 * (vee * u).sum(axis=-1)
    cos_psi = 0.5 * (np.trace(m, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin_psi, cos_psi), gc
