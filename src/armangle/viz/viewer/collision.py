"""The viewer's collision layer (``armangle view --collision``): the certified collision-free
sets of the target, the elbow circle's arcs coloured by them, and the scene's collision
geometry drawn on the arm's links, tinted where a pair is in collision.

The sets are :func:`armangle.collision.collision_free_arm_angles_all` of the target (all 8
GCs, recomputed when the target moves); an arc of the selected GC's circle is free when its
arm angles lie in the GC's collision-free set, colliding when they lie in the feasible set
but not in the free one (:func:`arc_sets`), and outside the limits otherwise
(:func:`armangle.viz.viewer.nodes.draw_circles` draws the three).

The geometry: each body of the scene is one mesh node, a child of the node of its frame, so
that it moves with the arm: ``/arm/frame_<k>/collision/<name>`` for DH frame k, and
``<parent>/collision/<name>`` for the bodies fixed in the arm's world frame (a space robot's
satellite frame is the parent: its body and obstacles turn with the satellite). A body of a
pair whose distance at the joints shown is at most the clearance is tinted red.

viser is imported inside the functions that need it (``armangle[viewer]``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from armangle.arm.configurations import GC
from armangle.arm.intervals import IntervalSet
from armangle.collision.free import CollisionFreeSets, collision_free_arm_angles_all
from armangle.collision.model import pair_distances, scene_arrays, world_frames
from armangle.collision.scene import CollisionScene, scene_for
from armangle.collision.shapes import WORLD, Body, Box, Capsule, check_clearance
from armangle.exceptions import InvalidArgumentError
from armangle.robots import SpaceRobot, SRSArm
from armangle.viz.scene import ElbowCircle

if TYPE_CHECKING:
    import viser

__all__ = [
    "GEOMETRY_COLOR", "GEOMETRY_OPACITY", "HIT_COLOR", "CollisionLayer", "arc_sets", "body_mesh",
    "colliding_pairs", "free_masks", "resolve_scene",
]

#: The collision geometry's colour (RGB) and opacity: a blue that nothing else in the scene has.
GEOMETRY_COLOR, GEOMETRY_OPACITY = (60, 120, 230), 0.45
#: The tint of a body of a pair in collision.
HIT_COLOR = (230, 20, 20)

_F = NDArray[np.float64]


def resolve_scene(model: SRSArm | SpaceRobot, collision: object, urdf: str | os.PathLike[str] | None = None,
                  root_link: str | None = None, tip_link: str | None = None) -> CollisionScene | None:
    """The viewer's scene of ``collision=``: None or False (none), True (the URDF's collision
    geometry when ``urdf`` is given, else the preset's capsules and a space robot's satellite
    body, :func:`armangle.collision.scene_for`), or a scene built for the model's arm.

    Raises:
        InvalidArgumentError: Anything else, or a scene of another arm.
    """
    arm = model.arm if isinstance(model, SpaceRobot) else model
    if collision is None or collision is False:
        return None
    if collision is True:
        if urdf is not None:
            from armangle.collision.urdf import urdf_scene

            return urdf_scene(urdf, arm, root_link, tip_link)
        return scene_for(model)
    if not isinstance(collision, CollisionScene):
        raise InvalidArgumentError("collision", collision,
                                   "True, False, None or a CollisionScene (armangle.collision.scene_for)")
    if collision.arm is not arm:
        raise InvalidArgumentError("collision", collision, f"a scene built for this arm ({arm.name!r})")
    return collision


def arc_sets(feasible: IntervalSet, free: IntervalSet) -> tuple[IntervalSet, IntervalSet]:
    """The free and the colliding arm angles of one GC: ``free`` (it lies in ``feasible``) and
    the feasible set less it."""
    return free, feasible.intersection(free.complement())


def free_masks(circles: Mapping[GC, ElbowCircle],
               free: Mapping[GC, IntervalSet]) -> dict[GC, NDArray[np.bool_]]:
    """Whether each sample of each circle lies in its GC's collision-free set."""
    return {gc: np.asarray(free[gc].contains(c.arm_angles), dtype=bool) for gc, c in circles.items()}


def colliding_pairs(scene: CollisionScene, q: _F, clearance: float) -> list[tuple[int, int]]:
    """The checked pairs (body indices) whose distance at joints ``q`` (7,) is at most ``clearance``."""
    arrays = scene_arrays(scene)
    order = np.concatenate([arrays.cc, arrays.cb, arrays.cx])
    dist, _ = pair_distances(scene, world_frames(scene, np.asarray(q, dtype=float)[None]))
    return [(int(i), int(j)) for (i, j), d in zip(order, dist[0], strict=True) if d <= clearance]


def _posed(vertices: _F, pose: _F) -> _F:
    return np.asarray(vertices @ pose[:3, :3].T + pose[:3, 3])


def _coal_mesh(geometry: object) -> tuple[_F, NDArray[np.int64]] | None:
    """A triangle mesh of a coal geometry (about its own origin), None when not known."""
    import coal  # type: ignore[import-untyped]
    import trimesh

    g: object = geometry
    if isinstance(g, coal.Sphere):
        m = trimesh.creation.icosphere(subdivisions=2, radius=float(g.radius))
    elif isinstance(g, coal.Capsule):
        m = trimesh.creation.capsule(height=2.0 * float(g.halfLength), radius=float(g.radius))
    elif isinstance(g, coal.Cylinder):
        m = trimesh.creation.cylinder(radius=float(g.radius), height=2.0 * float(g.halfLength))
    elif isinstance(g, coal.Box):
        m = trimesh.creation.box(extents=2.0 * np.asarray(g.halfSide, dtype=float))
    elif isinstance(g, coal.ConvexBase):
        from scipy.spatial import ConvexHull

        points = np.asarray(g.points(), dtype=float)
        return points, np.asarray(ConvexHull(points).simplices, dtype=np.int64)
    else:
        return None
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)


