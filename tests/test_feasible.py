"""Exact feasible arm-angle sets against dense sampling through the IK formulas, and
special cases."""

from __future__ import annotations

import re

import numpy as np
import pytest

import armangle
import armangle.arm.configurations
import armangle.arm.intervals
from armangle import GCS, presets
from armangle.arm.feasible import (
    FeasibleArmAngles,
    feasible_arm_angles,
    feasible_arm_angles_all,
    feasible_arm_angles_batch,
    feasible_from_plane,
)
from armangle.arm.kinematics import arm_angles_from_joints, ik
from armangle.arm.limit_avoidance import limit_avoiding_arm_angle
from armangle.arm.plane import arm_plane
from armangle.arm.window import window_of

from .helpers import LIMIT_TOL, assert_poses_close, random_joints

N_SAMPLES = 100_000
STEP = 2 * np.pi / N_SAMPLES


def _sample_check(arm, pose, gc, psi):
    """Compare one exact set with the sampled in-limit mask; return the set."""
    fs = feasible_arm_angles(arm, pose, gc)
    sampled = ik(arm, pose, psi, gc).within_limits
    inside = fs.contains(psi)
    # Every sampled feasible psi lies in the set.
    missed = sampled & ~inside
    assert not missed.any(), f"GC {gc}: sampled-feasible psi {np.degrees(psi[missed][:5])} deg not in {fs}"
    # A psi in the set that sampling calls infeasible is within a step of an endpoint.
    extra = inside & ~sampled
    if extra.any():
        ends = fs.intervals.ravel()
        dist = np.abs(np.mod(psi[extra][:, None] - ends + np.pi, 2 * np.pi) - np.pi).min(axis=1)
        assert dist.max() <= STEP, (
            f"GC {gc}: {fs} holds infeasible psi {np.degrees(psi[extra][dist > STEP][:5])}")
    # Every reported member, endpoints included, gives joints inside the limits.
    members = fs.grid(0.02)
    if members.size:
        q = ik(arm, pose, members, gc).q
        ok = ((q >= arm.lower - LIMIT_TOL) & (q <= arm.upper + LIMIT_TOL)).all(axis=-1)
        assert ok.all(), f"members {np.degrees(members[~ok])} deg give joints outside the limits"
    return fs


def test_dense_sampling_agrees(arm):
    """200 random reachable poses (30% with joints within 1e-3 rad of a limit); the
    GC cycles through all 8; 1e5 arm angles through the IK formulas per pose."""
    rng = np.random.default_rng(10)
    q = random_joints(arm, rng, 200)
    poses = armangle.fk(arm, q)
    psi = np.linspace(-np.pi, np.pi, N_SAMPLES, endpoint=False)
    nonempty = 0
    for i in range(200):
        fs = _sample_check(arm, poses[i], GCS[i % 8], psi)
        nonempty += not fs.is_empty
    assert nonempty > 50  # the check did look at real sets


def test_all_gcs_of_few_poses(arm):
    rng = np.random.default_rng(11)
    poses = armangle.fk(arm, random_joints(arm, rng, 12))
    psi = np.linspace(-np.pi, np.pi, 20_000, endpoint=False)
    for pose in poses:
        for gc in GCS:
            _sample_check(arm, pose, gc, psi)


def test_generating_configuration_is_feasible(arm):
    """The joints a pose was made from are in limits, so their own arm angle must
    lie in the exact set of their own GC."""
    rng = np.random.default_rng(12)
    q = random_joints(arm, rng, 2000)
    psi, gc = arm_angles_from_joints(arm, q)
    batch = feasible_arm_angles_batch(arm, armangle.fk(arm, q))
    k = np.array([GCS.index(tuple(g)) for g in gc])
    inside = batch.contains(psi[:, None], tol=1e-7)[np.arange(2000), k]
    assert inside.all(), np.flatnonzero(~inside)[:10]


def test_batch_equals_single_calls():
    arm = presets.iiwa14()
    rng = np.random.default_rng(13)
    poses = armangle.fk(arm, random_joints(arm, rng, 30)).reshape(5, 6, 4, 4)
    batch = feasible_arm_angles_batch(arm, poses)
    assert batch.intervals.shape[:3] == (5, 6, 8)
    for i in range(5):
        for j in range(6):
            single = feasible_arm_angles_all(arm, poses[i, j])
            for gc in GCS:
                assert batch.select((i, j), gc).isclose(single[gc], tol=0.0)


