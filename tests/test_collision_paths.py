"""plan_path and track with collision=: every pose and every step's joint segment certified
collision-free, checked by coal's own collision queries (tests/collision_oracle.py) densely
along each segment; and segment_collision_free against the same dense sampling."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.arm.kinematics import dh_frames
from armangle.collision.scene import obstacle_box, scene_for
from armangle.collision.segment import segment_collision_free
from armangle.exceptions import InvalidArgumentError
from armangle.paths.tracking import interpolate_poses

from .collision_oracle import coal_free_q

#: Samples per segment of the dense check (t step 0.01; joint steps here are <= 0.2 rad, so
#: about 0.002 rad of joint motion, a few mm of link motion, between samples).
DENSE = 101

ARM = presets.iiwa14()
Q0 = np.radians([10, 50, 0, -80, 0, 40, 0])


def _scene():
    """A 0.3 m square plate 0.2 m beside the elbow of Q0 (the path pushes the elbow into it)."""
    plate = np.eye(4)
    plate[:3, 3] = dh_frames(ARM, Q0)[3][:3, 3] + [0.0, 0.2, 0.0]
    return scene_for(ARM).add(obstacle_box("plate", [0.15, 0.02, 0.15], plate))


def _poses():
    start = armangle.fk(ARM, Q0)
    end = start.copy()
    end[:3, 3] += [0.0, 0.3, 0.0]
    return interpolate_poses(start, end, 12)


def _dense(scene, q_start, q):
    """(every pose free, every step free) by coal, sampled densely along each joint segment."""
    path = np.vstack([q_start, q])
    t = np.linspace(0.0, 1.0, DENSE)[:, None]
    segs = np.concatenate([path[i] + t * (path[i + 1] - path[i]) for i in range(len(q))])
    return bool(coal_free_q(scene, q).all()), bool(coal_free_q(scene, segs).all())


def test_segment_check_never_certifies_a_colliding_segment():
    scene = _scene()
    rng = np.random.default_rng(7)
    certified = refused = 0
    for _ in range(30):
        qa = Q0 + rng.normal(0.0, 0.3, 7)
        qb = qa + rng.normal(0.0, 0.15, 7)
        check = segment_collision_free(ARM, qa, qb, scene)
        t = np.linspace(0.0, 1.0, 201)[:, None]
        truth = coal_free_q(scene, qa + t * (qb - qa))
        if check:
            certified += 1
            assert truth.all(), f"certified free, but coal finds a collision at t = {t[~truth][:3].ravel()}"
        else:
            refused += 1
    assert certified >= 10 and refused >= 1, (certified, refused)  # both answers occur


def test_segment_check_bad_input():
    scene = _scene()
    with pytest.raises(InvalidArgumentError, match="clearance"):
        segment_collision_free(ARM, Q0, Q0, scene, clearance=-0.1)
    with pytest.raises(InvalidArgumentError, match="scene"):
        segment_collision_free(presets.zhou2015(), Q0, Q0, scene)


def test_plan_past_a_plate_is_collision_free_and_the_plain_plan_is_not():
    scene, poses = _scene(), _poses()
    plain = armangle.plan_path(ARM, poses, Q0, max_step=0.2)
    assert plain.complete
    assert _dense(scene, Q0, plain.q) != (True, True)  # the check can fail: the plain plan collides
    plan = armangle.plan_path(ARM, poses, Q0, max_step=0.2, collision=scene)
    assert plan.complete, plan.stop
    assert _dense(scene, Q0, plan.q) == (True, True)
    assert np.abs(armangle.fk(ARM, plan.q) - poses).max() < 1e-9


def test_plan_with_clearance_keeps_it():
    scene, poses = _scene(), _poses()
    plan = armangle.plan_path(ARM, poses, Q0, max_step=0.2, collision=scene, clearance=0.02)
    assert plan.complete or plan.stop.kind in ("collision", "step_bound")
    path = np.vstack([Q0, plan.q])
    t = np.linspace(0.0, 1.0, DENSE)[:, None]
    segs = np.concatenate([path[i] + t * (path[i + 1] - path[i]) for i in range(len(plan.q))])
    assert coal_free_q(scene, segs, clearance=0.02).all()


def test_track_answers_are_collision_free():
    scene, poses = _scene(), _poses()
    res = armangle.track(ARM, poses, Q0, max_step=0.2, collision=scene)
    assert res.complete or res.stop.kind == "collision", res.stop
    assert len(res.q) >= 1
    assert _dense(scene, Q0, res.q) == (True, True)


#: A start whose own arm angle collides with a box by its forearm (found by a random search of
#: plates near the arm: the first step from it must move the arm out of the box).
Q_IN_BOX = np.array([0.4017, 0.9374, -0.0951, -1.3083, -0.073, 0.9433, -0.2383])


def _box_scene():
    pose = np.eye(4)
    pose[:3, 3] = [0.3825, 0.2248, 0.5845]
    return scene_for(ARM).add(obstacle_box("box", [0.0412, 0.0956, 0.1406], pose))


def test_a_refused_step_certifies_its_neighbours_collide():
    """Every step `refused` names collides at the refusal's `at` (coal, with no tolerance:
    the margin is the colliding pair's depth less a Lipschitz bound), and both answers occur."""
    from armangle.collision.band import refusal, refused

    scene = _box_scene()
    assert not coal_free_q(scene, Q_IN_BOX[None])[0]  # the case's premise
    q_to = Q_IN_BOX + 0.3
    r = refusal(ARM, scene, Q_IN_BOX, q_to, 0.0)
    assert len(r.gap) >= 1 and (r.gap < 0).all()
    rng = np.random.default_rng(11)
    qa = Q_IN_BOX + rng.normal(0.0, 0.02, (400, 7))
    qb = q_to + rng.normal(0.0, 0.02, (400, 7))
    out = refused(r, qa, qb)
    assert 20 <= out.sum() < len(out), out.sum()
    at = qa + r.at * (qb - qa)
    assert not coal_free_q(scene, at[out]).any()
    assert refused(r, Q_IN_BOX[None], q_to[None])[0]  # the step itself


