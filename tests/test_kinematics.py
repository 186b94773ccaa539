"""Forward and inverse kinematics: FK(IK(T)) = T across GCs and arm angles, batch
shapes, special cases and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armangle
import armangle.arm.dh
from armangle import GCS, IKStatus, presets
from armangle.arm.kinematics import arm_angles_from_joints, ik, ik_all

from .helpers import POSE_TOL, assert_poses_close, examples, random_joints


def test_fk_shapes_and_single_equals_batch(arm):
    rng = np.random.default_rng(0)
    q = rng.uniform(arm.lower, arm.upper, size=(3, 5, 7))
    batch = armangle.fk(arm, q)
    assert batch.shape == (3, 5, 4, 4)
    assert armangle.fk(arm, q[0, 0]).shape == (4, 4)
    assert_poses_close(batch[1, 2], armangle.fk(arm, q[1, 2]), 1e-15)


def test_fk_matches_dh_product(arm):
    """The unrolled chain equals the textbook product of 4x4 DH transforms."""
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, size=7)
    t = np.eye(4)
    for theta, d, alpha in zip(q, arm.dh_d, armangle.arm.dh.DH_ALPHA, strict=True):
        c, s, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        t = t @ np.array([[c, -s * ca, s * sa, 0], [s, c * ca, -c * sa, 0], [0, sa, ca, d], [0, 0, 0, 1]])
    assert_poses_close(armangle.fk(arm, q), t, 1e-14)


def test_fk_of_ik_all_configurations(arm):
    """Thousands of random reachable poses, all 8 GCs, a random psi each."""
    rng = np.random.default_rng(2)
    q = random_joints(arm, rng, 3000)
    pose = armangle.fk(arm, q)
    psi = rng.uniform(-np.pi, np.pi, size=3000)
    sol = ik_all(arm, pose, psi)
    assert sol.q.shape == (3000, 8, 7)
    assert sol.valid.all()
    assert_poses_close(armangle.fk(arm, sol.q), pose[:, None], POSE_TOL)
    # Each family really has the signs of its GC.
    theta = arm.dh_from_joints(sol.q)
    wrapped = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    signs = np.sign(wrapped[..., [1, 3, 5]])
    assert (signs == np.array(GCS)).all()


def test_ik_broadcasts_poses_against_arm_angles(arm):
    rng = np.random.default_rng(3)
    pose = armangle.fk(arm, rng.uniform(arm.lower, arm.upper, size=(4, 7)))
    psi = np.linspace(-3, 3, 6)
    sol = ik(arm, pose[:, None], psi, gc=(1, -1, 1))
    assert sol.q.shape == (4, 6, 7)
    for i in range(4):
        for k in range(6):
            single = ik(arm, pose[i], psi[k], gc=(1, -1, 1))
            np.testing.assert_allclose(sol.q[i, k], single.q, rtol=0, atol=1e-13)
    assert ik(arm, pose[0], psi).q.shape == (6, 7)


def test_ik_recovers_the_joints_it_came_from(arm):
    """arm_angles_from_joints inverts ik: joints -> (psi, GC) -> the same joints."""
    rng = np.random.default_rng(4)
    q = rng.uniform(arm.lower, arm.upper, size=(500, 7))
    psi, gc = arm_angles_from_joints(arm, q)
    sol = ik_all(arm, armangle.fk(arm, q), psi)
    k = np.array([GCS.index(tuple(g)) for g in gc])
    got = sol.q[np.arange(500), k]
    # Differences may be 2 pi multiples only where a limit spans more than 2 pi (never here).
    np.testing.assert_allclose(got, q, rtol=0, atol=1e-8)


def test_joint_sign_offset_base_and_tool():
    """A remapped arm reaches the same poses in its own coordinates."""
    core = presets.iiwa14()
    rng = np.random.default_rng(5)
    base = np.eye(4)
    base[:3, :3] = armangle.rotation_from_matrix(rng.normal(size=(3, 3)))
    base[:3, 3] = (0.3, -0.2, 0.5)
    tool = np.eye(4)
    tool[:3, 3] = (0.0, 0.02, 0.1)
    sign = np.array([1, -1, 1, -1, 1, 1, -1.0])
    offset = np.array([0.1, 0.0, -0.2, 0.0, 0.3, 0.0, 0.5])
    arm = armangle.SRSArm("remapped", core.d_bs, core.d_se, core.d_ew, core.d_wt, core.lower, core.upper,
                          sign, offset, base, tool)
    q = rng.uniform(arm.lower, arm.upper, size=(200, 7))
    pose = armangle.fk(arm, q)
    theta = sign * q + offset
    expected = base @ armangle.fk(core.replace(lower=np.full(7, -10.0), upper=np.full(7, 10.0)), theta) @ tool
    assert_poses_close(pose, expected, 1e-13)
    sol = ik_all(arm, pose, rng.uniform(-np.pi, np.pi, 200))
    assert_poses_close(armangle.fk(arm, sol.q), pose[:, None], POSE_TOL)
    psi, gc = arm_angles_from_joints(arm, q)
    back = np.array([ik(arm, pose[i], psi[i], tuple(gc[i])).q for i in range(200)])
    np.testing.assert_allclose(back, q, atol=1e-8)


# -- special cases ---------------------------------------------------------------

def test_shoulder_singularity_reference_theta1_zero():
    """Wrist on the joint-1 axis: the reference plane takes theta_1 = 0, and every
    arm angle still solves the pose."""
    arm = presets.zhou2015()
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
    pose[:3, 3] = (0.0, 0.0, arm.d_bs + 2.2 - arm.d_wt)
    # The reference solution (theta_3 = 0) is the psi = 0 member of the GC2 branch
    # that has the sign of its theta_2.
    sol0 = ik_all(arm, pose, 0.0)
    ref = np.abs(sol0.q[[0, 4], 0]).min(), np.abs(sol0.q[[0, 4], 2]).min()
    assert ref[0] < 1e-12 and ref[1] < 1e-12
    psi = np.linspace(-np.pi, np.pi, 721)
    sol = ik_all(arm, pose, psi)
    assert_poses_close(armangle.fk(arm, sol.q), pose, POSE_TOL)


def test_stretched_elbow_families_coincide():
    """theta_4 = 0: the arm plane is undefined; psi turns the whole arm about the
    shoulder-wrist line, and the GC4 = +1 and -1 families are the same."""
    arm = presets.iiwa14()
    q = np.array([0.3, 0.7, -0.4, 0.0, 0.5, 0.9, 0.1])
    pose = armangle.fk(arm, q)
    psi = np.linspace(-np.pi, np.pi, 361)
    up, down = ik(arm, pose, psi, (1, 1, 1)), ik(arm, pose, psi, (1, -1, 1))
    assert np.abs(up.q[:, 3]).max() < 1e-6
    np.testing.assert_allclose(up.q, down.q, atol=1e-6)
    assert_poses_close(armangle.fk(arm, up.q), pose, 1e-9)


def test_algorithmic_singularity_gives_valid_joints():
    """At the arm angle where theta_2 = 0, theta_1 and theta_3 are not separately
    defined: theta_1 flips by pi across that arm angle, and IK there returns the split
    continuous with the arm angles below (when it is within limits), or the one nearest
    a seed; each reaches the pose."""
    arm = presets.iiwa14()
    q = np.array([0.4, 0.0, 0.3, 1.2, -0.5, 0.8, 0.2])
    pose = armangle.fk(arm, q)
    psi_s, gc = arm_angles_from_joints(arm, q)
    sol = ik(arm, pose, psi_s, (1, 1, 1))
    side = ik(arm, pose, psi_s + np.array([-1e-9, 1e-9]), (1, 1, 1)).q
    assert abs(sol.q[0] - side[0, 0]) < 1e-7 and abs(sol.q[1]) < 1e-12
    assert_poses_close(armangle.fk(arm, sol.q), pose, 1e-12)
    jump = abs(np.mod(side[1, 0] - side[0, 0] + np.pi, 2 * np.pi) - np.pi)
    assert abs(jump - np.pi) < 1e-6
    seeded = ik(arm, pose, psi_s, (1, 1, 1), seed=q)
    assert np.abs(seeded.q - q).max() < 1e-12  # q's own split is within limits: it is the nearest
    assert_poses_close(armangle.fk(arm, seeded.q), pose, 1e-12)


# -- bad input ---------------------------------------------------------------------

def test_unreachable_single_raises_with_distance():
    arm = presets.iiwa14()
    pose = np.eye(4)
    pose[:3, 3] = (2.0, 0.0, 0.5)
    message = r"distance 2\.0000\d+ m is outside .* by 1\.18 m"
    with pytest.raises(armangle.UnreachablePoseError, match=message) as err:
        ik(arm, pose, 0.0)
    assert err.value.distance > 1.5 and err.value.reach == pytest.approx((0.02, 0.82))
    # The numbers are printed in full, so a miss of 1e-13 at the edge can be seen.
    assert repr(err.value.reach[1]) in str(err.value)


def test_unreachable_too_close():
    arm = presets.iiwa14()
    pose = np.eye(4)
    pose[:3, 3] = (0.005, 0.0, arm.d_bs - arm.d_wt)  # z points down: wrist at z = d_bs
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
    with pytest.raises(armangle.UnreachablePoseError):
        ik(arm, pose, 0.0)


def test_batch_reports_status_per_pose():
    arm = presets.iiwa14()
    rng = np.random.default_rng(6)
    pose = armangle.fk(arm, rng.uniform(arm.lower, arm.upper, size=(4, 7)))
    pose[1, :3, 3] = (3.0, 0.0, 0.0)
    pose[2, 0, 0] = np.nan
    pose[3, :3, :3] *= 1.01
    sol = ik_all(arm, pose, 0.3)
    assert sol.status.tolist() == [IKStatus.OK, IKStatus.UNREACHABLE, IKStatus.NONFINITE,
                                   IKStatus.INVALID_ROTATION]
    assert sol.valid[0].all() and not sol.valid[1:].any()
    assert np.isnan(sol.q[1:]).all() and np.isfinite(sol.q[0]).all()
    assert "reachable" in sol.reasons()[1] and "NaN" in sol.reasons()[2]


@pytest.mark.parametrize(
    ("mutate", "error", "match"),
    [
        (lambda p: p.__setitem__((0, 3), np.nan), armangle.exceptions.NonFiniteInputError, "NaN"),
        (lambda p: p.__setitem__((0, 0), 1.2), armangle.exceptions.InvalidRotationError,
         "not orthonormal"),
        (lambda p: p.__setitem__((slice(None), 0), -p[:, 0]), armangle.exceptions.InvalidRotationError,
         "det"),
    ],
)
def test_bad_single_pose(mutate, error, match):
    arm = presets.zhou2015()
    pose = armangle.fk(arm, arm.mid_range)
    mutate(pose)
    with pytest.raises(error, match=match):
        ik(arm, pose, 0.0)


def test_shape_errors():
    arm = presets.zhou2015()
    with pytest.raises(armangle.exceptions.ShapeError, match=r"\(\.\.\., 4, 4\)"):
        ik(arm, np.eye(3), 0.0)
    with pytest.raises(armangle.exceptions.ShapeError, match=r"\(\.\.\., 7\)"):
        armangle.fk(arm, np.zeros(6))
    with pytest.raises(armangle.exceptions.ShapeError, match="broadcasting against the pose batch"):
        ik(arm, np.broadcast_to(armangle.fk(arm, arm.mid_range), (3, 4, 4)), np.zeros(4))
    with pytest.raises(ValueError, match="each \\+1 or -1"):
        ik(arm, armangle.fk(arm, arm.mid_range), 0.0, gc=(1, 0, 1))
    with pytest.raises(armangle.exceptions.NonFiniteInputError, match="arm_angle"):
        ik(arm, armangle.fk(arm, arm.mid_range), np.nan)


def test_dh_frames_end_in_fk_and_follow_the_dh_steps(arm):
    """dh_frames' last frame is the FK of an arm with identity transforms, and each frame
    is its predecessor times the textbook 4x4 DH step."""
    q = np.random.default_rng(11).uniform(arm.lower, arm.upper, size=(5, 7))
    frames = armangle.arm.kinematics.dh_frames(arm, q)
    assert frames.shape == (5, 8, 4, 4)
    assert_poses_close(frames[:, 7], armangle.fk(arm, q), 1e-15)
    theta = arm.dh_from_joints(q)
    for i in range(7):
        alpha = armangle.arm.dh.DH_ALPHA[i]
        c, s_, ca_, sa = np.cos(theta[:, i]), np.sin(theta[:, i]), np.cos(alpha), np.sin(alpha)
        step = np.zeros((5, 4, 4))
        step[:, 0] = np.stack([c, -s_ * ca_, s_ * sa, 0 * c], -1)
        step[:, 1] = np.stack([s_, c * ca_, -c * sa, 0 * c], -1)
        step[:, 2, 1], step[:, 2, 2], step[:, 2, 3], step[:, 3, 3] = sa, ca_, arm.dh_d[i], 1.0
        # cos(pi/2) is 6e-17 in float64 here and exactly 0 in the library: 1e-15.
        assert_poses_close(frames[:, i + 1], frames[:, i] @ step, 1e-15)


def test_limits_are_separate_from_the_arm(arm):
    """ik with narrowed JointLimits flags exactly the joints outside them, and equals
    ik on an arm built with those limits."""
    rng = np.random.default_rng(12)
    q = rng.uniform(arm.lower, arm.upper, size=(300, 7))
    pose = armangle.fk(arm, q)
    psi, gc = arm_angles_from_joints(arm, q)
    narrow = arm.joint_limits.inward(0.2)
    for k in range(8):
        g = armangle.GCS[k]
        sol = ik(arm, pose, psi, g, limits=narrow)
        other = ik(arm.replace(lower=narrow.lower, upper=narrow.upper), pose, psi, g)
        np.testing.assert_array_equal(sol.within_limits, other.within_limits)
        np.testing.assert_array_equal(sol.q, other.q)
        inside = ((sol.q >= narrow.lower - 1e-10) & (sol.q <= narrow.upper + 1e-10)).all(-1) & sol.valid
        np.testing.assert_array_equal(sol.within_limits, inside)


_NEAR_SINGULAR = st.sampled_from([0.0, -0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-10, -1e-10, 1e-8, 1e-6])


@settings(max_examples=examples(400))
@given(
    arm_name=st.sampled_from(["iiwa14", "zhou2015"]),
    u=st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7),
    joint=st.sampled_from([1, 5, -1]),
    tiny=_NEAR_SINGULAR,
    on_limit=st.sampled_from([None, 0, 2, 4, 6]),
    offset=st.sampled_from([0.0, 1e-12, -1e-12, 1e-9, 1e-6, 0.3]),
)
def test_fk_of_ik_near_singular_arm_angles(arm_name, u, joint, tiny, on_limit, offset):
    """FK(IK) reaches the pose to 1e-10 at a configuration's own arm angle and next to it,
    with theta_2 and/or theta_6 exactly 0 or within 1e-15..1e-6 of it (where theta_1 and
    theta_3 alone are atan2s of tiny terms), and joints on their limits. The sums
    theta_1 + theta_3, theta_5 + theta_7 and atan2(|sin|, cos) for theta_2, theta_6 keep
    full precision there (measured worst 1.6e-12 m; acos and the separate atan2s gave 3e-4)."""
    arm = getattr(presets, arm_name)()
    q = arm.lower + np.asarray(u) * (arm.upper - arm.lower)
    for j in ((1, 5) if joint == -1 else (joint,)):
        q[j] = tiny
    if on_limit is not None:
        q[on_limit] = arm.upper[on_limit]
    pose = armangle.fk(arm, q)
    psi, gc = arm_angles_from_joints(arm, q)
    sol = ik(arm, pose, psi + offset, tuple(int(g) for g in gc))
    assert np.abs(armangle.fk(arm, sol.q) - pose).max() < 1e-10
