r"""Forward and closed-form inverse kinematics of the SRS arm, parameterized by the arm angle.

Conventions (DESIGN.md section 1). Every joint but the elbow is, as a function of the
arm angle :math:`\psi`, either

* tan type: :math:`\theta = \mathrm{atan2}(a_n s + b_n c + c_n,\; a_d s + b_d c + c_d)`, or
* cos type: :math:`\theta = g\,\arccos(a s + b c + c)`,

with :math:`s = \sin\psi, c = \cos\psi`. :func:`joint_coefficients` returns those
coefficients for all 8 global configurations at once; IK and the exact feasible sets
(:mod:`armangle.feasible`) both evaluate them, so the two can never disagree.
"""

from __future__ import annotations

import weakref
from enum import IntEnum
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernels
from .exceptions import ShapeError, UnreachablePoseError
from .robots import DH_ALPHA, GCS, SRSArm
from .validation import ORTHONORMAL_TOL, check_joints, check_pose, raise_for_pose

__all__ = [
    "COS_TYPE",
    "PSI_JOINTS",
    "ArmPlane",
    "IKSolutions",
    "IKStatus",
    "arm_angles_from_joints",
    "arm_plane",
    "evaluate_joints",
    "fk",
    "gc_index",
    "ik",
    "ik_all",
    "joint_coefficients",
]

#: The joints (0-based) that depend on psi, in the order of the coefficient arrays.
PSI_JOINTS = (0, 1, 2, 4, 5, 6)
#: Which of PSI_JOINTS are cos type (theta_2 and theta_6); the rest are tan type.
COS_TYPE = np.array([False, True, False, False, True, False])

#: Relative distance tolerance at the edge of the workspace: a wrist this close to
#: full stretch (or full fold) is treated as on the edge, not beyond it. Float64
#: round-off in |x_sw|^2 is ~1e-16 relative; 1e-12 leaves room for poses that were
#: themselves produced by FK.
REACH_TOL = 1e-12
#: Below this |(N, D)| a tan-type joint is taken as undefined (algorithmic singularity).
SINGULAR_TOL = 1e-12


class IKStatus(IntEnum):
    """Per-pose outcome codes of the batched IK and feasible-set calls."""

    OK = 0
    UNREACHABLE = 1
    NONFINITE = 2
    INVALID_ROTATION = 3

    @property
    def reason(self) -> str:
        """A human-readable explanation."""
        return _REASONS[self]


_REASONS = {
    IKStatus.OK: "ok",
    IKStatus.UNREACHABLE: "wrist centre outside the reachable shoulder-to-wrist range",
    IKStatus.NONFINITE: "pose contains NaN or inf",
    IKStatus.INVALID_ROTATION: "rotation block is not proper orthonormal",
}


class IKSolutions(NamedTuple):
    """Joint solutions with their validity.

    Attributes:
        q: Joint vectors in the arm's coordinates [rad], shape (..., 7) or (..., 8, 7);
            NaN where not valid.
        valid: The pose was solvable (reachable, well formed), shape (...) or (..., 8).
        within_limits: Valid and every joint inside its limits.
        status: :class:`IKStatus` code per pose, shape (...) (broadcast over GCs).
    """

    q: NDArray[np.float64]
    valid: NDArray[np.bool_]
    within_limits: NDArray[np.bool_]
    status: NDArray[np.int8]

    def reasons(self) -> NDArray[np.str_]:
        """The status codes as text, same shape as ``status``."""
        table = np.array([_REASONS[s] for s in IKStatus])
        return table[self.status]


