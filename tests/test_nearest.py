"""ik_nearest: the in-limit solution nearest a seed over all GCs and the exact sets,
checked against dense sampling of every GC's arm angle and an independent FK."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import SRSArm, presets

from .helpers import assert_poses_close, random_joints

#: Dense sampling: 0.05 deg steps of psi over all 8 GCs. Its minimum is an upper bound of
#: the true one, which the search must reach: it refines to ~1e-5 rad of arm angle, where
#: the distance, flat at its minimum, differs from it by far less than SLACK [rad].
DENSE = np.linspace(-np.pi, np.pi, 7201)
SLACK = 1e-6


def _dense_nearest(arm: SRSArm, pose: np.ndarray, seed: np.ndarray) -> float:
    sol = armangle.ik_all(arm, pose, DENSE)
    d = np.where(sol.within_limits, np.linalg.norm(sol.q - seed, axis=-1), np.inf)
    return float(d.min())


@pytest.mark.parametrize("noise", [0.05, 0.5, 2.0])
def test_nearest_is_at_least_as_near_as_dense_sampling(noise):
    arm = presets.iiwa14()
    rng = np.random.default_rng(11)
    q = random_joints(arm, rng, 40)
    poses = armangle.fk(arm, q)
    seeds = q + rng.normal(0.0, noise, q.shape)
    res = armangle.ik_nearest(arm, poses, seeds)
    assert res.found.all()  # q itself is an in-limit solution of its pose
    assert_poses_close(armangle.fk(arm, res.q), poses, 1e-10)
    assert arm.within_limits(res.q, 1e-9).all()
    assert np.allclose(res.distance, np.linalg.norm(res.q - seeds, axis=-1), atol=1e-12)
    assert (res.distance <= np.linalg.norm(q - seeds, axis=-1) + SLACK).all()
    for i in range(len(q)):
        assert res.distance[i] <= _dense_nearest(arm, poses[i], seeds[i]) + SLACK, i
    # The GC and arm angle returned are the joints'.
    psi, gc = armangle.arm_angles_from_joints(arm, res.q)
    assert np.abs(np.mod(psi - res.arm_angle + np.pi, 2 * np.pi) - np.pi).max() < 1e-8


def test_seed_that_is_a_solution_is_returned():
    arm = presets.iiwa14()
    q = np.array([0.3, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])
    res = armangle.ik_nearest(arm, armangle.fk(arm, q), q)
    assert res.distance < 1e-7 and np.abs(res.q - q).max() < 1e-7
    assert tuple(res.gc.tolist()) == (1, 1, -1)


def test_batch_is_the_poses_one_by_one():
    arm = presets.zhou2015()
    rng = np.random.default_rng(2)
    q = random_joints(arm, rng, 6)
    poses = armangle.fk(arm, q)
    seeds = q + rng.normal(0.0, 0.3, q.shape)
    whole = armangle.ik_nearest(arm, poses.reshape(2, 3, 4, 4), seeds.reshape(2, 3, 7))
    for i in range(6):
        one = armangle.ik_nearest(arm, poses[i], seeds[i])  # the one-call fast path
        general = armangle.ik_nearest(arm, poses[i].tolist(), seeds[i].tolist())  # lists: the batch path
        np.testing.assert_array_equal(whole.q.reshape(6, 7)[i], one.q)
        assert whole.distance.reshape(6)[i] == one.distance
        for field in one._fields:
            a, b = getattr(one, field), getattr(general, field)
            np.testing.assert_array_equal(a, b, err_msg=field)
            assert a.shape == b.shape and a.dtype == b.dtype, field


def test_a_joint_wider_than_two_pi_takes_the_representative_nearest_the_seed():
    base = presets.iiwa14()
    lower, upper = base.lower.copy(), base.upper.copy()
    lower[0], upper[0] = -4.0, 4.0
    arm = SRSArm("wide", base.d_bs, base.d_se, base.d_ew, base.d_wt, lower, upper)
    q = np.array([3.5, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])  # joint 1 beyond pi
    res = armangle.ik_nearest(arm, armangle.fk(arm, q), q)
    assert res.distance < 1e-7 and abs(res.q[0] - 3.5) < 1e-7


def test_max_distance_and_errors():
    arm = presets.iiwa14()
    q = np.array([0.3, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])
    pose = armangle.fk(arm, q)
    far = q + 0.3
    near = armangle.ik_nearest(arm, pose, far)
    ok = armangle.ik_nearest(arm, pose, far, max_distance=near.distance + 1e-6)
    assert ok.found and ok.distance == near.distance
    with pytest.raises(armangle.EmptyFeasibleSetError, match="within max_distance .* rad away"):
        armangle.ik_nearest(arm, pose, far, max_distance=0.5 * float(near.distance))
    per_joint = np.abs(near.q - far) + 1e-6
    assert armangle.ik_nearest(arm, pose, far, max_distance=per_joint).found
    tight = per_joint.copy()
    tight[2] = 0.5 * abs(near.q[2] - far[2])
    batch = armangle.ik_nearest(arm, pose[None], far[None], max_distance=tight)
    assert not batch.found[0] and np.isnan(batch.q).all() and batch.distance[0] == np.inf
    with pytest.raises(armangle.InvalidArgumentError, match="max_distance"):
        armangle.ik_nearest(arm, pose, far, max_distance=-1.0)
    # The one-call path hands what it cannot solve to the general one, which names it.
    with pytest.raises(armangle.NonFiniteInputError):
        armangle.ik_nearest(arm, pose, np.full(7, np.nan))
    bad = pose.copy()
    bad[0, 3] = np.inf
    with pytest.raises(armangle.NonFiniteInputError):
        armangle.ik_nearest(arm, bad, far)
    out_of_reach = pose.copy()
    out_of_reach[:3, 3] *= 10.0
    with pytest.raises(armangle.UnreachablePoseError):
        armangle.ik_nearest(arm, out_of_reach, far)
    with pytest.raises(armangle.ShapeError, match="q_seed"):
        armangle.ik_nearest(arm, np.stack([pose] * 3), np.zeros((2, 7)))
    unreachable = np.eye(4)
    unreachable[:3, 3] = (2.0, 0.0, 0.5)
    with pytest.raises(armangle.UnreachablePoseError):
        armangle.ik_nearest(arm, unreachable, q)
    batch = armangle.ik_nearest(arm, np.stack([pose, unreachable]), q)
    assert batch.found.tolist() == [True, False]
    assert batch.status.tolist() == [armangle.IKStatus.OK, armangle.IKStatus.UNREACHABLE]


def test_no_in_limit_solution_names_the_blocking_joints():
    arm = presets.iiwa14()
    lower, upper = arm.lower.copy(), arm.upper.copy()
    lower[3], upper[3] = -0.6, -0.5  # neither elbow family (theta_4 = +-1.1) fits
    q = np.array([0.3, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])
    with pytest.raises(armangle.EmptyFeasibleSetError, match="blocking GC .*joints 4"):
        armangle.ik_nearest(arm, armangle.fk(arm, q), q, limits=armangle.JointLimits(lower, upper))


@pytest.mark.parametrize("joint", [1, 5])
def test_near_a_singular_point_it_is_never_farther_than_the_poses_own_joints(joint):
    """theta_2 (theta_6) within 1e-6 of 0: theta_1 and theta_3 swing through pi within a
    window of ~1e-6 rad of arm angle, too narrow for any grid; the pose's own joints are an
    in-limit solution, so the nearest is at most their distance from the seed."""
    arm = presets.iiwa14()
    rng = np.random.default_rng(5 + joint)
    q = random_joints(arm, rng, 60, near_limit_fraction=0.0)
    q[:, joint] = rng.uniform(-1e-6, 1e-6, len(q))
    seeds = np.clip(q + rng.normal(0.0, 0.1, q.shape), arm.lower, arm.upper)
    res = armangle.ik_nearest(arm, armangle.fk(arm, q), seeds)
    assert res.found.all()
    own = np.linalg.norm(q - seeds, axis=-1)
    assert (res.distance <= own + 1e-9).all(), np.max(res.distance - own)