def test_per_joint_sets_intersect_to_total(arm):
    rng = np.random.default_rng(14)
    for pose in armangle.fk(arm, random_joints(arm, rng, 20)):
        for fs in feasible_arm_angles_all(arm, pose).values():
            inter = armangle.arm.intervals.IntervalSet.full()
            for s in fs.per_joint:
                inter = inter & s
            assert inter.isclose(armangle.arm.intervals.IntervalSet(fs.intervals), tol=1e-12)


def test_binding_joints_are_at_their_limits(arm):
    """At an endpoint, the joint named as binding sits at one of its limits."""
    rng = np.random.default_rng(15)
    checked = 0
    for pose in armangle.fk(arm, random_joints(arm, rng, 40)):
        for gc, fs in feasible_arm_angles_all(arm, pose).items():
            for (lo, hi), (jl, jh) in zip(fs, fs.binding, strict=True):
                for psi, j in ((lo, jl), (hi, jh)):
                    if j == 0:
                        assert abs(abs(psi) - np.pi) < 1e-15
                        continue
                    qj = ik(arm, pose, psi, gc).q[j - 1]
                    gap = min(abs(qj - arm.lower[j - 1]), abs(qj - arm.upper[j - 1]))
                    assert gap < 1e-10, (gc, j, np.degrees(psi), qj)  # measured <= 2e-13: ulps of atan2/acos
                    checked += 1
    assert checked > 50


def test_algorithmic_singular_point_is_a_member_of_both_sign_twins():
    """theta_2 = 0 at the configuration's own arm angle: only theta_1 + theta_3 is fixed
    there, the split q itself uses lies within the limits, so the point is in the set of
    its GC and of the GC2 twin, and ik there returns an in-limit split reaching the pose."""
    arm = presets.iiwa14()
    q = np.array([0.4, 0.0, 0.3, 1.2, -0.5, 0.8, 0.2])
    psi_s, _ = arm_angles_from_joints(arm, q)
    pose = armangle.fk(arm, q)
    batch = feasible_arm_angles_batch(arm, pose)
    assert np.nanmin(np.abs(batch.singular[0, :2] - psi_s)) < 1e-12  # GC4 +, shoulder
    for gc in ((1, 1, 1), (-1, 1, 1)):
        fs = feasible_arm_angles(arm, pose, gc)
        assert psi_s in fs and fs.excluded.size == 0
        sol = ik(arm, pose, psi_s, gc)
        assert sol.within_limits
        assert_poses_close(armangle.fk(arm, sol.q), pose, 1e-12)
        assert sol.q[0] + sol.q[2] == pytest.approx(q[0] + q[2], abs=1e-12)
    # The twins meet there with continuous joints: (+) just below is (-) just above.
    below = ik(arm, pose, psi_s - 1e-7, (1, 1, 1)).q
    above = ik(arm, pose, psi_s + 1e-7, (-1, 1, 1)).q
    assert np.abs(below - above).max() < 1e-5


def test_elbow_limits_empty_a_whole_family():
    arm = presets.zhou2015()  # theta_4 in [30, 150] deg: GC4 = -1 is never feasible
    sets = feasible_arm_angles_all(arm, presets.zhou2015_target())
    for gc, fs in sets.items():
        if gc[1] < 0:
            assert fs.is_empty and fs.blocking_joints() == (4,)
            with pytest.raises(armangle.EmptyFeasibleSetError, match="joints 4"):
                limit_avoiding_arm_angle(arm, presets.zhou2015_target(), gc)


