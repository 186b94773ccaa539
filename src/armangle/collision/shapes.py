"""Collision shapes and the bodies that carry them.

A :class:`Body` is a shape attached to a frame: ``frame`` 0..7 is the arm's DH frame of
that index (0 is fixed to the arm's base), and :data:`WORLD` (-1) is the arm's world
frame, where obstacles, the satellite's body and anything else fixed to the base live.
Shapes are given in their frame's coordinates [m]:

* :class:`Capsule`: the points within ``radius`` of the segment from ``a`` to ``b``;
* :class:`Sphere`: a capsule of zero length (``centre``, ``radius``);
* :class:`Box`: half extents along the axes of ``pose`` (a rigid 4 x 4 pose in the frame);
* :class:`Convex`: a coal geometry (a URDF's convex mesh or primitive) at ``pose``, with
  its corner points, which bound how far it reaches from an axis, and (for a convex mesh or a
  box) its hull's vertices and their adjacency, the input of the native distance
  (``armangle._core.hull_distance``).

Every size is checked when the shape is made (finite, radius and extents positive) and
bad values raise :class:`~armangle.exceptions.InvalidArgumentError`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_rigid
from armangle.exceptions import InvalidArgumentError, InvalidArmError

__all__ = ["WORLD", "Body", "Box", "Capsule", "Convex", "Shape", "Sphere", "check_clearance"]

#: The frame index of geometry fixed in the arm's world frame.
WORLD = -1


def _point(value: ArrayLike, name: str) -> NDArray[np.float64]:
    try:
        p = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(name, value, "3 real numbers [m]") from None
    if p.shape != (3,) or not np.isfinite(p).all():
        raise InvalidArgumentError(name, value, "3 finite numbers [m]")
    p.setflags(write=False)
    return p


def _length(value: object, name: str, allow_zero: bool = False) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidArgumentError(name, value, "a real number [m]") from None
    ok = np.isfinite(v) and (v >= 0.0 if allow_zero else v > 0.0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise InvalidArgumentError(name, value, f"a finite number {bound} [m]")
    return v


def _pose(value: ArrayLike | None, name: str) -> NDArray[np.float64]:
    if value is None:
        return np.eye(4)
    try:
        p = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(name, value, "a rigid 4 x 4 pose") from None
    if p.shape != (4, 4) or not np.isfinite(p).all():
        raise InvalidArgumentError(name, value, "a finite rigid 4 x 4 pose")
    try:
        check_rigid(p, name)
    except InvalidArmError as err:
        raise InvalidArgumentError(name, value, f"a rigid 4 x 4 pose ({err})") from None
    p.setflags(write=False)
    return p


def check_clearance(clearance: object) -> float:
    """The clearance [m] as a float: finite and >= 0.

    Raises:
        InvalidArgumentError: Negative, NaN, infinite or not a number.
    """
    return _length(clearance, "clearance", allow_zero=True)


@dataclass(frozen=True)
class Capsule:
    """The points within ``radius`` [m] of the segment ``a`` -> ``b`` (frame coordinates [m])."""

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _point(self.a, "capsule end a"))
        object.__setattr__(self, "b", _point(self.b, "capsule end b"))
        object.__setattr__(self, "radius", _length(self.radius, "capsule radius"))


def Sphere(centre: ArrayLike, radius: float) -> Capsule:  # noqa: N802 (a shape's constructor)
    """A sphere: the capsule of zero length at ``centre`` [m] with ``radius`` [m]."""
    c = _point(centre, "sphere centre")
    return Capsule(c, c, _length(radius, "sphere radius"))


@dataclass(frozen=True)
class Box:
    """A box of half extents ``half`` [m] along the axes of ``pose`` (in its frame)."""

    half: NDArray[np.float64]
    pose: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        h = _point(self.half, "box half extents")
        if not (h > 0).all():
            raise InvalidArgumentError("box half extents", h.tolist(), "3 finite numbers > 0 [m]")
        object.__setattr__(self, "half", h)
        object.__setattr__(self, "pose", _pose(self.pose, "box pose"))


@dataclass(frozen=True, eq=False)
class Convex:
    """A coal collision geometry (``coal.CollisionGeometry``) at ``pose`` in its frame, with
    ``corners``, points of the frame whose convex hull contains it (the corners of its
    local bounding box), shape (k, 3) [m].

    :attr:`vertices` and :attr:`adjacency` describe the geometry as a polytope in its own
    frame (before ``pose``), read from coal once and kept: a convex mesh's hull vertices and
    edges, or a box's 8 corners; None for a geometry that is no polytope (a cylinder)."""

    geometry: object
    pose: NDArray[np.float64]
    corners: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "pose", _pose(self.pose, "geometry pose"))
        c = np.array(self.corners, dtype=float).reshape(-1, 3)
        if not c.size or not np.isfinite(c).all():
            raise InvalidArgumentError("geometry corners", c.tolist(), "finite points [m]")
        c.setflags(write=False)
        object.__setattr__(self, "corners", c)

    @cached_property
    def vertices(self) -> NDArray[np.float64] | None:
        """The geometry's hull vertices in its own frame, float64 (n, 3) [m] (read-only), or
        None where it is not a polytope: a coal convex mesh's points, a coal box's corners."""
        g: Any = self.geometry
        if hasattr(g, "points") and hasattr(g, "num_points"):
            v = np.array(g.points(), dtype=np.float64).reshape(-1, 3)
        elif hasattr(g, "halfSide"):
            h = np.array(g.halfSide, dtype=np.float64)
            v = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=np.float64) * h
        else:
            return None
        if not len(v) or not np.isfinite(v).all():
            return None
        v.setflags(write=False)
        return v

    @cached_property
    def adjacency(self) -> tuple[NDArray[np.int32], NDArray[np.int32]] | None:
        """The hull's edges as (offsets (n + 1,), neighbours) int32 arrays: vertex i's
        neighbours are ``neighbours[offsets[i]:offsets[i + 1]]`` (the input of the
        hill-climbing support); None where coal gives no adjacency (a box: 8 corners are
        scanned)."""
        g: Any = self.geometry
        if self.vertices is None or not hasattr(g, "neighbors"):
            return None
        lists = [[int(k) for k in g.neighbors(i)] for i in range(len(self.vertices))]
        offsets = np.cumsum([0] + [len(a) for a in lists]).astype(np.int32)
        neighbours = np.array([k for a in lists for k in a], dtype=np.int32)
        offsets.setflags(write=False)
        neighbours.setflags(write=False)
        return offsets, neighbours


