"""Paths from a singular start (armangle.paths.start): the paper's q_start (theta_2 = theta_6
= 0) planned and tracked to T_d along a straight line, the start's self-motion checked by
forward kinematics, the plan never longer than the walk on the same poses, the singularity
margin kept by both, and the attitude along a planned path."""

from __future__ import annotations

import os

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.paths.graph import MARGIN_TOL
from armangle.paths.start import singular_sides
from armangle.paths.tracking import interpolate_poses
from armangle.space.disturbance import attitude_history

#: Forward kinematics of a returned joint vector against its pose: the verification's own
#: tolerance (armangle.paths.plan.POSE_TOL).
POSE_TOL = 1e-9
#: A plan against the walk on the same poses: the plan may equal the walk (it is one of its
#: candidates), so only round-off of the two sums separates them.
COST_TOL = 1e-12
#: The paper's 200-pose line takes ~17 s to plan; ARMANGLE_QUICK=1 plans the 40-pose one only.
POSES = (40,) if os.environ.get("ARMANGLE_QUICK") else (40, 200)


def _paper_line(n):
    arm, q0 = presets.zhou2015(), presets.zhou2015_q_start()
    return arm, q0, interpolate_poses(armangle.fk(arm, q0), presets.zhou2015_target(), n)


def _check_start_motion(arm, q0, motion, step):
    """The self-motion starts at q0, keeps the tool at q0's pose, stays within the limits
    and moves no joint by more than the bound a step."""
    np.testing.assert_array_equal(motion[0], q0)
    assert np.abs(armangle.fk(arm, motion) - armangle.fk(arm, q0)).max() <= POSE_TOL
    assert (np.abs(np.diff(motion, axis=0)) <= step).all()
    assert ((motion >= arm.lower) & (motion <= arm.upper)).all()


def _check_reaches(arm, res, poses, step):
    assert res.complete, res.stop
    assert np.abs(armangle.fk(arm, res.q) - poses).max() <= POSE_TOL
    assert (np.abs(np.diff(res.joint_path, axis=0)) <= step).all()  # motion and path, one bound


def test_the_paper_start_is_singular_on_both_sides():
    arm, q0 = presets.zhou2015(), presets.zhou2015_q_start()
    assert singular_sides(arm, q0) == (True, True)
    assert singular_sides(arm, q0 + 0.01) == (False, False)


@pytest.mark.parametrize("n", POSES)
def test_plan_reaches_the_target_from_the_paper_start(n):
    """It stopped at pose 1, needing 1.01 rad on joint 1: the branches that leave the start
    need joints 1/3 and 5/7 redistributed by about 90 deg first, which the self-motion does."""
    arm, q0, poses = _paper_line(n)
    plan = armangle.plan_path(arm, poses, q0, max_step=0.1)
    _check_reaches(arm, plan, poses, 0.1)
    _check_start_motion(arm, q0, plan.start_motion, 0.1)
    assert len(plan.start_motion) > 10  # ~90 deg on joints 1, 3, 5, 7 in 0.1 rad steps
    moved = np.abs(plan.start_motion[-1] - q0)
    assert (moved[[0, 2, 4, 6]] > 1.0).all() and moved[3] < 1e-12  # the coaxial pairs; the elbow stays
    assert np.abs(armangle.fk(arm, plan.q[-1]) - presets.zhou2015_target()).max() <= POSE_TOL
    steps = np.linalg.norm(np.diff(plan.joint_path, axis=0), axis=1).sum()
    assert plan.cost == pytest.approx(steps, rel=1e-12)  # the motion's length is in the cost


@pytest.mark.parametrize("n", (40, 200))
def test_track_reaches_the_target_from_the_paper_start(n):
    arm, q0, poses = _paper_line(n)
    walk = armangle.track(arm, poses, q0, max_step=0.1)
    _check_reaches(arm, walk, poses, 0.1)
    _check_start_motion(arm, q0, walk.start_motion, 0.1)


def test_a_regular_start_has_no_self_motion():
    arm, q0, poses = _paper_line(40)
    q1 = q0 + np.radians([5, 10, 5, 0, 5, 10, 5])
    poses = interpolate_poses(armangle.fk(arm, q1), presets.zhou2015_target(), 20)
    for res in (armangle.plan_path(arm, poses, q1), armangle.track(arm, poses, q1)):
        np.testing.assert_array_equal(res.start_motion, q1[None])
        np.testing.assert_array_equal(res.joint_path, np.vstack([q1, res.q]))


