"""The viewer's 3-D scene nodes: the arm, the elbow circles, the satellite and its trail.

Every node lives in viser's scene tree (``/arm``, ``/circle``, ``/target``, ``/satellite``,
``/trail``) and is placed in the world frame (the arm's world frame, or a space robot's
satellite frame at the start of the motion); a space robot's target and elbow circles are
children of its satellite (``/satellite/target``, ``/satellite/circle``): the target is a
pose relative to the satellite and turns with it. The arm is one frame node per DH frame,
``/arm/frame_<i>`` for i = 0..7, posed at :func:`armangle.viz.scene.frames_in_world`; the
simple link geometry hangs below them (the link from frame i-1's origin to frame i's is a
cylinder along z_{i-1} of length d_i, the DH translation), so the drawn links are exactly
the DH chain. A URDF's own meshes, where it has them, are drawn by viser's URDF loader
(``viser.extras.ViserUrdf``) at the same joints.

viser is imported inside the functions that need it (``armangle[viewer]``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.arm.configurations import GC, GCS, gc_label
from armangle.arm.urdf import chain_from_urdf
from armangle.robots import SpaceRobot, SRSArm
from armangle.viz.scene import ElbowCircle, arm_size, satellite_box

if TYPE_CHECKING:
    import viser
    import viser.extras

__all__ = [
    "ARM_COLOR", "COLLIDING_COLOR", "GC_COLORS", "LIMIT_COLOR", "ArmNodes", "SatelliteNodes", "draw_circles",
    "label_points", "wxyz_from_matrix",
]

#: The arm's colour (RGB): an orange nothing else in the scene has, which the browser
#: test finds in the rendered page.
ARM_COLOR = (235, 110, 20)
#: Feasible and infeasible arcs of the selected GC's elbow circle.
FEASIBLE_COLOR, INFEASIBLE_COLOR = (40, 170, 70), (210, 40, 40)
#: With a collision scene: the arcs within the limits but in collision (red, as the
#: infeasible arcs without one), and the arcs outside the joint limits (grey).
COLLIDING_COLOR, LIMIT_COLOR = INFEASIBLE_COLOR, (120, 120, 120)
#: The other GCs' feasible arcs, one colour per GC in the order of GCS.
GC_COLORS = ((31, 119, 180), (148, 103, 189), (23, 190, 207), (188, 189, 34),
             (127, 127, 127), (140, 86, 75), (227, 119, 194), (44, 160, 44))
#: Radial spacing of the other GCs' rings, as a fraction of the circle's radius.
RING_STEP = 0.045


def wxyz_from_matrix(rotation: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion (wxyz) of rotation matrices of shape (..., 3, 3) (viser's ``SO3.from_matrix``)."""
    from viser.transforms import SO3

    return np.asarray(SO3.from_matrix(np.asarray(rotation, dtype=float)).wxyz)


def _place(node: viser.SceneNodeHandle, pose: NDArray[np.float64]) -> None:
    node.wxyz = wxyz_from_matrix(pose[:3, :3])
    node.position = pose[:3, 3]


