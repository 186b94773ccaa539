r"""Inertial model of a free-floating space robot: an SRS arm on a satellite base.

Frames and conventions (DESIGN.md section 4):

* The **base frame** B has its origin at the satellite's (base body's) centre of mass
  and is fixed to the satellite. Every vector of the dynamic model
  (:mod:`armangle.dynamics`) is expressed in B's axes.
* ``mount`` is the pose, in B, of the frame in which the arm's own kinematics are
  written: the frame that :meth:`SRSArm.fk` and :meth:`SRSArm.ik` call "world". DH frame 0
  is therefore at ``mount @ arm.base_transform`` in B, and a target given relative to
  the satellite's centre of mass is ``inv(mount) @ target`` for the arm.
* Link i (i = 1..7) is rigidly attached to DH frame i: it moves with joints 1..i.
  Its centre of mass ``link_com[i-1]`` is given in frame i, its inertia tensor
  ``link_inertia[i-1]`` is about that centre of mass in frame i's axes.
* The base body has mass ``base_mass`` and inertia ``base_inertia`` about its centre
  of mass (B's origin), in B's axes. Anything carried by the tool flange beyond link 7
  (a payload) is not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InvalidArmError, InvalidInertiaError, InvalidMassError
from .robots import DH_ALPHA, SRSArm

if TYPE_CHECKING:
    from .dynamics import AttitudeHistory, DisturbanceCurve
    from .motion import TrapezoidalProfile

__all__ = [
    "INERTIA_TOL",
    "InvalidInertiaError",
    "InvalidMassError",
    "SpaceRobot",
    "check_inertia",
    "coms_from_chain_lengths",
    "zhou2015_space",
]

#: Relative tolerance of the inertia checks, as a fraction of trace(I). Symmetry and
#: the triangle inequality are exact identities of a physical body; a tensor typed
#: from a table or rotated in float64 deviates by ~1e-16 relative, and a body that is
#: exactly a rod or a plate sits on the triangle-inequality boundary, so the checks
#: allow 1e-9 of the trace and no more.
INERTIA_TOL = 1e-9
#: How far the paper-style piece lengths may miss the DH distances they split [m].
CHAIN_LENGTH_TOL = 1e-9


def check_inertia(inertia: ArrayLike, body: str = "body") -> NDArray[np.float64]:
    """Return ``inertia`` as a (3, 3) float array if a rigid body can have it, else raise.

    A physical inertia tensor about the centre of mass is symmetric, positive definite
    and its principal moments satisfy the triangle inequality
    ``I_a <= I_b + I_c`` (equality for a body with no extent along one axis).

    Args:
        inertia: Tensor [kg m^2], shape (3, 3).
        body: Name used in the error message.

    Raises:
        InvalidInertiaError: Wrong shape, non-finite, not symmetric, not positive
            definite or violating the triangle inequality (tolerance
            :data:`INERTIA_TOL` times the trace).
    """
    arr = np.array(inertia, dtype=float)
    if arr.shape != (3, 3):
        raise InvalidInertiaError(body, np.full((3, 3), np.nan), f"shape must be (3, 3), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInertiaError(body, arr, "entries must be finite")
    scale = abs(np.trace(arr))
    tol = INERTIA_TOL * max(scale, np.finfo(float).tiny)
    asym = np.abs(arr - arr.T).max()
    if asym > tol:
        raise InvalidInertiaError(body, arr, f"not symmetric (max |I - I^T| = {asym:.3g})")
    moments = np.linalg.eigvalsh(0.5 * (arr + arr.T))
    if moments[0] <= 0.0 or scale == 0.0:
        raise InvalidInertiaError(body, arr, f"not positive definite (principal moments {moments.tolist()})")
    excess = moments[2] - moments[0] - moments[1]
    if excess > tol:
        raise InvalidInertiaError(
            body,
            arr,
            f"principal moments {moments.tolist()} violate the triangle inequality "
            f"I_max <= I_a + I_b by {excess:.3g}",
        )
    return arr


def _check_mass(mass: Any, body: str) -> float:
    try:
        value = float(mass)
    except (TypeError, ValueError):
        raise InvalidMassError(body, float("nan")) from None
    if not np.isfinite(value) or value <= 0.0:
        raise InvalidMassError(body, value)
    return value


def _frozen(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    arr = np.array(arr, dtype=float)
    arr.setflags(write=False)
    return arr


def _dh_frames(arm: SRSArm, theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """Poses of DH frames 0..7 in DH frame 0, shape (8, 4, 4), for one theta (7,)."""
    frames = [np.eye(4)]
    for th, d, al in zip(theta, arm.dh_d, DH_ALPHA, strict=True):
        c, s, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        step = np.array(
            [[c, -s * ca, s * sa, 0.0], [s, c * ca, -c * sa, 0.0], [0.0, sa, ca, d], [0, 0, 0, 1]]
        )
        frames.append(frames[-1] @ step)
    return np.stack(frames)


def coms_from_chain_lengths(arm: SRSArm, lengths: ArrayLike) -> NDArray[np.float64]:
    r"""Link centres of mass for the paper's reading of Table 3 (DESIGN.md section 4).

    The seven lengths are consecutive pieces of the chain: ``l1 = d_bs`` (frame 0 to
    the shoulder, along z_0), ``l2 + l3 = d_se`` (shoulder to elbow, along z_2),
    ``l4 + l5 = d_ew`` (elbow to wrist, along z_4), ``l6 + l7 = d_wt`` (wrist to
    flange, along z_6). Link i's centre of mass is the midpoint of its piece. Each
    piece lies on a joint axis, so it is fixed in both adjacent frames and "link i is
    attached to frame i" is consistent.

    Args:
        arm: The arm.
        lengths: l_1..l_7 [m], shape (7,).

    Returns:
        Centre of mass of link i in DH frame i [m], shape (7, 3).

    Raises:
        InvalidArmError: The pieces do not add up to the DH distances or one is negative.
    """
    lengths = np.array(lengths, dtype=float)
    if lengths.shape != (7,) or not np.isfinite(lengths).all() or (lengths < 0).any():
        raise InvalidArmError(f"lengths must be 7 finite non-negative numbers, got {lengths}")
    segments = (arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt)
    sums = (lengths[0], lengths[1] + lengths[2], lengths[3] + lengths[4], lengths[5] + lengths[6])
    for name, seg, tot in zip(("l1", "l2 + l3", "l4 + l5", "l6 + l7"), segments, sums, strict=True):
        if abs(seg - tot) > CHAIN_LENGTH_TOL:
            raise InvalidArmError(f"{name} = {tot} m must equal the DH distance {seg} m it splits")
    frames = _dh_frames(arm, np.zeros(7))
    # (start frame whose origin begins the segment, frame whose z is the segment axis,
    #  offset of the piece's start along the segment) for links 1..7.
    pieces = [
        (0, 0, 0.0),
        (1, 2, 0.0),
        (1, 2, lengths[1]),
        (3, 4, 0.0),
        (3, 4, lengths[3]),
        (5, 6, 0.0),
        (5, 6, lengths[5]),
    ]
    coms = np.empty((7, 3))
    for i, (origin, axis, start) in enumerate(pieces):
        point = frames[origin][:3, 3] + (start + 0.5 * lengths[i]) * frames[axis][:3, 2]
        link = frames[i + 1]
        coms[i] = link[:3, :3].T @ (point - link[:3, 3])
    # Round-off of cos(+-pi/2) leaves ~1e-18 m where the centre lies exactly on an axis.
    coms[np.abs(coms) < 1e-15 * max(arm.d_se, arm.d_ew)] = 0.0
    return coms


@dataclass(frozen=True, eq=False)
class SpaceRobot:
    """An SRS arm on a free-floating base, with the inertial parameters of every body.

    See the module docstring for frames. Instances hash by identity (``eq=False``),
    so the CasADi models of :mod:`armangle.dynamics` are cached per instance.

    Attributes:
        arm: Kinematics and joint limits.
        link_mass: Masses of links 1..7 [kg], shape (7,).
        link_com: Centre of mass of link i in DH frame i [m], shape (7, 3).
        link_inertia: Inertia of link i about its centre of mass, in frame i's axes
            [kg m^2], shape (7, 3, 3).
        base_mass: Mass of the base body [kg].
        base_inertia: Inertia of the base about its centre of mass, in base axes
            [kg m^2], shape (3, 3).
        mount: Pose of the arm's world frame (the frame of ``arm.fk``) in the base
            frame, shape (4, 4).
        name: A label.
    """

    arm: SRSArm
    link_mass: NDArray[np.float64]
    link_com: NDArray[np.float64]
    link_inertia: NDArray[np.float64]
    base_mass: float
    base_inertia: NDArray[np.float64]
    mount: NDArray[np.float64]
    name: str = "space robot"

    def __post_init__(self) -> None:
        if not isinstance(self.arm, SRSArm):
            raise InvalidArmError(f"arm must be an SRSArm, got {type(self.arm).__name__}")
        masses = np.array(self.link_mass, dtype=float).reshape(-1)
        if masses.shape != (7,):
            raise InvalidArmError(f"link_mass must have 7 entries, got shape {masses.shape}")
        for i, m in enumerate(masses):
            _check_mass(m, f"link {i + 1}")
        object.__setattr__(self, "link_mass", _frozen(masses))
        object.__setattr__(self, "base_mass", _check_mass(self.base_mass, "base"))
        com = np.array(self.link_com, dtype=float)
        if com.shape != (7, 3) or not np.isfinite(com).all():
            raise InvalidArmError(f"link_com must be finite with shape (7, 3), got {com.shape}")
        object.__setattr__(self, "link_com", _frozen(com))
        inertia = np.array(self.link_inertia, dtype=float)
        if inertia.shape != (7, 3, 3):
            raise InvalidArmError(f"link_inertia must have shape (7, 3, 3), got {inertia.shape}")
        object.__setattr__(
            self,
            "link_inertia",
            _frozen(np.stack([check_inertia(inertia[i], f"link {i + 1}") for i in range(7)])),
        )
        object.__setattr__(self, "base_inertia", _frozen(check_inertia(self.base_inertia, "base")))
        mount = np.array(self.mount, dtype=float)
        if mount.shape != (4, 4) or not np.isfinite(mount).all():
            raise InvalidArmError(f"mount must be a finite (4, 4) transform, got shape {mount.shape}")
        rot = mount[:3, :3]
        dev = np.abs(rot.T @ rot - np.eye(3)).max()
        if dev > 1e-9 or np.linalg.det(rot) <= 0 or np.abs(mount[3] - (0, 0, 0, 1)).max() > 0:
            raise InvalidArmError(f"mount is not a rigid transform (max |R^T R - I| = {dev:.3g})")
        object.__setattr__(self, "mount", _frozen(mount))

    @property
    def total_mass(self) -> float:
        """Mass of base and arm [kg]."""
        return float(self.base_mass + self.link_mass.sum())

    @property
    def dh0_in_base(self) -> NDArray[np.float64]:
        """Pose of DH frame 0 in the base frame, ``mount @ arm.base_transform``, shape (4, 4)."""
        return self.mount @ self.arm.base_transform

    def pose_in_arm_frame(self, pose_in_base: ArrayLike) -> NDArray[np.float64]:
        """A pose given in the base frame, re-expressed in the arm's world frame, shape (..., 4, 4)."""
        return np.linalg.inv(self.mount) @ np.asarray(pose_in_base, dtype=float)

    def replace(self, **changes: Any) -> SpaceRobot:
        """A copy with some fields changed (a new identity, so new cached models)."""
        import dataclasses

        return dataclasses.replace(self, **changes)

    @overload
    def base_disturbance(
        self,
        q0: ArrayLike,
        qf: ArrayLike,
        *,
        n_steps: int | None = ...,
        history: Literal[False] = ...,
        profile: TrapezoidalProfile | None = ...,
    ) -> NDArray[np.float64]: ...

    @overload
    def base_disturbance(
        self,
        q0: ArrayLike,
        qf: ArrayLike,
        *,
        n_steps: int | None = ...,
        history: Literal[True],
        profile: TrapezoidalProfile | None = ...,
    ) -> AttitudeHistory: ...

    def base_disturbance(
        self,
        q0: ArrayLike,
        qf: ArrayLike,
        *,
        n_steps: int | None = None,
        history: bool = False,
        profile: TrapezoidalProfile | None = None,
    ) -> NDArray[np.float64] | AttitudeHistory:
        """|delta_q| of the base after a straight joint-space move q0 -> qf.

        See :func:`armangle.dynamics.base_disturbance`.
        """
        from .dynamics import base_disturbance

        return base_disturbance(self, q0, qf, n_steps=n_steps, history=history, profile=profile)  # type: ignore[call-overload, no-any-return]

    def disturbance_curve(
        self,
        pose: ArrayLike,
        q0: ArrayLike,
        arm_angles: ArrayLike,
        gc: tuple[int, int, int] = (1, 1, 1),
        n_steps: int | None = None,
    ) -> DisturbanceCurve:
        """|delta_q| as a function of the arm angle; see :func:`armangle.dynamics.disturbance_curve`."""
        from .dynamics import disturbance_curve

        return disturbance_curve(self, pose, q0, arm_angles, gc, n_steps=n_steps)

    def __repr__(self) -> str:
        return (
            f"SpaceRobot(name={self.name!r}, arm={self.arm.name!r}, base_mass={self.base_mass}, "
            f"arm_mass={float(self.link_mass.sum()):.6g}, mount_xyz={self.mount[:3, 3].tolist()})"
        )


