"""A collision scene from a URDF's ``<collision>`` elements (:func:`urdf_scene`).

The geometry is read by pinocchio's geometry model (``pin.buildGeomFromUrdf``, which loads
meshes through coal) and mapped onto the arm's DH frames: a body fixed to joint i's child
link (or to a link fixed to it) moves with DH frame i, a body on the chain's root link (or
anything fixed to it) sits in DH frame 0, which is fixed to the base (so that it is joint 1's
link's neighbour, a pair the scene does not check). The pose of each body in
its DH frame is taken at the zero configuration, where both the URDF's placements and the
DH frames are known (:func:`armangle.arm.urdf.arm_from_urdf` maps the chain); it is the same
at every configuration because both move rigidly with joint i.

Shapes: a sphere becomes our :class:`~armangle.collision.shapes.Capsule`
(closed-form distances); a box on the root link our ``Box``; a box on a moving link, a
cylinder and every mesh a :class:`~armangle.collision.shapes.Convex` (coal's distances): a
mesh by its convex hull (coal's), which contains it, so a pair reported free is free for the
meshes too. Scales in the URDF apply (pinocchio scales the vertices).

Before pinocchio is asked, the file's ``<collision>`` elements are checked here, so that bad
input names its link: a mesh file that does not exist raises
:class:`~armangle.exceptions.URDFError`, as does a size that is not a positive finite number
(box size, radius, length, mesh scale).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armangle.arm.kinematics import dh_frames, fk
from armangle.arm.urdf import arm_from_urdf, chain_fk, chain_from_urdf
from armangle.collision.scene import CollisionScene
from armangle.collision.shapes import WORLD, Body, Box, Capsule, Convex
from armangle.exceptions import InvalidArgumentError, URDFError
from armangle.robots import SRSArm

__all__ = ["check_collision_elements", "urdf_bodies", "urdf_scene"]

_F = NDArray[np.float64]
#: The attributes of each primitive that must be positive finite numbers.
_SIZES = {"box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",)}


def _numbers(text: str | None, link: str, what: str) -> list[float]:
    try:
        values = [float(v) for v in (text or "").split()]
    except ValueError:
        raise URDFError(f"link {link!r}: {what} {text!r} is not a list of numbers") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise URDFError(f"link {link!r}: {what} {text!r} must be positive finite numbers [m]")
    return values


def _mesh_path(filename: str, base: Path, package_dirs: Sequence[Path]) -> list[Path]:
    """The places a mesh's filename may refer to."""
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        tail = rest.split("/", 1)[1] if "/" in rest else rest
        return [d / rest for d in package_dirs] + [d / tail for d in package_dirs] + [base / tail]
    if filename.startswith("file://"):
        return [Path(filename[len("file://"):])]
    p = Path(filename)
    return [p] if p.is_absolute() else [base / p]


def check_collision_elements(path: str | os.PathLike[str], package_dirs: Iterable[str | os.PathLike[str]] = ()
                             ) -> list[tuple[str, str]]:
    """Check every ``<collision>`` element of a URDF; return (link, geometry kind) of each.

    Raises:
        URDFError: The file cannot be parsed, a mesh file does not exist, or a size or a
            scale is not a positive finite number (each naming the link).
    """
    file = Path(path)
    try:
        root = ET.parse(file).getroot()
    except (OSError, ET.ParseError) as exc:
        raise URDFError(f"cannot read the URDF {str(file)!r}: {exc}") from None
    dirs = [Path(d) for d in package_dirs] + [file.parent]
    found = []
    for link in root.iter("link"):
        name = link.get("name", "?")
        for col in link.findall("collision"):
            geom = col.find("geometry")
            shape = None if geom is None else next(iter(geom), None)
            if shape is None:
                raise URDFError(f"link {name!r}: a <collision> without a geometry")
            kind = shape.tag
            if kind in _SIZES:
                for attr in _SIZES[kind]:
                    _numbers(shape.get(attr), name, f"{kind} {attr}")
            elif kind == "mesh":
                filename = shape.get("filename") or ""
                if not any(p.is_file() for p in _mesh_path(filename, file.parent, dirs)):
                    raise URDFError(f"link {name!r}: mesh file {filename!r} not found")
                if shape.get("scale") is not None:
                    _numbers(shape.get("scale"), name, "mesh scale")
            elif kind == "capsule":  # some tools write it; URDF has none, and its parsers refuse it
                raise URDFError(f"link {name!r}: <capsule> is not a URDF geometry (URDF has box, cylinder, "
                                "sphere and mesh); add the capsule to the scene instead "
                                "(CollisionScene.add with a Body of a Capsule)")
            else:
                raise URDFError(f"link {name!r}: unknown collision geometry <{kind}>")
            found.append((name, kind))
    return found


