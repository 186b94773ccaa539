r"""Import an SRS arm from a URDF and map it onto the DH core of docs/conventions.md.

The steps, each a function of its own:

1. :func:`~armangle.arm._urdf_chain.chain_from_urdf` reads the file (with ``yourdfpy``, the optional extra
   ``armangle[urdf]``) and walks the kinematic tree from ``tip_link`` up to
   ``root_link``. Fixed joints are folded into the next joint's placement; the chain
   must hold exactly 7 revolute (or continuous) joints and nothing that moves
   otherwise. :func:`chain_fk` is that chain's own forward kinematics.
2. :func:`srs_geometry` takes every joint axis as a line in the zero configuration and
   checks the SRS structure that the DH core ``T_i = Rz(theta_i) Tz(d_i) Rx(alpha_i)``
   with ``a_i = 0`` and ``d = (d_bs, 0, d_se, 0, d_ew, 0, d_wt)`` needs:

   * consecutive axes are perpendicular (``alpha_i = +-pi/2``);
   * consecutive axes intersect (``a_i = 0``), and on each even axis 2, 4, 6 the two
     neighbours cross it at one point (``d_2 = d_4 = d_6 = 0``): axes 1-2-3 meet in the
     shoulder, 5-6-7 in the wrist, and axis 4 meets axes 3 and 5 at one elbow point,
     i.e. it crosses the shoulder-wrist line with no elbow offset.

   These quantities do not depend on the configuration (each pair of axes is fixed in
   one link), so checking them at q = 0 checks them for every q. The shoulder, elbow
   and wrist points are then the least-squares common points of axes (1, 2, 3),
   (3, 4, 5) and (5, 6, 7).
3. :func:`arm_from_urdf` builds the DH frames
   from those points and axes, reads off the lengths, the per-joint sign and zero
   offset (``theta = joint_sign * q + joint_offset``), the DH frame 0 transform (DH frame 0 in
   ``root_link``) and the tool transform (``tip_link`` in DH frame 7), and verifies that
   the result reproduces :func:`chain_fk`.
4. :func:`link_inertials_from_urdf` and :func:`space_robot_from_urdf` re-express the
   links' inertials in the DH frames, so that a :class:`~armangle.SpaceRobot` can be built
   from a URDF plus a satellite.

Choices where the geometry leaves freedom: DH frame 0 sits on axis 1 at the foot of the
perpendicular from ``root_link``'s origin, with its x axis as close to ``root_link``'s as
possible; the even joints 2, 4, 6 keep the URDF's axis direction (sign +1); joints 1, 3,
5, 7 take the direction that makes d_bs, d_se, d_ew, d_wt non-negative; the flange (DH
frame 7's origin) is the foot of ``tip_link``'s origin on axis 7, and its x axis is as
close to ``tip_link``'s as possible, so that a tip frame on axis 7 gets an identity
tool transform.
"""

from __future__ import annotations

import os
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.arm._urdf_chain import URDFChain, chain_fk, chain_from_urdf
from armangle.arm.dh import DH_ALPHA
from armangle.arm.kinematics import fk
from armangle.exceptions import NotSRSError, URDFError
from armangle.robots import SpaceRobot, SRSArm

__all__ = [
    "SRS_TOL",
    "LinkInertials",
    "SRSGeometry",
    "URDFChain",
    "arm_from_urdf",
    "chain_fk",
    "chain_from_urdf",
    "link_inertials_from_urdf",
    "space_robot_from_urdf",
    "srs_geometry",
]