class ArmNodes:
    """The arm in the scene: DH frames, simple links and joints, or a URDF's meshes.

    Args:
        server: The viser server, or one client (its own scene).
        arm: The arm.
        urdf: A URDF whose visual meshes are drawn instead of the simple geometry, when it
            has any (``arm`` must be its :func:`armangle.arm_from_urdf`).
        root_link, tip_link: The URDF chain's ends, as given to :func:`armangle.arm_from_urdf`.
    """

    def __init__(self, server: viser.ViserServer | viser.ClientHandle, arm: SRSArm,
                 urdf: str | os.PathLike[str] | None = None,
                 root_link: str | None = None, tip_link: str | None = None) -> None:
        size = arm_size(arm)
        scene = server.scene
        self.arm = arm
        self.joint_names: tuple[str, ...] = ()
        self.root = scene.add_frame("/arm", show_axes=False)
        self.frames = [scene.add_frame(f"/arm/frame_{i}", axes_length=0.07 * size, axes_radius=0.004 * size)
                       for i in range(8)]
        self.links: list[viser.SceneNodeHandle] = []
        d = arm.dh_d
        for i in range(1, 8):
            if d[i - 1] > 0:
                self.links.append(scene.add_cylinder(
                    f"/arm/frame_{i - 1}/link", radius=0.035 * size, height=float(d[i - 1]), color=ARM_COLOR,
                    position=(0.0, 0.0, 0.5 * float(d[i - 1]))))
        for i in (1, 3, 5):
            self.links.append(scene.add_icosphere(f"/arm/frame_{i}/joint", radius=0.055 * size,
                                                  color=ARM_COLOR))
        self.urdf = self._load_urdf(server, urdf, root_link, tip_link) if urdf is not None else None
        for link in self.links:
            link.visible = self.urdf is None

    def _load_urdf(self, server: viser.ViserServer | viser.ClientHandle, path: str | os.PathLike[str],
                   root_link: str | None,
                   tip_link: str | None) -> viser.extras.ViserUrdf | None:
        from pathlib import Path

        import yourdfpy
        from viser.extras import ViserUrdf

        file = Path(path)
        model = yourdfpy.URDF.load(str(file), load_meshes=True, build_scene_graph=True,
                                   filename_handler=partial(yourdfpy.filename_handler_magic, dir=file.parent))
        if model.scene is None or not model.scene.geometry:
            return None
        self.joint_names = chain_from_urdf(file, root_link, tip_link).joint_names
        return ViserUrdf(server, model, root_node_name="/arm/urdf")

    @property
    def visible(self) -> bool:
        """Whether the arm is shown."""
        return bool(self.root.visible)

    @visible.setter
    def visible(self, value: bool) -> None:
        self.root.visible = bool(value)

    def update(self, frames: NDArray[np.float64], q: NDArray[np.float64]) -> None:
        """Pose the arm: DH frames (8, 4, 4) in the world frame and joints q (7,) [rad]."""
        for node, pose in zip(self.frames, frames, strict=True):
            _place(node, pose)
        if self.urdf is not None:
            names = self.urdf.get_actuated_joint_names()
            value = dict(zip(self.joint_names, q, strict=True))
            self.urdf.update_cfg(np.array([value.get(n, 0.0) for n in names]))