def test_empty_by_combination_names_the_joints():
    """Narrow limits on joints 1 and 7, each satisfiable, that no psi meets together."""
    base = presets.iiwa14()
    q = np.array([0.2, 0.6, -0.3, 1.1, 0.4, -0.7, 0.5])
    pose = armangle.fk(base, q)
    psi = np.linspace(-np.pi, np.pi, 3601)
    sol = ik(base, pose, psi)
    a, b = np.searchsorted(psi, [0.0, 0.2])
    found = False
    for start in np.arange(-3.0, 3.0, 0.25):  # windows of joint 7's values elsewhere
        c, d = np.searchsorted(psi, [start, start + 0.2])
        lo, hi = base.lower.copy(), base.upper.copy()
        lo[0], hi[0] = sol.q[a:b, 0].min(), sol.q[a:b, 0].max()
        lo[6], hi[6] = sol.q[c:d, 6].min(), sol.q[c:d, 6].max()
        arm = base.replace(lower=lo, upper=hi)
        fs = feasible_arm_angles(arm, pose, (1, 1, 1))
        assert not fs.per_joint[0].is_empty and not fs.per_joint[6].is_empty
        if fs.is_empty:
            found = True
            assert set(fs.blocking_joints()) >= {1, 7}
            with pytest.raises(armangle.EmptyFeasibleSetError, match=r"joints 1, .*7"):
                limit_avoiding_arm_angle(arm, pose, (1, 1, 1))
    assert found


def test_unreachable_and_batch_status():
    arm = presets.zhou2015()
    far = np.eye(4)
    far[:3, 3] = (5.0, 0.0, 0.0)
    with pytest.raises(armangle.UnreachablePoseError):
        feasible_arm_angles(arm, far)
    batch = feasible_arm_angles_batch(arm, np.stack([far, presets.zhou2015_target()]))
    assert batch.status.tolist() == [1, 0]
    assert (batch.count[0] == 0).all() and batch.count[1, 0] > 0


def test_feasible_arm_angles_type_and_repr():
    arm = presets.zhou2015()
    fs = feasible_arm_angles(arm, presets.zhou2015_target(), (1, 1, 1))
    assert isinstance(fs, FeasibleArmAngles) and fs.gc == (1, 1, 1)
    assert len(fs.per_joint) == 7 and fs.binding.shape == (len(fs), 2)
    pairs = list(fs)
    assert all(lo <= hi for lo, hi in pairs) and pairs == sorted(pairs)
    # The repr states the set's own numbers (3 decimals of a degree) and its GC.
    text = repr(fs)
    printed = [(float(a), float(b)) for a, b in re.findall(r"\[(-?[\d.]+), (-?[\d.]+)\]", text)]
    np.testing.assert_allclose(printed, np.degrees(pairs), atol=5e-4)
    measure = float(re.search(r"measure ([\d.]+) deg", text).group(1))
    assert measure == pytest.approx(np.degrees(fs.measure), abs=5e-4)
    assert armangle.arm.configurations.parse_gc(re.search(r"gc (\([+-,]+\))", text).group(1)) == fs.gc


def test_other_limits_from_the_same_plane_equal_an_arm_with_those_limits(arm):
    """feasible_from_plane with narrowed JointLimits is, interval for interval, the set of
    an arm built with those limits, and is contained in the arm's own set."""
    rng = np.random.default_rng(21)
    poses = armangle.fk(arm, random_joints(arm, rng, 50))
    plane = arm_plane(arm, poses)
    narrow = arm.joint_limits.inward(0.15)
    ours = feasible_from_plane(arm, plane, narrow)
    theirs = feasible_arm_angles_batch(arm.replace(lower=narrow.lower, upper=narrow.upper), poses)
    np.testing.assert_array_equal(ours.count, theirs.count)
    np.testing.assert_array_equal(ours.intervals, theirs.intervals)
    full = feasible_from_plane(arm, plane)
    np.testing.assert_array_equal(full.intervals, feasible_arm_angles_batch(arm, poses).intervals)
    assert (ours.measure <= full.measure + 1e-12).all()


def test_one_pose_calls_name_their_shapes():
    arm = presets.zhou2015()
    with pytest.raises(armangle.exceptions.ShapeError, match="feasible_arm_angles_batch"):
        feasible_arm_angles(arm, np.tile(presets.zhou2015_target(), (2, 1, 1)))
    sets = feasible_arm_angles_all(arm, presets.zhou2015_target())
    assert list(sets) == list(GCS)
    for gc, fs in sets.items():
        assert fs.isclose(feasible_arm_angles(arm, presets.zhou2015_target(), gc), tol=0.0)