#: Default tolerance of the SRS check: axes may miss by ``SRS_TOL`` times the arm's
#: size (the summed distances between consecutive joint origins and the tip) and be off
#: perpendicular by ``SRS_TOL`` rad. URDFs print their numbers to 10-12 digits
#: (pi/2 as 1.57079632679, a 5e-12 rad error), which gives misses of ~1e-11 relative,
#: while the offsets of real non-SRS arms are millimetres (Franka's 0.0825 m elbow
#: offset, Sawyer's 0.081 m shoulder offset), >= 1e-3 relative. An accepted miss of
#: delta lets armangle's FK differ from the URDF's by about delta, so 1e-6 keeps the
#: model at micrometre fidelity; a URDF whose angles are rounded to 4 decimals
#: (1.5708, 4e-6 rad off) needs ``tol=1e-5`` and then matches to some micrometres.
SRS_TOL = 1e-6
#: The mapped arm's FK must reproduce the chain's within this many times the accepted
#: miss (a guard against a wrong mapping; ~6 joints each add about one miss).
_FK_GUARD = 20.0
class SRSGeometry(NamedTuple):
    """The SRS structure of a chain in its zero configuration, in ``root_link`` coordinates.

    Attributes:
        axis_points: A point on each joint axis (the joint frame's origin) [m], shape (7, 3).
        axis_directions: Unit direction of each axis, shape (7, 3).
        shoulder: Least-squares common point of axes 1, 2, 3 [m], shape (3,).
        elbow: Least-squares common point of axes 3, 4, 5 [m], shape (3,).
        wrist: Least-squares common point of axes 5, 6, 7 [m], shape (3,).
        size: The arm's size used to scale the distance tolerance [m].
        checks: Every check as ``(what, axes, value, unit)``, passed or not.
    """

    axis_points: NDArray[np.float64]
    axis_directions: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    elbow: NDArray[np.float64]
    wrist: NDArray[np.float64]
    size: float
    checks: list[tuple[str, tuple[int, ...], float, str]]


class LinkInertials(NamedTuple):
    """Inertials of links 1..7 in armangle's DH frames (the convention of :class:`SpaceRobot`).

    Attributes:
        mass: [kg], shape (7,).
        com: Centre of mass of link i in DH frame i [m], shape (7, 3).
        inertia: Inertia about the centre of mass in frame i's axes [kg m^2], shape (7, 3, 3).
    """

    mass: NDArray[np.float64]
    com: NDArray[np.float64]
    inertia: NDArray[np.float64]


# -- reading ------------------------------------------------------------------------


def _common_point(points: NDArray[np.float64], dirs: NDArray[np.float64]) -> NDArray[np.float64]:
    """Least-squares point nearest to the lines (points[k], dirs[k])."""
    proj = np.eye(3) - dirs[:, :, None] * dirs[:, None, :]
    return np.linalg.solve(proj.sum(axis=0), np.einsum("kij,kj->i", proj, points))


def _feet(p1: Any, a1: Any, p2: Any, a2: Any) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """Distance of two lines and the feet of their common normal on each (unit directions)."""
    w = p1 - p2
    b, d, e = a1 @ a2, a1 @ w, a2 @ w
    denom = 1.0 - b * b
    if denom < 1e-12:  # parallel: no unique common normal
        dist = float(np.linalg.norm(w - e * a2))
        return dist, p1, p2 + e * a2
    t1, t2 = (b * e - d) / denom, (e - b * d) / denom
    foot1, foot2 = p1 + t1 * a1, p2 + t2 * a2
    return float(np.linalg.norm(foot1 - foot2)), foot1, foot2


