"""A scene as arrays: the bodies' geometry, the checked pairs, the distances at many arm
angles at once, and each body's speed bound in the arm angle.

Speeds (docs/collision.md). Along the self-motion of a pose the shoulder S and the wrist
W stay put, DH frame 7 (the tool) does not move, and the shoulder rotation is the rotation
by psi about the shoulder-wrist axis, so that a point p of

* frame 0 or the world frame does not move;
* frame 1 turns about joint 1's axis: ``|v| <= |theta_1'| dist(p, z_0)``, a constant of frame 1;
* frame 2 turns about axes through S: ``|v| <= (|theta_1'| + |theta_2'|) |p - S|``;
* frames 3 and 4 turn rigidly about the shoulder-wrist axis at unit rate: ``|v| = dist(p, SW)``;
* frame 5 turns about axes through W: ``|v| <= (|theta_6'| + |theta_7'|) |p - W|``;
* frame 6 turns about joint 7's axis: ``|v| <= |theta_7'| dist(p, z_6)``;
* frame 7 does not move.

The distances to axes and centres are taken over the body's hull points plus its radius
(convex functions: their largest value over a capsule is at an end), and the joint rates
are bounded over the arc in question (:mod:`armangle.collision.rates`).
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle.arm.kinematics import dh_frames
from armangle.collision.distance import segment_box_distance, segment_distance
from armangle.collision.scene import CollisionScene
from armangle.collision.shapes import WORLD, Body, Box, Capsule, Convex

__all__ = ["GJK_EPS", "SceneArrays", "body_speeds", "convex_vertices_known", "native_scene", "pair_distances",
           "scene_arrays", "world_frames"]

_F = NDArray[np.float64]
_I = NDArray[np.int64]


class SceneArrays(NamedTuple):
    """The scene's bodies as arrays (every index into the scene's bodies).

    Attributes:
        frame: Each body's frame for indexing :func:`world_frames` (0..7; 8 for the world).
        ends: Each body's hull points in its frame [m], shape (n_bodies, 8, 3) (capsules:
            the two ends repeated; boxes and convex shapes: their bounding corners).
        radius: The radius about the hull [m], shape (n_bodies,).
        rho: Each body's constant distance bound of its frame's rule [m] (module
            docstring; frames 3 and 4 are computed per arm angle), shape (n_bodies,).
        cc: Capsule-capsule pairs (i, j), shape (k, 2).
        cb: Capsule-box pairs (capsule, box), shape (k, 2).
        cx: Pairs with a convex shape (coal's distance), shape (k, 2).
        box_inverse: World-to-box transform per body (identity for others), shape (n_bodies, 4, 4).
        half: Box half extents per body (zeros for others), shape (n_bodies, 3).
    """

    frame: _I
    ends: _F
    radius: _F
    rho: _F
    cc: _I
    cb: _I
    cx: _I
    box_inverse: _F
    half: _F


_CACHE: weakref.WeakKeyDictionary[CollisionScene, SceneArrays] = weakref.WeakKeyDictionary()
_NATIVE: weakref.WeakKeyDictionary[CollisionScene, tuple[object, ...]] = weakref.WeakKeyDictionary()

#: The gap a convex pair's distance bounds may leave (upper - lower) in the native covering [m].
GJK_EPS = 1e-9


def _line_distance(p: _F, origin: _F, direction: _F) -> _F:
    rel = p - origin
    along = rel @ direction
    return np.sqrt(np.maximum(np.einsum("...i,...i->...", rel, rel) - along ** 2, 0.0))


def scene_arrays(scene: CollisionScene) -> SceneArrays:
    """The scene's arrays (cached per scene)."""
    cached = _CACHE.get(scene)
    if cached is not None:
        return cached
    arm = scene.arm
    f0 = dh_frames(arm, arm.joints_from_dh(np.zeros(7)))
    n = len(scene.bodies)
    frame = np.empty(n, dtype=np.int64)
    ends, radius, rho = np.zeros((n, 8, 3)), np.zeros(n), np.zeros(n)
    box_inverse, half = np.tile(np.eye(4), (n, 1, 1)), np.zeros((n, 3))
    s0, w0 = f0[1][:3, 3], f0[5][:3, 3]
    for i, b in enumerate(scene.bodies):
        pts, r = b.hull()
        frame[i] = 8 if b.frame == WORLD else b.frame
        ends[i] = pts[np.arange(8) % len(pts)]
        radius[i] = r
        if isinstance(b.shape, Box):
            pose = b.shape.pose if b.frame == WORLD else arm.dh0_transform @ b.shape.pose
            box_inverse[i] = np.linalg.inv(pose)
            half[i] = b.shape.half
        if b.fixed or b.frame == 7:
            continue
        world = pts @ f0[b.frame][:3, :3].T + f0[b.frame][:3, 3]  # DH frame 0 coordinates at q0
        if b.frame == 1:
            rho[i] = _line_distance(world, f0[0][:3, 3], f0[0][:3, 2]).max() + r
        elif b.frame == 2:
            rho[i] = np.linalg.norm(world - s0, axis=-1).max() + r
        elif b.frame == 5:
            rho[i] = np.linalg.norm(world - w0, axis=-1).max() + r
        elif b.frame == 6:
            rho[i] = _line_distance(world, f0[6][:3, 3], f0[6][:3, 2]).max() + r
    kinds = [type(b.shape) for b in scene.bodies]
    cc, cb, cx = [], [], []
    for i, j in scene.pairs:
        ki, kj = kinds[i], kinds[j]
        if Convex in (ki, kj):
            cx.append((i, j))
        elif ki is Capsule and kj is Capsule:
            cc.append((i, j))
        else:
            cb.append((i, j) if ki is Capsule else (j, i))
    def idx(pairs: list[tuple[int, int]]) -> _I:
        return np.array(pairs, dtype=np.int64).reshape(-1, 2)

    arrays = SceneArrays(frame, ends, radius, rho, idx(cc), idx(cb), idx(cx), box_inverse, half)
    _CACHE[scene] = arrays
    return arrays


def native_scene(scene: CollisionScene) -> tuple[object, ...]:
    """The scene as the native covering reads it (``armangle._core.collision_free_one``; cached
    per scene): each body's frame (0..8), its count of distinct hull points, the hull points
    (n_bodies, 8, 3), radius and speed factor of :class:`SceneArrays`, the checked pairs in the
    order of :func:`pair_distances` with their kind (0 capsules, 1 capsule-box, 2 convex), the
    boxes' inverse poses and half extents, the convex bodies' vertices in their frames with
    each body's first row (n_bodies + 1,), :data:`GJK_EPS`, and the convex meshes' vertex
    adjacency for hill-climbing supports: per vertex row its first entry in the neighbour list
    (n_vertices + 1,) and the neighbours (indices within the body), both int32 (a body without
    adjacency has empty ranges and is scanned)."""
    cached = _NATIVE.get(scene)
    if cached is not None:
        return cached
    arr = scene_arrays(scene)
    npts = np.array([min(len(b.hull()[0]), 8) for b in scene.bodies], dtype=np.int64)
    in_convex = {int(k) for k in arr.cx.ravel()}
    verts = [_vertices(b) if i in in_convex else np.zeros((0, 3)) for i, b in enumerate(scene.bodies)]
    vstart = np.concatenate([[0], np.cumsum([len(v) for v in verts])]).astype(np.int64)
    pairs = np.ascontiguousarray(np.concatenate([arr.cc, arr.cb, arr.cx]), dtype=np.int64).reshape(-1, 2)
    kind = np.repeat(np.arange(3, dtype=np.int8), [len(arr.cc), len(arr.cb), len(arr.cx)])
    starts, neighbours, at = [np.zeros(0, np.int32)], [np.zeros(0, np.int32)], 0
    for i, (b, v) in enumerate(zip(scene.bodies, verts, strict=True)):
        adj = b.shape.adjacency if (i in in_convex and isinstance(b.shape, Convex)) else None
        if adj is None or len(adj[0]) != len(v) + 1:
            starts.append(np.full(len(v), at, np.int32))
        else:
            starts.append((adj[0][:-1] + at).astype(np.int32))
            neighbours.append(np.asarray(adj[1], dtype=np.int32))
            at += len(adj[1])
    adj_start = np.concatenate([*starts, np.array([at], np.int32)])
    f = np.ascontiguousarray
    out: tuple[object, ...] = (f(arr.frame, dtype=np.int64), npts, f(arr.ends), f(arr.radius), f(arr.rho),
                               pairs, kind, f(arr.box_inverse), f(arr.half),
                               f(np.concatenate([np.zeros((0, 3)), *verts]).reshape(-1, 3)), vstart, GJK_EPS,
                               f(adj_start), f(np.concatenate(neighbours)))
    _NATIVE[scene] = out
    return out


def _vertices(body: Body) -> _F:
    """The points of a body's frame whose convex hull, grown by the body's radius, is the body
    (a capsule's ends, a box's corners, a convex mesh's vertices); none (0, 3) for a shape
    that is no grown polytope (a cylinder, a cone: such a pair stays off the native path)."""
    s = body.shape
    if isinstance(s, Convex):
        local = s.vertices  # a mesh's hull points or a coal box's corners, in the geometry's frame
        if local is None:
            return np.zeros((0, 3))
        return np.asarray(local @ s.pose[:3, :3].T + s.pose[:3, 3])
    return np.asarray(body.hull()[0], dtype=float)


def convex_vertices_known(scene: CollisionScene) -> bool:
    """Whether every body of the scene's convex pairs has vertices (:func:`native_scene`)."""
    t = native_scene(scene)
    arr = scene_arrays(scene)
    vstart = np.asarray(t[10])
    return all(vstart[int(k) + 1] > vstart[int(k)] for k in arr.cx.ravel())


def world_frames(scene: CollisionScene, q: _F) -> _F:
    """DH frames 0..7 in the arm's world frame and the world frame itself (index 8), shape
    (n, 9, 4, 4), at joints q (n, 7)."""
    arm = scene.arm
    frames = arm.dh0_transform @ dh_frames(arm, q)
    out = np.empty(frames.shape[:-3] + (9, 4, 4))
    out[..., :8, :, :] = frames
    out[..., 8, :, :] = np.eye(4)
    return out


def _hull_world(arrays: SceneArrays, frames: _F) -> _F:
    """Hull points in the world frame, shape (n, n_bodies, 8, 3)."""
    f = frames[:, arrays.frame]  # (n, nb, 4, 4)
    return np.einsum("nbij,bkj->nbki", f[..., :3, :3], arrays.ends) + f[:, :, None, :3, 3]


def pair_distances(scene: CollisionScene, frames: _F) -> tuple[_F, _F]:
    """The distance of every checked pair [m] at each configuration (<= 0: touching or
    overlapping), and the world hull points, shapes (n, n_pairs) in the order of
    ``cc``, ``cb``, ``cx`` of :func:`scene_arrays`, and (n, n_bodies, 8, 3)."""
    arr = scene_arrays(scene)
    hull = _hull_world(arr, frames)
    parts = []
    if len(arr.cc):
        i, j = arr.cc[:, 0], arr.cc[:, 1]
        d = segment_distance(hull[:, i, 0], hull[:, i, 1], hull[:, j, 0], hull[:, j, 1])
        parts.append(d - arr.radius[i] - arr.radius[j])
    if len(arr.cb):
        i, j = arr.cb[:, 0], arr.cb[:, 1]
        d = segment_box_distance(hull[:, i, 0], hull[:, i, 1], arr.box_inverse[j], arr.half[j])
        parts.append(d - arr.radius[i])
    if len(arr.cx):
        parts.append(_coal_distances(scene, arr, frames))
    if not parts:
        return np.zeros((len(frames), 0)), hull
    return np.concatenate(parts, axis=1), hull


def _coal_geometry(body_shape: Capsule | Box | Convex) -> tuple[object, _F]:
    """A coal geometry of a shape and its pose in the body's frame."""
    import coal  # type: ignore[import-untyped]

    if isinstance(body_shape, Convex):
        return body_shape.geometry, body_shape.pose
    if isinstance(body_shape, Box):
        return coal.Box(*(2.0 * body_shape.half)), body_shape.pose
    a, b = body_shape.a, body_shape.b
    axis = b - a
    length = float(np.linalg.norm(axis))
    pose = np.eye(4)
    pose[:3, 3] = 0.5 * (a + b)
    if length > 0:
        z = axis / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    return coal.Capsule(body_shape.radius, length), pose


def _coal_distances(scene: CollisionScene, arr: SceneArrays, frames: _F) -> _F:
    import coal

    out = np.empty((len(frames), len(arr.cx)))
    geoms = {}
    for i in {int(k) for k in arr.cx.ravel()}:
        b = scene.bodies[i]
        g, pose = _coal_geometry(b.shape)
        base = np.eye(4) if b.frame == WORLD else None
        geoms[i] = (g, pose, base)
    request = coal.DistanceRequest()
    for n in range(len(frames)):
        for p, (i, j) in enumerate(arr.cx):
            tf = []
            for k in (i, j):
                g, pose, _ = geoms[int(k)]
                m = frames[n, arr.frame[k]] @ pose
                tf.append(coal.Transform3s(m[:3, :3], m[:3, 3]))
            result = coal.DistanceResult()
            out[n, p] = coal.distance(geoms[int(i)][0], tf[0], geoms[int(j)][0], tf[1], request, result)
    return out


def body_speeds(arrays: SceneArrays, rates: _F, hull: _F, frames: _F) -> _F:
    """Each body's speed bound [m/rad] over an arc, shape (n, n_bodies), from the joints' rate
    bounds over it (n, 6: joints 1, 2, 3, 5, 6, 7) and, for frames 3 and 4, the hull in the
    world frame (n, n_bodies, 8, 3) with the shoulder and wrist of ``frames`` (n, 9, 4, 4)."""
    factor = np.zeros((len(rates), 9))
    factor[:, 1] = rates[:, 0]
    factor[:, 2] = rates[:, 0] + rates[:, 1]
    factor[:, 5] = rates[:, 4] + rates[:, 5]
    factor[:, 6] = rates[:, 5]
    f = factor[:, arrays.frame]
    with np.errstate(invalid="ignore"):
        speed = np.where(arrays.rho > 0.0, f * arrays.rho, 0.0)
    turning = np.isin(arrays.frame, (3, 4))
    if turning.any():
        s, w = frames[:, 1, :3, 3], frames[:, 5, :3, 3]
        u = w - s
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        pts = hull[:, turning]  # (n, k, 8, 3)
        rel = pts - s[:, None, None, :]
        along = np.einsum("nkpi,ni->nkp", rel, u)
        dist = np.sqrt(np.maximum(np.einsum("nkpi,nkpi->nkp", rel, rel) - along ** 2, 0.0))
        speed[:, turning] = dist.max(axis=-1) + arrays.radius[turning]
    return speed
