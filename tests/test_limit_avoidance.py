"""The closed-form joint-limit-avoiding arm angle (armangle.arm.limit_avoidance), checked
against the trace objective evaluated from the IK joints themselves."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import GCS, presets
from armangle.arm.feasible import feasible_arm_angles
from armangle.arm.kinematics import dh_rotations, ik
from armangle.arm.limit_avoidance import (
    limit_avoidance_coefficients,
    limit_avoiding_arm_angle,
    limit_avoiding_arm_angle_batch,
)

from .helpers import random_joints


def avoidance_objective(arm, pose, psi, gc):
    """trace(R_s R_s^dT) + trace(R_w R_w^dT) from the IK joints themselves."""
    q = ik(arm, pose, psi, gc).q
    r = dh_rotations(arm.dh_from_joints(q), range(7))
    rd = dh_rotations(arm.dh_from_joints(arm.mid_range), range(7))
    rs = r[..., 0, :, :] @ r[..., 1, :, :] @ r[..., 2, :, :]
    rw = r[..., 4, :, :] @ r[..., 5, :, :] @ r[..., 6, :, :]
    rsd, rwd = rd[0] @ rd[1] @ rd[2], rd[4] @ rd[5] @ rd[6]
    return (rs * rsd).sum(axis=(-1, -2)) + (rw * rwd).sum(axis=(-1, -2))


def test_coefficients_are_the_objective(arm):
    """a sin + b cos + c equals half the trace objective at every psi, to round-off."""
    rng = np.random.default_rng(17)
    psi = np.linspace(-np.pi, np.pi, 101)
    for pose in armangle.fk(arm, random_joints(arm, rng, 5, 0.0)):
        coef = limit_avoidance_coefficients(arm, pose)
        for k, gc in enumerate(GCS):
            a, b, c = coef[k]
            np.testing.assert_allclose(a * np.sin(psi) + b * np.cos(psi) + c,
                                       0.5 * avoidance_objective(arm, pose, psi, gc), atol=1e-12)


def test_limit_avoiding_psi_maximizes_the_trace_objective(arm):
    rng = np.random.default_rng(16)
    psi = np.linspace(-np.pi, np.pi, 20_001)
    for pose in armangle.fk(arm, random_joints(arm, rng, 10, 0.0)):
        star, feas = limit_avoiding_arm_angle_batch(arm, pose)
        for k, gc in enumerate(GCS):
            f = avoidance_objective(arm, pose, psi, gc)
            best = psi[np.argmax(f)]
            assert abs(np.mod(best - star[k] + np.pi, 2 * np.pi) - np.pi) < 2 * (psi[1] - psi[0])
            fs = feasible_arm_angles(arm, pose, gc)
            if fs.is_empty:
                assert np.isnan(feas[k])
            else:
                assert feas[k] in fs
                if star[k] in fs:
                    assert feas[k] == pytest.approx(star[k], abs=1e-15)
                    assert limit_avoiding_arm_angle(arm, pose, gc) == pytest.approx(star[k], abs=1e-15)


def test_empty_family_raises_with_the_joints():
    arm = presets.zhou2015()
    pose = presets.zhou2015_target()
    for gc in GCS:
        if gc[1] < 0:  # theta_4 < 0 is outside [30, 150] deg: the whole GC4 = -1 family is empty
            with pytest.raises(armangle.EmptyFeasibleSetError, match="joints 4"):
                limit_avoiding_arm_angle(arm, pose, gc)


@pytest.mark.parametrize("name", ["iiwa14", "zhou2015"])
def test_one_pose_equals_the_batch_and_the_set_nearest(name):
    """The one-pose call (one GC4 swept) gives the batch's psi bit for bit, and the
    feasible choice is IntervalSet.nearest of the exact set (an independent, numpy
    implementation) at psi*: inside the set psi* itself, else the nearest end (up to the
    round-off of nearest()'s own wrap)."""
    arm = getattr(presets, name)()
    rng = np.random.default_rng(33)
    q = random_joints(arm, rng, 40)
    q[0] = 0.0  # the home pose: singular shoulder and wrist
    poses = armangle.fk(arm, q)
    star, feas = limit_avoiding_arm_angle_batch(arm, poses.reshape(8, 5, 4, 4))
    star, feas = star.reshape(40, 8), feas.reshape(40, 8)
    checked = 0
    for i, pose in enumerate(poses):
        for k, gc in enumerate(GCS):
            fs = feasible_arm_angles(arm, pose, gc)
            if fs.is_empty:
                assert np.isnan(feas[i, k])
                with pytest.raises(armangle.EmptyFeasibleSetError):
                    limit_avoiding_arm_angle(arm, pose, gc)
                continue
            one = limit_avoiding_arm_angle(arm, pose, gc)
            assert one == feas[i, k]
            # nearest() wraps psi by mod(psi + pi, 2 pi) - pi: round-off of 2 ulp(pi) ~ 9e-16
            assert one == pytest.approx(fs.nearest(star[i, k]), abs=1e-15)
            checked += 1
    assert checked > 100


def test_bad_poses_raise_or_are_nan():
    arm = presets.iiwa14()
    far = np.eye(4)
    far[0, 3] = 5.0
    with pytest.raises(armangle.UnreachablePoseError):
        limit_avoiding_arm_angle(arm, far)
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(armangle.exceptions.InvalidRotationError):
        limit_avoiding_arm_angle(arm, bad)
    with pytest.raises(armangle.exceptions.ShapeError):
        limit_avoiding_arm_angle(arm, np.stack([np.eye(4)] * 2))
    star, feas = limit_avoiding_arm_angle_batch(arm, np.stack([far, armangle.fk(arm, np.zeros(7) + 0.3)]))
    assert np.isnan(star[0]).all() and np.isnan(feas[0]).all() and np.isfinite(star[1]).all()
