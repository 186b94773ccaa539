"""Tracking a Cartesian path one step at a time with a bounded joint step (armangle.track).

Every check is independent of the tracker's own bookkeeping: steps are recomputed from the
returned joints, poses by forward kinematics, and "nothing admissible" by dense sampling of
IK over all 8 GCs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet_data
import pytest

import armangle
from armangle import presets
from armangle.arm.kinematics import ik_all
from armangle.paths.tracking import interpolate_poses, track

from .helpers import check_joint_path, line_path

IIWA_URDF = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
Q_START = np.array([0.2, 0.6, -0.3, 1.1, 0.4, -0.7, 0.5])


@pytest.fixture
def iiwa():
    return presets.iiwa14()


_line = line_path


def _check(arm, res, q0, path, step):
    """The walk's joints reach their poses, within limits, and every step within the bound."""
    steps = check_joint_path(arm, q0, res.q, path, step)
    np.testing.assert_array_equal(steps, res.steps)
    signs = np.sign(arm.dh_from_joints(res.q)[:, [1, 3, 5]])
    # Each reported GC is the sign pattern of its joints (where no joint is exactly 0).
    assert ((signs == res.gc) | (signs == 0)).all()


def _rz(angles):
    c, s = np.cos(angles), np.sin(angles)
    rz = np.zeros((len(angles), 4, 4))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1] = c, -s, s, c
    rz[:, 2, 2] = rz[:, 3, 3] = 1.0
    return rz


@pytest.mark.parametrize("cost", ["nearest", "joint_limits"])
def test_continuous_path_within_the_step_bound(iiwa, cost):
    path = _line(iiwa, Q_START, (0.05, -0.1, -0.05), 60)
    res = track(iiwa, path, Q_START, cost=cost, max_step=0.1)
    assert res.complete and res.stop is None and res.q.shape == (60, 7)
    _check(iiwa, res, Q_START, path, 0.1)


def test_nearest_cost_takes_small_steps(iiwa):
    path = _line(iiwa, Q_START, (0.05, -0.1, -0.05), 60)
    res = track(iiwa, path, Q_START, cost="nearest", max_step=0.1)
    # A straight line of 0.12 m in 60 steps moves no joint by more than a few mrad
    # (measured 0.0045 rad).
    assert res.max_joint_step < 0.01


def test_holding_a_singular_pose_does_not_move():
    """theta_2 = 0 in q_start: the pose is held with no step (0.1.x moved by 0.2 rad)."""
    arm = presets.iiwa14()
    q = np.array([0.2, 0.0, 0.3, 1.0, 0.1, 0.5, 0.4])
    res = track(arm, np.stack([armangle.fk(arm, q)] * 3), q, max_step=0.1)
    assert res.complete and res.max_joint_step < 1e-12


def test_holding_the_home_pose_of_the_urdf_does_not_move():
    """From q = 0 on pybullet's iiwa URDF (every theta_2, theta_6 singular), 0.1.x moved
    joint 5 by pi on the first step."""
    arm = armangle.arm_from_urdf(IIWA_URDF)
    res = track(arm, np.stack([armangle.fk(arm, np.zeros(7))] * 3), np.zeros(7), max_step=0.1)
    assert res.complete and res.max_joint_step < 1e-12


def test_joint_2_through_zero_changes_the_gc_with_continuous_joints(iiwa):
    """A joint path moving theta_2 from 0.5 to -0.5: the walk follows it through the join
    (the GC2 label flips) with every step within the bound."""
    qs = np.linspace([0.2, 0.5, 0.3, 1.0, 0.1, 0.5, 0.4], [0.3, -0.5, 0.4, 1.1, 0.1, 0.5, 0.4], 40)
    path = armangle.fk(iiwa, qs)
    res = track(iiwa, path, qs[0], max_step=0.1)
    assert res.complete
    _check(iiwa, res, qs[0], path, 0.1)
    assert [s[1:] for s in res.switches] == [((1, 1, 1), (-1, 1, 1))]
    assert res.q[-1, 1] < -0.4  # theta_2 went through 0 with the poses


def test_a_joint_with_a_range_beyond_two_pi_moves_through_pi(iiwa):
    """Joint 1 limited to +-4 rad moving from 170 to 200 deg: the walk goes on past pi
    (0.1.x jumped to -187 deg, a 6.2 rad step)."""
    wide = iiwa.replace(lower=np.r_[-4.0, iiwa.lower[1:]], upper=np.r_[4.0, iiwa.upper[1:]])
    qs = np.linspace([np.radians(170), 0.5, 0.3, 1.0, 0.1, 0.5, 0.4],
                     [np.radians(200), 0.5, 0.3, 1.0, 0.1, 0.5, 0.4], 30)
    path = armangle.fk(wide, qs)
    res = track(wide, path, qs[0], max_step=0.1)
    assert res.complete
    _check(wide, res, qs[0], path, 0.1)
    assert res.q[-1, 0] > np.pi + 0.2  # past pi on the upper representative, not a jump back


