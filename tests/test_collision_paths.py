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
