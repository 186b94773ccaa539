"""The robots as data: an SRS arm (:class:`SRSArm`) and a free-floating space robot
(:class:`SpaceRobot`), with their joint limits (:class:`JointLimits`).

These classes hold geometry, limits and masses, check them once at construction, and
compute nothing else: kinematics, feasible sets and dynamics are functions of the
modules above (``armangle.fk(arm, q)``, ``armangle.feasible_arm_angles(arm, pose)``,
``armangle.space.dynamics``), which take the data as their first argument.

Frames of a space robot (docs/space-robot.md):

* The **satellite frame** S has its origin at the satellite's centre of mass and is
  fixed to the satellite. Every vector of the dynamic model is in S's axes.
* ``mount`` is the pose, in S, of the arm's world frame (the frame of ``fk``/``ik``).
  DH frame 0 is at ``mount @ arm.dh0_transform`` in S, and a target given relative to
  the satellite's centre of mass is ``inv(mount) @ target`` for the arm.
* Link i (i = 1..7) is rigidly attached to DH frame i: it moves with joints 1..i. Its
  centre of mass ``link_com[i-1]`` is given in frame i, its inertia tensor
  ``link_inertia[i-1]`` about that centre of mass in frame i's axes.
* The satellite has mass ``satellite_mass`` and inertia ``satellite_inertia`` about its
  centre of mass, in S's axes. A payload beyond link 7 belongs in link 7's inertials.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from typing import NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_inertia, check_mass, check_rigid, frozen_array
from armangle.exceptions import InvalidArgumentError, InvalidArmError

__all__ = ["JointLimits", "SRSArm", "SpaceRobot"]


def _limit_array(value: object, name: str) -> NDArray[np.float64]:
    """``value`` as a read-only float array (7,) for :class:`JointLimits`; the array itself
    where it is one already (the arm's own limits keep their identity)."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (7,) \
            and not value.flags.writeable:
        return value
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(name, value, "7 real numbers [rad]") from None
    if arr.shape != (7,):
        raise InvalidArgumentError(name, value, f"7 real numbers [rad] (shape (7,), got {arr.shape})")
    arr.setflags(write=False)
    return arr


class _Limits(NamedTuple):
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]


class JointLimits(_Limits):
    """Lower and upper limits of the 7 joints [rad], each shape (7,), read-only.

    Feasible sets, IK limit checks and the search take limits separately from the arm
    (default: the arm's own), so that a margin or a tracker's step bound changes only
    these arrays and never the arm or its compiled models.

    Checked when built: each side is 7 real numbers, finite, with ``lower < upper`` per
    joint.

    Raises:
        InvalidArgumentError: A side that is not 7 numbers, a NaN or infinite limit, or
            ``lower >= upper``; the message names the joints (1-based).

    Examples:
        >>> import numpy as np
        >>> from armangle import presets
        >>> arm = presets.iiwa14()
        >>> narrow = arm.joint_limits.inward(0.1)
        >>> print(type(narrow).__name__, np.round(narrow.upper - arm.upper, 6))
        JointLimits [-0.1 -0.1 -0.1 -0.1 -0.1 -0.1 -0.1]
    """

    __slots__ = ()

    def __new__(cls, lower: ArrayLike, upper: ArrayLike) -> JointLimits:
        """The checked limits (see the class docstring)."""
        lo, hi = _limit_array(lower, "lower"), _limit_array(upper, "upper")
        for name, arr in (("lower", lo), ("upper", hi)):
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise InvalidArgumentError(f"{name} (joints {[int(i) + 1 for i in bad]})",
                                           arr[bad].tolist(), "finite limits [rad]")
        bad = np.flatnonzero(~(lo < hi))
        if bad.size:
            raise InvalidArgumentError(f"limits of joints {[int(i) + 1 for i in bad]}",
                                       [(float(lo[i]), float(hi[i])) for i in bad], "lower < upper")
        return super().__new__(cls, lo, hi)

    def inward(self, margin: float) -> JointLimits:
        """The limits moved inward by ``margin`` [rad] on both sides.

        Raises:
            InvalidArmError: The margin is negative or leaves no range for some joint.
        """
        if not margin >= 0.0:
            raise InvalidArmError(f"a margin must be a non-negative number of radians, got {margin}")
        lower, upper = self.lower + margin, self.upper - margin
        if not (lower < upper).all():
            raise InvalidArmError(f"a margin of {margin} rad leaves no range for some joints")
        return JointLimits(lower, upper)

    def around(self, q: NDArray[np.float64], step: float | NDArray[np.float64]) -> JointLimits | None:
        """The limits intersected with ``[q - step, q + step]`` per joint, or None when
        some joint's intersection is empty (``q`` [rad] shape (7,), ``step`` [rad], one
        or one per joint)."""
        lower, upper = np.maximum(self.lower, q - step), np.minimum(self.upper, q + step)
        return JointLimits(lower, upper) if (lower < upper).all() else None