def test_break_at_joint_limits_names_the_joint(iiwa):
    """Turning the target about the base axis turns joint 1 with it; with joint 1
    limited to [-0.6, 0.6] rad the walk must stop where no arm angle is left in any GC."""
    arm = iiwa.replace(lower=np.r_[-0.6, iiwa.lower[1:]], upper=np.r_[0.6, iiwa.upper[1:]])
    path = _rz(np.linspace(0.0, 2.5, 80)) @ armangle.fk(arm, Q_START)
    res = track(arm, path, Q_START, max_step=0.2)
    stop = res.stop
    assert not res.complete and stop.kind == "joint_limits"
    assert 1 in stop.joints and stop.limits[stop.joints.index(1)] == "upper"
    psi = np.linspace(-np.pi, np.pi, 20001)
    assert not ik_all(arm, path[stop.index], psi).within_limits.any()  # sampled, all 8 GCs
    assert ik_all(arm, path[stop.index - 1], psi).within_limits.any()
    assert res.q.shape[0] == stop.index
    assert "joint 1 beyond its upper limit" in stop.message


def test_step_bound_break_gives_the_exact_smallest_bound(iiwa):
    q1 = Q_START + np.r_[0.3, 0, 0, 0, 0, 0, 0]
    path = armangle.fk(iiwa, np.stack([Q_START, q1]))
    res = track(iiwa, path, Q_START, max_step=0.05)
    stop = res.stop
    assert stop.kind == "step_bound" and stop.index == 1 and 0.05 < stop.min_step <= 0.3
    # Exact on both sides: 1e-6 above the bound admits the pose, 1e-6 below does not.
    assert track(iiwa, path[1:], res.q[-1], max_step=stop.min_step * (1 + 1e-6)).complete
    assert not track(iiwa, path[1:], res.q[-1], max_step=stop.min_step * (1 - 1e-6)).complete


def test_unreachable_pose_stops_the_path(iiwa):
    path = _line(iiwa, Q_START, (0.0, 0.0, 0.0), 3)
    path[2, :3, 3] = (3.0, 0.0, 0.0)
    res = track(iiwa, path, Q_START)
    assert res.stop.kind == "unreachable" and res.stop.index == 2 and res.q.shape == (2, 7)


def test_lookahead_avoids_the_dead_end_the_greedy_walk_meets(iiwa):
    """Joint 1 in [-0.6, 0.6]: the greedy walk stops on its step bound before the poses run
    out of in-limit solutions; with a lookahead it reaches the last pose before them."""
    arm = iiwa.replace(lower=np.r_[-0.6, iiwa.lower[1:]], upper=np.r_[0.6, iiwa.upper[1:]])
    path = _rz(np.linspace(0.0, 2.5, 80)) @ armangle.fk(arm, Q_START)
    first = int(np.flatnonzero(~armangle.feasible_band(arm, path).feasible)[0])
    greedy = track(arm, path[:first], Q_START, max_step=0.1)
    ahead = track(arm, path[:first], Q_START, max_step=0.1, lookahead=6)
    assert not greedy.complete and greedy.stop.kind == "step_bound"
    assert ahead.complete
    _check(arm, ahead, Q_START, path, 0.1)


def test_disturbance_cost_on_a_space_robot():
    """Each chosen step's first-order base rotation is no more than that of any admissible
    alternative sampled at 0.05 deg (to the polish's tolerance, 1e-9 relative)."""
    robot = presets.zhou2015_space()
    q = np.radians([20.0, 40.0, -30.0, 100.0, 25.0, 50.0, 10.0])
    path = _line(robot.arm, q, (0.1, 0.05, -0.05), 5)
    res = track(robot, path, q, cost="disturbance", max_step=0.2)
    assert res.complete
    _check(robot.arm, res, q, path, 0.2)
    from armangle.paths.costs import DisturbanceCost
    from armangle.paths.graph import admissible_states
    cost = DisturbanceCost(robot)
    band = armangle.feasible_band(robot.arm, path)
    prev = q
    for k in range(5):
        alt = admissible_states(robot.arm, band.plane, k, prev, np.full(7, 0.2), robot.arm.joint_limits,
                                np.radians(0.05))
        chosen = cost.total(prev[None], res.q[k][None])[0]
        assert chosen <= cost.total(np.broadcast_to(prev, alt.q.shape), alt.q).min() * (1 + 1e-9) + 1e-15
        prev = res.q[k]


def test_a_callable_cost(iiwa):
    path = _line(iiwa, Q_START, (0.05, -0.1, -0.05), 10)
    # Keep joint 4 near 1 rad: a node cost written as a step cost on q_to.
    res = track(iiwa, path, Q_START, cost=lambda a, b: (b[:, 3] - 1.0) ** 2, max_step=0.1)
    assert res.complete
    _check(iiwa, res, Q_START, path, 0.1)
    with pytest.raises(armangle.InvalidArgumentError, match="returned shape"):
        track(iiwa, path, Q_START, cost=lambda a, b: np.zeros(3))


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
    with pytest.raises(armangle.exceptions.ShapeError):
        track(iiwa, path[0], Q_START)
    with pytest.raises(armangle.InvalidArgumentError, match="lookahead"):
        track(iiwa, path, Q_START, lookahead=-1)
    with pytest.raises(ValueError, match="at least 2"):
        interpolate_poses(path[0], path[1], 1)
