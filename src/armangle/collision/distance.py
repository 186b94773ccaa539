"""Closed-form distances between segments and boxes, vectorized over any batch.

A capsule is a segment grown by its radius, so capsule-capsule and capsule-box distances
are the segment-segment and segment-box distances less the radii (negative: the depth of
an overlap is not measured; any value <= 0 means touching or overlapping).

* :func:`segment_distance`: the closest points of two segments, with the ends clamped
  (parallel and zero-length segments included);
* :func:`segment_box_distance`: zero where the segment meets the box (slab clipping), else
  the least of its ends' distances to the box and its distances to the box's 12 edges.
  That is exact: the closest point of the box to a disjoint segment lies on an edge, or
  on a face, where an end of the segment is as close (the segment is then parallel to
  the face) or the face's edge is.

Every function is plain numpy arithmetic; results are exact up to round-off
(~1e-15 m for lengths of metres).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["point_box_distance", "segment_box_distance", "segment_distance"]

_F = NDArray[np.float64]


def _dot(u: _F, v: _F) -> _F:
    return np.einsum("...i,...i->...", u, v)


def _div(num: _F, den: _F) -> _F:
    """num / den where den > 0, else 0."""
    safe = np.where(den > 0.0, den, 1.0)
    return np.where(den > 0.0, num / safe, 0.0)


def segment_distance(p1: _F, q1: _F, p2: _F, q2: _F) -> _F:
    """Distance between the segments p1 -> q1 and p2 -> q2 [m], shape (...,) of the broadcast
    batch of the (..., 3) ends."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    denom = a * e - b * b
    # the line parameters of the closest points, then clamped to the segments
    skew = denom > 1e-14 * np.maximum(a * e, 1e-300)
    s = np.where(skew, np.clip(_div(b * f - c * e, denom), 0.0, 1.0), 0.0)
    s = np.where(e > 0.0, s, np.clip(_div(-c, a), 0.0, 1.0))  # a point: the closest point of segment 1
    t = _div(b * s + f, e)
    low, high = t < 0.0, t > 1.0
    t = np.clip(t, 0.0, 1.0)
    s = np.where(low, np.clip(_div(-c, a), 0.0, 1.0), np.where(high, np.clip(_div(b - c, a), 0.0, 1.0), s))
    diff = p1 + s[..., None] * d1 - p2 - t[..., None] * d2
    return np.sqrt(_dot(diff, diff))


def point_box_distance(p: _F, half: _F) -> _F:
    """Distance of points ``p`` (..., 3) in a box's own frame to the box of half extents ``half``."""
    out = np.abs(p) - half
    out = np.maximum(out, 0.0)
    return np.sqrt(_dot(out, out))


def _unit_edges() -> _F:
    edges = []
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        for s1 in (-1.0, 1.0):
            for s2 in (-1.0, 1.0):
                a = np.zeros(3)
                a[others[0]], a[others[1]] = s1, s2
                b = a.copy()
                a[axis], b[axis] = -1.0, 1.0
                edges.append((a, b))
    return np.array(edges)


#: The 12 edges of the cube [-1, 1]^3 as (start, end), shape (12, 2, 3).
_UNIT_EDGES = _unit_edges()


def _meets(p: _F, d: _F, half: _F) -> NDArray[np.bool_]:
    """Whether the segment p -> p + d (box frame) meets the box (slab clipping)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - p) / d
        t2 = (half - p) / d
    flat = d == 0.0
    inside_flat = np.abs(p) <= half
    lo = np.where(flat, np.where(inside_flat, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(flat, np.where(inside_flat, np.inf, -np.inf), np.maximum(t1, t2))
    enter = np.maximum(lo.max(axis=-1), 0.0)
    leave = np.minimum(hi.min(axis=-1), 1.0)
    return enter <= leave


def segment_box_distance(p: _F, q: _F, box_inverse: _F, half: _F) -> _F:
    """Distance between segments p -> q (..., 3) and boxes (world coordinates) [m].

    Args:
        p: Segment starts, shape (..., 3).
        q: Segment ends, shape (..., 3).
        box_inverse: The inverse of each box's pose (world to box frame), shape (..., 4, 4).
        half: The boxes' half extents, shape (..., 3).
    """
    rot, off = box_inverse[..., :3, :3], box_inverse[..., :3, 3]
    pb = np.einsum("...ij,...j->...i", rot, p) + off
    qb = np.einsum("...ij,...j->...i", rot, q) + off
    ends = np.minimum(point_box_distance(pb, half), point_box_distance(qb, half))
    edges = _UNIT_EDGES * half[..., None, None, :]  # (..., 12, 2, 3)
    along = segment_distance(pb[..., None, :], qb[..., None, :], edges[..., 0, :], edges[..., 1, :])
    along = along.min(axis=-1)
    out = np.minimum(ends, along)
    return np.where(_meets(pb, qb - pb, half), 0.0, out)
