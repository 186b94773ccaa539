"""Preset robots and the printed data of Zhou et al. 2015's example, in one place.

* :func:`zhou2015` (Tables 1-2), :func:`zhou2015_space` (Table 3, as docs/space-robot.md
  reads it), the example's target :func:`zhou2015_target` and start
  :func:`zhou2015_q_start`;
* :func:`iiwa14`, the KUKA LBR iiwa 14 R820 on the DH core;
* :data:`ZHOU2015_PRINTED`, what the paper prints for its example (section 6), kept for
  comparison only: nothing is computed from it but the target pose;
* :data:`PRESETS`, the registry of them by name (:class:`Preset`), which the command line
  (``--model``), the viewer, the animation and the tests read: adding a robot is one row.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import rotation_from_matrix
from armangle.arm.kinematics import dh_frames
from armangle.exceptions import InvalidArgumentError, InvalidArmError
from armangle.robots import SpaceRobot, SRSArm

__all__ = [
    "CHAIN_LENGTH_TOL",
    "ZHOU2015_MOUNT",
    "ZHOU2015_PRINTED",
    "PRESETS",
    "PaperExample",
    "Preset",
    "coms_from_chain_lengths",
    "get",
    "iiwa14",
    "names",
    "zhou2015",
    "zhou2015_q_start",
    "zhou2015_space",
    "zhou2015_target",
]


class PaperExample(NamedTuple):
    """The numbers Zhou et al. 2015 print for their example (section 6), as printed.

    Attributes:
        target: T_d relative to the satellite's centre of mass, rounded to 3 decimals
            (not orthonormal: :func:`zhou2015_target` projects it), shape (4, 4)
            (translation [m]).
        per_joint_deg: Each joint's feasible arm angles for GC (+,+,+) [deg].
        feasible_deg: Their intersection [deg].
        psi_opt_deg: The optimal arm angle [deg].
        q_psi0_deg: Joints at psi = 0 [deg].
        q_opt_deg: Joints at psi_opt [deg].
        delta_q: |delta_q| at psi_opt (dimensionless).
        attitude_deg: Final base attitude (roll, pitch, yaw) [deg].
        time: What the paper says of its run time.
    """

    target: tuple[tuple[float, ...], ...]
    per_joint_deg: tuple[tuple[tuple[float, float], ...], ...]
    feasible_deg: tuple[tuple[float, float], ...]
    psi_opt_deg: float
    q_psi0_deg: tuple[float, ...]
    q_opt_deg: tuple[float, ...]
    delta_q: float
    attitude_deg: tuple[float, float, float]
    time: str


#: The paper's printed values (docs/paper.md says which of them are in error).
ZHOU2015_PRINTED = PaperExample(
    target=((0.105, 0.824, 0.557, 1.500), (0.653, 0.365, -0.663, 1.200), (-0.750, 0.433, -0.500, 0.700),
            (0.0, 0.0, 0.0, 1.0)),
    per_joint_deg=(((-180.0, 180.0),), ((-180.0, 180.0),), ((-159.454, 159.454),), ((-180.0, 180.0),),
                   ((-180.0, 116.769),), ((-180.0, 180.0),), ((-180.0, -38.236), (32.140, 180.0))),
    feasible_deg=((-159.454, -38.216), (32.143, 116.769)),
    psi_opt_deg=-96.452,
    q_psi0_deg=(15.479, 29.437, 0.0, 121.282, -95.001, 52.2726, 175.764),
    q_opt_deg=(70.389, 92.328, -97.949, 121.281, 89.096, 38.009, 28.5831),
    delta_q=0.1556,
    attitude_deg=(17.029, 5.658, 1.632),
    time="a few seconds; 100 times or more faster than earlier planning methods",
)

#: Mount of the arm's frame 0 relative to the satellite's centre of mass [m]
#: (paper section 6; docs/space-robot.md).
ZHOU2015_MOUNT = np.array([0.0, 0.850, 0.476])
#: How far the paper-style piece lengths may miss the DH distances they split [m].
CHAIN_LENGTH_TOL = 1e-9

#: Table 3 of Zhou et al. 2015 (docs/paper.md).
_ZHOU_MASS = (3.691, 60.416, 3.678, 35.653, 3.460, 2.624, 0.113)
_ZHOU_LENGTH = (0.130, 1.500, 0.120, 1.240, 0.220, 0.070, 0.010)
_ZHOU_IXX = (0.013, 13.556, 0.012, 1.235, 0.0619, 0.006, 2.55e-5)
_ZHOU_IYY = (0.005, 2.274, 0.010, 7.309, 0.028, 0.004, 2.55e-5)
_ZHOU_IZZ = (0.015, 15.756, 0.005, 6.104, 0.035, 0.004, 4.92e-5)
_ZHOU_TOTAL_MASS = 1146.347
#: I_0 of the paper with the garbled (2,3)/(3,2) entries -4.100/-5.000 replaced by their mean.
_ZHOU_SATELLITE_INERTIA = ((291.1, 10.16, -25.15), (10.16, 536.3, -4.55), (-25.15, -4.55, 669.6))


def zhou2015() -> SRSArm:
    """The 7-DOF space arm of Zhou et al. 2015, Tables 1-2.

    d_bs = 0.13, d_se = 1.62, d_ew = 1.46, d_wt = 0.08 m; limits (deg)
    (-170, -150, -150, 30, -170, -170, -170) to (170, 150, 150, 150, 170, 170, 170).
    DH frame 0 is the arm's world frame; the target of the paper's example is given
    relative to the satellite's centre of mass, see :func:`zhou2015_target`.
    """
    lo = np.radians([-170, -150, -150, 30, -170, -170, -170])
    hi = np.radians([170, 150, 150, 150, 170, 170, 170])
    return SRSArm("zhou2015", 0.13, 1.62, 1.46, 0.08, lo, hi)


def zhou2015_target(frame: str = "arm") -> NDArray[np.float64]:
    """The paper's target pose T_d, with its rotation projected onto SO(3).

    The printed matrix is rounded to 3 decimals (``|R^T R - I|`` ~ 1e-3), so it is
    replaced by the nearest rotation (SVD).

    Args:
        frame: "satellite" for the pose relative to the satellite's centre of mass,
            as printed; "arm" (default) for the same pose in the arm's frame 0,
            i.e. with the mount offset (0, 0.850, 0.476) m subtracted
            (docs/space-robot.md).
    """
    pose = rotation_from_matrix(np.array(ZHOU2015_PRINTED.target))
    if frame == "satellite":
        return pose
    if frame == "arm":
        pose[:3, 3] -= ZHOU2015_MOUNT
        return pose
    raise InvalidArgumentError("frame", frame, "'arm' or 'satellite'")


def zhou2015_q_start() -> NDArray[np.float64]:
    """Start joints of the paper's example: mid-range, (0, 0, 0, 90, 0, 0, 0) deg [rad]."""
    return zhou2015().mid_range.copy()