class ArmPlane(NamedTuple):
    """Per-pose quantities of the arm-angle parameterization (DH frame 0).

    Attributes:
        x_sw: Shoulder-to-wrist vector [m], shape (..., 3).
        distance: |x_sw| [m], shape (...).
        theta4: Elbow angle for GC4 = +1 and -1 [rad], shape (..., 2).
        shoulder: (A_s, B_s, C_s) for GC4 = +1, -1, shape (..., 2, 3, 3, 3):
            axis -3 picks A, B, C; R_s(psi) = A sin + B cos + C.
        wrist: (A_w, B_w, C_w) likewise, R_w(psi) = A sin + B cos + C.
        status: :class:`IKStatus` code per pose, shape (...).
    """

    x_sw: NDArray[np.float64]
    distance: NDArray[np.float64]
    theta4: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    wrist: NDArray[np.float64]
    status: NDArray[np.int8]


def gc_index(gc: tuple[int, int, int]) -> int:
    """Index of a global configuration in :data:`armangle.robots.GCS`."""
    key = tuple(int(np.sign(v)) for v in gc)
    if len(gc) != 3 or key not in GCS:
        raise ValueError(f"gc must be a triple of +1/-1 (GC2, GC4, GC6); got {gc!r}; choices: {GCS}")
    return GCS.index(key)  # type: ignore[arg-type]