@dataclass(frozen=True, eq=False)
class SRSArm:
    """A 7-DOF spherical-revolute-spherical arm.

    The kinematic core is the standard-DH chain of :mod:`armangle.arm.dh`. A real arm's joint
    coordinates ``q`` map onto the DH angles by ``theta = joint_sign * q + joint_offset``,
    and its tool pose in its world frame is ``dh0_transform @ T_dh(theta) @ tool_transform``.
    Joint limits, feasible arm-angle sets and every returned joint vector are in the
    arm's own ``q``. Instances hash by identity.

    Attributes:
        name: A label.
        d_bs: Base-to-shoulder distance (DH frame 0 to the shoulder) [m].
        d_se: Shoulder-to-elbow distance [m].
        d_ew: Elbow-to-wrist distance [m].
        d_wt: Wrist-to-tip (flange) distance [m].
        lower: Lower joint limits [rad], shape (7,).
        upper: Upper joint limits [rad], shape (7,).
        joint_sign: +1 or -1 per joint, shape (7,).
        joint_offset: DH angle at q = 0 [rad], shape (7,).
        dh0_transform: Pose of DH frame 0 in the arm's world frame, shape (4, 4)
            (translation [m]).
        tool_transform: Pose of the tool in DH frame 7, shape (4, 4) (translation [m]).

    Examples:
        >>> import numpy as np
        >>> from armangle import SRSArm
        >>> upper = np.radians([170, 120, 170, 120, 170, 120, 175])
        >>> arm = SRSArm("demo", 0.36, 0.42, 0.4, 0.126, -upper, upper)
        >>> print(arm.name, np.round(arm.reach, 3), np.degrees(arm.mid_range).round(1))
        demo [0.02 0.82] [0. 0. 0. 0. 0. 0. 0.]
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
    dh0_transform: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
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
            ("dh0_transform", (4, 4)),
            ("tool_transform", (4, 4)),
        ):
            object.__setattr__(self, attr, frozen_array(getattr(self, attr), shape, attr))
        if not (self.lower < self.upper).all():
            bad = [i + 1 for i in np.flatnonzero(~(self.lower < self.upper))]
            raise InvalidArmError(f"lower < upper must hold for every joint; fails for joints {bad}")
        if not np.isin(self.joint_sign, (-1.0, 1.0)).all():
            raise InvalidArmError(f"joint_sign entries must be +1 or -1, got {self.joint_sign}")
        check_rigid(self.dh0_transform, "dh0_transform")
        check_rigid(self.tool_transform, "tool_transform")

    @property
    def limits(self) -> NDArray[np.float64]:
        """Joint limits [rad], shape (7, 2): rows (lower, upper)."""
        return np.stack([self.lower, self.upper], axis=-1)

    @property
    def joint_limits(self) -> JointLimits:
        """The arm's own limits as :class:`JointLimits`."""
        return JointLimits(self.lower, self.upper)

    def has_own_limits(self, limits: JointLimits | None) -> bool:
        """Whether ``limits`` are the arm's own: None, or its own (frozen) limit arrays
        (:attr:`joint_limits` is a new tuple of them each time), as the per-arm caches of
        the kernels' limit arguments take them."""
        return limits is None or (limits.lower is self.lower and limits.upper is self.upper)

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

    @property
    def is_plain(self) -> bool:
        """Whether joint and DH coordinates agree (signs +1, offsets 0) and every limit
        lies within [-pi, pi], so that DH angles from atan2/acos need no 2 pi shift."""
        return self.joints_are_dh()

    def joints_are_dh(self, limits: JointLimits | None = None) -> bool:
        """Whether :meth:`joints_from_dh` is the identity under ``limits`` (default the
        arm's): signs +1, offsets 0, and limits within [-pi, pi], where the DH angles from
        atan2/acos lie already."""
        if self.has_own_limits(limits):
            return self._own_plain
        return self._plain_under(limits.lower, limits.upper)  # type: ignore[union-attr]

    @functools.cached_property
    def _own_plain(self) -> bool:
        """joints_are_dh under the arm's own limits (its arrays are frozen: computed once)."""
        return self._plain_under(self.lower, self.upper)

    def _plain_under(self, lower: NDArray[np.float64], upper: NDArray[np.float64]) -> bool:
        """Signs +1, offsets 0 and these limits within [-pi, pi]."""
        plain = (self.joint_sign == 1).all() and (self.joint_offset == 0).all()
        return bool(plain and (lower >= -np.pi).all() and (upper <= np.pi).all())

    def dh_from_joints(self, q: ArrayLike) -> NDArray[np.float64]:
        """DH angles theta = joint_sign * q + joint_offset [rad], shape (..., 7)."""
        return self.joint_sign * np.asarray(q, dtype=float) + self.joint_offset

    def joints_from_dh(self, theta: ArrayLike, limits: JointLimits | None = None) -> NDArray[np.float64]:
        """Joint coordinates q [rad] for DH angles theta, shape (..., 7).

        Each joint is moved by a multiple of 2 pi into [lower, lower + 2 pi) of
        ``limits`` (default the arm's), so that it lies within the limits whenever some
        equivalent angle does; outside them even then, the representative nearest the
        range is taken.
        """
        theta = np.asarray(theta, dtype=float)
        lim = self.joint_limits if limits is None else limits
        q = self.joint_sign * (theta - self.joint_offset)
        if self.joints_are_dh(lim):
            return q
        two_pi = 2.0 * np.pi
        shifted = lim.lower + np.mod(q - lim.lower, two_pi)
        below = shifted - two_pi
        use_below = (shifted > lim.upper) & ((lim.lower - below) < (shifted - lim.upper))
        return np.where(use_below, below, shifted)

    def within_limits(self, q: ArrayLike, tol: float = 1e-12) -> NDArray[np.bool_]:
        """Whether every joint of q [rad] lies in [lower - tol, upper + tol], shape (...)."""
        q = np.asarray(q, dtype=float)
        inside = ((q >= self.lower - tol) & (q <= self.upper + tol)).all(axis=-1)
        return cast("NDArray[np.bool_]", inside)  # a numpy bool for a single q: a 0-d array alike

    def replace(self, **changes: object) -> SRSArm:
        """A copy with some fields changed (a new identity)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def __repr__(self) -> str:
        return (
            f"SRSArm(name={self.name!r}, d_bs={self.d_bs}, d_se={self.d_se}, d_ew={self.d_ew}, "
            f"d_wt={self.d_wt}, limits_deg={np.round(np.degrees(self.limits), 3).tolist()})"
        )


@dataclass(frozen=True, eq=False)
class SpaceRobot:
    """An SRS arm on a free-floating satellite, with the inertial parameters of every body.

    See the module docstring for frames. Every :class:`SpaceRobot` of any geometry and
    masses shares the same compiled CasADi functions: its numbers are inputs of those
    functions (:func:`armangle.space.dynamics.model_parameters`), not constants of them.

    Attributes:
        arm: Kinematics and joint limits.
        link_mass: Masses of links 1..7 [kg], shape (7,).
        link_com: Centre of mass of link i in DH frame i [m], shape (7, 3).
        link_inertia: Inertia of link i about its centre of mass, in frame i's axes
            [kg m^2], shape (7, 3, 3).
        satellite_mass: Mass of the satellite [kg].
        satellite_inertia: Inertia of the satellite about its centre of mass, in
            satellite axes [kg m^2], shape (3, 3).
        mount: Pose of the arm's world frame in the satellite frame, shape (4, 4)
            (translation [m]).
        name: A label.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> print(robot.arm.name, f'{robot.satellite_mass:.3f}', robot.link_mass.shape)
        zhou2015 1036.712 (7,)
    """

    arm: SRSArm
    link_mass: NDArray[np.float64]
    link_com: NDArray[np.float64]
    link_inertia: NDArray[np.float64]
    satellite_mass: float
    satellite_inertia: NDArray[np.float64]
    mount: NDArray[np.float64]
    name: str = "space robot"

    def __post_init__(self) -> None:
        if not isinstance(self.arm, SRSArm):
            raise InvalidArmError(f"arm must be an SRSArm, got {type(self.arm).__name__}")
        masses = np.array(self.link_mass, dtype=float).reshape(-1)
        if masses.shape != (7,):
            raise InvalidArmError(f"link_mass must have 7 entries, got shape {masses.shape}")
        object.__setattr__(self, "link_mass", frozen_array([check_mass(m, f"link {i + 1}")
                                                           for i, m in enumerate(masses)], (7,), "link_mass"))
        object.__setattr__(self, "satellite_mass", check_mass(self.satellite_mass, "satellite"))
        object.__setattr__(self, "link_com", frozen_array(self.link_com, (7, 3), "link_com"))
        inertia = np.array(self.link_inertia, dtype=float)
        if inertia.shape != (7, 3, 3):
            raise InvalidArmError(f"link_inertia must have shape (7, 3, 3), got {inertia.shape}")
        checked = np.stack([check_inertia(inertia[i], f"link {i + 1}") for i in range(7)])
        object.__setattr__(self, "link_inertia", frozen_array(checked, (7, 3, 3), "link_inertia"))
        sat = check_inertia(self.satellite_inertia, "satellite")
        object.__setattr__(self, "satellite_inertia", frozen_array(sat, (3, 3), "satellite_inertia"))
        mount = frozen_array(self.mount, (4, 4), "mount")
        check_rigid(mount, "mount")
        object.__setattr__(self, "mount", mount)

    @property
    def total_mass(self) -> float:
        """Mass of satellite and arm [kg]."""
        return float(self.satellite_mass + self.link_mass.sum())

    @property
    def dh0_in_satellite(self) -> NDArray[np.float64]:
        """Pose of DH frame 0 in the satellite frame, ``mount @ arm.dh0_transform``, shape
        (4, 4) (translation [m])."""
        return self.mount @ self.arm.dh0_transform

    def replace(self, **changes: object) -> SpaceRobot:
        """A copy with some fields changed (e.g. a new payload in link 7)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def __repr__(self) -> str:
        return (
            f"SpaceRobot(name={self.name!r}, arm={self.arm.name!r}, satellite_mass={self.satellite_mass}, "
            f"arm_mass={float(self.link_mass.sum()):.6g}, mount_xyz={self.mount[:3, 3].tolist()})"
        )
