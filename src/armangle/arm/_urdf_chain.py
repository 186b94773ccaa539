"""Read a URDF's 7R chain (the first step of :mod:`armangle.arm.urdf`).

:func:`chain_from_urdf` reads the file (with ``yourdfpy``, the optional extra
``armangle[urdf]``) and walks the kinematic tree from ``tip_link`` up to ``root_link``.
Fixed joints are folded into the next joint's placement; the chain must hold exactly 7
revolute (or continuous) joints and nothing that moves otherwise. :func:`chain_fk` is
that chain's own forward kinematics, against which the SRS model is verified.
"""

from __future__ import annotations

import os
from collections import defaultdict, deque
from typing import Any, NamedTuple
from xml.etree import ElementTree

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.exceptions import URDFError

__all__ = ["URDFChain", "chain_fk", "chain_from_urdf"]

_MOVING = ("revolute", "continuous")


class URDFChain(NamedTuple):
    """The 7R chain from ``root_link`` to ``tip_link``, fixed joints folded in.

    Its FK (:func:`chain_fk`) is ``P_1 R(a_1, q_1) P_2 R(a_2, q_2) ... P_7 R(a_7, q_7) P_tip``
    with ``R(a, q)`` the rotation by q about the unit axis a.

    Attributes:
        name: The robot's name in the URDF.
        root_link: Name of the chain's first link.
        tip_link: Name of the tip link.
        joint_names: The 7 moving joints, base to tip.
        link_names: The child link of each moving joint.
        placements: ``P_i``: pose of joint i's frame in joint i-1's child frame
            (``root_link`` for i = 1), shape (7, 4, 4) (translations [m]).
        axes: Unit axis of each joint in its own frame, shape (7, 3).
        tip_placement: Pose of ``tip_link`` in joint 7's child frame, shape (4, 4)
            (translation [m]).
        lower: Lower joint limits [rad], shape (7,) (-pi for a continuous joint).
        upper: Upper joint limits [rad], shape (7,) (pi for a continuous joint).
        link_mass: Mass of each moving body [kg], shape (7,): the child link of joint i
            and every link attached to it through fixed joints (0 where none has an
            inertial).
        link_com: Its centre of mass in joint i's child frame [m], shape (7, 3).
        link_inertia: Its inertia about that centre of mass, in joint i's child frame
            axes [kg m^2], shape (7, 3, 3).
    """

    name: str
    root_link: str
    tip_link: str
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    placements: NDArray[np.float64]
    axes: NDArray[np.float64]
    tip_placement: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    link_mass: NDArray[np.float64]
    link_com: NDArray[np.float64]
    link_inertia: NDArray[np.float64]