def body_mesh(body: Body) -> tuple[_F, NDArray[np.int64]]:
    """A triangle mesh of a body's shape in its frame's coordinates: vertices (k, 3) [m] and
    faces (m, 3). A capsule is a cylinder with hemispherical ends (a sphere when its ends
    meet); a convex body is its hull, or the box of its corners when coal's geometry is of a
    kind not drawn here."""
    import trimesh

    s = body.shape
    if isinstance(s, Capsule):
        axis = s.b - s.a
        length = float(np.linalg.norm(axis))
        if length == 0.0:
            m = trimesh.creation.icosphere(subdivisions=2, radius=s.radius)
            return np.asarray(m.vertices) + s.a, np.asarray(m.faces, dtype=np.int64)
        m = trimesh.creation.capsule(height=length, radius=s.radius, count=[24, 12])
        z = axis / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        pose = np.eye(4)
        pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
        pose[:3, 3] = 0.5 * (s.a + s.b)
        return _posed(np.asarray(m.vertices, dtype=float), pose), np.asarray(m.faces, dtype=np.int64)
    if isinstance(s, Box):
        m = trimesh.creation.box(extents=2.0 * s.half)
        return _posed(np.asarray(m.vertices, dtype=float), s.pose), np.asarray(m.faces, dtype=np.int64)
    mesh = _coal_mesh(s.geometry)
    if mesh is None:
        lo, hi = s.corners.min(axis=0), s.corners.max(axis=0)
        m = trimesh.creation.box(extents=hi - lo)
        mesh = np.asarray(m.vertices, dtype=float) + 0.5 * (lo + hi), np.asarray(m.faces, dtype=np.int64)
    return _posed(mesh[0], s.pose), mesh[1]


class CollisionLayer:
    """One page's collision state and drawing (module docstring).

    Args:
        host: The viser server or client to draw on.
        scene: The collision scene, built for the page's arm.
        clearance: The least distance every checked pair keeps [m] (>= 0).
        parent: The node the arm's world frame hangs on ("" or a space robot's "/satellite").
        base: The arm's world frame in ``parent``'s frame, shape (4, 4).

    Attributes: ``scene``, ``clearance``, ``free`` (the target's collision-free sets, after
    :meth:`solve`), ``nodes`` (one mesh handle per body), ``hits`` (the pairs in collision at
    the joints last shown, by body name).
    """

    def __init__(self, host: viser.ViserServer | viser.ClientHandle, scene: CollisionScene, clearance: float,
                 parent: str, base: _F) -> None:
        self.scene, self.clearance = scene, check_clearance(clearance)
        self.free: CollisionFreeSets | None = None
        self.hits: list[tuple[str, str]] = []
        self._visible = True
        self.nodes: list[viser.MeshHandle] = []
        for body in scene.bodies:
            vertices, faces = body_mesh(body)
            name = re.sub(r"[^A-Za-z0-9_.-]", "_", body.name)
            if body.frame == WORLD:
                node, vertices = f"{parent}/collision/{name}", _posed(vertices, base)
            else:
                node = f"/arm/frame_{body.frame}/collision/{name}"
            self.nodes.append(host.scene.add_mesh_simple(
                node, vertices.astype(np.float32), faces.astype(np.uint32), color=GEOMETRY_COLOR,
                opacity=GEOMETRY_OPACITY, side="double", cast_shadow=False))

    def solve(self, pose: _F) -> CollisionFreeSets:
        """The collision-free sets of a target (the arm's world frame), kept as ``free``."""
        self.free = collision_free_arm_angles_all(self.scene.arm, pose, self.scene, self.clearance)
        return self.free

    def masks(self, circles: Mapping[GC, ElbowCircle]) -> dict[GC, NDArray[np.bool_]]:
        """:func:`free_masks` of the circles against ``free``."""
        assert self.free is not None, "solve() first"
        return free_masks(circles, self.free)

    def update(self, q: _F) -> None:
        """Tint the bodies of the pairs in collision at joints ``q`` (7,) [rad], the rest plain."""
        pairs = colliding_pairs(self.scene, q, self.clearance)
        names = [b.name for b in self.scene.bodies]
        self.hits = [(names[i], names[j]) for i, j in pairs]
        hit = {k for pair in pairs for k in pair}
        for k, node in enumerate(self.nodes):
            color = HIT_COLOR if k in hit else GEOMETRY_COLOR
            if tuple(node.color) != color:
                node.color = color

    @property
    def visible(self) -> bool:
        """Whether the geometry is shown."""
        return self._visible

    @visible.setter
    def visible(self, value: bool) -> None:
        self._visible = bool(value)
        for node in self.nodes:
            node.visible = self._visible

    def status(self, gc: GC) -> str:
        """The page's lines on collisions: the GC's collision-free set and the pairs in collision."""
        sets = " U ".join(f"[{lo:.1f}, {hi:.1f}]" for lo, hi in self.free[gc].degrees()) if self.free else ""
        hits = ", ".join(f"{a} - {b}" for a, b in self.hits) or "none"
        return f"collision-free psi [deg]: {sets or 'empty'}  \nin collision here: {hits}"
