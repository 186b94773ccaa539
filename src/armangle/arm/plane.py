r"""The arm-angle parameterization (docs/conventions.md): everything about a target pose
that does not depend on the arm angle, computed once per pose.

For a tool pose, the wrist centre, the shoulder-to-wrist vector ``x_sw`` and the elbow
angle theta_4 are fixed; what remains free is the rotation of the arm plane about
``x_sw`` by the arm angle :math:`\psi`. The shoulder rotation ``R_s = R1 R2 R3`` and the
wrist rotation ``R_w = R5 R6 R7`` are then

.. math:: R_s(\psi) = A_s \sin\psi + B_s \cos\psi + C_s, \qquad
          R_w(\psi) = A_w \sin\psi + B_w \cos\psi + C_w,

and every joint but the elbow is, as a function of psi, either

* tan type: :math:`\theta = \mathrm{atan2}(a_n s + b_n c + c_n,\; a_d s + b_d c + c_d)`, or
* cos type: :math:`\theta = g\,\arccos(a s + b c + c)`,

with :math:`s = \sin\psi, c = \cos\psi`. :func:`arm_plane` computes ``x_sw``, theta_4,
(A, B, C) of both rotations and those coefficients for both elbow signs (GC4) in one
compiled call; :func:`joint_coefficients` folds in the signs of the 8 global
configurations, and :func:`joint_angles` is the one formula that turns evaluated
coefficients into joint angles, for numpy and CasADi alike. IK, the exact feasible sets,
the limit-avoidance objective and the arm-angle search all start from one
:class:`ArmPlane`, so a pose's plane is computed once however many limits or arm angles
are asked about.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._validation import ORTHONORMAL_TOL, check_pose
from armangle.arm._core_args import PlaneArgs
from armangle.arm.configurations import GC4_INDEX, TAN_FLIP
from armangle.arm.dh import DH_COS_ALPHA, DH_SIN_ALPHA, Expr
from armangle.robots import SRSArm

__all__ = [
    "REACH_TOL",
    "ArmPlane",
    "arm_plane",
    "joint_angles",
    "joint_coefficients",
    "joint_rates",
    "plane_args",
    "pose_stack",
]

#: Relative distance tolerance at the edge of the workspace: a wrist this close to
#: full stretch (or full fold) is treated as on the edge, not beyond it. Float64
#: round-off in ``|x_sw|^2`` is ~1e-16 relative; 1e-12 leaves room for poses that were
#: themselves produced by FK.
REACH_TOL = 1e-12


class ArmPlane(NamedTuple):
    """Per-pose quantities of the arm-angle parameterization (DH frame 0).

    Invalid poses (non-finite, non-orthonormal, unreachable) carry a status code and
    finite placeholder values, so that vectorized code downstream needs no branches.

    Attributes:
        x_sw: Shoulder-to-wrist vector [m], shape (..., 3).
        distance: ``|x_sw|`` [m] of the pose (also when it is out of reach; NaN for a
            malformed pose), shape (...).
        theta4: Elbow angle for GC4 = +1 and -1 [rad], shape (..., 2).
        shoulder: (A_s, B_s, C_s) for GC4 = +1, -1, shape (..., 2, 3, 3, 3):
            axis -3 picks A, B, C; R_s(psi) = A sin + B cos + C.
        wrist: (A_w, B_w, C_w) likewise, R_w(psi) = A sin + B cos + C.
        coefficients: The psi joints' coefficients for GC2 = GC6 = +1 and both GC4,
            shape (..., 2, 6, 2, 3): GC4 (+1, -1), joint (:data:`~armangle.arm.configurations.PSI_JOINTS`),
            numerator or denominator, and (a, b, c) of ``a sin(psi) + b cos(psi) + c``.
            For the cos-type joints the numerator holds the argument of acos and the
            denominator is zero.
        split_coefficients: The same for the joint sums and differences and the tilt
            (cpp/singular.hpp), shape (..., 2, 6, 2, 3): GC4, then
            theta_1 + theta_3, theta_1 - theta_3, tilt (sin theta_2)(cos, sin)(theta_1),
            and the same of theta_5, theta_6, theta_7; (num, den) or (x, y); (a, b, c).
        singular: Algorithmic singular points [rad] per GC4: where theta_2 is 0, where
            it is pi, where theta_6 is 0, where it is pi; NaN where none, shape (..., 2, 4).
        degenerate: Per GC4 and side (shoulder, wrist): 1 (2) where theta_2 (theta_6)
            is 0 (pi) at every arm angle, 0 otherwise, shape (..., 2, 2).
        status: :class:`~armangle.exceptions.IKStatus` code per pose, shape (...).

    At the wrist on the shoulder (``distance`` 0, only when d_se = d_ew) u is taken as the
    joint-1 axis: the limit of the wrist reaching the shoulder from above, where the
    upper arm is square to u (theta_2 = +-pi/2 in the reference plane).
    """

    x_sw: NDArray[np.float64]
    distance: NDArray[np.float64]
    theta4: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    wrist: NDArray[np.float64]
    coefficients: NDArray[np.float64]
    split_coefficients: NDArray[np.float64]
    singular: NDArray[np.float64]
    degenerate: NDArray[np.int8]
    status: NDArray[np.int8]

    def at(self, index: int | tuple[int, ...] | slice) -> ArmPlane:
        """The planes of some poses of the batch (numpy indexing of the batch axes)."""
        return ArmPlane._make(np.asarray(f)[index] for f in self)


_PLANE_ARGS: weakref.WeakKeyDictionary[SRSArm, PlaneArgs] = weakref.WeakKeyDictionary()


def plane_args(arm: SRSArm) -> PlaneArgs:
    """The arm's constants for the arm-plane kernel (cached per arm)."""
    args = _PLANE_ARGS.get(arm)
    if args is None:
        use_dh0 = not bool((arm.dh0_transform == np.eye(4)).all())
        use_tool = not bool((arm.tool_transform == np.eye(4)).all())
        dh0_inv = np.asarray(np.linalg.inv(arm.dh0_transform) if use_dh0 else np.eye(4), dtype=np.float64)
        tool_inv = np.asarray(np.linalg.inv(arm.tool_transform) if use_tool else np.eye(4), dtype=np.float64)
        geom = np.array([arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt, *arm.reach])
        args = PlaneArgs(dh0_inv, tool_inv, use_dh0, use_tool, geom, DH_COS_ALPHA, DH_SIN_ALPHA,
                         ORTHONORMAL_TOL, REACH_TOL)
        _PLANE_ARGS[arm] = args
    return args


