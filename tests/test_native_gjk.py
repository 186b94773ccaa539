"""The native convex-hull distance (cpp/gjk.hpp, ``_core.hull_distance``), against coal and
against exact rational arithmetic.

* coal (an independent GJK/EPA and closed forms): the 8 convex hulls of pybullet_data's
  kuka_iiwa/model.urdf at 2,400 random relative poses, and boxes, capsules and spheres at
  2,400 more: our lower bound is at most coal's distance and our upper bound at least it,
  within coal's own tolerance (below), the bounds are within eps = 1e-9 m of each other, and
  lower <= 0 exactly where coal.collide reports a collision (outside a band of eps plus that
  tolerance about 0, where either answer is right).
* Exact arithmetic (fractions): axis-aligned boxes placed by signed permutations, whose
  distance is a closed form in rationals, drawn by hypothesis at the degenerate set: faces,
  edges and corners exactly touching, parallel faces at tiny gaps, boxes flattened to
  squares, segments and points (coplanar, collinear and repeated points), one box inside
  the other, at scales 2^-30 .. 2^30; the bounds must hold exactly (they carry their own
  rounding allowance, cpp/gjk.hpp).
* The hill-climbing support (vertex adjacency) gives the same bounds as the scan.

coal's tolerance. coal's GJK is run with gjk_tolerance 1e-12 (its default relative criterion:
it stops when |v|^2 - v.w <= 1e-12 |v|^2, so its distance, the length of its nearest points'
difference, exceeds the true one by at most 1e-12 of it): TOL_MESH = 2e-12 d + 1e-13 m, the
second term for rounding at the meshes' scale (0.3 m). Pairs with a coal.Box: coal reports
a box-box distance of two unit cubes 2 m apart as 1.99999999995 while its own nearest points
are 2 m apart (a 5e-11 m offset of its box support): TOL_BOX = 1e-10 m. Spheres and capsules
(closed forms in coal): rounding only, TOL_ROUND = 1e-12 m.
"""

from __future__ import annotations

import os
from fractions import Fraction
from itertools import product

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from armangle import _core

from .helpers import examples

coal = pytest.importorskip("coal", reason="coal is the independent distance of these tests")
pybullet_data = pytest.importorskip("pybullet_data", reason="pybullet provides kuka_iiwa/model.urdf")
KUKA = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")

EPS = 1e-9
TOL_MESH_REL, TOL_MESH_ABS = 2e-12, 1e-13
TOL_BOX = 1e-10
TOL_ROUND = 1e-12
#: Gaps [m] the mesh test slides a third of its pairs to: touching closely from both sides.
NEAR = [1e-3, 1e-5, 1e-7, 3e-9, 0.0, -1e-7, -1e-5]
#: coal's contact band on the meshes: its collide and distance report contact (distance 0)
#: for gaps up to 4e-7 m that the slid pairs make exact (seen here with gjk_tolerance 1e-12;
#: its GJK and EPA tolerances are 1e-6 by default). Outside it, ours and coal's agree.
BAND_COAL = 1e-6
SIGNS = np.array(list(product((-1.0, 1.0), repeat=3)))


@pytest.fixture(scope="module")
def meshes():
    from armangle.collision.urdf import urdf_scene

    scene = urdf_scene(KUKA)
    return [b.shape for b in scene.bodies]


def _request():
    req = coal.DistanceRequest()
    req.gjk_tolerance = 1e-12
    req.gjk_max_iterations = 1000
    return req


def _tf(T):
    return coal.Transform3s(np.array(T[:3, :3]), np.array(T[:3, 3]))


def _coal(ga, Ta, gb, Tb, req):
    d = coal.distance(ga, _tf(Ta), gb, _tf(Tb), req, coal.DistanceResult())
    res = coal.CollisionResult()
    creq = coal.CollisionRequest()
    creq.gjk_tolerance = 1e-12  # its default (1e-6) reports pairs up to ~1e-8 m apart as colliding
    coal.collide(ga, _tf(Ta), gb, _tf(Tb), creq, res)
    return d, res.isCollision()


def _random_pose(rng, spread):
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    T[:3, 3] = rng.normal(size=3) * spread
    return T


