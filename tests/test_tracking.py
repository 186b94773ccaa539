"""Tracking a Cartesian path in one GC with a bounded joint step."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.feasible import feasible_batch
from armangle.kinematics import ik
from armangle.tracking import interpolate_poses, track

from .helpers import POSE_TOL


@pytest.fixture
def iiwa():
    return presets.iiwa14()


Q_START = np.array([0.2, 0.6, -0.3, 1.1, 0.4, -0.7, 0.5])


def _line(arm, q, delta, n):
    t0 = armangle.fk(arm, q)
    t1 = t0.copy()
    t1[:3, 3] += delta
    return interpolate_poses(t0, t1, n)


@pytest.mark.parametrize("cost", ["nearest", "limits"])
def test_continuous_path_within_the_step_bound(iiwa, cost):
    path = _line(iiwa, Q_START, (0.05, -0.1, -0.05), 60)
    res = track(iiwa, path, Q_START, cost=cost, max_step=0.1)
    assert res.complete and res.stop is None and res.q.shape == (60, 7)
    steps = np.abs(np.diff(np.vstack([Q_START, res.q]), axis=0))
    assert steps.max() <= 0.1 + 1e-9 and res.max_joint_step == pytest.approx(steps.max())
    assert np.abs(armangle.fk(iiwa, res.q) - path).max() < POSE_TOL
    assert iiwa.within_limits(res.q, tol=1e-9).all()
    signs = np.sign(iiwa.dh_from_joints(res.q)[:, [1, 3, 5]])
    assert (signs == np.array(res.gc)).all()  # one GC throughout


def test_nearest_cost_takes_small_steps(iiwa):
    path = _line(iiwa, Q_START, (0.05, -0.1, -0.05), 60)
    res = track(iiwa, path, Q_START, cost="nearest", max_step=0.1)
    # A straight line of 0.12 m in 60 steps moves no joint by more than a few mrad
    # (measured 0.0045 rad).
    assert res.max_joint_step < 0.01


def test_break_at_joint_limits_names_the_joint(iiwa):
    """Turning the target about the base axis turns joint 1 with it; with joint 1
    limited to [-0.6, 0.6] rad the path must stop where no arm angle is left."""
    arm = iiwa.replace(lower=np.r_[-0.6, iiwa.lower[1:]], upper=np.r_[0.6, iiwa.upper[1:]])
    q = Q_START
    t0 = armangle.fk(arm, q)
    angles = np.linspace(0.0, 2.5, 80)
    c, s = np.cos(angles), np.sin(angles)
    rz = np.zeros((80, 4, 4))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1] = c, -s, s, c
    rz[:, 2, 2] = rz[:, 3, 3] = 1.0
    path = rz @ t0
    res = track(arm, path, q, max_step=0.2)
    assert not res.complete
    stop = res.stop
    assert stop.kind == "joint_limits" and 1 in stop.joints and stop.limits[stop.joints.index(1)] == "upper"
    # Independent check by sampling: no arm angle of the GC is in limits at the break,
    # and the pose before it was reached.
    psi = np.linspace(-np.pi, np.pi, 20001)
    assert not ik(arm, path[stop.index], psi, res.gc).within_limits.any()
    assert res.q.shape[0] == stop.index
    assert "joint 1 beyond its upper limit" in stop.message


def test_step_bound_break_and_the_step_that_admits_it(iiwa):
    path = _line(iiwa, Q_START, (0.6, 0.0, -0.3), 80)
    res = track(iiwa, path, Q_START, max_step=0.1)
    if res.complete or res.stop.kind != "step_bound":
        pytest.fail(f"expected a step-bound break, got {res.stop}")
    stop = res.stop
    assert stop.min_step > 0.1 and stop.joints
    assert any(g != res.gc for g in stop.other_gcs)
    # With the reported bound (plus round-off) the same pose is admitted.
    again = track(iiwa, path[stop.index:stop.index + 1], res.q[-1], max_step=stop.min_step * (1 + 1e-6),
                  gc=res.gc)
    assert again.complete


def test_unreachable_pose_stops_the_path(iiwa):
    path = _line(iiwa, Q_START, (0.0, 0.0, 0.0), 3)
    path[2, :3, 3] = (3.0, 0.0, 0.0)
    res = track(iiwa, path, Q_START)
    assert res.stop.kind == "unreachable" and res.stop.index == 2 and res.q.shape == (2, 7)


def test_disturbance_cost_on_a_space_robot():
    robot = presets.zhou2015_space()
    q = np.radians([20.0, 40.0, -30.0, 100.0, 25.0, 50.0, 10.0])
    path = _line(robot.arm, q, (0.1, 0.05, -0.05), 5)
    res = track(robot, path, q, cost="disturbance", max_step=0.2)
    assert res.complete and res.max_joint_step <= 0.2 + 1e-9
    # Each chosen step disturbs the base no more than any sampled admissible alternative.
    prev = q
    for k in range(5):
        narrowed = robot.arm.replace(lower=np.maximum(robot.arm.lower, prev - 0.2),
                                     upper=np.minimum(robot.arm.upper, prev + 0.2))
        fs = feasible_batch(narrowed, path[k]).select((), res.gc)
        grid = fs.grid(np.radians(0.5))
        alt = armangle.disturbance_curve(robot, path[k], prev, grid, res.gc).delta_q_norm
        chosen = float(armangle.attitude_disturbance(robot, prev, res.q[k]))
        assert chosen <= np.nanmin(alt) + 1e-12
        prev = res.q[k]


def test_interpolation_is_a_geodesic():
    rng = np.random.default_rng(0)
    a = np.eye(4)
    b = np.eye(4)
    a[:3, :3] = armangle.rotation_from_matrix(rng.normal(size=(3, 3)))
    b[:3, :3] = armangle.rotation_from_matrix(rng.normal(size=(3, 3)))
    a[:3, 3], b[:3, 3] = (0.1, 0.2, 0.3), (0.5, -0.2, 0.9)
    path = interpolate_poses(a, b, 11)
    np.testing.assert_allclose(path[0], a, atol=1e-12)
    np.testing.assert_allclose(path[-1], b, atol=1e-12)
    rel = np.einsum("nji,njk->nik", path[:-1, :3, :3], path[1:, :3, :3])
    step = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    np.testing.assert_allclose(step, step[0], atol=1e-9)  # constant angular speed
    np.testing.assert_allclose(np.diff(path[:, :3, 3], axis=0), np.tile((b[:3, 3] - a[:3, 3]) / 10, (10, 1)),
                               atol=1e-12)


def test_bad_arguments(iiwa):
    path = _line(iiwa, Q_START, (0.01, 0.0, 0.0), 3)
    with pytest.raises(ValueError, match="cost"):
        track(iiwa, path, Q_START, cost="fast")
    with pytest.raises(TypeError, match="SpaceRobot"):
        track(iiwa, path, Q_START, cost="disturbance")
    with pytest.raises(armangle.ShapeError):
        track(iiwa, path[0], Q_START)
    with pytest.raises(ValueError, match="at least 2"):
        interpolate_poses(path[0], path[1], 1)