#: Table 3 of Zhou et al. 2015 (DESIGN.md section 5).
_ZHOU_MASS = (3.691, 60.416, 3.678, 35.653, 3.460, 2.624, 0.113)
_ZHOU_LENGTH = (0.130, 1.500, 0.120, 1.240, 0.220, 0.070, 0.010)
_ZHOU_IXX = (0.013, 13.556, 0.012, 1.235, 0.0619, 0.006, 2.55e-5)
_ZHOU_IYY = (0.005, 2.274, 0.010, 7.309, 0.028, 0.004, 2.55e-5)
_ZHOU_IZZ = (0.015, 15.756, 0.005, 6.104, 0.035, 0.004, 4.92e-5)
_ZHOU_TOTAL_MASS = 1146.347


def zhou2015_space() -> SpaceRobot:
    r"""The free-floating space robot of Zhou et al. 2015 (Section 6, Table 3), as read
    by DESIGN.md section 4.

    Assumptions, each one a reading of an ambiguous or garbled table:

    * Arm: :func:`armangle.models.zhou2015` (Tables 1-2).
    * Link i is rigidly attached to DH frame i.
    * The l_i of Table 3 are consecutive lengths along the chain:
      l1 = d_bs, l2 + l3 = d_se, l4 + l5 = d_ew, l6 + l7 = d_wt (they add up exactly).
      Link i's centre of mass is at the midpoint of its piece
      (:func:`coms_from_chain_lengths`).
    * Ixx, Iyy, Izz are principal moments about the link's centre of mass, in frame
      i's axes. The printed products of inertia are garbled (link 3's 2.274 violates
      the triangle inequality) and are dropped. Read this way, links 2 and 4 have
      their largest moment about their own long axis (z_2, z_4), which a slender
      link would not: the table's axes may differ from frame i. This literal
      reading is kept because it is the paper's data; pass your own inertias to
      :class:`SpaceRobot` for another reading.
    * Base: mass 1146.347 - 109.635 = 1036.712 kg (system total minus the arm);
      inertia I_0 about the satellite's centre of mass, symmetrized: the printed
      (2,3) and (3,2) entries -4.100 and -5.000 are replaced by their mean -4.55.
    * The arm's frame 0 sits at r = (0, 0.850, 0.476) m from the satellite's centre of
      mass with axes parallel to the satellite's (``mount``), the paper's
      "position of the base with respect to the center of mass of the satellite".

    The start configuration of the paper's example is
    :func:`armangle.models.zhou2015_q0` and its target
    :func:`armangle.models.zhou2015_target`.
    """
    from . import models

    arm = models.zhou2015()
    mass = np.array(_ZHOU_MASS)
    inertia = np.stack([np.diag(d) for d in zip(_ZHOU_IXX, _ZHOU_IYY, _ZHOU_IZZ, strict=True)])
    base_inertia = np.array([[291.1, 10.16, -25.15], [10.16, 536.3, -4.55], [-25.15, -4.55, 669.6]])
    mount = np.eye(4)
    mount[:3, 3] = models.ZHOU2015_MOUNT
    return SpaceRobot(
        arm=arm,
        link_mass=mass,
        link_com=coms_from_chain_lengths(arm, _ZHOU_LENGTH),
        link_inertia=inertia,
        base_mass=_ZHOU_TOTAL_MASS - float(mass.sum()),
        base_inertia=base_inertia,
        mount=mount,
        name="zhou2015 space robot",
    )
