"""The feasible band of a pose sequence and globally planned arm-angle profiles
(armangle.feasible_band, armangle.plan_path).

Checked against what the planner does not use: forward kinematics of the returned joints,
dense IK sampling for the band's sets and joins, per-pose minima of a node cost over densely
sampled feasible sets for the global optimum, and joint paths that are themselves within the
bound as witnesses that a profile exists.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import armangle
import armangle.arm.intervals
from armangle import GCS, _core, presets
from armangle.arm.kinematics import ik_all
from armangle.paths.costs import LimitCost
from armangle.paths.graph import SPLITS, best_per_target, step_pairs

from .helpers import check_joint_path, examples, line_path

Q_START = np.array([0.2, 0.6, -0.3, 1.1, 0.4, -0.7, 0.5])
#: Examples of the witness property (each plans a path of up to 11 poses, 0.01-1 s).
EXAMPLES = 30 if os.environ.get("ARMANGLE_QUICK") else 150


@pytest.fixture(scope="module")
def iiwa():
    return presets.iiwa14()


_line = line_path


def _check(arm, plan, q0, poses, step):
    # From a singular start the plan may first move along the start pose's self-motion (the
    # tool held still, armangle.paths.start): each of its steps within the bound as well, and
    # the path's first step leaves from its last row.
    motion = plan.start_motion if plan.start_motion is not None else np.asarray(q0)[None]
    np.testing.assert_array_equal(motion[0], q0)
    assert (np.abs(np.diff(motion, axis=0)) <= step).all()
    assert np.abs(armangle.fk(arm, motion) - armangle.fk(arm, q0)).max() < 1e-9
    check_joint_path(arm, motion[-1], plan.q, poses, step)
    n = plan.q.shape[0]
    # The reported arm angles and GCs give the returned joints back (away from singular
    # points, where the split is the planner's choice).
    for k in range(n):
        sol = armangle.ik(arm, poses[k], plan.arm_angle[k], tuple(plan.gc[k]), seed=plan.q[k])
        assert np.abs(sol.q - plan.q[k]).max() < 1e-6


def test_band_sets_are_the_per_pose_sets(iiwa):
    poses = _line(iiwa, Q_START, (0.1, 0.2, -0.1), 7)
    band = armangle.feasible_band(iiwa, poses)
    assert len(band) == 7 and band.measure.shape == (7, 8) and band.feasible.all()
    for k in (0, 3, 6):
        one = armangle.feasible_arm_angles_all(iiwa, poses[k])
        for g in GCS:
            np.testing.assert_array_equal(band.select(k, g).intervals, one[g].intervals)


def test_band_joins_are_where_theta_2_comes_nearest_zero(iiwa):
    """The closed-form least |theta_2| and its arm angle against dense IK sampling."""
    qs = np.linspace([0.2, 0.3, 0.3, 1.0, 0.1, 0.5, 0.4], [0.3, -0.3, 0.4, 1.1, 0.1, 0.5, 0.4], 9)
    band = armangle.feasible_band(iiwa, armangle.fk(iiwa, qs))
    psi = np.linspace(-np.pi, np.pi, 200001)
    for k in range(9):
        theta2 = np.abs(ik_all(iiwa, armangle.fk(iiwa, qs[k]), psi).q[:, 0, 1])  # GC (1, 1, 1)
        i = int(np.argmin(theta2))
        # Sampling at 3e-5 rad: theta_2 is ~linear near its minimum, so the sampled minimum is
        # above the true one by at most its slope (< 1) times the half spacing.
        assert band.near_angle[k, 0, 0] == pytest.approx(theta2[i], abs=2e-5)
        assert abs(armangle.arm.intervals.wrap_angle(band.near_arm_angle[k, 0, 0] - psi[i])) < 1e-3
    joins = band.joins(np.radians(2.0))
    assert joins and all(j.twin == (-j.gc[0], j.gc[1], j.gc[2]) and j.side == "shoulder 0" for j in joins)
    assert {j.index for j in joins} <= {3, 4, 5}  # theta_2 of the joint path is within 0.11 rad of 0 there


def test_smooth_line_plan_is_verified_and_no_worse_than_the_walk(iiwa):
    poses = _line(iiwa, Q_START, (0.05, -0.1, -0.05), 30)
    plan = armangle.plan_path(iiwa, poses, Q_START, max_step=0.1)
    walk = armangle.track(iiwa, poses, Q_START, max_step=0.1)
    assert plan.complete and plan.stop is None and plan.q.shape == (30, 7)
    _check(iiwa, plan, Q_START, poses, 0.1)
    # The plan's online candidate steps by the certified ik_nearest (each step within its gap,
    # 1e-9 rad, of the nearest); track by the compiled nearest walk: the two may differ by up to
    # a gap per step (found: 1.6e-11 over 30 steps after the lazy search).
    assert plan.cost <= walk.cost + len(poses) * 1e-9
    length = np.linalg.norm(np.diff(np.vstack([Q_START, plan.q]), axis=0), axis=1).sum()
    assert plan.cost == pytest.approx(length, rel=1e-12)


def test_limits_cost_is_globally_optimal_with_a_loose_bound(iiwa):
    """With a bound no step can break (every joint's range), the best limits profile is each
    pose's own best state: the per-pose minimum of the node cost over its 8 feasible sets,
    sampled at 1e-4 rad (the sampled minimum is above the true one by O(h^2))."""
    poses = _line(iiwa, Q_START, (0.1, 0.05, -0.05), 5)
    plan = armangle.plan_path(iiwa, poses, Q_START, max_step=iiwa.upper - iiwa.lower, cost="joint_limits")
    cost = LimitCost(iiwa)
    psi = np.arange(-np.pi, np.pi, 1e-4)
    best = 0.0
    for k in range(5):
        sol = ik_all(iiwa, poses[k], psi)
        node = cost.node(sol.q, None)
        best += np.where(sol.within_limits, node, np.inf).min()
    assert plan.complete
    assert plan.cost <= best + 1e-9
    assert plan.cost >= best - 1e-6  # not below the dense minimum by more than its O(h^2) error


def test_plan_completes_where_the_greedy_walk_meets_a_dead_end(iiwa):
    arm = iiwa.replace(lower=np.r_[-0.6, iiwa.lower[1:]], upper=np.r_[0.6, iiwa.upper[1:]])
    angles = np.linspace(0.0, 2.5, 80)
    rz = np.zeros((80, 4, 4))
    c, s = np.cos(angles), np.sin(angles)
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1] = c, -s, s, c
    rz[:, 2, 2] = rz[:, 3, 3] = 1.0
    path = rz @ armangle.fk(arm, Q_START)
    band = armangle.feasible_band(arm, path)
    first = int(np.flatnonzero(~band.feasible)[0])
    assert not armangle.track(arm, path[:first], Q_START, max_step=0.1).complete
    plan = armangle.plan_path(arm, path[:first], Q_START, max_step=0.1)
    assert plan.complete
    _check(arm, plan, Q_START, path, 0.1)
    # On the whole path it stops at the first pose with no in-limit solution, and says so.
    whole = armangle.plan_path(arm, path, Q_START, max_step=0.1)
    assert whole.stop.kind == "joint_limits" and whole.stop.index == first and 1 in whole.stop.joints
    assert not ik_all(arm, path[first], np.linspace(-np.pi, np.pi, 20001)).within_limits.any()


def test_certificate_bound_is_exact_from_the_state_it_names(iiwa):
    q1 = Q_START + np.r_[0.3, 0, 0, 0, 0, 0, 0]
    path = armangle.fk(iiwa, np.stack([Q_START, q1]))
    plan = armangle.plan_path(iiwa, path, Q_START, max_step=0.05)
    stop = plan.stop
    assert not plan.complete and stop.kind == "step_bound" and stop.index == 1 and stop.states >= 1
    assert plan.q.shape == (1, 7)
    end = plan.q[-1]
    assert armangle.track(iiwa, path[1:], end, max_step=stop.min_step * (1 + 1e-6)).complete
    assert not armangle.track(iiwa, path[1:], end, max_step=stop.min_step * (1 - 1e-6)).complete


def test_per_joint_bounds_and_certificate(iiwa):
    q1 = Q_START + np.r_[0.3, 0, 0, 0, 0, 0, 0.2]
    path = armangle.fk(iiwa, np.stack([Q_START, q1]))
    steps = np.array([0.05, 0.2, 0.2, 0.2, 0.2, 0.2, 0.02])
    plan = armangle.plan_path(iiwa, path, Q_START, max_step=steps)
    assert plan.stop.kind == "step_bound" and plan.stop.min_step.shape == (7,)
    factor = plan.stop.min_step / steps
    np.testing.assert_allclose(factor, factor[0], rtol=1e-12)  # one common factor
    assert armangle.plan_path(iiwa, path[1:], plan.q[-1], max_step=plan.stop.min_step * (1 + 1e-6)).complete


def test_switch_through_theta_2_zero(iiwa):
    qs = np.linspace([0.2, 0.5, 0.3, 1.0, 0.1, 0.5, 0.4], [0.3, -0.5, 0.4, 1.1, 0.1, 0.5, 0.4], 40)
    poses = armangle.fk(iiwa, qs)
    plan = armangle.plan_path(iiwa, poses, qs[0], max_step=0.1)
    assert plan.complete
    _check(iiwa, plan, qs[0], poses, 0.1)
    assert [s[1:] for s in plan.switches] == [((1, 1, 1), (-1, 1, 1))]
    k = plan.switches[0][0]
    assert plan.q[k - 1, 1] > 0 > plan.q[k, 1]  # theta_2 changes sign at the switch, continuously


def test_compiled_relaxation_equals_the_pairs_it_skips():
    """The native step of the dynamic programme (_core.relax) (length and node-only costs) against the
    explicit pairs within the bound and their per-target minimum, on random states with a
    third of the sources unreached."""
    rng = np.random.default_rng(3)
    q_from, q_to = rng.uniform(-0.5, 0.5, (400, 7)), rng.uniform(-0.5, 0.5, (300, 7))
    c_from = np.where(rng.random(400) < 0.33, np.inf, rng.random(400))
    node = rng.random(300)
    step = np.full(7, 0.28)
    for weight in (0.0, 1.0):
        key = 2
        order = np.argsort(q_from[:, key], kind="stable")
        best, back = _core.relax(q_from, c_from, order, q_from[order, key], key, q_to, node, step, weight)
        reached = np.flatnonzero(np.isfinite(c_from))
        ia, ib = step_pairs(q_from[reached], q_to, step)
        ia = reached[ia]
        c = c_from[ia] + weight * np.linalg.norm(q_to[ib] - q_from[ia], axis=1) + node[ib]
        ref, ref_back = best_per_target(ia, ib, c, 300)
        assert np.isfinite(ref).sum() > 50 and np.isinf(ref).sum() > 10  # both cases occur
        np.testing.assert_allclose(best, ref, rtol=1e-15, atol=0)
        assert (back[np.isfinite(ref)] >= 0).all() and (back[np.isinf(ref)] == -1).all()


def test_callable_cost(iiwa):
    poses = _line(iiwa, Q_START, (0.05, -0.1, -0.05), 8)
    a = armangle.plan_path(iiwa, poses, Q_START, max_step=0.1, cost="length")
    b = armangle.plan_path(iiwa, poses, Q_START, max_step=0.1,
                           cost=lambda qa, qb: np.linalg.norm(qb - qa, axis=1))
    _check(iiwa, b, Q_START, poses, 0.1)
    # The same cost through a callable (sampled walk, pairs in numpy) and built in (compiled):
    # equal to the refinement's tolerance (bounded search to 1e-10 rad of psi).
    assert b.cost == pytest.approx(a.cost, rel=1e-7)
    with pytest.raises(armangle.InvalidArgumentError, match="non-finite"):
        armangle.plan_path(iiwa, poses, Q_START, cost=lambda qa, qb: np.full(len(qa), np.nan))


def test_disturbance_cost_on_a_space_robot():
    robot = presets.zhou2015_space()
    q = np.radians([20.0, 40.0, -30.0, 100.0, 25.0, 50.0, 10.0])
    poses = _line(robot.arm, q, (0.1, 0.05, -0.05), 6)
    plan = armangle.plan_path(robot, poses, q, max_step=0.2, cost="disturbance", resolution=np.radians(2.0))
    walk = armangle.track(robot, poses, q, max_step=0.2, cost="disturbance")
    assert plan.complete and plan.cost <= walk.cost + 1e-12
    _check(robot.arm, plan, q, poses, 0.2)


def test_bad_arguments(iiwa):
    poses = _line(iiwa, Q_START, (0.01, 0.0, 0.0), 3)
    for bad in (0.0, -1.0, np.nan, np.ones(6), "x"):
        with pytest.raises(armangle.InvalidArgumentError, match="max_step"):
            armangle.plan_path(iiwa, poses, Q_START, max_step=bad)
    with pytest.raises(armangle.InvalidArgumentError, match="resolution"):
        armangle.plan_path(iiwa, poses, Q_START, resolution=0.0)
    with pytest.raises(armangle.InvalidArgumentError, match="SpaceRobot"):
        armangle.plan_path(iiwa, poses, Q_START, cost="disturbance")
    with pytest.raises(armangle.InvalidArgumentError, match="cost"):
        armangle.plan_path(iiwa, poses, Q_START, cost="fastest")
    with pytest.raises(armangle.exceptions.ShapeError):
        armangle.plan_path(iiwa, poses[0], Q_START)
    with pytest.raises(armangle.exceptions.ShapeError):
        armangle.plan_path(iiwa, poses, Q_START[:6])
    with pytest.raises(armangle.exceptions.NonFiniteInputError):
        armangle.plan_path(iiwa, poses, np.r_[Q_START[:6], np.nan])
    with pytest.raises(armangle.InvalidArgumentError, match="index"):
        armangle.feasible_band(iiwa, poses).select(3, (1, 1, 1))
    unreachable = poses.copy()
    unreachable[1, :3, 3] = (3.0, 0.0, 0.0)
    plan = armangle.plan_path(iiwa, unreachable, Q_START)
    assert plan.stop.kind == "unreachable" and plan.stop.index == 1 and "outside" in plan.stop.message


# Joint values aimed at the singular set: exact zeros of theta_2 / theta_6, limits, +-pi.
_SPECIAL = st.sampled_from([0.0, 0.0, 1e-12, -1e-12, 1e-6])


@st.composite
def _joint_path(draw):
    """Two joint vectors of the iiwa (some joints exactly at singular values or limits) and
    the straight joint path between them. The elbow keeps 0.05 rad from stretched along the
    whole path (both ends' theta_4 of one sign, so the line never crosses 0): with theta_2 =
    theta_4 = theta_6 = 0 the self-motion is 3-D (psi and both splits), and the planner's
    states cover psi with one split per side (README, paths), so a witness moving both
    splits at once is not always matched there (a line from theta_4 = 1.5 to -0.6 with
    theta_2 = theta_6 = 0 is such a case: the planner stops at the stretched pose)."""
    arm = presets.iiwa14()
    ends = []
    elbow_sign = 1.0 if draw(st.booleans()) else -1.0
    for _ in range(2):
        q = np.array([draw(st.floats(float(lo) + 0.05, float(hi) - 0.05))
                      for lo, hi in zip(arm.lower, arm.upper, strict=True)])
        q[3] = elbow_sign * max(abs(q[3]), 0.05)
        for j in (1, 5):
            if draw(st.booleans()):
                q[j] = draw(_SPECIAL)
        if draw(st.integers(0, 3)) == 0:
            j = draw(st.sampled_from([0, 2, 4, 6]))
            q[j] = arm.upper[j] if draw(st.booleans()) else arm.lower[j]
        ends.append(q)
    n = draw(st.integers(4, 12))
    return arm, np.linspace(ends[0], ends[1], n)


@settings(max_examples=examples(EXAMPLES),
          suppress_health_check=[HealthCheck.too_slow])
@given(_joint_path())
# CI's case: a start with theta_2 = theta_6 = 0 and joint 3 on its limit, whose plan begins
# with the start pose's self-motion (the check once took the path's first step from q_start)
@example((presets.iiwa14(), np.c_[np.zeros((6, 2)), np.linspace(-np.radians(170.0), 0.0, 6),
                                  np.full((6, 1), -0.05), np.zeros((6, 3))]))
def test_a_witness_path_within_the_bound_means_a_complete_plan(case):
    """When the joint path itself keeps within the bound, a profile exists, and the planner
    must find one. (Its cost is not compared with the witness's: where theta_2 or theta_6
    stays at 0 the witness may move along the free split of theta_1 +- theta_3, which the
    planner's states, one split per arm angle, do not parametrize.)"""
    arm, qs = case
    poses = armangle.fk(arm, qs)
    # The states lie within a quarter of the bound of each other along psi (so 1.5 times the
    # witness's step leaves room for them to sit beside its joints), and at a singular point
    # they carry SPLITS samples of the joint sum's range: one spacing of those more.
    split_spacing = max(arm.upper[0] - arm.lower[0] + arm.upper[2] - arm.lower[2],
                        arm.upper[4] - arm.lower[4] + arm.upper[6] - arm.lower[6]) / SPLITS
    step = np.abs(np.diff(qs, axis=0)).max(axis=0).max() * 1.5 + split_spacing + 1e-3
    plan = armangle.plan_path(arm, poses[1:], qs[0], max_step=step)
    assert plan.complete, plan.stop
    _check(arm, plan, qs[0], poses[1:], step)


def test_every_representative_of_a_wide_joint_is_a_state(iiwa):
    """Joint 1 over [-3 pi, 3 pi]: each sampled joint-1 value appears at all three of its
    representatives."""
    from armangle.paths.graph import sample_band

    wide = iiwa.replace(lower=np.r_[-3 * np.pi, iiwa.lower[1:]], upper=np.r_[3 * np.pi, iiwa.upper[1:]])
    band = armangle.feasible_band(wide, armangle.fk(wide, Q_START)[None])
    states = sample_band(wide, band, np.radians(2.0), np.inf, 0)
    q1 = states.q[:, 0]
    assert q1.max() > 2 * np.pi and q1.min() < -2 * np.pi
    base = np.round(np.mod(q1, 2 * np.pi), 9)
    _, counts = np.unique(np.c_[base, states.gc, np.round(states.psi, 9)], axis=0, return_counts=True)
    assert (counts == 3).all()


def test_band_membership_at_pi_is_the_same_as_at_minus_pi(iiwa):
    band = armangle.feasible_band(iiwa, armangle.fk(iiwa, Q_START)[None])
    g = np.arange(8)
    np.testing.assert_array_equal(band.contains(0, np.pi, g), band.contains(0, -np.pi, g))
    with pytest.raises(armangle.InvalidArgumentError, match="integer"):
        band.contains(0.5, 0.0, 0)