def _segments(points: NDArray[np.float64], keep: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Line segments (k, 2, 3) between consecutive points where both ends are kept."""
    both = keep[:-1] & keep[1:]
    return np.stack([points[:-1][both], points[1:][both]], axis=1)


def _lines(server: viser.ViserServer | viser.ClientHandle, name: str, segments: NDArray[np.float64],
           color: tuple[int, int, int], thickness: float) -> None:
    if segments.shape[0] == 0:
        server.scene.remove_by_name(name)
        return
    server.scene.add_line_segments(name, segments, color, thickness=thickness)


def label_points(circles: dict[GC, ElbowCircle], selected: GC) -> dict[GC, int]:
    """Where each other GC's ring gets its label: the index of a sample on its feasible arcs.

    The labels are placed one ring after another (the rings with the least feasible arc
    first, as they have the fewest places), each at the feasible sample farthest in arm angle
    from the labels placed before it (ties: the middle of its feasible run), so that labels
    whose rings lie side by side do not fall on one spot (they all sat at the first feasible
    sample, which many GCs share)."""
    rings = [(gc, c) for gc, c in circles.items() if gc != selected and c.feasible.any()]
    rings.sort(key=lambda item: (int(item[1].feasible.sum()), GCS.index(item[0])))
    placed: list[float] = []
    out: dict[GC, int] = {}
    for gc, c in rings:
        idx = np.flatnonzero(c.feasible)
        psi = c.arm_angles[idx]
        if placed:
            gap = np.abs(np.remainder(psi[:, None] - np.array(placed)[None, :] + np.pi, 2 * np.pi) - np.pi)
            score = gap.min(axis=1)
        else:
            score = np.zeros(idx.size)
        # the depth inside the feasible run (samples to its nearer end), to break ties
        run_edge = np.flatnonzero(~c.feasible)
        depth = (np.abs(idx[:, None] - run_edge[None, :]).min(axis=1) if run_edge.size
                 else np.full(idx.size, c.feasible.size))
        best = int(np.lexsort((-depth, -np.round(score, 6)))[0])
        out[gc] = int(idx[best])
        placed.append(float(psi[best]))
    return out


def draw_circles(server: viser.ViserServer | viser.ClientHandle, circles: dict[GC, ElbowCircle], selected: GC,
                 size: float, parent: str = "",
                 free: Mapping[GC, NDArray[np.bool_]] | None = None) -> dict[GC, NDArray[np.float64]]:
    """Draw the elbow circles: the selected GC's on the circle itself (feasible arcs green, the
    rest red), every other GC's feasible arcs on a ring of its own colour just outside it,
    labelled with the GC at :func:`label_points`, a little outside its ring (``size``: the
    arm's length [m], the drawing's scale), as the node ``<parent>/circle`` (a space robot's
    circles turn with its satellite). Returns the labels' positions (in the circle's frame).

    With ``free`` (per GC, whether each sample of its circle is collision-free, see
    :mod:`armangle.viz.viewer.collision`) the selected circle has three kinds of arc: free
    (green), in the limits but in collision (``<parent>/circle/colliding``, red) and outside
    the limits (grey); the other rings show their free arcs only."""
    own = circles[selected]
    if free is not None:
        circles = {gc: c._replace(feasible=c.feasible & free[gc]) for gc, c in circles.items()}
    at = label_points(circles, selected)
    labels = {}
    for k, gc in enumerate(GCS):
        name = f"{parent}/circle/gc_{gc_label(gc, compact=True)}"
        circle = circles.get(gc)
        if circle is None or gc == selected:
            server.scene.remove_by_name(name)
            continue
        ring = circle.centre + (1.0 + RING_STEP * (k + 1)) * (circle.points - circle.centre)
        _lines(server, f"{name}/arcs", _segments(ring, circle.feasible), GC_COLORS[k], 0.004 * size)
        if gc in at:
            out = circle.centre + (1.0 + RING_STEP * (k + 2.5)) * (circle.points[at[gc]] - circle.centre)
            labels[gc] = out
            server.scene.add_label(f"{name}/label", gc_label(gc), position=out)
        else:
            server.scene.remove_by_name(f"{name}/label")
    root = f"{parent}/circle"
    ok = own.feasible if free is None else own.feasible & free[selected]
    _lines(server, f"{root}/feasible", _segments(own.points, ok), FEASIBLE_COLOR, 0.012 * size)
    _lines(server, f"{root}/infeasible", _segments(own.points, ~own.feasible),
           INFEASIBLE_COLOR if free is None else LIMIT_COLOR, 0.005 * size)
    colliding = own.feasible & ~ok
    _lines(server, f"{root}/colliding", _segments(own.points, colliding), COLLIDING_COLOR, 0.012 * size)
    return labels


class SatelliteNodes:
    """The satellite (the uniform box of its mass and inertia, :func:`armangle.viz.scene.satellite_box`)
    and the trail its attitude leaves: the paths of the tips of its body axes.

    Args:
        server: The viser server.
        robot: The space robot.
    """

    def __init__(self, server: viser.ViserServer | viser.ClientHandle, robot: SpaceRobot) -> None:
        edges, axes = satellite_box(robot)
        self.server = server
        self.reach = self.reach_of(robot)
        self.root = server.scene.add_frame("/satellite", axes_length=self.reach, axes_radius=0.01)
        server.scene.add_box("/satellite/body", dimensions=tuple(edges), color=(170, 175, 185),
                             opacity=0.5, wxyz=wxyz_from_matrix(axes))

    @staticmethod
    def reach_of(robot: SpaceRobot) -> float:
        """The length of the satellite's drawn axes [m]: 0.75 of its box's longest edge."""
        return 0.75 * float(satellite_box(robot)[0].max())

    def update(self, base: NDArray[np.float64]) -> None:
        """Turn the satellite to its pose ``base`` (4, 4) in the scene."""
        _place(self.root, base)

    def draw_trail(self, bases: NDArray[np.float64], tool: NDArray[np.float64] | None = None) -> None:
        """The paths of the body axes' tips over the satellite poses ``bases`` (k, 4, 4) played so
        far (red, green, blue for x, y, z), and of the tool positions ``tool`` (k, 3) (orange)."""
        tips = bases[:, :3, :3] * self.reach + bases[:, :3, 3, None]
        keep = np.ones(bases.shape[0], dtype=bool)
        for j, color in enumerate(((220, 40, 40), (40, 170, 40), (40, 90, 220))):
            _lines(self.server, f"/trail/axis_{'xyz'[j]}", _segments(tips[:, :, j], keep), color, 0.012)
        if tool is not None:
            _lines(self.server, "/trail/tool", _segments(tool, keep), ARM_COLOR, 0.008)

    def clear_trail(self) -> None:
        """Remove the trail."""
        self.server.scene.remove_by_name("/trail")
