"""A collision scene: an arm's bodies, the fixed ones around it, and the pairs to check.

:func:`arm_capsules` models an arm by capsules on its DH links (the presets' model),
:func:`scene_for` builds the scene of an :class:`~armangle.robots.SRSArm` or of a
:class:`~armangle.robots.SpaceRobot` (whose satellite body is a box), and
:meth:`CollisionScene.add` puts more bodies in (obstacles in the arm's world frame).

Pairs are filtered once, when the scene is made, and both lists can be read
(:attr:`CollisionScene.pairs`, :attr:`CollisionScene.excluded`). A pair is left out when

* both bodies are fixed to the base (frame 0 or the world frame): their distance never changes;
* the bodies are on neighbouring links (DH frames i and i + 1), which meet at their joint;
* both arm bodies (capsules or convex shapes) enclose the same joint centre (shoulder, elbow
  or wrist) that is fixed in both their frames: they overlap at every arm angle (e.g. the
  base column and the upper arm at the shoulder);
* the pair is named in ``exclude``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.arm.kinematics import dh_frames
from armangle.collision.distance import segment_distance
from armangle.collision.shapes import WORLD, Body, Box, Capsule, Convex
from armangle.exceptions import InvalidArgumentError
from armangle.robots import SpaceRobot, SRSArm

__all__ = [
    "CAPSULE_RADII",
    "JOINT_CENTRES",
    "CollisionScene",
    "ExcludedPair",
    "arm_capsules",
    "obstacle_box",
    "satellite_body",
    "scene_for",
]

#: The DH frames in which each joint centre is fixed: the shoulder (origin of frame 1) in
#: frames 0-3, the elbow (origin of frame 3) in 2-5 (it lies on axes 3, 4 and 5), the wrist
#: (origin of frame 5) in 4-7.
JOINT_CENTRES: dict[str, tuple[int, tuple[int, ...]]] = {
    "shoulder": (1, (0, 1, 2, 3)), "elbow": (3, (2, 3, 4, 5)), "wrist": (5, (4, 5, 6, 7)),
}

#: Capsule radii [m] of the presets' models (a modelling choice: round links of about the
#: real arm's girth): the KUKA iiwa 14's links are ~0.14 m across, the Zhou et al. 2015
#: space arm's booms (not given in the paper) are taken as 0.16 m across.
CAPSULE_RADII: dict[str, float] = {"iiwa14": 0.07, "zhou2015": 0.08}


class ExcludedPair(NamedTuple):
    """A pair of bodies the scene never checks, and why."""

    a: str
    b: str
    reason: str


def _encloses(body: Body, point: NDArray[np.float64]) -> bool:
    """Whether a capsule or convex body contains ``point`` (its frame's coordinates)."""
    s = body.shape
    if isinstance(s, Convex):
        import coal  # type: ignore[import-untyped]

        tf = coal.Transform3s(s.pose[:3, :3], s.pose[:3, 3])
        at = coal.Transform3s(np.eye(3), np.asarray(point, dtype=float))
        result = coal.CollisionResult()
        return bool(coal.collide(s.geometry, tf, coal.Sphere(1e-9), at, coal.CollisionRequest(), result))
    if not isinstance(s, Capsule):
        return False
    return float(segment_distance(s.a, s.b, point, point)) <= s.radius


class CollisionScene:
    """An arm's collision bodies and the fixed bodies around it (immutable).

    Args:
        arm: The arm whose DH frames the bodies' frames refer to.
        bodies: The bodies (names unique).
        exclude: Pairs of body names never to check, besides the filtered ones.

    Attributes:
        arm: The arm.
        bodies: The bodies, in order.
        pairs: The checked pairs as body indices (i, j), i < j.
        excluded: The pairs left out, with their reasons.

    Raises:
        InvalidArgumentError: A name used twice, or ``exclude`` naming an unknown body.
    """

    def __init__(self, arm: SRSArm, bodies: Iterable[Body], exclude: Iterable[tuple[str, str]] = ()) -> None:
        if not isinstance(arm, SRSArm):
            raise InvalidArgumentError("arm", arm, "an SRSArm (a SpaceRobot's is robot.arm)")
        self.arm = arm
        self.bodies: tuple[Body, ...] = tuple(bodies)
        for b in self.bodies:
            if not isinstance(b, Body):
                raise InvalidArgumentError("bodies", b, "Body instances")
        names = [b.name for b in self.bodies]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise InvalidArgumentError("body names", dup, "unique names")
        self._exclude = tuple((str(a), str(b)) for a, b in exclude)
        for first, second in self._exclude:
            for n in (first, second):
                if n not in names:
                    raise InvalidArgumentError("exclude", (first, second),
                                               f"names of bodies in the scene ({names})")
        self.pairs, self.excluded = self._filter()

    def _filter(self) -> tuple[tuple[tuple[int, int], ...], tuple[ExcludedPair, ...]]:
        frames0 = dh_frames(self.arm, self.arm.joints_from_dh(np.zeros(7)))
        centres = {name: frames0[k][:3, 3] for name, (k, _) in JOINT_CENTRES.items()}
        manual = {frozenset(p) for p in self._exclude}
        pairs, excluded = [], []
        for i, a in enumerate(self.bodies):
            for j in range(i + 1, len(self.bodies)):
                b = self.bodies[j]
                reason = None
                if a.fixed and b.fixed:
                    reason = "both fixed to the base"
                elif a.frame != WORLD and b.frame != WORLD and abs(a.frame - b.frame) <= 1:
                    reason = "same link" if a.frame == b.frame else "neighbouring links"
                elif frozenset((a.name, b.name)) in manual:
                    reason = "excluded by the caller"
                elif a.frame != WORLD and b.frame != WORLD:
                    for name, (_, fixed_in) in JOINT_CENTRES.items():
                        if a.frame in fixed_in and b.frame in fixed_in:
                            inside = [_encloses(x, _local(frames0[x.frame], centres[name])) for x in (a, b)]
                            if all(inside):
                                reason = f"both enclose the {name}"
                                break
                if reason is None:
                    pairs.append((i, j))
                else:
                    excluded.append(ExcludedPair(a.name, b.name, reason))
        return tuple(pairs), tuple(excluded)

    @property
    def pair_names(self) -> list[tuple[str, str]]:
        """The checked pairs by body name."""
        return [(self.bodies[i].name, self.bodies[j].name) for i, j in self.pairs]

    def add(self, *bodies: Body, exclude: Iterable[tuple[str, str]] = ()) -> CollisionScene:
        """A new scene with more bodies (and more excluded pairs)."""
        return CollisionScene(self.arm, self.bodies + tuple(bodies), self._exclude + tuple(exclude))

    def __repr__(self) -> str:
        return (f"CollisionScene(arm={self.arm.name!r}, bodies={[b.name for b in self.bodies]}, "
                f"{len(self.pairs)} pairs checked, {len(self.excluded)} excluded)")


def _local(frame: NDArray[np.float64], point: NDArray[np.float64]) -> NDArray[np.float64]:
    """A world point in a frame's coordinates."""
    return np.asarray(frame[:3, :3].T @ (point - frame[:3, 3]))


def arm_capsules(arm: SRSArm, radius: float | None = None) -> list[Body]:
    """Capsules on an arm's DH links: the presets' collision model.

    Bodies (DH frame): ``base`` (0, from frame 0 to the shoulder), ``shoulder`` (1, across
    the shoulder along joint 2's axis), ``upper_arm`` (3, shoulder to elbow), ``elbow``
    (3, across the elbow along joint 4's axis), ``forearm`` (4, elbow to wrist), ``wrist``
    (6, across the wrist along joint 6's axis) and ``hand`` (7, wrist to flange). The
    joint housings are capsules of half length ``radius`` on either side of the centre.
    With frame 0 the DH frame 0 of the arm; coordinates are each frame's own.

    Args:
        arm: The arm.
        radius: Every capsule's radius [m] (default :data:`CAPSULE_RADII` of the arm's
            name, else 8 % of the upper arm's length).
    """
    if radius is None:
        radius = CAPSULE_RADII.get(arm.name, 0.08 * arm.d_se)
    r = float(radius)
    f0 = dh_frames(arm, arm.joints_from_dh(np.zeros(7)))
    o = [f[:3, 3] for f in f0]
    z = [f[:3, 2] for f in f0]

    def cap(name: str, frame: int, a: NDArray[np.float64], b: NDArray[np.float64]) -> Body:
        return Body(name, frame, Capsule(_local(f0[frame], a), _local(f0[frame], b), r))

    return [
        cap("base", 0, o[0], o[1]),
        cap("shoulder", 1, o[1] - r * z[1], o[1] + r * z[1]),
        cap("upper_arm", 3, o[1], o[3]),
        cap("elbow", 3, o[3] - r * z[3], o[3] + r * z[3]),
        cap("forearm", 4, o[3], o[5]),
        cap("wrist", 6, o[5] - r * z[5], o[5] + r * z[5]),
        cap("hand", 7, o[5], o[7]),
    ]


def satellite_body(robot: SpaceRobot) -> Body:
    """The satellite's body as a box in the arm's world frame: the uniform box with the
    satellite's mass and inertia (edges ``sqrt(6 (I_y + I_z - I_x) / m)`` and so on, along
    the principal axes, centred on the centre of mass), the box the figures draw."""
    moments, axes = np.linalg.eigh(robot.satellite_inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    edges = np.sqrt(6.0 / robot.satellite_mass * (moments.sum() - 2.0 * moments))
    in_sat = np.eye(4)
    in_sat[:3, :3] = axes
    return Body("satellite", WORLD, Box(0.5 * edges, np.linalg.inv(robot.mount) @ in_sat))


def scene_for(robot: SRSArm | SpaceRobot, bodies: Sequence[Body] | None = None,
              exclude: Iterable[tuple[str, str]] = (), radius: float | None = None) -> CollisionScene:
    """The collision scene of an arm (its capsules, :func:`arm_capsules`) or of a space robot
    (its arm's capsules and the satellite's box, :func:`satellite_body`).

    Args:
        robot: The arm or the space robot.
        bodies: The arm's bodies instead of its capsules (e.g. from a URDF).
        exclude: Pairs of body names never to check.
        radius: The capsules' radius [m] (see :func:`arm_capsules`).
    """
    arm = robot.arm if isinstance(robot, SpaceRobot) else robot
    own = list(bodies) if bodies is not None else arm_capsules(arm, radius)
    if isinstance(robot, SpaceRobot):
        own.append(satellite_body(robot))
    return CollisionScene(arm, own, exclude)


def obstacle_box(name: str, half: ArrayLike, pose: ArrayLike | None = None) -> Body:
    """A box obstacle in the arm's world frame (half extents [m], pose 4 x 4)."""
    box_pose = np.eye(4) if pose is None else np.asarray(pose, dtype=float)
    return Body(name, WORLD, Box(np.asarray(half, dtype=float), box_pose))