def test_shoulder_and_wrist_singular_at_one_point():
    """The mid-range pose of zhou2015 is singular in both shoulder and wrist at psi = 0:
    many boundaries coincide there, and the set is one interval through that point."""
    arm = presets.zhou2015()
    pose = armangle.fk(arm, arm.mid_range)
    fs = feasible_arm_angles(arm, pose, (1, 1, 1))
    sing = feasible_arm_angles_batch(arm, pose).singular[0]
    assert np.abs(sing[0]) < 1e-12 and sing[2] == sing[0]  # one point for both sides
    assert len(fs) == 1 and fs.excluded.size == 0
    assert 0.0 in fs and 1e-3 in fs and -1e-3 in fs
    assert ik(arm, pose, 0.0, (1, 1, 1)).within_limits


@pytest.mark.parametrize("margin_deg", [10.0, (0, 10, 0, 30, 0, 10, 0), (0, 25, 0, 5, 0, 0, 0)])
def test_singularity_margin_against_dense_sampling(arm, margin_deg):
    """With a singularity margin m (the paper's section 5: theta_4 30 deg from 0 and 180,
    theta_2 and theta_6 10 deg from theirs), the set is exactly the sampled arm angles
    whose IK joints are within the limits and have |theta_2|, |theta_6| in [m, pi - m]
    and |theta_4| in [m_4, pi - m_4] (DH angles): disagreement only within a sampling
    step of an endpoint; and no margin gives the set without one, bit for bit."""
    m = np.radians(np.broadcast_to(np.asarray(margin_deg, dtype=float), (7,)))
    rng = np.random.default_rng(31)
    psi = np.linspace(-np.pi, np.pi, 20_001)
    step = psi[1] - psi[0]
    checked = 0
    for pose in armangle.fk(arm, random_joints(arm, rng, 12)):
        plain = feasible_arm_angles_all(arm, pose)
        zero = feasible_arm_angles_all(arm, pose, singularity_margin=0.0)
        sets = feasible_arm_angles_all(arm, pose, singularity_margin=m if np.ndim(margin_deg) else m[1])
        for gc in GCS:
            assert zero[gc].isclose(plain[gc], tol=0.0)
            sol = ik(arm, pose, psi, gc)
            th = np.abs(arm.dh_from_joints(sol.q))
            keep = sol.within_limits.copy()
            for j in (1, 3, 5):
                keep &= (th[:, j] >= m[j]) & (th[:, j] <= np.pi - m[j])
            got = sets[gc].contains(psi, tol=0.0)
            ends = np.r_[sets[gc].intervals.ravel(), plain[gc].intervals.ravel(), -np.pi, np.pi]
            for i in np.flatnonzero(keep != got):
                assert np.min(np.abs(psi[i] - ends)) <= 2 * step, (gc, np.degrees(psi[i]))
            # Every member within the margin: checked at the set's own endpoints too.
            for lo, hi in sets[gc]:
                for p in (lo, hi, 0.5 * (lo + hi)):
                    t = np.abs(arm.dh_from_joints(ik(arm, pose, p, gc).q))
                    assert all(m[j] - 1e-9 <= t[j] <= np.pi - m[j] + 1e-9 for j in (1, 3, 5)), (gc, p, t)
            assert sets[gc].measure <= plain[gc].measure + 1e-12
            checked += 1
    assert checked == 12 * 8


def test_singularity_margin_is_checked():
    arm = presets.iiwa14()
    pose = armangle.fk(arm, arm.mid_range + 0.2)
    for bad in (-0.1, np.pi / 2, np.nan, np.ones(3), "x"):
        with pytest.raises(armangle.InvalidArgumentError, match="singularity_margin"):
            feasible_arm_angles(arm, pose, (1, 1, 1), singularity_margin=bad)


def _special_poses(arm):
    """Random poses and singular ones: the home pose (all joints 0), joints 2 and 6 at
    exactly 0 with a bent elbow, and joints on their limits."""
    rng = np.random.default_rng(31)
    q = random_joints(arm, rng, 12)
    q[0] = 0.0
    q[1, [1, 5]] = 0.0
    q[2] = arm.joint_limits.upper
    q[3] = arm.joint_limits.lower
    q[3, 3] = 0.5 * (arm.joint_limits.lower[3] + arm.joint_limits.upper[3]) or 0.5
    return armangle.fk(arm, q)


