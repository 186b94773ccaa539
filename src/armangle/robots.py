"""The SRS arm description: lengths, limits, joint-frame mapping, base and tool."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._gc import gc_label, parse_gc
from .exceptions import InvalidArmError
from .validation import ORTHONORMAL_TOL

if TYPE_CHECKING:
    import os

    from .kinematics import IKSolutions

__all__ = ["DH_ALPHA", "GCS", "SRSArm", "gc_label", "parse_gc"]

#: Standard-DH twist angles alpha_i of the SRS core (DESIGN.md section 1).
DH_ALPHA = np.array([-np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0])

#: The 8 global configurations (GC2, GC4, GC6), in the order used by every
#: batched result's GC axis.
GCS: tuple[tuple[int, int, int], ...] = tuple(
    (g2, g4, g6) for g2 in (1, -1) for g4 in (1, -1) for g6 in (1, -1)
)


def _frozen_array(value: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    arr = np.array(value, dtype=float)
    if arr.shape != shape:
        raise InvalidArmError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidArmError(f"{name} must be finite")
    arr.setflags(write=False)
    return arr


def _check_rigid(transform: NDArray[np.float64], name: str) -> None:
    rot = transform[:3, :3]
    dev = np.abs(rot.T @ rot - np.eye(3)).max()
    if dev > ORTHONORMAL_TOL or np.linalg.det(rot) <= 0 or np.abs(transform[3] - (0, 0, 0, 1)).max() > 0:
        raise InvalidArmError(f"{name} is not a rigid transform (max |R^T R - I| = {dev:.3g})")


@dataclass(frozen=True, eq=False)
class SRSArm:
    """A 7-DOF spherical-revolute-spherical arm.

    The kinematic core is the standard-DH chain of DESIGN.md section 1,
    ``T_i = Rz(theta_i) Tz(d_i) Rx(alpha_i)`` with ``d = (d_bs, 0, d_se, 0, d_ew, 0, d_wt)``.
    A real arm's joint coordinates ``q`` map onto the DH angles by
    ``theta = joint_sign * q + joint_offset``, and its world pose of the tool is
    ``base_transform @ T_dh(theta) @ tool_transform``. Joint limits, feasible
    arm-angle sets and every returned joint vector are in the arm's own ``q``.

    Attributes:
        name: A label.
        d_bs: Base-to-shoulder distance [m].
        d_se: Shoulder-to-elbow distance [m].
        d_ew: Elbow-to-wrist distance [m].
        d_wt: Wrist-to-tip (flange) distance [m].
        lower: Lower joint limits [rad], shape (7,).
        upper: Upper joint limits [rad], shape (7,).
        joint_sign: +1 or -1 per joint, shape (7,).
        joint_offset: DH angle at q = 0 [rad], shape (7,).
        base_transform: Pose of DH frame 0 in the world frame, shape (4, 4).
        tool_transform: Pose of the tool in DH frame 7, shape (4, 4).
    """

    name: str
    d_bs: float
    d_se: float
    d_ew: float
    d_wt: float
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    joint_sign: NDArray[np.float64] = field(default_factory=lambda: np.ones(7))
    joint_offset: NDArray[np.float64] = field(default_factory=lambda: np.zeros(7))
    base_transform: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    tool_transform: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        for attr in ("d_bs", "d_se", "d_ew", "d_wt"):
            value = float(getattr(self, attr))
            if not np.isfinite(value):
                raise InvalidArmError(f"{attr} must be finite, got {value}")
            object.__setattr__(self, attr, value)
        if self.d_se <= 0 or self.d_ew <= 0:
            raise InvalidArmError(f"d_se and d_ew must be positive, got {self.d_se}, {self.d_ew}")
        if self.d_bs < 0 or self.d_wt < 0:
            raise InvalidArmError(f"d_bs and d_wt must be non-negative, got {self.d_bs}, {self.d_wt}")
        for attr, shape in (
            ("lower", (7,)),
            ("upper", (7,)),
            ("joint_sign", (7,)),
            ("joint_offset", (7,)),
            ("base_transform", (4, 4)),
            ("tool_transform", (4, 4)),
        ):
            object.__setattr__(self, attr, _frozen_array(getattr(self, attr), shape, attr))
        if not (self.lower < self.upper).all():
            bad = [i + 1 for i in np.flatnonzero(~(self.lower < self.upper))]
            raise InvalidArmError(f"lower < upper must hold for every joint; fails for joints {bad}")
        if not np.isin(self.joint_sign, (-1.0, 1.0)).all():
            raise InvalidArmError(f"joint_sign entries must be +1 or -1, got {self.joint_sign}")
        _check_rigid(self.base_transform, "base_transform")
        _check_rigid(self.tool_transform, "tool_transform")
        object.__setattr__(self, "_base_is_identity", bool((self.base_transform == np.eye(4)).all()))
        object.__setattr__(self, "_tool_is_identity", bool((self.tool_transform == np.eye(4)).all()))
        plain = (self.joint_sign == 1).all() and (self.joint_offset == 0).all()
        plain = plain and (self.lower >= -np.pi).all() and (self.upper <= np.pi).all()
        object.__setattr__(self, "_plain", bool(plain))

    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike[str],
        base_link: str | None = None,
        tip_link: str | None = None,
        tol: float | None = None,
        name: str | None = None,
    ) -> SRSArm:
        """The SRS arm of a URDF's chain from ``base_link`` to ``tip_link``.

        Checks that the 7 revolute axes have the SRS structure (within ``tol``, default
        :data:`armangle.urdf.SRS_TOL`) and maps them onto the DH core, so that
        ``fk(q)`` is the URDF's pose of ``tip_link`` in ``base_link`` for the URDF's own
        joint values q. Needs the extra ``armangle[urdf]``; see :mod:`armangle.urdf`.

        Raises:
            URDFError: Unreadable file, unknown link, or a chain that is not 7R.
            NotSRSError: Which axes miss the SRS structure, and by how much.
        """
        from .urdf import SRS_TOL, arm_from_urdf

        return arm_from_urdf(path, base_link, tip_link, SRS_TOL if tol is None else tol, name)

    # -- derived parameters -------------------------------------------------
    @property
    def limits(self) -> NDArray[np.float64]:
        """Joint limits [rad], shape (7, 2): rows (lower, upper)."""
        return np.stack([self.lower, self.upper], axis=-1)

    @property
    def mid_range(self) -> NDArray[np.float64]:
        """Mid-range joint values (lower + upper) / 2 [rad], shape (7,)."""
        return 0.5 * (self.lower + self.upper)

    @property
    def dh_d(self) -> NDArray[np.float64]:
        """DH offsets d_i [m], shape (7,)."""
        return np.array([self.d_bs, 0.0, self.d_se, 0.0, self.d_ew, 0.0, self.d_wt])

    @property
    def reach(self) -> tuple[float, float]:
        """(min, max) shoulder-to-wrist distance [m]."""
        return abs(self.d_se - self.d_ew), self.d_se + self.d_ew

    def dh_from_joints(self, q: ArrayLike) -> NDArray[np.float64]:
        """DH angles theta = joint_sign * q + joint_offset, shape (..., 7)."""
        return self.joint_sign * np.asarray(q, dtype=float) + self.joint_offset

    def joints_from_dh(self, theta: ArrayLike, wrapped: bool = False) -> NDArray[np.float64]:
        """Joint coordinates q for DH angles, each moved by a multiple of 2 pi into
        [lower, lower + 2 pi) so that it lies within the limits whenever some
        equivalent angle does. Shape (..., 7)."""
        if self._plain:  # type: ignore[attr-defined]
            # theta from atan2/acos lies in [-pi, pi], and so do the limits.
            return np.asarray(theta, dtype=float)
        q = self.joint_sign * (np.asarray(theta, dtype=float) - self.joint_offset)
        two_pi = 2.0 * np.pi
        shifted = self.lower + np.mod(q - self.lower, two_pi)
        # Outside the limits even after the shift: take the representative nearest the range.
        below = shifted - two_pi
        use_below = (shifted > self.upper) & ((self.lower - below) < (shifted - self.upper))
        return np.where(use_below, below, shifted)

    def within_limits(self, q: ArrayLike, tol: float = 1e-12) -> NDArray[np.bool_]:
        """Whether every joint of q lies in [lower - tol, upper + tol], shape (...)."""
        q = np.asarray(q, dtype=float)
        return ((q >= self.lower - tol) & (q <= self.upper + tol)).all(axis=-1)

    def replace(self, **changes: Any) -> SRSArm:
        """A copy with some fields changed (e.g. limits moved inward by a margin)."""
        import dataclasses

        return dataclasses.replace(self, **changes)

    def with_margin(self, margin: float) -> SRSArm:
        """A copy whose every joint limit is moved inward by ``margin`` [rad]."""
        lower, upper = self.lower + margin, self.upper - margin
        if not (lower < upper).all():
            raise InvalidArmError(f"a margin of {margin} rad leaves no range for some joints")
        return self.replace(lower=lower, upper=upper, name=f"{self.name} (margin {margin:.4g} rad)")

    # -- kinematics (thin wrappers over armangle.kinematics / armangle.feasible) --
    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """Tool pose in the world frame, shape (..., 4, 4), for joints q of shape (..., 7)."""
        from .kinematics import fk

        return fk(self, q)

    def ik(self, pose: ArrayLike, arm_angle: ArrayLike, gc: tuple[int, int, int] = (1, 1, 1)) -> IKSolutions:
        """Closed-form IK at given arm angle(s); see :func:`armangle.kinematics.ik`."""
        from .kinematics import ik

        return ik(self, pose, arm_angle, gc)

    def ik_all(self, pose: ArrayLike, arm_angle: ArrayLike) -> IKSolutions:
        """IK for all 8 global configurations; see :func:`armangle.kinematics.ik_all`."""
        from .kinematics import ik_all

        return ik_all(self, pose, arm_angle)

    def feasible_arm_angles(self, pose: ArrayLike, gc: tuple[int, int, int] | None = None) -> Any:
        """Exact feasible arm angles; see :func:`armangle.feasible.feasible_arm_angles`."""
        from .feasible import feasible_arm_angles

        return feasible_arm_angles(self, pose, gc)

    def limit_avoiding_arm_angle(self, pose: ArrayLike, gc: tuple[int, int, int] = (1, 1, 1)) -> float:
        """Closed-form joint-limit-avoiding arm angle; see
        :func:`armangle.feasible.limit_avoiding_arm_angle`."""
        from .feasible import limit_avoiding_arm_angle

        return limit_avoiding_arm_angle(self, pose, gc)

    def __repr__(self) -> str:
        return (
            f"SRSArm(name={self.name!r}, d_bs={self.d_bs}, d_se={self.d_se}, d_ew={self.d_ew}, "
            f"d_wt={self.d_wt}, limits_deg={np.round(np.degrees(self.limits), 3).tolist()})"
        )