Shape = Capsule | Box | Convex


@dataclass(frozen=True)
class Body:
    """A named shape attached to a frame (0..7: DH frame; :data:`WORLD`: the arm's world frame)."""

    name: str
    frame: int
    shape: Shape

    def __post_init__(self) -> None:
        if not isinstance(self.frame, int | np.integer) or not WORLD <= int(self.frame) <= 7:
            raise InvalidArgumentError(f"frame of body {self.name!r}", self.frame,
                                       "a DH frame 0..7 or WORLD (-1)")
        object.__setattr__(self, "frame", int(self.frame))
        if not isinstance(self.shape, Capsule | Box | Convex):
            raise InvalidArgumentError(f"shape of body {self.name!r}", self.shape,
                                       "a Capsule, Sphere, Box or Convex")
        if isinstance(self.shape, Box) and self.frame not in (WORLD, 0):
            raise InvalidArgumentError(f"frame of box {self.name!r}", self.frame,
                                       "WORLD or 0: boxes are fixed to the base "
                                       "(links carry capsules or convex shapes)")

    @property
    def fixed(self) -> bool:
        """Whether the body is fixed to the arm's base (it never moves with the joints)."""
        return self.frame in (WORLD, 0)

    def hull(self) -> tuple[NDArray[np.float64], float]:
        """Points of the frame and a radius [m]: the body lies within ``radius`` of their
        convex hull (the bound of how far it reaches from an axis or a point)."""
        s = self.shape
        if isinstance(s, Capsule):
            return np.stack([s.a, s.b]), s.radius
        if isinstance(s, Box):
            signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
            local = signs * s.half
            return local @ s.pose[:3, :3].T + s.pose[:3, 3], 0.0
        return s.corners @ s.pose[:3, :3].T + s.pose[:3, 3], 0.0