@pytest.mark.parametrize("name", ["iiwa14", "zhou2015"])
def test_one_pose_fast_paths_equal_the_batch_bit_for_bit(name):
    """feasible_arm_angles_batch of one float64 pose (one compiled call), feasible_arm_angles (one
    GC4 swept) and feasible_arm_angles_all give the batch path's arrays exactly: the same
    arithmetic, so no tolerance."""
    arm = getattr(presets, name)()
    poses = _special_poses(arm)
    batch = feasible_arm_angles_batch(arm, [p.tolist() for p in poses])  # a list: the general path
    for i, pose in enumerate(poses):
        one = feasible_arm_angles_batch(arm, pose)
        for field in one._fields:
            mine, ref = getattr(one, field), getattr(batch, field)[i]
            if field in ("intervals", "binding"):
                k = mine.shape[-2]
                rest = ref[..., k:, :]
                assert not (np.isfinite(rest).any() if field == "intervals" else rest.any())
                ref = ref[..., :k, :]
            np.testing.assert_array_equal(mine, ref, err_msg=field)
            assert mine.dtype == ref.dtype, field
        sets = feasible_arm_angles_all(arm, pose)
        if window_of(arm, pose):
            # the elbow window: the one-pose sets are the union over its bends
            # (armangle.arm.window), which holds bend 0's, the batch's
            for gc in GCS:
                ref = batch.select(i, gc).intervals
                for fs in (feasible_arm_angles(arm, pose, gc), sets[gc]):
                    assert fs.contains(ref.ravel(), tol=0.0).all()
            continue
        for k, gc in enumerate(GCS):
            single, ref = feasible_arm_angles(arm, pose, gc), batch.select(i, gc)
            for fs in (single, sets[gc]):
                np.testing.assert_array_equal(fs.intervals, ref.intervals)
                np.testing.assert_array_equal(fs.binding, ref.binding)
                assert fs.gc == gc
                for a, b in zip(fs.per_joint, ref.per_joint, strict=True):
                    np.testing.assert_array_equal(a.intervals, b.intervals)
            assert sets.count[k] == batch.count[i, k]


def test_feasible_sets_mapping():
    """feasible_arm_angles_all is a read-only mapping over the 8 GCs in GCS order."""
    arm = presets.iiwa14()
    pose = armangle.fk(arm, random_joints(arm, np.random.default_rng(32), 1))[0]
    sets = feasible_arm_angles_all(arm, pose)
    assert list(sets) == list(GCS) and len(sets) == 8
    assert sets["+-+"] is sets[(1, -1, 1)]
    assert (1, 1, 1) in sets and (1, 2, 1) not in sets and "bad" not in sets
    with pytest.raises(KeyError):
        sets[(1, 2, 1)]
    np.testing.assert_allclose(sets.measure, [fs.measure for fs in sets.values()], rtol=0, atol=1e-15)
    assert sets.feasible == tuple(gc for gc in GCS if not sets[gc].is_empty)
    assert dict(sets) == {gc: sets[gc] for gc in GCS}
    assert "FeasibleSets(" in repr(sets)
    # The general path (limits given: a FeasibleBatch inside) reads the same as the flat one.
    general = feasible_arm_angles_all(arm, pose, limits=arm.joint_limits)
    for gc in GCS:
        np.testing.assert_array_equal(general[gc].intervals, sets[gc].intervals)
        np.testing.assert_array_equal(general[gc].binding, sets[gc].binding)
    np.testing.assert_array_equal(general.count, sets.count)
    np.testing.assert_array_equal(general.intervals, sets.intervals)
    for field in sets.batch._fields:
        np.testing.assert_array_equal(getattr(sets.batch, field),
                                      getattr(feasible_arm_angles_batch(arm, pose), field))
    with pytest.raises(TypeError):
        sets[(1, 1, 1)] = sets[(1, 1, 1)]  # type: ignore[index]