def _iiwa_line():
    pybullet_data = pytest.importorskip("pybullet_data", reason="pybullet provides the iiwa URDF")
    from pathlib import Path

    arm = armangle.arm_from_urdf(Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf",
                                 tip_link="lbr_iiwa_link_7")
    q_start = np.array([0.3, 0.7, -0.2, -1.2, 0.4, 0.8, 0.0])
    start = armangle.fk(arm, q_start)
    end = start.copy()
    end[:3, 3] += (-0.5, 0.0, -0.3)
    return arm, q_start, interpolate_poses(start, end, 120)


@pytest.mark.parametrize("n", (59, 120))
def test_plan_is_never_longer_than_track(n):
    """examples/track_iiwa_urdf.py's line: its first 59 poses (both complete), and all 120
    (both stop at pose 59, no in-limit solution): the partial plan was 1.2499 rad against the
    walk's 1.2385 (it was left unrefined); now it is refined and the walk is a candidate."""
    arm, q_start, poses = _iiwa_line()
    step = np.radians(3.0)
    walk = armangle.track(arm, poses[:n], q_start, max_step=step)
    plan = armangle.plan_path(arm, poses[:n], q_start, max_step=step)
    assert len(plan.q) == len(walk.q) == 59
    assert plan.complete == walk.complete == (n == 59)
    if not plan.complete:
        assert plan.stop.kind == walk.stop.kind == "joint_limits"
    assert plan.cost <= walk.cost + COST_TOL, (plan.cost, walk.cost)


def test_plan_is_never_longer_than_track_from_the_singular_start():
    arm, q0, poses = _paper_line(40)
    walk = armangle.track(arm, poses, q0, max_step=0.1)
    plan = armangle.plan_path(arm, poses, q0, max_step=0.1)
    assert plan.cost <= walk.cost + COST_TOL, (plan.cost, walk.cost)


def _clearance(arm, q):
    """Least distance of theta_2, theta_4, theta_6 from 0 and +-pi [rad], per row."""
    a = np.abs(np.angle(np.exp(1j * arm.dh_from_joints(q)[:, [1, 3, 5]])))
    return np.minimum(a, np.pi - a).min(axis=1)


def test_singularity_margin_is_kept_by_plan_and_track():
    """A line on which theta_2 changes sign (the GC2 join): the walk without a margin passes
    theta_2 ~ 0.005 rad; with 0.15 rad every pose returned keeps it (computed here from the DH
    angles), and the plan still completes by going around (in arm angle)."""
    arm = presets.zhou2015()
    q1 = np.radians([23.5, 25.9, -39.9, 98.9, -16.1, 26.3, 0.0])
    q2 = q1 * [1, -1, 1, 1, 1, 1, 1] + [0.3, 0, 0, 0, 0, 0, 0]
    poses = interpolate_poses(armangle.fk(arm, q1), armangle.fk(arm, q2), 30)[1:]
    free = armangle.track(arm, poses, q1)
    assert free.complete and _clearance(arm, free.q).min() < 0.01  # the margin has work to do
    margin = 0.15
    plan = armangle.plan_path(arm, poses, q1, singularity_margin=margin)
    assert plan.complete, plan.stop
    for res in (plan, armangle.track(arm, poses, q1, singularity_margin=margin),
                armangle.track(arm, poses, q1, singularity_margin=margin, cost="joint_limits")):
        assert len(res.q) >= 5, res.stop
        assert _clearance(arm, res.q).min() >= margin - MARGIN_TOL
        assert np.abs(armangle.fk(arm, res.q) - poses[: len(res.q)]).max() <= POSE_TOL
        assert (np.abs(np.diff(res.joint_path, axis=0)) <= 0.1).all()


def test_attitude_of_a_disturbance_plan():
    """A plan with cost="disturbance" from the paper's start reports its attitude over time,
    which is attitude_history along its whole joint path, start motion included."""
    robot = presets.zhou2015_space()
    _, q0, poses = _paper_line(12)
    plan = armangle.plan_path(robot, poses, q0, max_step=0.2, cost="disturbance", refine=0)
    assert plan.complete, plan.stop
    times = np.linspace(0.0, 20.0, len(plan.joint_path))
    hist = plan.attitude(robot, times)
    ref = attitude_history(robot, plan.joint_path, times)
    np.testing.assert_array_equal(hist.quaternions, ref.quaternions)
    assert hist.quaternions.shape == (len(plan.start_motion) + len(plan.q), 4)
    assert 0.0 < hist.delta_q_norm < 0.5