def _load(path: str | os.PathLike[str]) -> Any:
    try:
        import yourdfpy
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("reading a URDF needs yourdfpy: pip install 'armangle[urdf]'") from exc
    try:
        # yourdfpy silently recovers from malformed XML; a strict parse first refuses it.
        ElementTree.parse(os.fspath(path))
        return yourdfpy.URDF.load(
            os.fspath(path),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except (OSError, ValueError, SyntaxError, KeyError, AttributeError, TypeError) as exc:
        raise URDFError(f"cannot read URDF {os.fspath(path)!r}: {exc}") from exc


def _transform(origin: Any) -> NDArray[np.float64]:
    return np.eye(4) if origin is None else np.array(origin, dtype=float)


def _lumped_inertial(
    start: str, links: dict[str, Any], children: dict[str, list[Any]]
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """Mass, CoM and inertia about the CoM (in ``start``'s frame) of ``start`` and every
    link attached to it through fixed joints."""
    parts = []
    queue: deque[tuple[str, NDArray[np.float64]]] = deque([(start, np.eye(4))])
    while queue:
        name, pose = queue.popleft()
        inertial = links[name].inertial
        if inertial is not None and inertial.mass is not None and float(inertial.mass) > 0.0:
            frame = pose @ _transform(inertial.origin)
            inertia = (
                np.zeros((3, 3)) if inertial.inertia is None else np.array(inertial.inertia, dtype=float)
            )
            rot = frame[:3, :3]
            parts.append((float(inertial.mass), frame[:3, 3], rot @ inertia @ rot.T))
        for joint in children[name]:
            if joint.type == "fixed":
                queue.append((joint.child, pose @ _transform(joint.origin)))
    if not parts:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    mass = sum((m for m, _, _ in parts), 0.0)
    com = sum((m * c for m, c, _ in parts), np.zeros(3)) / mass
    inertia = np.zeros((3, 3))
    for m, c, i_c in parts:
        r = c - com
        inertia += i_c + m * (r @ r * np.eye(3) - np.outer(r, r))  # parallel-axis theorem
    return mass, com, inertia


def chain_from_urdf(
    path: str | os.PathLike[str], root_link: str | None = None, tip_link: str | None = None
) -> URDFChain:
    """Read the 7R chain between two links of a URDF.

    Args:
        path: The URDF file.
        root_link: Where the chain starts; default the tree's root.
        tip_link: Where it ends; default the only leaf below ``root_link``.

    Raises:
        URDFError: The file cannot be read, a link does not exist, ``tip_link`` is not
            below ``root_link``, or the chain does not hold exactly 7 revolute or
            continuous joints (a prismatic, planar or floating joint, or a mimic joint,
            in the chain is an error too).
    """
    robot = _load(path).robot
    links = {link.name: link for link in robot.links}
    parent_joint = {joint.child: joint for joint in robot.joints}
    children: dict[str, list[Any]] = defaultdict(list)
    for joint in robot.joints:
        children[joint.parent].append(joint)
    known = ", ".join(sorted(links))
    roots = [name for name in links if name not in parent_joint]
    if root_link is None:
        if len(roots) != 1:
            raise URDFError(f"the URDF has roots {roots}; name root_link (one of: {known})")
        root_link = roots[0]
    for role, name in (("root_link", root_link), ("tip_link", tip_link)):
        if name is not None and name not in links:
            raise URDFError(f"{role} {name!r} is not a link of the URDF; its links are: {known}")
    if tip_link is None:
        leaves, stack = [], [root_link]
        while stack:
            name = stack.pop()
            below = [j.child for j in children[name]]
            leaves += [] if below else [name]
            stack += below
        if len(leaves) != 1:
            raise URDFError(f"links {sorted(leaves)} are leaves below {root_link!r}; name tip_link")
        tip_link = leaves[0]

    path_joints: list[Any] = []
    link = tip_link
    while link != root_link:
        joint = parent_joint.get(link)
        if joint is None:
            up = " <- ".join([tip_link] + [j.parent for j in path_joints])
            raise URDFError(f"tip_link {tip_link!r} is not below root_link {root_link!r} (chain {up})")
        path_joints.append(joint)
        link = joint.parent
    path_joints.reverse()

    bad = [f"{j.name} ({j.type})" for j in path_joints if j.type not in (*_MOVING, "fixed")]
    moving = [j for j in path_joints if j.type in _MOVING]
    if bad or len(moving) != 7:
        problem = f"joints of unsupported type {bad}" if bad else f"{len(moving)} moving joints"
        raise URDFError(
            f"the chain {root_link!r} -> {tip_link!r} must have exactly 7 revolute or continuous "
            f"joints and no other moving ones; it has {problem}: {[j.name for j in moving]}"
        )
    mimic = [j.name for j in moving if j.mimic is not None]
    if mimic:
        raise URDFError(f"joints {mimic} of the chain are mimic joints; the 7 joints must be independent")

    placements, axes, lower, upper = [], [], [], []
    acc = np.eye(4)
    for joint in path_joints:
        acc = acc @ _transform(joint.origin)
        if joint.type == "fixed":
            continue
        axis = np.array([1.0, 0.0, 0.0] if joint.axis is None else joint.axis, dtype=float)
        norm = np.linalg.norm(axis)
        if not np.isfinite(norm) or norm == 0.0:
            raise URDFError(f"joint {joint.name!r} has the axis {axis.tolist()}")
        placements.append(acc)
        axes.append(axis / norm)
        acc = np.eye(4)
        if joint.type == "continuous":
            lower.append(-np.pi)
            upper.append(np.pi)
        elif joint.limit is None or joint.limit.lower is None or joint.limit.upper is None:
            raise URDFError(f"revolute joint {joint.name!r} has no <limit lower upper>")
        else:
            lower.append(float(joint.limit.lower))
            upper.append(float(joint.limit.upper))

    inertials = [_lumped_inertial(j.child, links, children) for j in moving]
    return URDFChain(
        name=str(robot.name),
        root_link=root_link,
        tip_link=tip_link,
        joint_names=tuple(j.name for j in moving),
        link_names=tuple(j.child for j in moving),
        placements=np.stack(placements),
        axes=np.stack(axes),
        tip_placement=acc,
        lower=np.array(lower),
        upper=np.array(upper),
        link_mass=np.array([m for m, _, _ in inertials]),
        link_com=np.stack([c for _, c, _ in inertials]),
        link_inertia=np.stack([i for _, _, i in inertials]),
    )


def _axis_rotations(axes: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rodrigues: rotations by q (..., 7) about the unit axes (7, 3), shape (..., 7, 3, 3)."""
    k = np.zeros((7, 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axes[:, 2], axes[:, 1], -axes[:, 0]
    k -= np.swapaxes(k, -1, -2)
    s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def chain_fk(chain: URDFChain, q: ArrayLike) -> NDArray[np.float64]:
    """Pose of ``tip_link`` in ``root_link`` for joints q (the URDF's own FK).

    Args:
        chain: From :func:`chain_from_urdf`.
        q: Joint values [rad], shape (..., 7).

    Returns:
        Poses, shape (..., 4, 4) (translations [m]).
    """
    q = np.asarray(q, dtype=float)
    rot = _axis_rotations(chain.axes, q)
    pose = np.broadcast_to(np.eye(4), (*q.shape[:-1], 4, 4)).copy()
    step = np.zeros((*q.shape[:-1], 4, 4))
    step[..., 3, 3] = 1.0
    for i in range(7):
        step[..., :3, :3] = rot[..., i, :, :]
        pose = pose @ chain.placements[i] @ step
    return pose @ chain.tip_placement


# -- the SRS check ------------------------------------------------------------------