def iiwa14() -> SRSArm:
    """KUKA LBR iiwa 14 R820 on the SRS DH core.

    d_bs 0.360, d_se 0.420, d_ew 0.400, d_wt 0.126 m; limits +-170, +-120, +-170,
    +-120, +-170, +-120, +-175 deg. Joint signs and zeros are those of the DH core
    (the real controller's frames map on through its URDF: :func:`armangle.arm.urdf.arm_from_urdf`).
    """
    lim = np.radians([170, 120, 170, 120, 170, 120, 175])
    return SRSArm("iiwa14", 0.360, 0.420, 0.400, 0.126, -lim, lim)


def coms_from_chain_lengths(arm: SRSArm, lengths: ArrayLike) -> NDArray[np.float64]:
    r"""Link centres of mass for the paper's reading of Table 3 (docs/space-robot.md).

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
    frames = dh_frames(arm, arm.joints_from_dh(np.zeros(7)))
    # (start frame whose origin begins the segment, frame whose z is the segment axis,
    #  offset of the piece's start along the segment) for links 1..7.
    pieces = [(0, 0, 0.0), (1, 2, 0.0), (1, 2, lengths[1]), (3, 4, 0.0), (3, 4, lengths[3]), (5, 6, 0.0),
              (5, 6, lengths[5])]
    coms = np.empty((7, 3))
    for i, (origin, axis, start) in enumerate(pieces):
        point = frames[origin][:3, 3] + (start + 0.5 * lengths[i]) * frames[axis][:3, 2]
        link = frames[i + 1]
        coms[i] = link[:3, :3].T @ (point - link[:3, 3])
    # Round-off of cos(+-pi/2) leaves ~1e-18 m where the centre lies exactly on an axis.
    coms[np.abs(coms) < 1e-15 * max(arm.d_se, arm.d_ew)] = 0.0
    return coms


def zhou2015_space() -> SpaceRobot:
    r"""The free-floating space robot of Zhou et al. 2015 (Section 6, Table 3), as read
    by docs/space-robot.md.

    Assumptions, each one a reading of an ambiguous or garbled table:

    * Arm: :func:`zhou2015` (Tables 1-2).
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
      :class:`~armangle.robots.SpaceRobot` for another reading.
    * Satellite: mass 1146.347 - 109.635 = 1036.712 kg (system total minus the arm);
      inertia I_0 about the satellite's centre of mass, symmetrized: the printed
      (2,3) and (3,2) entries -4.100 and -5.000 are replaced by their mean -4.55.
    * The arm's frame 0 sits at r = (0, 0.850, 0.476) m from the satellite's centre of
      mass with axes parallel to the satellite's (``mount``), the paper's
      "position of the base with respect to the center of mass of the satellite".
    """
    arm = zhou2015()
    mass = np.array(_ZHOU_MASS)
    inertia = np.stack([np.diag(d) for d in zip(_ZHOU_IXX, _ZHOU_IYY, _ZHOU_IZZ, strict=True)])
    mount = np.eye(4)
    mount[:3, 3] = ZHOU2015_MOUNT
    return SpaceRobot(
        arm=arm,
        link_mass=mass,
        link_com=coms_from_chain_lengths(arm, _ZHOU_LENGTH),
        link_inertia=inertia,
        satellite_mass=_ZHOU_TOTAL_MASS - float(mass.sum()),
        satellite_inertia=np.array(_ZHOU_SATELLITE_INERTIA),
        mount=mount,
        name="zhou2015 space robot",
    )


class Preset(NamedTuple):
    """One row of the registry of preset robots (:data:`PRESETS`).

    Attributes:
        name: What ``--model`` and :func:`get` take.
        arm: Builds the arm.
        space_robot: Builds the arm on its satellite (None: an arm alone).
        target: The target pose of its example, in the arm's world frame (None: none).
        q_start: The start joints of its example [rad] (None: none).
        summary: One line on what it is.

    Examples:
        >>> from armangle import presets
        >>> row = presets.get("zhou2015")
        >>> print(row.arm().name, type(row.robot()).__name__, row.q_start().round(4))
        zhou2015 SpaceRobot [0.     0.     0.     1.5708 0.     0.     0.    ]
    """

    name: str
    arm: Callable[[], SRSArm]
    space_robot: Callable[[], SpaceRobot] | None = None
    target: Callable[[], NDArray[np.float64]] | None = None
    q_start: Callable[[], NDArray[np.float64]] | None = None
    summary: str = ""

    def robot(self) -> SRSArm | SpaceRobot:
        """The space robot where there is one, else the arm."""
        return self.space_robot() if self.space_robot is not None else self.arm()


#: The preset robots by name: the one list the command line, the viewer, the animation and
#: the tests read.
PRESETS: dict[str, Preset] = {
    "zhou2015": Preset("zhou2015", zhou2015, zhou2015_space, zhou2015_target, zhou2015_q_start,
                       "the space arm of Zhou et al. 2015 on its free-floating satellite"),
    "iiwa14": Preset("iiwa14", iiwa14, summary="KUKA LBR iiwa 14 R820"),
}


def get(name: str) -> Preset:
    """The preset named ``name``.

    Raises:
        InvalidArgumentError: No such preset (names the presets there are).

    Examples:
        >>> from armangle import presets
        >>> print(presets.get("iiwa14").arm().d_se)
        0.42
    """
    row = PRESETS.get(name)
    if row is None:
        raise InvalidArgumentError("model", name, f"one of {names()}")
    return row


def names(space_robot: bool = False) -> tuple[str, ...]:
    """The presets' names, sorted (``space_robot``: those with a satellite).

    Examples:
        >>> from armangle import presets
        >>> print(presets.names(), presets.names(space_robot=True))
        ('iiwa14', 'zhou2015') ('zhou2015',)
    """
    return tuple(sorted(n for n, r in PRESETS.items() if r.space_robot is not None or not space_robot))