def srs_geometry(chain: URDFChain, tol: float = SRS_TOL) -> SRSGeometry:
    """Check the SRS structure of a 7R chain and locate its shoulder, elbow and wrist.

    Args:
        chain: From :func:`chain_from_urdf`.
        tol: Relative tolerance: distances up to ``tol`` times the arm's size and
            angles up to ``tol`` rad pass (see :data:`SRS_TOL`).

    Raises:
        NotSRSError: Naming every check that fails: which axes miss and by how much.
    """
    frames = np.eye(4)
    points, dirs = [], []
    for i in range(7):
        frames = frames @ chain.placements[i]
        points.append(frames[:3, 3])
        dirs.append(frames[:3, :3] @ chain.axes[i])
    p, a = np.array(points), np.array(dirs)
    tip = (frames @ chain.tip_placement)[:3, 3]
    size = float(np.linalg.norm(np.diff(np.vstack([p, tip]), axis=0), axis=1).sum())
    length_tol = tol * max(size, np.finfo(float).tiny)

    checks: list[tuple[str, tuple[int, ...], float, str]] = []
    for i in range(6):
        angle = float(np.arcsin(min(1.0, abs(a[i] @ a[i + 1]))))
        checks.append((f"axes {i + 1} and {i + 2} are off perpendicular", (i + 1, i + 2), angle, "rad"))
    for label, (j, k, m) in (("shoulder", (0, 1, 2)), ("elbow", (2, 3, 4)), ("wrist", (4, 5, 6))):
        d_jk, _, foot_j = _feet(p[j], a[j], p[k], a[k])
        d_km, foot_m, _ = _feet(p[k], a[k], p[m], a[m])
        checks.append((f"{label}: axes {j + 1} and {k + 1} miss each other", (j + 1, k + 1), d_jk, "m"))
        checks.append((f"{label}: axes {k + 1} and {m + 1} miss each other", (k + 1, m + 1), d_km, "m"))
        gap = float(np.linalg.norm(foot_j - foot_m))
        checks.append(
            (
                f"{label}: axes {j + 1} and {m + 1} cross axis {k + 1} at points apart",
                (j + 1, k + 1, m + 1),
                gap,
                "m",
            )
        )
    failed = [c for c in checks if c[2] > (tol if c[3] == "rad" else length_tol)]
    if failed:
        raise NotSRSError(failed, length_tol, tol)
    shoulder = _common_point(p[0:3], a[0:3])
    elbow = _common_point(p[2:5], a[2:5])
    wrist = _common_point(p[4:7], a[4:7])
    for name, x, y in (("shoulder and elbow", shoulder, elbow), ("elbow and wrist", elbow, wrist)):
        if np.linalg.norm(x - y) <= length_tol:
            raise NotSRSError(
                [(f"the {name} coincide: distance", (), float(np.linalg.norm(x - y)), "m")], length_tol, tol
            )
    return SRSGeometry(p, a, shoulder, elbow, wrist, size, checks)


# -- the mapping onto the DH core -----------------------------------------------------


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return v / np.linalg.norm(v)


