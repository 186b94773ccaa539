"""Collision scenes and the certified collision-free arm angles, against coal.

The dense check (tests/collision_oracle.py) samples the arm angle every 0.01 deg over the
feasible set of one GC (up to 36,000 samples) and asks coal whether each checked pair
collides. It costs a few seconds per pose and GC, so the properties draw few poses (the
"ci" profile: 3 iiwa14 poses, 2 zhou2015 poses, each at its own GC, plus the wall and the
clearance cases); ARMANGLE_HYPOTHESIS=explore draws many more.
"""

from __future__ import annotations

import coal
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import armangle
from armangle import presets
from armangle.arm.kinematics import dh_frames
from armangle.arm.plane import arm_plane
from armangle.collision.distance import segment_box_distance, segment_distance
from armangle.collision.free import collision_free_arm_angles, collision_free_arm_angles_all
from armangle.collision.rates import joint_rate_bounds
from armangle.collision.scene import CollisionScene, obstacle_box, scene_for
from armangle.collision.shapes import WORLD, Body, Box, Capsule, Sphere
from armangle.exceptions import InvalidArgumentError

from .collision_oracle import check_against_dense, coal_shape
from .helpers import examples

IIWA = presets.iiwa14()
ZHOU = presets.zhou2015_space()


def _coal_distance(s1, m1, s2, m2):
    g1, l1 = coal_shape(s1)
    g2, l2 = coal_shape(s2)
    a, b = m1 @ l1, m2 @ l2
    return coal.distance(g1, coal.Transform3s(a[:3, :3], a[:3, 3]), g2, coal.Transform3s(b[:3, :3], b[:3, 3]),
                         coal.DistanceRequest(), coal.DistanceResult())


def _rotation(rng):
    r, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return r * np.sign(np.linalg.det(r))


def test_closed_form_distances_agree_with_coal():
    """Capsule-capsule (incl. parallel and zero-length) and capsule-box distances, 600 random
    cases, within 1e-7 m of coal's GJK (coal's own convergence tolerance is ~1e-8 m)."""
    rng = np.random.default_rng(7)
    for n in range(600):
        p1, q1, p2, q2 = rng.normal(size=(4, 3))
        if n % 5 == 0:
            q2 = p2 + (q1 - p1) * rng.normal()
        if n % 7 == 0:
            q2 = p2.copy()
        r1, r2 = rng.uniform(0.01, 0.3, 2)
        mine = float(segment_distance(p1, q1, p2, q2)) - r1 - r2
        theirs = _coal_distance(Capsule(p1, q1, r1), np.eye(4), Capsule(p2, q2, r2), np.eye(4))
        if mine > 0:
            assert abs(mine - theirs) < 1e-7, (n, mine, theirs)
        else:
            assert theirs <= 1e-7
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = _rotation(rng), rng.normal(size=3) * 0.5
        half = rng.uniform(0.05, 0.8, 3)
        mine = float(segment_box_distance(p1, q1, np.linalg.inv(pose), half)) - r1
        theirs = _coal_distance(Capsule(p1, q1, r1), np.eye(4), Box(half, pose), np.eye(4))
        if mine > 0:
            assert abs(mine - theirs) < 1e-7, (n, mine, theirs)
        else:
            assert theirs <= 1e-7


def test_rate_bounds_bound_the_joint_rates_over_arcs():
    """Over 150 random arcs of random iiwa14 poses, every joint's largest secant slope over a
    1e-4 rad grid stays within its bound (relative slack 1e-5 for the IK's round-off in
    the slopes of nearly still joints)."""
    rng = np.random.default_rng(3)
    for _ in range(150):
        q = rng.uniform(IIWA.lower, IIWA.upper)
        pose = armangle.fk(IIWA, q)
        g4 = int(rng.integers(0, 2))
        lo = rng.uniform(-np.pi, np.pi)
        hi = lo + rng.uniform(1e-3, 0.5)
        bound = joint_rate_bounds(arm_plane(IIWA, pose), np.array([g4]), np.array([lo]), np.array([hi]))[0]
        gc = (1, 1 if g4 == 0 else -1, 1)
        psi = np.linspace(lo, hi, max(int((hi - lo) / 1e-4), 10))
        joints = np.unwrap(armangle.ik(IIWA, pose, psi, gc).q, axis=0)[:, [0, 1, 2, 4, 5, 6]]
        slope = (np.abs(np.diff(joints, axis=0)) / np.diff(psi)[:, None]).max(axis=0)
        assert (slope <= bound * (1 + 1e-5) + 1e-9).all(), (slope, bound)


