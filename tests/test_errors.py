"""Bad input across the API is answered by armangle's own exceptions (armangle.exceptions),
with the rules the docstrings state: GC forms, argument domains, arm-angle shapes, pose
last rows, float32 poses."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import armangle
import armangle.paths.tracking
from armangle import IKStatus, JointLimits, presets, rotation_from_matrix
from armangle.exceptions import (
    ArmAngleError,
    InvalidArgumentError,
    InvalidPoseError,
    InvalidRotationError,
    ShapeError,
)


@pytest.fixture(scope="module")
def iiwa_pose():
    arm = presets.iiwa14()
    return arm, armangle.fk(arm, arm.mid_range + 0.1)


def test_gc_forms(iiwa_pose):
    arm, pose = iiwa_pose
    ref = armangle.ik(arm, pose, 0.3, (1, -1, 1)).q
    for form in ("+-+", "(+,-,+)", (1.0, -1.0, 1.0), np.array([1, -1, 1])):
        np.testing.assert_array_equal(armangle.ik(arm, pose, 0.3, form).q, ref)
    for bad in ((1, 0, 1), (1, 2, 1), (1, 1), (1, 1, 1, 1), "++", "+x+", (1, "a", 1), None):
        with pytest.raises(InvalidArgumentError, match="gc"):
            armangle.ik(arm, pose, 0.3, bad)  # type: ignore[arg-type]
    # Still a ValueError (and a TypeError) for code that caught those before.
    assert issubclass(InvalidArgumentError, ValueError) and issubclass(InvalidArgumentError, TypeError)


def test_solve_arguments():
    robot, pose, q0 = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    one = armangle.solve(robot, pose, q0, gcs=[(1, 1, 1)])
    for form in ((1, 1, 1), "+++", ["+++"]):
        s = armangle.solve(robot, pose, q0, gcs=form)
        assert s.gc == (1, 1, 1) and s.arm_angle == one.arm_angle and list(s.feasible) == [(1, 1, 1)]
    bad = [dict(gcs=[]), dict(gcs=[(1, 0, 1)]), dict(grid_step=0.0), dict(grid_step=np.nan), dict(xtol=-1e-8),
           dict(n_steps=2.5), dict(n_steps=0), dict(n_steps=True), dict(attitude_bound=-0.1),
           dict(attitude_bound=np.nan), dict(objective="fast")]
    for kw in bad:
        with pytest.raises(InvalidArgumentError):
            armangle.solve(robot, pose, q0, **kw)
    with pytest.raises(ArmAngleError, match="non-negative"):
        armangle.solve(robot, pose, q0, margin=-0.1)
    # An infinite attitude bound is no bound.
    free = armangle.solve(robot, pose, q0)
    unbounded = armangle.solve(robot, pose, q0, attitude_bound=np.inf)
    assert (unbounded.arm_angle, unbounded.gc) == (free.arm_angle, free.gc)
    assert unbounded.objective == free.objective
    with pytest.raises(InvalidArgumentError, match="SpaceRobot"):
        armangle.solve(robot.arm, pose, q0)


def test_arm_angle_values_and_shapes(iiwa_pose):
    arm, pose = iiwa_pose
    poses = np.stack([pose] * 3)
    for bad in ("a", 1j, np.array([1 + 2j]), [None]):
        with pytest.raises(InvalidArgumentError, match="arm_angle"):
            armangle.ik(arm, pose, bad)
    with pytest.raises(armangle.exceptions.NonFiniteInputError):
        armangle.ik(arm, poses, np.array([0.0, np.nan, 0.0]))
    # One psi per pose, one for all, every pose at every psi (poses (N, 1)), one pose at
    # any shape of psi: fine. psi with more axes than the pose batch: refused.
    assert armangle.ik(arm, poses, np.zeros(3)).q.shape == (3, 7)
    assert armangle.ik(arm, poses, 0.2).q.shape == (3, 7)
    assert armangle.ik(arm, poses[:, None], np.zeros(5)).q.shape == (3, 5, 7)
    assert armangle.ik(arm, pose, np.zeros((2, 5))).q.shape == (2, 5, 7)
    for psi in (np.zeros((3, 1)), np.zeros(4), np.zeros((1, 3))):
        with pytest.raises(ShapeError, match="broadcasting against the pose batch"):
            armangle.ik_all(arm, poses, psi)


def test_feasible_batch_queries(iiwa_pose):
    arm, pose = iiwa_pose
    batch = armangle.feasible_arm_angles_batch(arm, np.stack([pose, pose]))
    assert batch.contains(0.1).shape == (2, 8) and batch.contains(np.zeros(8)).shape == (2, 8)
    with pytest.raises(ShapeError):
        batch.contains(np.zeros(3))
    with pytest.raises(InvalidArgumentError, match="index"):
        batch.select(2)
    with pytest.raises(InvalidArgumentError, match="index"):
        batch.select((0, 0))
    assert batch.select(-1, "+++").isclose(batch.select(1, (1, 1, 1)), tol=0.0)
    with pytest.raises(ShapeError, match="feasible_arm_angles_batch"):
        armangle.limit_avoiding_arm_angle(arm, np.stack([pose, pose]))


def test_last_row_is_its_own_error(iiwa_pose):
    arm, pose = iiwa_pose
    bad = pose.copy()
    bad[3, 3] = 2.0
    with pytest.raises(InvalidPoseError, match="last row"):
        armangle.ik(arm, bad, 0.1)
    batch = armangle.ik(arm, np.stack([pose, bad]), 0.1)
    assert batch.status.tolist() == [IKStatus.OK, IKStatus.INVALID_LAST_ROW]
    assert "last row" in batch.reasons()[1]
    rot = pose.copy()
    rot[0, 0] += 1e-3
    with pytest.raises(armangle.exceptions.InvalidRotationError):
        armangle.ik(arm, rot, 0.1)


def test_float32_poses_are_projected(iiwa_pose):
    """A pose given in float32 (orthonormal to float32 precision, ~1e-7) is accepted and
    projected onto SO(3): its IK reaches the float32 pose to float32 precision. A float32
    pose off by 1e-4 is still refused, and float64 keeps its 1e-9."""
    arm, pose = iiwa_pose
    p32 = pose.astype(np.float32)
    assert np.abs(p32[:3, :3].T.astype(float) @ p32[:3, :3] - np.eye(3)).max() > 1e-9  # not float64-clean
    sol = armangle.ik(arm, p32, 0.3)
    # float32 rounding of the entries is ~6e-8 relative; the pose's scale is ~1 m.
    np.testing.assert_allclose(armangle.fk(arm, sol.q), p32.astype(float), atol=1e-6)
    off = p32.copy()
    off[0, 0] += np.float32(1e-4)
    with pytest.raises(armangle.exceptions.InvalidRotationError):
        armangle.ik(arm, off, 0.3)
    with pytest.raises(armangle.exceptions.InvalidRotationError):
        armangle.ik(arm, p32.astype(float), 0.3)
    batch = armangle.feasible_arm_angles_batch(arm, np.stack([p32, off]))
    assert batch.status.tolist() == [IKStatus.OK, IKStatus.INVALID_ROTATION]


def test_tracking_step_bounds_per_joint(iiwa_pose):
    arm, pose = iiwa_pose
    q0 = arm.mid_range + 0.1
    target = armangle.fk(arm, q0 + np.r_[0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2])
    path = armangle.paths.tracking.interpolate_poses(pose, target, 20)
    steps = np.array([0.05, 0.2, 0.2, 0.2, 0.2, 0.2, 0.05])
    res = armangle.track(arm, path, q0, max_step=steps)
    taken = np.abs(np.diff(np.vstack([q0[None], res.q]), axis=0))
    assert (taken <= steps).all()
    same = armangle.track(arm, path, q0, max_step=np.full(7, 0.1))
    scalar = armangle.track(arm, path, q0, max_step=0.1)
    np.testing.assert_array_equal(same.q, scalar.q)
    for bad in (0.0, -0.1, np.nan, np.ones(6), "0.1"):
        with pytest.raises(InvalidArgumentError, match="max_step"):
            armangle.track(arm, path, q0, max_step=bad)


def test_unreachable_message_has_the_numbers(iiwa_pose):
    arm, pose = iiwa_pose
    far = pose.copy()
    far[:3, 3] = (0.0, 0.0, arm.d_bs + arm.d_se + arm.d_ew + arm.d_wt + 1e-3)
    with pytest.raises(armangle.UnreachablePoseError) as err:
        armangle.ik(arm, far, 0.0)
    text = str(err.value)
    assert repr(err.value.reach[1]) in text and repr(err.value.distance) in text
    assert f"by {err.value.distance - err.value.reach[1]:.3g} m" in text


# --- Input checks of joint limits, rotations and start joints (issue: bad input) ---------


def test_joint_limits_are_checked_when_built():
    arm = presets.iiwa14()
    lo, hi = arm.lower, arm.upper
    with pytest.raises(InvalidArgumentError, match=r"joints \[1\]"):
        JointLimits(np.r_[hi[0], lo[1:]], np.r_[lo[0], hi[1:]])  # joint 1 inverted
    with pytest.raises(InvalidArgumentError, match=r"joints \[4\]"):
        JointLimits(lo, np.r_[hi[:3], lo[3], hi[4:]])  # joint 4 of zero width
    with pytest.raises(InvalidArgumentError, match=r"lower \(joints \[3\]\)"):
        JointLimits(np.r_[lo[:2], np.nan, lo[3:]], hi)
    with pytest.raises(InvalidArgumentError, match=r"upper \(joints \[7\]\)"):
        JointLimits(lo, np.r_[hi[:6], np.inf])
    with pytest.raises(InvalidArgumentError, match=r"shape \(7,\), got \(6,\)"):
        JointLimits(lo[:6], hi[:6])
    with pytest.raises(InvalidArgumentError, match="7 real numbers"):
        JointLimits(["a"] * 7, hi)
    lim = JointLimits(list(lo), tuple(hi))  # any sequence of numbers, stored as read-only arrays
    assert isinstance(lim.lower, np.ndarray) and not lim.lower.flags.writeable
    np.testing.assert_array_equal(lim.upper, hi)
    own = arm.joint_limits
    assert arm.has_own_limits(own) and own.lower is arm.lower  # the arm's own arrays, not copies
    back = pickle.loads(pickle.dumps(lim))
    np.testing.assert_array_equal(back.lower, lim.lower)


def test_a_rank_deficient_matrix_has_no_nearest_rotation():
    for m in (np.zeros((3, 3)), np.outer([1.0, 2.0, 3.0], [0.0, 1.0, 0.0]), np.eye(4) * [1, 0, 0, 1]):
        with pytest.raises(InvalidRotationError, match="rank is below 2"):
            rotation_from_matrix(m)
    # rank 2 is enough: the third axis follows from the other two
    r = rotation_from_matrix(np.diag([1.0, 1.0, 0.0]))
    np.testing.assert_allclose(r, np.eye(3), atol=1e-15)


def test_a_start_outside_the_limits_is_an_error_unless_clamped():
    robot = presets.zhou2015_space()
    arm = robot.arm
    pose = presets.zhou2015_target()
    q0 = presets.zhou2015_q_start() + np.r_[0.0, 0.0, 10.0, 0.0, 0.0, 0.0, 0.0]
    with pytest.raises(InvalidArgumentError, match=r"q_start \(joints \[3\]\)"):
        armangle.solve(robot, pose, q0)
    with pytest.raises(InvalidArgumentError, match=r"q_start\[1\] \(joints \[3\]\)"):
        armangle.solve_batch(robot, np.stack([pose, pose]), np.stack([presets.zhou2015_q_start(), q0]))
    clamped = np.clip(q0, arm.lower, arm.upper)
    a = armangle.solve(robot, pose, q0, clamp_start=True)
    b = armangle.solve(robot, pose, clamped)
    assert a.arm_angle == b.arm_angle and a.gc == b.gc