def _dh_rotations(theta: NDArray[np.float64], alpha: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rz(theta_i) Rx(alpha_i), shape (..., k, 3, 3) for theta (..., k), alpha (k,)."""
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    zero = np.zeros_like(c)
    rows = [
        [c, -s * ca, s * sa],
        [s, c * ca, -c * sa],
        [zero, zero + sa, zero + ca],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def fk_dh(theta: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pose of DH frame 7 in frame 0 for DH angles theta (..., 7): shape (..., 4, 4).

    The chain is unrolled on the columns (x, y, z) of the running rotation: with
    alpha = +-pi/2, ``R Rz(theta) Rx(alpha)`` has columns ``c x + s y``,
    ``sin(alpha) z`` and ``sin(alpha) (s x - c y)``; no 4x4 products are formed.
    """
    shape = theta.shape[:-1]
    c, s = np.cos(theta), np.sin(theta)
    x = np.zeros(shape + (3,))
    y = np.zeros(shape + (3,))
    z = np.zeros(shape + (3,))
    x[..., 0] = 1.0
    y[..., 1] = 1.0
    z[..., 2] = 1.0
    p = np.zeros(shape + (3,))
    for i in range(7):
        ci, si = c[..., i, None], s[..., i, None]
        if d[i] != 0.0:
            p = p + d[i] * z
        if i == 6:
            x, y = ci * x + si * y, ci * y - si * x
        else:
            sa = 1.0 if DH_ALPHA[i] > 0 else -1.0
            x, y, z = ci * x + si * y, sa * z, sa * (si * x - ci * y)
    out = np.zeros(shape + (4, 4))
    out[..., :3, 0] = x
    out[..., :3, 1] = y
    out[..., :3, 2] = z
    out[..., :3, 3] = p
    out[..., 3, 3] = 1.0
    return out


def fk(arm: SRSArm, q: ArrayLike) -> NDArray[np.float64]:
    """Forward kinematics.

    Args:
        arm: The arm.
        q: Joint coordinates [rad], shape (..., 7).

    Returns:
        Tool pose in the world frame, shape (..., 4, 4).
    """
    q = check_joints(q)
    out = fk_dh(arm.dh_from_joints(q), arm.dh_d)
    if not arm._tool_is_identity:  # type: ignore[attr-defined]
        out = out @ arm.tool_transform
    if not arm._base_is_identity:  # type: ignore[attr-defined]
        out = arm.base_transform @ out
    return out


#: cos and sin of the DH twists, as :func:`_dh_rotations` computes them.
_ALPHA_COS, _ALPHA_SIN = np.cos(DH_ALPHA), np.sin(DH_ALPHA)
_PLANE_ARGS: weakref.WeakKeyDictionary[SRSArm, tuple[Any, ...]] = weakref.WeakKeyDictionary()


def _plane_args(arm: SRSArm) -> tuple[Any, ...]:
    """The arm's arguments of the arm-plane kernels after the poses (cached per arm):
    inverse base and tool transforms and whether to apply them, the lengths and reach,
    the DH twists, and the tolerances."""
    args = _PLANE_ARGS.get(arm)
    if args is None:
        use_base = not arm._base_is_identity  # type: ignore[attr-defined]
        use_tool = not arm._tool_is_identity  # type: ignore[attr-defined]
        base_inv = np.linalg.inv(arm.base_transform) if use_base else np.eye(4)
        tool_inv = np.linalg.inv(arm.tool_transform) if use_tool else np.eye(4)
        geom = np.array([arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt, *arm.reach])
        args = (base_inv, tool_inv, use_base, use_tool, geom, _ALPHA_COS, _ALPHA_SIN,
                ORTHONORMAL_TOL, REACH_TOL)
        _PLANE_ARGS[arm] = args
    return args


def _pose_stack(pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """Poses (..., 4, 4) as a C-contiguous float stack (n, 4, 4) for the kernels."""
    return np.ascontiguousarray(pose, dtype=float).reshape(-1, 4, 4)


def arm_plane(arm: SRSArm, pose: NDArray[np.float64]) -> ArmPlane:
    """The arm-angle parameterization of a batch of (checked-shape) poses.

    The pose is taken into DH frame 7 in DH frame 0 (``base^-1 @ pose @ tool^-1``); the
    wrist is ``p - d_wt z``, ``x_sw`` runs from the shoulder (0, 0, d_bs) to it and
    ``cos(theta_4)`` follows from ``|x_sw|`` (Eqn. 2.3). The reference plane has
    theta_3 = 0 and theta_1 = atan2(y_sw, x_sw) (0 on the joint-1 axis), which makes
    theta_2 a planar two-link angle; ``R_s0 = R1 R2 R3``. With ``u = x_sw / |x_sw|``,
    ``A_s = [u]x R_s0``, ``B_s = -[u]x^2 R_s0``, ``C_s = u u^T R_s0`` and
    ``(A_w, B_w, C_w) = R34^T (A_s, B_s, C_s)^T R_tip``. The computation is a compiled
    per-pose loop (:func:`armangle._kernels.arm_plane`).

    Invalid poses (non-finite, non-orthonormal, unreachable) get a status code and
    finite placeholder values, so that downstream vectorized code needs no branches.

    Args:
        arm: The arm.
        pose: Tool poses in the world frame, shape (..., 4, 4).
    """
    batch = pose.shape[:-2]
    x_sw, dist, theta4, shoulder, wrist, status = _kernels.arm_plane(_pose_stack(pose), *_plane_args(arm))
    return ArmPlane(
        x_sw.reshape(batch + (3,)),
        dist.reshape(batch),
        theta4.reshape(batch + (2,)),
        shoulder.reshape(batch + (2, 3, 3, 3)),
        wrist.reshape(batch + (2, 3, 3, 3)),
        status.reshape(batch),
    )


def _wrist_distance(arm: SRSArm, pose: NDArray[np.float64]) -> float:
    """|x_sw| [m] of one pose, also when it is out of reach (for error messages)."""
    return float(_kernels.wrist_distance(_pose_stack(pose), *_plane_args(arm)[:5])[0])


def base_coefficients(plane: ArmPlane) -> NDArray[np.float64]:
    """Coefficients of the psi-dependent joints for GC2 = GC6 = +1 and both GC4.

    Returns:
        Shape (..., 2, 6, 2, 3): GC4 (+1, -1), joint (PSI_JOINTS), numerator or
        denominator, and (a, b, c) of ``a sin(psi) + b cos(psi) + c``. For the
        cos-type joints the numerator holds the argument of acos and the
        denominator is zero. GC2 = -1 (GC6 = -1) negates numerator and denominator
        of theta_1, theta_3 (theta_5, theta_7) and the sign of theta_2 (theta_6).
        Each entry is one element of A, B, C of R_s or R_w (Eqns. 2.4, 2.5); the
        table of which is ``_kernels._SRC/_ROW/_COL/_SGN``.
    """
    batch = plane.shoulder.shape[:-4]
    sh = np.ascontiguousarray(plane.shoulder).reshape(-1, 2, 3, 3, 3)
    wr = np.ascontiguousarray(plane.wrist).reshape(-1, 2, 3, 3, 3)
    return _kernels.base_coefficients(sh, wr).reshape(batch + (2, 6, 2, 3))


def joint_coefficients(plane: ArmPlane) -> NDArray[np.float64]:
    """Coefficients of the psi-dependent joints for all 8 GCs.

    Returns:
        Shape (..., 8, 6, 2, 3): GC (order of GCS), then as :func:`base_coefficients`,
        with the GC's signs folded in.
    """
    base = base_coefficients(plane)
    return base[..., _GC4_INDEX, :, :, :] * _TAN_FLIP[:, :, None, None]


#: Sign of the cos-type joints per GC: GC2 for theta_2, GC6 for theta_6. Shape (8, 6).
_COS_SIGN = np.array([[1.0, g2, 1.0, 1.0, g6, 1.0] for g2, _, g6 in GCS])
#: Tan- and cos-type entries of PSI_JOINTS, and their places among the 7 joints.
_TAN_J, _TAN_OUT = np.array([0, 2, 3, 5]), np.array([0, 2, 4, 6])
_COS_J, _COS_OUT = np.array([1, 4]), np.array([1, 5])
#: Sign applied to numerator and denominator of the tan-type joints per GC, (8, 6).
_TAN_FLIP = np.array([[g2, 1.0, g2, g6, 1.0, g6] for g2, _, g6 in GCS])
#: GC4 index (0: +1, 1: -1) of each GC.
_GC4_INDEX = np.array([0 if g4 > 0 else 1 for _, g4, _ in GCS])


def evaluate_joints(coef: NDArray[np.float64], arm_angle: ArrayLike, cos_sign: NDArray[np.float64]) -> NDArray[np.float64]:
    """DH angles of the psi-dependent joints.

    Args:
        coef: Shape (..., 6, 2, 3) (from :func:`joint_coefficients`, one GC or all).
        arm_angle: psi [rad], broadcastable against coef's leading axes.
        cos_sign: Sign of the cos-type joints, broadcastable to (..., 6).

    Returns:
        theta of the joints in PSI_JOINTS, shape (..., 6).
    """
    return joints_from_values(evaluate_values(coef, arm_angle), cos_sign)


def _values_matmul(coef: NDArray[np.float64], psi: NDArray[np.float64], batch: tuple[int, ...]) -> NDArray[np.float64]:
    """evaluate_values for many psi per pose as one (batched) matrix product
    [sin, cos, 1] @ coefficients: shape batch + coef.shape[-4:-1]."""
    tail = coef.shape[-4:-1]
    n = int(np.prod(tail))
    sc1 = np.stack([np.sin(psi), np.cos(psi), np.ones_like(psi)], axis=-1)  # (A..., 3)
    ct = np.swapaxes(coef.reshape(coef.shape[:-4] + (n, 3)), -1, -2)  # (P..., 3, n)
    if ct.ndim == 2:
        out = sc1.reshape(-1, 3) @ ct
    else:
        out = sc1[..., None, :] @ ct
    return np.broadcast_to(out.reshape(psi.shape + tail if ct.ndim == 2 else out.shape[:-2] + tail), batch + tail)


def evaluate_values(coef: NDArray[np.float64], arm_angle: ArrayLike) -> NDArray[np.float64]:
    """``a sin(psi) + b cos(psi) + c`` for coefficients (..., 6, 2, 3): shape (..., 6, 2)."""
    psi = np.asarray(arm_angle, dtype=float)[..., None, None]
    return coef[..., 0] * np.sin(psi) + coef[..., 1] * np.cos(psi) + coef[..., 2]


def joints_from_values(val: NDArray[np.float64], cos_sign: NDArray[np.float64]) -> NDArray[np.float64]:
    """DH angles of PSI_JOINTS from the evaluated numerators/denominators (..., 6, 2)."""
    tan = np.arctan2(val[..., 0], val[..., 1])
    cos = cos_sign * np.arccos(np.clip(val[..., 0], -1.0, 1.0))
    return np.where(COS_TYPE, cos, tan)


def _fix_singular(theta: NDArray[np.float64], plane_rs: NDArray[np.float64], plane_rw: NDArray[np.float64],
                  mask_s: NDArray[np.bool_], mask_w: NDArray[np.bool_]) -> None:
    """At an algorithmic singularity (sin theta_2 = 0 or sin theta_6 = 0) theta_1 and
    theta_3 (theta_5 and theta_7) are not separately defined: set theta_1 = 0
    (theta_5 = 0) and give the whole rotation to theta_3 (theta_7). In place."""
    if mask_s.any():
        rs = plane_rs[mask_s]
        th = theta[mask_s]
        r12 = _dh_rotations(np.stack([np.zeros(len(th)), th[:, 1]], -1), DH_ALPHA[:2])
        r3 = np.swapaxes(r12[:, 0] @ r12[:, 1], -1, -2) @ rs
        th[:, 0] = 0.0
        th[:, 2] = np.arctan2(r3[:, 1, 0], r3[:, 0, 0])
        theta[mask_s] = th
    if mask_w.any():
        rw = plane_rw[mask_w]
        th = theta[mask_w]
        r56 = _dh_rotations(np.stack([np.zeros(len(th)), th[:, 5]], -1), DH_ALPHA[4:6])
        r7 = np.swapaxes(r56[:, 0] @ r56[:, 1], -1, -2) @ rw
        th[:, 4] = 0.0
        th[:, 6] = np.arctan2(r7[:, 1, 0], r7[:, 0, 0])
        theta[mask_w] = th


def _solve(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike, gcs: list[int]) -> IKSolutions:
    pose_arr = check_pose(pose)
    psi = np.asarray(arm_angle, dtype=float)
    single = pose_arr.ndim == 2 and psi.ndim == 0
    if single:
        raise_for_pose(pose_arr)
    if not np.isfinite(psi).all():
        from .exceptions import NonFiniteInputError

        raise NonFiniteInputError("arm_angle", int((~np.isfinite(psi)).sum()))
    plane = arm_plane(arm, pose_arr)
    if single and plane.status != IKStatus.OK:
        raise UnreachablePoseError(_wrist_distance(arm, pose_arr), arm.reach)
    try:
        batch = np.broadcast_shapes(pose_arr.shape[:-2], psi.shape)
    except ValueError:
        raise ShapeError("arm_angle", psi.shape, f"broadcastable against the pose batch {pose_arr.shape[:-2]}") from None
    coef = joint_coefficients(plane)[..., gcs, :, :, :]  # (P..., G, 6, 2, 3)
    cos_sign = _COS_SIGN[gcs]
    psi_b = psi[..., None]  # broadcast over the GC axis
    val = _values_matmul(coef, psi, batch)  # (B..., G, 6, 2)
    i4 = np.array([0 if GCS[k][1] > 0 else 1 for k in gcs])
    theta = np.empty(batch + (len(gcs), 7))
    tv = val[..., _TAN_J, :]
    theta[..., _TAN_OUT] = np.arctan2(tv[..., 0], tv[..., 1])
    theta[..., _COS_OUT] = cos_sign[:, _COS_J] * np.arccos(np.clip(val[..., _COS_J, 0], -1.0, 1.0))
    theta[..., 3] = plane.theta4[..., i4]

    # Algorithmic singularities: where both N and D of theta_1 (theta_5) vanish.
    val = np.broadcast_to(val, batch + val.shape[-3:])
    mask_s = np.hypot(val[..., 0, 0], val[..., 0, 1]) < SINGULAR_TOL
    mask_w = np.hypot(val[..., 3, 0], val[..., 3, 1]) < SINGULAR_TOL
    if mask_s.any() or mask_w.any():
        rs_all, rw_all = _rotations_at(plane, psi_b, gcs, batch)
        _fix_singular(theta, rs_all, rw_all, mask_s, mask_w)

    status = np.broadcast_to(plane.status, batch)
    valid = np.broadcast_to((status == IKStatus.OK)[..., None], theta.shape[:-1])
    q = arm.joints_from_dh(theta, wrapped=True)
    if not valid.all():
        q = np.where(valid[..., None], q, np.nan)
    within = valid & arm.within_limits(q if valid.all() else np.where(valid[..., None], q, 0.0), tol=LIMIT_TOL)
    return IKSolutions(q, valid, within, status.astype(np.int8))


#: Tolerance of the limit check on returned joints [rad]: a joint computed exactly at
#: a limit (an interval endpoint) lands within a few ulps of it.
LIMIT_TOL = 1e-10


def _rotations_at(plane: ArmPlane, psi_b: NDArray[np.float64], gcs: list[int],
                  batch: tuple[int, ...]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    i4 = [0 if GCS[k][1] > 0 else 1 for k in gcs]
    sc = np.stack([np.sin(psi_b), np.cos(psi_b), np.ones_like(psi_b)], -1)[..., None, None]
    rs = (plane.shoulder[..., i4, :, :, :] * sc).sum(axis=-3)
    rw = (plane.wrist[..., i4, :, :, :] * sc).sum(axis=-3)
    shape = batch + (len(gcs), 3, 3)
    return np.broadcast_to(rs, shape), np.broadcast_to(rw, shape)


def ik(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike, gc: tuple[int, int, int] = (1, 1, 1)) -> IKSolutions:
    """Closed-form IK of one global configuration at given arm angle(s).

    Args:
        arm: The arm.
        pose: Tool pose(s) in the world frame, shape (..., 4, 4).
        arm_angle: psi [rad]; its shape broadcasts against the pose batch
            (numpy rules), e.g. pose (4, 4) with psi (1000,), or pose (N, 1, 4, 4)
            with psi (M,) for N x M solutions.
        gc: (GC2, GC4, GC6), the signs of theta_2, theta_4, theta_6.

    Returns:
        :class:`IKSolutions` with ``q`` of shape (batch..., 7).

    Raises:
        ShapeError: Wrong shapes.
        NonFiniteInputError, InvalidRotationError, UnreachablePoseError: Only for a
            single pose with a scalar arm angle; a batch reports these per pose in
            ``status``.
    """
    res = _solve(arm, pose, arm_angle, [gc_index(gc)])
    return IKSolutions(res.q[..., 0, :], res.valid[..., 0], res.within_limits[..., 0], res.status)


def ik_all(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike) -> IKSolutions:
    """Closed-form IK of all 8 global configurations (order of GCS).

    Same arguments as :func:`ik`; ``q`` has shape (batch..., 8, 7).
    """
    return _solve(arm, pose, arm_angle, list(range(8)))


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
    pose = fk(arm, q)
    plane = arm_plane(arm, pose)
    wrapped = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    gc = np.where(wrapped[..., [1, 3, 5]] < 0, -1, 1)
    r = _dh_rotations(theta[..., :3], DH_ALPHA[:3])
    rs = r[..., 0, :, :] @ r[..., 1, :, :] @ r[..., 2, :, :]
    i4 = (gc[..., 1] < 0).astype(int)
    rs0 = np.take_along_axis(plane.shoulder[..., 1, :, :] + plane.shoulder[..., 2, :, :],
                             i4[..., None, None, None], axis=-3)[..., 0, :, :]
    m = rs @ np.swapaxes(rs0, -1, -2)
    u = plane.x_sw / plane.distance[..., None]
    vee = np.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]], -1)
    sin_psi = 0.5 * (vee * u).sum(axis=-1)
    cos_psi = 0.5 * (np.trace(m, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin_psi, cos_psi), gc