def _check_against_coal(ours, d, tol):
    """Our bounds around coal's distance of a separated pair."""
    lower, upper = ours
    assert lower <= d + tol, (lower, upper, d)
    assert upper >= d - tol, (lower, upper, d)
    assert 0.0 <= upper - lower <= EPS, (lower, upper)


def test_mesh_vertices(meshes):
    """Each URDF hull's vertices and adjacency: coal's points, in range, symmetric."""
    assert len(meshes) == 8
    for c in meshes:
        v, (start, adj) = c.vertices, c.adjacency
        assert v.dtype == np.float64 and v.shape == (c.geometry.num_points, 3) and not v.flags.writeable
        np.testing.assert_array_equal(v, np.asarray(c.geometry.points()))
        assert start[0] == 0 and start[-1] == len(adj) and (np.diff(start) >= 3).all()
        edges = {(i, int(j)) for i in range(len(v)) for j in adj[start[i]:start[i + 1]]}
        assert edges == {(j, i) for i, j in edges}


def test_urdf_meshes_against_coal(meshes):
    """2,400 random relative poses of the iiwa's hulls, a third slid to a known gap."""
    rng = np.random.default_rng(29)
    req = _request()
    counts = {"separated": 0, "colliding": 0, "slid": 0}
    for trial in range(2400):
        i, j = rng.choice(8, 2, replace=trial % 7 != 0)
        a, b = meshes[i], meshes[j]
        Ta, Tb = _random_pose(rng, 0.15), _random_pose(rng, 0.15)
        d, collides = _coal(a.geometry, Ta, b.geometry, Tb, req)
        target = None
        if trial % 3 == 0 and not collides:
            # Slide b along coal's nearest points' line to a gap of `target`: the pair's
            # separating plane moves by as much, so the new distance is the target, to coal's
            # tolerance on the old distance (and 0 for a negative target).
            res = coal.DistanceResult()
            coal.distance(a.geometry, _tf(Ta), b.geometry, _tf(Tb), req, res)
            n = (res.getNearestPoint1() - res.getNearestPoint2()) / d
            target, tol = NEAR[trial // 3 % len(NEAR)], TOL_MESH_REL * d + TOL_MESH_ABS
            Tb[:3, 3] += (d - target) * n
            d, collides = _coal(a.geometry, Ta, b.geometry, Tb, req)
        scan = _core.hull_distance(a.vertices, Ta, 0.0, b.vertices, Tb, 0.0, EPS)
        climb = _core.hull_distance(a.vertices, Ta, 0.0, b.vertices, Tb, 0.0, EPS, *a.adjacency, *b.adjacency)
        for lower, upper in (scan, climb):
            # a proven gap: bounds eps wide; else (touching or overlapping, or apart by less than
            # the rounding) lower is the deepest penetration's bound and upper <= eps
            proven = upper - lower <= EPS
            assert 0.0 <= upper - lower and (proven or (lower < 0.0 and upper <= EPS)), (lower, upper)
            if target is not None:
                counts["slid"] += 1
                assert lower <= max(target, 0.0) + tol and upper >= target - tol, (lower, upper, target)
            if collides:
                # Where coal reports a contact, its distance is a depth (< 0) or 0.
                assert lower <= BAND_COAL, (lower, d)
                if d < -BAND_COAL:
                    assert lower <= 0.0 and upper <= EPS, (lower, upper, d)
                    # coal's depth (EPA) against our penetration bound: upper >= -depth
                    assert upper >= d - TOL_MESH_REL * abs(d) - TOL_MESH_ABS - 1e-9, (upper, d)
                    counts["depth"] = counts.get("depth", 0) + (upper < -1e-6)
            else:
                _check_against_coal((lower, upper), d, TOL_MESH_REL * d + TOL_MESH_ABS)
                if d > BAND_COAL:
                    assert lower > 0.0
        counts["colliding" if collides else "separated"] += 1
        # Grown by radii: the same hull distance less the radii.
        ra, rb = rng.uniform(0.0, 0.05, 2)
        grown = _core.hull_distance(a.vertices, Ta, ra, b.vertices, Tb, rb, EPS)
        assert abs(grown[0] - (scan[0] - ra - rb)) <= 1e-15 and abs(grown[1] - (scan[1] - ra - rb)) <= 1e-15
    assert min(counts.values()) >= 500, counts


def _primitive(kind, rng):
    """A coal primitive and its points and radius in its frame."""
    if kind == "box":
        half = rng.uniform(0.02, 0.3, 3)
        return coal.Box(*(2.0 * half)), SIGNS * half, 0.0, TOL_BOX
    if kind == "capsule":
        r, length = rng.uniform(0.01, 0.15), rng.uniform(0.0, 0.5)
        ends = np.array([[0.0, 0.0, -0.5 * length], [0.0, 0.0, 0.5 * length]])
        return coal.Capsule(r, length), ends, r, TOL_ROUND
    r = rng.uniform(0.01, 0.2)
    return coal.Sphere(r), np.zeros((1, 3)), r, TOL_ROUND


@pytest.mark.parametrize("kinds", [("box", "box"), ("box", "capsule"), ("box", "sphere"),
                                   ("capsule", "capsule"),
                                   ("capsule", "sphere"), ("sphere", "sphere")])
def test_primitives_against_coal(kinds):
    """400 random poses per pair of kinds (2,400 in all), radii included."""
    rng = np.random.default_rng(sum(map(ord, "".join(kinds))))
    req = _request()
    collided = 0
    for _ in range(400):
        ga, va, ra, ta = _primitive(kinds[0], rng)
        gb, vb, rb, tb = _primitive(kinds[1], rng)
        Ta, Tb = _random_pose(rng, 0.2), _random_pose(rng, 0.2)
        d, collides = _coal(ga, Ta, gb, Tb, req)
        collided += collides
        ours = _core.hull_distance(va, Ta, ra, vb, Tb, rb, EPS)
        # Where the grown bodies overlap coal gives a depth (< 0); ours is the hull distance
        # less the radii, which is >= coal's value there.
        tol = max(ta, tb)
        if collides:
            assert ours[0] <= 0.0 and ours[1] >= d - tol, (ours, d)
        else:
            _check_against_coal(ours, d, tol)
            assert (ours[0] > 0.0) == (d > EPS + tol) or abs(d) <= EPS + tol, (ours, d)
    assert 20 <= collided <= 380, collided  # both outcomes present


# Exact oracle: axis-aligned boxes (as corner sets, possibly flattened), placed by signed
# permutations and translations, distance in rationals.

def _exact_box_distance_sq(lo_a, hi_a, lo_b, hi_b):
    total = Fraction(0)
    for k in range(3):
        gap = max(lo_b[k] - hi_a[k], lo_a[k] - hi_b[k], Fraction(0))
        total += gap * gap
    return total


def _world_interval(lo, hi, P, t):
    """The exact world box of the local box [lo, hi] under x -> P x + t (P a signed permutation)."""
    a = [sum(Fraction(P[i, j]) * Fraction(lo[j] if P[i, j] > 0 else hi[j]) for j in range(3)) + Fraction(t[i])
         for i in range(3)]
    b = [sum(Fraction(P[i, j]) * Fraction(hi[j] if P[i, j] > 0 else lo[j]) for j in range(3)) + Fraction(t[i])
         for i in range(3)]
    return a, b


def _corners(lo, hi):
    ends = (lo, hi)
    return np.array([[ends[i][0], ends[j][1], ends[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])


_VALUES = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0, -0.5, -1.0, 1e-9, 1e-12, 0.3, 0.7, 1 / 3]
_palette = st.lists(st.sampled_from(_VALUES),
                    min_size=2, max_size=5)
_perm = st.tuples(st.permutations([0, 1, 2]), st.tuples(*[st.sampled_from([-1.0, 1.0])] * 3))


@st.composite
def box_pairs(draw):
    """Two boxes [lo, hi] per axis whose ends are drawn from one small set of values, so that
    ends coincide (touching faces, edges, corners; flat boxes) as often as not."""
    lo_a, hi_a, lo_b, hi_b = [], [], [], []
    for _ in range(3):
        values = draw(_palette)
        ends = [draw(st.sampled_from(values)) for _ in range(4)]
        lo_a.append(min(ends[:2]))
        hi_a.append(max(ends[:2]))
        lo_b.append(min(ends[2:]))
        hi_b.append(max(ends[2:]))
    scale = 2.0 ** draw(st.integers(-30, 30))
    pa, pb = draw(_perm), draw(_perm)
    shift = draw(st.sampled_from([0.0, 0.75, -3.0, 1e-6]))
    return [np.array(x) * scale for x in (lo_a, hi_a, lo_b, hi_b)], pa, pb, shift * scale, scale


def _signed_permutation(perm, signs):
    P = np.zeros((3, 3))
    for i, j in enumerate(perm):
        P[i, j] = signs[i]
    return P


def _pose(P, t):
    T = np.eye(4)
    T[:3, :3] = P
    T[:3, 3] = t
    return T


@settings(max_examples=examples(400))
@given(box_pairs(), st.sampled_from([0.0, 0.01]))
@example(([np.array([0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0]), np.array([1.0, 0.0, 0.0]),
           np.array([2.0, 1.0, 1.0])], ((0, 1, 2), (1.0, 1.0, 1.0)), ((0, 1, 2), (1.0, 1.0, 1.0)), 0.0, 1.0),
         0.0)  # two cubes sharing a face exactly
@example(([np.array([0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0]), np.array([0.5, 1.0, 1.0]),
           np.array([0.5, 1.0, 1.0])], ((0, 1, 2), (1.0, 1.0, 1.0)), ((0, 1, 2), (1.0, 1.0, 1.0)), 0.0, 1.0),
         0.0)  # a point on an edge (repeated 8 times)
@example(([np.array([0.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 4e-09, 0.0]),
           np.array([0.0, 4e-09, 0.0])], ((0, 1, 2), (-1.0, -1.0, -1.0)), ((0, 1, 2), (-1.0, -1.0, -1.0)),
          3.0, 4.0),
         0.0)  # a point 3 m from a segment whose end is 4e-9 m past the foot: |v|^2 stalls in rounding
@example(([np.array([0.25, 1e-9, 0.0]), np.array([0.25, 1e-9, 0.0]), np.array([0.0, 0.0, 0.0]),
           np.array([0.25, 1e-9, 0.0])], ((0, 1, 2), (-1.0, -1.0, -1.0)), ((0, 1, 2), (-1.0, -1.0, -1.0)),
          0.0, 1.0),
         0.0)  # a point on the corner of a 0.25 x 1e-9 rectangle: the iteration stalled at |v| = 1e-9
def test_boxes_exact(case, radius):
    """Bounds against the exact distance of axis-aligned boxes, their flat and point limits."""
    (lo_a, hi_a, lo_b, hi_b), pa, pb, shift, scale = case
    Pa, Pb = _signed_permutation(*pa), _signed_permutation(*pb)
    # Body b is placed so that its world box is the drawn one shifted along x: its local box
    # is Pb^T ([lo_b, hi_b] - t), t a float translation, and the oracle works from the
    # local corners actually passed.
    t_b = np.array([shift, 0.0, 0.0])
    local_b = _corners(lo_b, hi_b) @ Pb  # Pb^T x for each corner x (exact: signed permutation)
    t_a = np.zeros(3)
    local_a = _corners(lo_a, hi_a) @ Pa
    wa = _world_interval(local_a.min(axis=0), local_a.max(axis=0), Pa, t_a)
    wb = _world_interval(local_b.min(axis=0), local_b.max(axis=0), Pb, t_b)
    exact_sq = _exact_box_distance_sq(wa[0], wa[1], wb[0], wb[1])
    Ta, Tb = _pose(Pa, t_a), _pose(Pb, t_b)
    lower, upper, status, _ = _core.hull_distance(local_a, Ta, radius, local_b, Tb, radius, EPS, report=True)
    # d = dist - 2 radius exactly; lower <= d <= upper, compared squared in rationals.
    x = Fraction(lower) + 2 * Fraction(radius)
    y = Fraction(upper) + 2 * Fraction(radius)
    if exact_sq == 0:  # touching or overlapping: the signed distance is minus the penetration,
        # for axis-aligned boxes the least overlap along an axis (exact, in rationals)
        depth = min(min(wa[1][k] - wb[0][k], wb[1][k] - wa[0][k]) for k in range(3))
        assert x <= -depth <= y, (lower, upper, float(depth))
        return
    assert x <= 0 or x * x <= exact_sq, (lower, float(exact_sq) ** 0.5)
    assert y >= 0 and y * y >= exact_sq, (upper, float(exact_sq) ** 0.5)
    extent = float(np.abs(local_a).sum(axis=1).max() + np.abs(local_b).sum(axis=1).max() + abs(shift))
    width = max(EPS, 1e-13 * extent)  # eps, or the rounding allowance at huge scales
    if x <= 0:  # no gap proven (apart by less than the rounding): upper only, as for a touch
        assert y * y <= Fraction(width) ** 2 + exact_sq, (lower, upper)
        return
    if upper - lower > width:
        # Only where the iteration stalled at the limit of the arithmetic, next to a feature
        # thinner than sqrt(u) ~ 1e-8 of the scale, and no wider than a few times it.
        sizes = np.r_[hi_a - lo_a, hi_b - lo_b]
        thin = sizes[(sizes > 0) & (sizes < 1e-8 * extent)]
        assert status == _core.GJK_STALLED and len(thin), (lower, upper, sizes, status)
        width = max(width, 4.0 * thin.max())
    assert upper - lower <= width, (lower, upper, extent, status)


@settings(max_examples=examples(300))
@given(st.floats(0.0, 0.2), st.sampled_from([0.0, 1e-12, 1e-9, 1e-6, 0.05]),
       st.integers(-20, 20), st.integers(0, 2**32 - 1))
@example(0.0, 0.0, 0, 0)  # faces exactly on top of each other (full face contact)
def test_parallel_faces_rotated(slide, gap, log_scale, seed):
    """Two boxes face to face at a gap, rotated together by a random rotation: the distance is
    the gap up to the rounding of the rotated inputs (1e-13 of the scale)."""
    rng = np.random.default_rng(seed)
    scale = 2.0 ** log_scale
    R = _random_pose(rng, 0.0)[:3, :3]
    half_a, half_b = np.array([0.3, 0.2, 0.1]), np.array([0.1, 0.25, 0.15])
    va, vb = SIGNS * half_a * scale, SIGNS * half_b * scale
    offset = np.array([0.3 + 0.1 + gap, slide, -slide / 2]) * scale
    Ta, Tb = _pose(R, np.zeros(3)), _pose(R, R @ offset)
    lower, upper = _core.hull_distance(va, Ta, 0.0, vb, Tb, 0.0, EPS)
    tol = 1e-13 * scale
    assert lower <= gap * scale + tol and upper >= gap * scale - tol, (lower, upper, gap * scale)
    # A gap within 100 x the rotated inputs' rounding may go unproven (the support plane's
    # bound does not clear the rounding allowance): lower is then the deepest penetration's.
    assert upper - lower <= max(EPS, tol) or (lower <= 0.0 and gap * scale <= 100 * tol)


@settings(max_examples=examples(200))
@given(st.integers(0, 7), st.integers(0, 2**32 - 1), st.integers(1, 4))
def test_duplicated_and_interior_points(mesh, seed, copies):
    """Repeating a hull's points and adding points inside it changes no bound beyond rounding."""
    from armangle.collision.urdf import urdf_scene

    rng = np.random.default_rng(seed)
    shapes = _kuka_shapes(urdf_scene)
    a, b = shapes[mesh], shapes[(mesh + 3) % 8]
    Ta, Tb = _random_pose(rng, 0.3), _random_pose(rng, 0.3)
    base = _core.hull_distance(a.vertices, Ta, 0.0, b.vertices, Tb, 0.0, EPS)
    centre = a.vertices.mean(axis=0)
    inner = centre + 0.5 * (a.vertices[rng.integers(0, len(a.vertices), 20)] - centre)
    padded = np.concatenate([inner] + [a.vertices] * copies)[rng.permutation(20 + copies * len(a.vertices))]
    ours = _core.hull_distance(padded, Ta, 0.0, b.vertices, Tb, 0.0, EPS)
    assert ours[0] <= base[1] + 1e-14 and ours[1] >= base[0] - 1e-14


_SHAPES: list = []


def _kuka_shapes(urdf_scene):
    if not _SHAPES:
        _SHAPES.extend(b.shape for b in urdf_scene(KUKA).bodies)
    return _SHAPES


def test_single_points_and_segments():
    """Coincident points, a point on a segment, collinear points, a point inside a box."""
    o = np.eye(4)
    p = np.zeros((1, 3))
    lower, upper = _core.hull_distance(p, o, 0.1, p, o, 0.2, EPS)  # coincident: no depth
    assert upper == -0.30000000000000004 and lower <= upper
    seg = np.array([[0.0, 0.0, 0.0], [0.25, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    T = np.eye(4)
    T[:3, 3] = [0.5, 0.0, 0.0]
    lower, upper = _core.hull_distance(seg, o, 0.0, p, T, 0.0, EPS)
    assert lower <= 0.0 <= upper <= EPS
    T[:3, 3] = [0.5, 0.75, 0.0]
    lower, upper = _core.hull_distance(seg, o, 0.0, p, T, 0.0, EPS)
    assert lower <= 0.75 <= upper and upper - lower <= EPS
    box = SIGNS * 0.5
    small = SIGNS * 0.1
    T[:3, 3] = [0.2, -0.1, 0.3]
    lower, upper = _core.hull_distance(box, o, 0.01, small, T, 0.02, EPS)
    # the small box inside: its least way out is 0.3 (along +z), so d = -0.3 - 0.03
    assert lower <= -0.33 - 1e-15 and -0.33 + 1e-15 <= upper <= -0.03


def test_bad_input():
    o = np.eye(4)
    p = np.zeros((1, 3))
    with pytest.raises(ValueError, match="va must have shape"):
        _core.hull_distance(np.zeros((2, 2)), o, 0.0, p, o, 0.0)
    with pytest.raises(ValueError, match="at least one point"):
        _core.hull_distance(np.zeros((0, 3)), o, 0.0, p, o, 0.0)
    with pytest.raises(ValueError, match="vb must be finite"):
        _core.hull_distance(p, o, 0.0, np.full((1, 3), np.nan), o, 0.0)
    with pytest.raises(ValueError, match="ra must be a finite number >= 0"):
        _core.hull_distance(p, o, -1.0, p, o, 0.0)
    with pytest.raises(ValueError, match="Tb must be finite"):
        _core.hull_distance(p, o, 0.0, p, np.full((4, 4), np.inf), 0.0)
    with pytest.raises(ValueError, match="adjacency offsets must have 2 entries"):
        _core.hull_distance(p, o, 0.0, p, o, 0.0, EPS, np.zeros(3, np.int32), np.zeros(0, np.int32))
    with pytest.raises(ValueError, match="neighbours must be point indices"):
        _core.hull_distance(p, o, 0.0, p, o, 0.0, EPS, np.array([0, 1], np.int32), np.array([5], np.int32))
    with pytest.raises(ValueError, match="Tb must have shape"):
        _core.hull_distance_batch(p, np.tile(o, (3, 1, 1)), 0.0, p, np.tile(o, (2, 1, 1)), 0.0)


def test_batch_matches_single(meshes):
    """The batch entry (threads 1 and 2) gives each pose pair's single answer, bit for bit."""
    rng = np.random.default_rng(7)
    a, b = meshes[2], meshes[5]
    Ta = np.stack([_random_pose(rng, 0.3) for _ in range(1200)])
    Tb = np.stack([_random_pose(rng, 0.3) for _ in range(1200)])
    Ta[5, 0, 3] = np.nan
    adj = (*a.adjacency, *b.adjacency)
    one = _core.hull_distance_batch(a.vertices, Ta, 0.01, b.vertices, Tb, 0.0, EPS, 1, *adj)
    two = _core.hull_distance_batch(a.vertices, Ta, 0.01, b.vertices, Tb, 0.0, EPS, 2, *adj)
    np.testing.assert_array_equal(one, two)
    assert np.isnan(one[5]).all()
    for k in (0, 1, 2, 600, 1199):
        assert tuple(one[k]) == _core.hull_distance(a.vertices, Ta[k], 0.01, b.vertices, Tb[k], 0.0, EPS,
                                                    *a.adjacency, *b.adjacency)