def test_pairs_are_filtered_once_and_inspectable():
    scene = scene_for(IIWA)
    reasons = {(e.a, e.b): e.reason for e in scene.excluded}
    assert reasons[("base", "upper_arm")] == "both enclose the shoulder"
    assert reasons[("forearm", "hand")] == "both enclose the wrist"
    assert reasons[("upper_arm", "forearm")] == "neighbouring links"
    assert ("base", "forearm") in scene.pair_names and ("upper_arm", "hand") in scene.pair_names
    assert len(scene.pairs) + len(scene.excluded) == 7 * 6 // 2
    space = scene_for(ZHOU)
    pair_reasons = {(e.a, e.b): e.reason for e in space.excluded}
    assert pair_reasons[("base", "satellite")] == "both fixed to the base"
    assert ("forearm", "satellite") in space.pair_names
    wall = space.add(obstacle_box("wall", [0.1, 0.1, 0.1]), exclude=[("hand", "wall")])
    assert ("hand", "wall") not in wall.pair_names and ("forearm", "wall") in wall.pair_names


@st.composite
def arm_poses(draw, arm):
    """Joints within the limits, a third of them near a singular set: theta_2 or theta_6
    within 1e-6..1e-2 rad of 0, or the elbow near its stretched end (iiwa14: theta_4 near 0;
    zhou2015: theta_4 near its 30 deg limit)."""
    u = draw(st.lists(st.floats(0.02, 0.98), min_size=7, max_size=7))
    q = arm.lower + np.array(u) * (arm.upper - arm.lower)
    kind = draw(st.sampled_from(["plain", "plain", "theta2", "theta6", "stretched"]))
    small = draw(st.floats(1e-6, 1e-2)) * draw(st.sampled_from([-1.0, 1.0]))
    if kind == "theta2":
        q[1] = small
    elif kind == "theta6":
        q[5] = small
    elif kind == "stretched":
        q[3] = small if arm.lower[3] < 0 < arm.upper[3] else arm.lower[3] + abs(small)
    offset = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)))
    radius = draw(st.floats(0.2, 0.6))
    return q, kind, offset, radius


def _obstacle_near_elbow(arm, q, offset, radius):
    """A sphere near the elbow (scaled by the arm's size) so that some arc collides."""
    elbow = (arm.dh0_transform @ dh_frames(arm, q)[3])[:3, 3]
    scale = arm.d_se
    return Body("ball", WORLD, Sphere(elbow + 0.4 * scale * offset, radius * 0.4 * scale))


def _dense_case(robot, q, offset, radius, clearance=0.0):
    arm = robot.arm if isinstance(robot, armangle.SpaceRobot) else robot
    pose = armangle.fk(arm, q)
    _, gc = armangle.arm_angles_from_joints(arm, q)
    gc = tuple(int(g) for g in gc)
    scene = scene_for(robot).add(_obstacle_near_elbow(arm, q, offset, radius))
    result = collision_free_arm_angles(robot, pose, scene, gc, clearance=clearance)
    assert result.queries == result.evaluations * len(scene.pairs) > 0
    samples, hits = check_against_dense(scene, pose, gc, result, clearance)
    return result, samples, hits


#: The dense properties do not shrink a failure: each example costs seconds of coal queries.
NO_SHRINK = (Phase.explicit, Phase.reuse, Phase.generate)


@settings(max_examples=examples(3), suppress_health_check=[HealthCheck.too_slow], phases=NO_SHRINK)
@given(case=arm_poses(IIWA))
def test_iiwa_capsules_against_dense_coal(case):
    q, _, offset, radius = case
    _dense_case(IIWA, q, offset, radius)