def _corners(lo: _F, hi: _F) -> _F:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _shape(geometry: object, pose: _F, frame: int, link: str) -> Capsule | Box | Convex:
    """Our shape of a coal geometry at ``pose`` in its frame."""
    import coal  # type: ignore[import-untyped]

    if isinstance(geometry, coal.Sphere):
        return Capsule(pose[:3, 3], pose[:3, 3], float(geometry.radius))
    if isinstance(geometry, coal.Box) and frame in (WORLD, 0):
        return Box(np.array(geometry.halfSide, dtype=float), pose)
    if isinstance(geometry, coal.BVHModelBase):
        geometry.buildConvexHull(True, "Qt")
        hull = geometry.convex
        if hull is None:
            raise URDFError(f"link {link!r}: the mesh has no convex hull (too few points not in a plane)")
        geometry = hull
    geom: Any = geometry
    geom.computeLocalAABB()
    box = geom.aabb_local
    return Convex(geometry, pose, _corners(np.array(box.min_), np.array(box.max_)))


def urdf_bodies(arm: SRSArm, path: str | os.PathLike[str], root_link: str | None = None,
                tip_link: str | None = None,
                package_dirs: Iterable[str | os.PathLike[str]] = ()) -> list[Body]:
    """The URDF's collision bodies on ``arm``'s frames (``arm`` from :func:`arm_from_urdf` of the
    same file and links): each named as pinocchio names its geometry object.

    Raises:
        URDFError: Bad ``<collision>`` input (:func:`check_collision_elements`), pinocchio
            failing to read the file, or a body on a link that moves with a joint outside
            the chain.
        InvalidArgumentError: ``arm`` is not this URDF's arm.
    """
    import pinocchio as pin

    dirs = [str(d) for d in package_dirs]
    check_collision_elements(path, dirs)
    chain = chain_from_urdf(path, root_link, tip_link)
    q_test = np.linspace(-0.9, 0.8, 7)
    if np.abs(fk(arm, q_test) - chain_fk(chain, q_test)).max() > 1e-6:
        raise InvalidArgumentError("arm", arm.name, "the arm of this URDF (armangle.arm_from_urdf)")
    try:
        model = pin.buildModelFromUrdf(str(path))
        geoms = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION,
                                      package_dirs=dirs + [str(Path(path).parent)])
    except (RuntimeError, ValueError) as exc:
        raise URDFError(f"pinocchio cannot read the collision geometry of {str(path)!r}: {exc}") from None
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    root_pose = data.oMf[model.getFrameId(chain.root_link)].homogeneous
    to_root = np.linalg.inv(root_pose)
    dh0 = arm.dh0_transform @ dh_frames(arm, np.zeros(7))  # DH frames at q = 0 in root_link
    index = {n: k + 1 for k, n in enumerate(chain.joint_names)}
    bodies = []
    for obj in geoms.geometryObjects:
        link = model.frames[obj.parentFrame].name
        joint = model.names[obj.parentJoint]
        world = to_root @ data.oMi[obj.parentJoint].homogeneous @ obj.placement.homogeneous
        if obj.parentJoint == 0 or joint in index:  # the base's bodies on DH frame 0 (joint 1's neighbour)
            frame = index.get(joint, 0) if obj.parentJoint else 0
            pose = np.linalg.inv(dh0[frame]) @ world
        else:
            raise URDFError(f"link {link!r}: its collision geometry moves with joint {joint!r}, which is "
                            f"not in the chain {chain.root_link!r} -> {chain.tip_link!r}")
        bodies.append(Body(str(obj.name), frame, _shape(obj.geometry, pose, frame, link)))
    return bodies


def urdf_scene(path: str | os.PathLike[str], arm: SRSArm | None = None, root_link: str | None = None,
               tip_link: str | None = None, package_dirs: Iterable[str | os.PathLike[str]] = (),
               exclude: Iterable[tuple[str, str]] = ()) -> CollisionScene:
    """The collision scene of a URDF's arm from its ``<collision>`` elements (module docstring).

    Args:
        path: The URDF file.
        arm: Its arm (default :func:`~armangle.arm.urdf.arm_from_urdf` of the file and links).
        root_link: The chain's first link, as :func:`~armangle.arm.urdf.arm_from_urdf`.
        tip_link: Its last link.
        package_dirs: Where ``package://`` mesh names are looked for (and the URDF's folder).
        exclude: Pairs of body names never to check (besides the scene's own filtering).

    Returns:
        A :class:`~armangle.collision.scene.CollisionScene` built for ``arm`` (``scene.arm``).
    """
    check_collision_elements(path, [Path(d) for d in package_dirs])  # before any parser reads it
    own = arm if arm is not None else arm_from_urdf(path, root_link, tip_link)
    return CollisionScene(own, urdf_bodies(own, path, root_link, tip_link, package_dirs), exclude)