def test_forbid_equals_the_layer_without_the_refused_steps():
    """paths.layers.forbid against brute force: each state's least cost over the predecessors
    within the bound whose steps are not refused (random states, a random refusal)."""
    from armangle.paths.costs import LengthCost
    from armangle.paths.graph import States
    from armangle.paths.layers import Layer, advance, forbid

    rng = np.random.default_rng(5)
    cost, step = LengthCost(), np.full(7, 0.3)
    qa, qb = rng.normal(0, 0.2, (60, 7)), rng.normal(0, 0.2, (50, 7))
    prev = Layer(States(np.zeros(60, np.int64), np.zeros(60, np.int64), np.zeros(60), qa), None,
                  rng.uniform(0, 1, 60), np.zeros(60, np.int64))
    nxt = States(np.ones(50, np.int64), np.zeros(50, np.int64), np.zeros(50), qb)
    layer = advance(cost, prev, nxt, step)
    bad = rng.uniform(0, 1, (60, 50)) < 0.6
    lookup = {(qa[i].tobytes(), qb[j].tobytes()): bad[i, j] for i in range(60) for j in range(50)}

    def refuse(x, y):
        return np.array([lookup[(a.tobytes(), b.tobytes())] for a, b in zip(x, y, strict=True)], dtype=bool)

    new, taken = forbid(cost, prev, layer, refuse, step)
    within = (np.abs(qb[None] - qa[:, None]) <= step).all(axis=2)
    total = prev.cost[:, None] + np.linalg.norm(qb[None] - qa[:, None], axis=2)
    expect = np.where(within & ~bad, total, np.inf).min(axis=0)
    assert taken == int((within & bad).sum()) > 0
    finite = np.isfinite(expect)
    assert np.array_equal(np.isfinite(new.cost), finite)
    assert np.allclose(new.cost[finite], expect[finite], rtol=1e-12)
    back = new.back[finite]
    assert not bad[back, np.flatnonzero(finite)].any()


def test_a_stop_from_a_colliding_start_is_collision_free_and_names_it():
    """From a start inside the box: with a small bound the certificate's min_step is taken over
    the collision-free sets (no longer ~1e-16, the start's own arm angle), and a plan with a
    bound above it leaves the box; with a large bound, the graph's colliding steps are taken
    out (repairs) and whatever is returned is free by coal's dense check."""
    scene = _box_scene()
    start = armangle.fk(ARM, Q_IN_BOX)
    end = start.copy()
    end[:3, 3] += 0.3 * np.array([0.2353, -0.1942, 0.9523])
    poses = interpolate_poses(start, end, 6)
    small = armangle.plan_path(ARM, poses, Q_IN_BOX, max_step=0.1, collision=scene)
    assert small.stop is not None and small.stop.index == 0 and small.stop.kind == "step_bound"
    assert small.stop.min_step > 0.1
    psi, gc = armangle.arm_angles_from_joints(ARM, Q_IN_BOX)
    assert not armangle.collision.collision_free_arm_angles(ARM, poses[0], scene, tuple(gc)).contains(psi)
    big = armangle.plan_path(ARM, poses, Q_IN_BOX, max_step=0.5, collision=scene)
    assert big.repairs >= 1, big.stop
    assert big.stop is not None and big.stop.kind == "collision"
    if len(big.q):
        assert coal_free_q(scene, big.q).all()


def test_the_band_in_one_batch_equals_pose_by_pose(monkeypatch):
    """collision_free_band's one native batch call gives the sets of the per-pose calls."""
    from armangle.collision import band as cband
    from armangle.paths.band import feasible_band

    scene, poses = _scene(), _poses()
    plain = feasible_band(ARM, poses)
    batch = cband.collision_free_band(ARM, plain, scene)
    monkeypatch.setattr(cband, "native_covering", lambda s: False)
    each = cband.collision_free_band(ARM, plain, scene)
    assert np.array_equal(batch.sets.count, each.sets.count)
    assert np.array_equal(batch.sets.intervals, each.sets.intervals, equal_nan=True)

    def measure(b):
        return float(np.nansum(b.sets.intervals[..., 1] - b.sets.intervals[..., 0]))

    assert measure(batch) < measure(plain) - 0.1  # the plate cuts the sets