def pose_stack(pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """Poses (..., 4, 4) as a C-contiguous float stack (n, 4, 4) for the kernels."""
    return np.ascontiguousarray(pose, dtype=float).reshape(-1, 4, 4)


def arm_plane(arm: SRSArm, pose: NDArray[np.float64]) -> ArmPlane:
    """The arm-angle parameterization of a batch of poses.

    The pose is taken into DH frame 7 in DH frame 0 (``dh0^-1 @ pose @ tool^-1``); the
    wrist is ``p - d_wt z``, ``x_sw`` runs from the shoulder (0, 0, d_bs) to it and
    ``cos(theta_4)`` follows from ``|x_sw|`` (Eqn. 2.3). The reference plane has
    theta_3 = 0 and theta_1 = atan2(y_sw, x_sw) (0 on the joint-1 axis), which makes
    theta_2 a planar two-link angle; ``R_s0 = R1 R2 R3``. With ``u = x_sw / |x_sw|``,
    ``A_s = [u]x R_s0``, ``B_s = -[u]x^2 R_s0``, ``C_s = u u^T R_s0`` and
    ``(A_w, B_w, C_w) = R34^T (A_s, B_s, C_s)^T R_tip`` (Eqns. 2.4, 2.5); each joint
    coefficient is one entry of these matrices. One native per-pose loop
    (``armangle._core.arm_plane``, cpp/singular.hpp) does the pose checks and all of this.

    Args:
        arm: The arm.
        pose: Tool poses in the arm's world frame, shape (..., 4, 4) (translation [m]).
    """
    pose = check_pose(pose)
    batch = pose.shape[:-2]
    x_sw, dist, theta4, shoulder, wrist, coef, split, sing, deg, status = _core.arm_plane(
        pose_stack(pose), *plane_args(arm))
    return ArmPlane(
        x_sw.reshape(batch + (3,)),
        dist.reshape(batch),
        theta4.reshape(batch + (2,)),
        shoulder.reshape(batch + (2, 3, 3, 3)),
        wrist.reshape(batch + (2, 3, 3, 3)),
        coef.reshape(batch + (2, 6, 2, 3)),
        split.reshape(batch + (2, 6, 2, 3)),
        sing.reshape(batch + (2, 4)),
        deg.reshape(batch + (2, 2)),
        status.reshape(batch),
    )


def joint_coefficients(plane: ArmPlane) -> NDArray[np.float64]:
    """Coefficients of the psi-dependent joints for all 8 GCs.

    GC2 = -1 (GC6 = -1) negates numerator and denominator of theta_1, theta_3
    (theta_5, theta_7) and the sign of theta_2 (theta_6), which :func:`joint_angles`
    applies.

    Returns:
        Shape (..., 8, 6, 2, 3): GC (order of :data:`~armangle.arm.configurations.GCS`),
        then as :attr:`ArmPlane.coefficients`.
    """
    return plane.coefficients[..., GC4_INDEX, :, :, :] * TAN_FLIP[:, :, None, None]


def joint_rates(plane: ArmPlane, psi: ArrayLike, gc4: ArrayLike, pose: ArrayLike = 0) -> NDArray[np.float64]:
    """The largest ``|d theta_i / d psi|`` over the joints (dimensionless), at arm angles psi
    [rad], for elbow indices gc4 (0 or 1) and pose indices into the plane's flattened batch
    (0 for a one-pose plane), both broadcast against psi.

    Tan type: ``(u' v - u v') / (u^2 + v^2)``; cos type: ``|w'| / sqrt(1 - w^2)``
    (``armangle._core.joint_rates``, native). The GC2 and GC6 signs change
    neither magnitude. At an exact singular point (0 / 0) the result is nan.
    """
    p = np.asarray(psi, dtype=float)
    g = np.ascontiguousarray(np.broadcast_to(np.asarray(gc4, dtype=np.int64), p.shape)).ravel()
    k = np.ascontiguousarray(np.broadcast_to(np.asarray(pose, dtype=np.int64), p.shape)).ravel()
    out = np.empty(p.size)
    coef = np.ascontiguousarray(np.asarray(plane.coefficients, dtype=float).reshape(-1, 2, 6, 2, 3))
    _core.joint_rates(coef, np.ascontiguousarray(p).ravel(), k, g, out)
    return out.reshape(p.shape)


def joint_angles(num: Sequence[Expr] | NDArray[np.float64], den: Sequence[Expr] | NDArray[np.float64],
                 cos_sign2: Expr, cos_sign6: Expr, theta4: Expr,
                 atan2: Callable[[Expr, Expr], Expr], acos: Callable[[Expr], Expr]) -> list[Expr]:
    """DH angles theta_1..theta_7 from the evaluated numerators and denominators of the
    psi joints: the one formula of IK for every array library.

    Args:
        num: Indexable by psi joint (0..5): ``a sin(psi) + b cos(psi) + c`` of the
            numerator (numpy arrays with the joint axis first, or a CasADi row).
        den: The same of the denominator.
        cos_sign2: The sign GC2 of theta_2.
        cos_sign6: The sign GC6 of theta_6.
        theta4: The elbow angle of the GC [rad].
        atan2: Two-argument arctangent of the array library.
        acos: Arc cosine with its argument clipped to [-1, 1].

    Returns:
        The seven DH angles [rad], as a list.
    """
    return [
        atan2(num[0], den[0]),
        cos_sign2 * acos(num[1]),
        atan2(num[2], den[2]),
        theta4,
        atan2(num[3], den[3]),
        cos_sign6 * acos(num[4]),
        atan2(num[5], den[5]),
    ]