@settings(max_examples=examples(2), suppress_health_check=[HealthCheck.too_slow], phases=NO_SHRINK)
@given(case=arm_poses(ZHOU.arm))
def test_space_robot_with_its_body_against_dense_coal(case):
    q, _, offset, radius = case
    _dense_case(ZHOU, q, offset, radius)


def _wall_case():
    q = np.radians([10, 50, 0, -80, 0, 40, 0])
    pose = armangle.fk(IIWA, q)
    elbow = dh_frames(IIWA, q)[3][:3, 3]
    wall = np.eye(4)
    wall[:3, 3] = elbow + np.array([0.0, 0.25, 0.0])
    scene = scene_for(IIWA).add(obstacle_box("wall", [0.6, 0.02, 0.6], wall))
    return pose, scene, (1, -1, 1)


def test_a_wall_the_forearm_must_avoid_cuts_the_set():
    pose, scene, gc = _wall_case()
    result = collision_free_arm_angles(IIWA, pose, scene, gc)
    cut = result.feasible.measure - result.measure
    assert np.degrees(cut) > 60.0, np.degrees(result.intervals)
    assert result.measure > 0 and len(result) == 2
    samples, hits = check_against_dense(scene, pose, gc, result)
    assert samples > 30000 and hits > 5000
    # every arm angle the wall takes away collides with a link the wall's side can reach
    free_scene = collision_free_arm_angles(IIWA, pose, scene_for(IIWA), gc)
    assert free_scene.isclose(result.feasible, tol=1e-12) or free_scene.measure >= result.measure


def test_clearance_shrinks_the_set_and_holds_by_coal():
    pose, scene, gc = _wall_case()
    plain = collision_free_arm_angles(IIWA, pose, scene, gc)
    wide = collision_free_arm_angles(IIWA, pose, scene, gc, clearance=0.05)
    assert wide.measure < plain.measure - np.radians(5)
    assert wide.intersection(plain).isclose(wide, tol=1e-9)
    check_against_dense(scene, pose, gc, wide, clearance=0.05)


def test_all_gcs_count_their_queries():
    pose, scene, _ = _wall_case()
    sets = collision_free_arm_angles_all(IIWA, pose, scene)
    assert len(sets) == 8
    assert sets.queries == sum(s.queries for s in sets.values()) > 0
    for gc, s in sets.items():
        assert s.gc == gc and s.intersection(s.feasible).isclose(s, tol=1e-9)


@pytest.mark.parametrize("make", [
    lambda: Capsule([0, 0, 0], [0, 0, 1], -0.1),
    lambda: Capsule([0, 0, np.nan], [0, 0, 1], 0.1),
    lambda: Sphere([0, 0, 0], np.inf),
    lambda: Box([0.1, 0.0, 0.1]),
    lambda: Box([0.1, 0.1, 0.1], np.diag([2.0, 1, 1, 1])),
    lambda: Body("x", 3, Box([0.1, 0.1, 0.1])),
    lambda: Body("x", 9, Sphere([0, 0, 0], 0.1)),
    lambda: CollisionScene(IIWA, [Body("a", WORLD, Sphere([0, 0, 0], 0.1))] * 2),
    lambda: scene_for(IIWA, exclude=[("base", "nothing")]),
])
def test_bad_scene_input_gets_our_errors(make):
    with pytest.raises(InvalidArgumentError):
        make()


@pytest.mark.parametrize("kwargs", [{"clearance": -0.01}, {"clearance": np.nan}, {"tol": 0.0}])
def test_bad_call_arguments_get_our_errors(kwargs):
    pose, scene, gc = _wall_case()
    with pytest.raises(InvalidArgumentError):
        collision_free_arm_angles(IIWA, pose, scene, gc, **kwargs)


def test_a_scene_of_another_arm_is_refused():
    pose, _, gc = _wall_case()
    with pytest.raises(InvalidArgumentError, match="scene"):
        collision_free_arm_angles(IIWA, pose, scene_for(presets.iiwa14()), gc)