def _perpendicular_part(
    v: NDArray[np.float64], z: NDArray[np.float64], fallback: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Unit vector of v's part perpendicular to z (fallback's if v is nearly along z)."""
    w = v - (v @ z) * z
    if np.linalg.norm(w) < 1e-6:
        w = fallback - (fallback @ z) * z
    return _unit(w)


def _frame(
    x: NDArray[np.float64], z: NDArray[np.float64], origin: NDArray[np.float64]
) -> NDArray[np.float64]:
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2], out[:3, 3] = x, np.cross(z, x), z, origin
    return out


def _rigid_inverse(pose: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.eye(4)
    out[:3, :3] = pose[:3, :3].T
    out[:3, 3] = -pose[:3, :3].T @ pose[:3, 3]
    return out


def _dh_frames_at_zero(
    chain: URDFChain, geom: SRSGeometry
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """DH frames 0..7 at q = 0 in ``root_link``, (8, 4, 4); joint signs (7,); d (7,);
    zero offsets (7,)."""
    p, a = geom.axis_points, geom.axis_directions
    tip = chain_fk(chain, np.zeros(7))
    origin0 = p[0] + ((-p[0]) @ a[0]) * a[0]
    sign = np.ones(7)
    sign[0] = 1.0 if (geom.shoulder - origin0) @ a[0] >= 0 else -1.0
    sign[2] = 1.0 if (geom.elbow - geom.shoulder) @ a[2] >= 0 else -1.0
    sign[4] = 1.0 if (geom.wrist - geom.elbow) @ a[4] >= 0 else -1.0
    sign[6] = 1.0 if (tip[:3, 3] - geom.wrist) @ a[6] >= 0 else -1.0
    z = sign[:, None] * a  # z_{i-1} of DH frame i-1 is joint i's axis
    d = np.zeros(7)
    d[0] = (geom.shoulder - origin0) @ z[0]
    d[2] = (geom.elbow - geom.shoulder) @ z[2]
    d[4] = (geom.wrist - geom.elbow) @ z[4]
    d[6] = (tip[:3, 3] - geom.wrist) @ z[6]
    frames = [_frame(_perpendicular_part(np.eye(3)[0], z[0], np.eye(3)[1]), z[0], origin0)]
    origin = origin0
    for i in range(1, 7):
        # alpha_i = -pi/2 gives x_i = z_i x z_{i-1}, alpha_i = +pi/2 gives z_{i-1} x z_i.
        x = np.cross(z[i], z[i - 1]) if DH_ALPHA[i - 1] < 0 else np.cross(z[i - 1], z[i])
        origin = origin + d[i - 1] * z[i - 1]
        frames.append(_frame(_unit(x), z[i], origin))
    origin = origin + d[6] * z[6]
    frames.append(_frame(_perpendicular_part(tip[:3, 0], z[6], tip[:3, 1]), z[6], origin))
    offsets = np.array(
        [
            np.arctan2(
                z[i] @ np.cross(frames[i][:3, 0], frames[i + 1][:3, 0]),
                frames[i][:3, 0] @ frames[i + 1][:3, 0],
            )
            for i in range(7)
        ]
    )
    return np.stack(frames), sign, d, offsets


def arm_from_urdf(
    path: str | os.PathLike[str],
    root_link: str | None = None,
    tip_link: str | None = None,
    tol: float = SRS_TOL,
    name: str | None = None,
) -> SRSArm:
    """An :class:`SRSArm` whose FK equals the URDF's pose of ``tip_link`` in ``root_link``.

    The arm's world frame is ``root_link``, its joints are the URDF's joints (same zero,
    same direction, same limits): ``fk(arm, q)`` is the URDF's FK of q.

    Args:
        path: The URDF file.
        root_link: First link of the chain (the arm's world frame); default the root.
        tip_link: Last link (the tool); default the only leaf below ``root_link``.
        tol: Tolerance of the SRS check, see :data:`SRS_TOL`.
        name: The arm's label; default the URDF's robot name.

    Raises:
        URDFError: See :func:`chain_from_urdf`.
        NotSRSError: The axes miss the SRS structure by more than ``tol``
            (see :func:`srs_geometry`).

    Examples:
        >>> import tempfile, pathlib
        >>> import numpy as np
        >>> import armangle
        >>> from armangle import presets
        >>> from armangle.bench.dh_urdf import write_urdf
        >>> path = write_urdf(presets.iiwa14(), pathlib.Path(tempfile.mkdtemp()) / 'iiwa.urdf')
        >>> arm = armangle.arm_from_urdf(path)
        >>> q = np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> print(np.abs(armangle.fk(arm, q) - armangle.fk(presets.iiwa14(), q)).max() < 1e-9)
        True
    """
    chain = chain_from_urdf(path, root_link, tip_link)
    return _arm_from_chain(chain, tol, name)[0]


def _arm_from_chain(chain: URDFChain, tol: float, name: str | None) -> tuple[SRSArm, NDArray[np.float64]]:
    """The arm and its DH frames 0..7 at q = 0 in ``root_link``, shape (8, 4, 4)."""
    geom = srs_geometry(chain, tol)
    frames, sign, d, offsets = _dh_frames_at_zero(chain, geom)
    tool = _rigid_inverse(frames[7]) @ chain_fk(chain, np.zeros(7))
    tool[3] = (0.0, 0.0, 0.0, 1.0)
    arm = SRSArm(
        name or chain.name,
        d[0],
        d[2],
        d[4],
        d[6],
        chain.lower,
        chain.upper,
        joint_sign=sign,
        joint_offset=offsets,
        dh0_transform=frames[0],
        tool_transform=tool,
    )
    q = np.random.default_rng(0).uniform(chain.lower, chain.upper, size=(32, 7))
    miss = float(np.abs(fk(arm, q) - chain_fk(chain, q)).max())
    bound = _FK_GUARD * tol * max(1.0, geom.size)
    if miss > bound:
        raise NotSRSError([("the DH model's FK misses the URDF's", (), miss, "m")], tol * geom.size, tol)
    return arm, frames


# -- inertials ------------------------------------------------------------------------


def link_inertials_from_urdf(
    path: str | os.PathLike[str],
    root_link: str | None = None,
    tip_link: str | None = None,
    tol: float = SRS_TOL,
) -> tuple[SRSArm, LinkInertials]:
    """The arm of :func:`arm_from_urdf` and its links' inertials in its DH frames.

    Body i is joint i's child link together with every link attached to it through
    fixed joints (for body 7 that includes ``tip_link`` and whatever is fixed to it),
    lumped by the parallel-axis theorem. Links behind a moving joint that is not in
    the chain (a gripper's fingers) and the links before joint 1 (the arm's mounting base) are left out.

    Raises:
        URDFError, NotSRSError: As :func:`arm_from_urdf`; URDFError also if a body has
            no mass.
    """
    chain = chain_from_urdf(path, root_link, tip_link)
    arm, frames = _arm_from_chain(chain, tol, None)
    massless = [chain.link_names[i] for i in range(7) if chain.link_mass[i] <= 0.0]
    if massless:
        raise URDFError(
            f"links {massless} (with their fixed children) have no mass; each moving body needs one"
        )
    child = np.eye(4)
    com, inertia = [], []
    for i in range(7):
        child = child @ chain.placements[i]
        dh_from_child = _rigid_inverse(frames[i + 1]) @ child
        rot = dh_from_child[:3, :3]
        com.append(rot @ chain.link_com[i] + dh_from_child[:3, 3])
        inertia.append(rot @ chain.link_inertia[i] @ rot.T)
    return arm, LinkInertials(chain.link_mass.copy(), np.stack(com), np.stack(inertia))


def space_robot_from_urdf(
    path: str | os.PathLike[str],
    *,
    satellite_mass: float,
    satellite_inertia: ArrayLike,
    mount: ArrayLike,
    root_link: str | None = None,
    tip_link: str | None = None,
    tol: float = SRS_TOL,
    name: str | None = None,
) -> SpaceRobot:
    """A :class:`~armangle.robots.SpaceRobot` from a URDF arm plus a satellite.

    Args:
        path: The URDF file.
        satellite_mass: Mass of the satellite [kg].
        satellite_inertia: Its inertia about its centre of mass, in satellite axes [kg m^2],
            shape (3, 3).
        mount: Pose of ``root_link`` in the satellite frame (origin at the satellite's centre of
            mass), shape (4, 4) (translation [m]).
        root_link: First link of the chain; default the root.
        tip_link: Last link; default the only leaf below ``root_link``.
        tol: Tolerance of the SRS check, see :data:`SRS_TOL`.
        name: A label; default the URDF's robot name.

    Raises:
        URDFError, NotSRSError: See :func:`link_inertials_from_urdf`.
        InvalidInertiaError, InvalidMassError: A body no rigid body can be.

    Examples:
        >>> import tempfile, pathlib
        >>> import numpy as np
        >>> import armangle
        >>> from armangle import presets
        >>> from armangle.bench.dh_urdf import write_urdf
        >>> path = write_urdf(presets.iiwa14(), pathlib.Path(tempfile.mkdtemp()) / 'iiwa.urdf')
        >>> robot = armangle.space_robot_from_urdf(
        ...     path, satellite_mass=500.0, satellite_inertia=np.diag([50.0, 60.0, 70.0]), mount=np.eye(4))
        >>> print(type(robot).__name__, robot.link_mass)
        SpaceRobot [1. 1. 1. 1. 1. 1. 2.]
    """
    arm, inertials = link_inertials_from_urdf(path, root_link, tip_link, tol)
    return SpaceRobot(
        arm=arm,
        link_mass=inertials.mass,
        link_com=inertials.com,
        link_inertia=inertials.inertia,
        satellite_mass=satellite_mass,
        satellite_inertia=np.asarray(satellite_inertia, dtype=float),
        mount=np.asarray(mount, dtype=float),
        name=name or arm.name,
    )
