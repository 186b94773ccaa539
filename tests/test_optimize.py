"""The minimal-disturbance arm angle: reproduction from its own joints, global
optimality against dense sampling and against IPOPT, margins, attitude bounds, errors."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import models
from armangle.baseline import ipopt_full
from armangle.feasible import feasible_arm_angles, limit_avoiding_arm_angles
from armangle.optimize import AttitudeBoundError, attitude_feasible_arm_angles, solve

from .helpers import POSE_TOL

#: The refined optimum must not be worse than any sample of a 0.1 deg grid by more
#: than round-off of the objective (|delta_q| ~ 0.1 computed to ~1e-15).
OBJ_TOL = 1e-12
#: "Never worse than IPOPT's best" (issue 4), in |delta_q|.
IPOPT_TOL = 1e-9


@pytest.fixture(scope="module")
def robot():
    return models.zhou2015_space()


def _tasks(robot, n, seed):
    rng = np.random.default_rng(seed)
    arm = robot.arm
    return arm.fk(rng.uniform(arm.lower, arm.upper, size=(n, 7)))


def _dense_min(robot, pose, q0, fs, gc, step=np.radians(0.1)):
    grid = fs.grid(step)
    if not grid.size:
        return np.inf
    c = robot.disturbance_curve(pose, q0, grid, gc)
    return float(np.nanmin(c.delta_q_norm))


def test_paper_case_reproduces_from_its_joints(robot):
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    s = solve(robot, pose, q0)
    assert s.objective_name == "base_disturbance" and s.gc in armangle.GCS
    assert np.abs(robot.arm.fk(s.q) - pose).max() < POSE_TOL
    assert robot.arm.within_limits(s.q, tol=1e-9)
    assert float(robot.base_disturbance(q0, s.q)) == pytest.approx(s.objective, rel=0, abs=1e-14)
    assert s.arm_angle in s.feasible[s.gc]
    print(f"\npsi_opt = {np.degrees(s.arm_angle):.4f} deg, GC {s.gc}, |delta_q| = {s.objective:.6f}"
          f" (paper: -96.452 deg, 0.1556); {s.stats}")


@pytest.mark.parametrize("seed", [0, 1])
def test_global_over_dense_sampling(robot, seed):
    """On every GC and interval, no sample of a 0.1 deg grid beats the result."""
    q0 = models.zhou2015_q0()
    for pose in _tasks(robot, 3, seed):
        s = solve(robot, pose, q0)
        for gc, fs in s.feasible.items():
            if fs.is_empty:
                continue
            assert s.objective <= _dense_min(robot, pose, q0, fs, gc) + OBJ_TOL
        for cand in s.candidates:
            lo, hi = cand.interval
            assert lo - 1e-7 <= cand.arm_angle <= hi + 1e-7
            sub = armangle.intervals.IntervalSet([cand.interval])
            assert cand.objective <= _dense_min(robot, pose, q0, sub, cand.gc) + OBJ_TOL


def test_interior_optimum_is_stationary(robot):
    """Where the best point of an interval is interior, d|dq|/dpsi vanishes there:
    a central difference of 1e-5 rad sees no descent beyond the second-order term."""
    q0 = models.zhou2015_q0()
    seen = 0
    for pose in _tasks(robot, 6, 3):
        for c in solve(robot, pose, q0).candidates:
            if c.at_endpoint:
                continue
            h = 1e-5
            vals = robot.disturbance_curve(pose, q0, [c.arm_angle - h, c.arm_angle + h], c.gc).delta_q_norm
            assert (vals >= c.objective - 1e-13).all()
            seen += 1
    assert seen > 0


@pytest.mark.slow
def test_never_worse_than_ipopt(robot):
    """Paper case and random tasks: the arm-angle optimum is at most IPOPT's best
    (exact and limited-memory Hessian, q0 and 3 random starts each)."""
    q0 = models.zhou2015_q0()
    poses = np.concatenate([models.zhou2015_target()[None], _tasks(robot, 3, 4)])
    rng = np.random.default_rng(5)
    for pose in poses:
        s = solve(robot, pose, q0)
        for mode in ("exact", "limited-memory"):
            res = ipopt_full(robot, pose, q0, 3, rng=rng, hessian=mode)
            for run in res.runs:
                if run.success:
                    # Independently of IPOPT's report: pose and limits hold at 1e-8.
                    assert np.abs(robot.arm.fk(run.q) - pose).max() < 1e-8
                    assert robot.arm.within_limits(run.q, tol=1e-8)
                    assert s.objective <= run.objective + IPOPT_TOL


def test_margin_keeps_joints_away_from_limits(robot):
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    m = np.radians(5.0)
    s = solve(robot, pose, q0, margin=m)
    assert (s.q >= robot.arm.lower + m - 1e-9).all() and (s.q <= robot.arm.upper - m + 1e-9).all()
    plain = solve(robot, pose, q0)
    assert s.objective >= plain.objective - 1e-15


def test_joint_limit_objective(robot):
    pose = models.zhou2015_target()
    s = solve(robot.arm, pose, objective="joint_limits")
    star, feas = limit_avoiding_arm_angles(robot.arm, pose)
    k = armangle.GCS.index(s.gc)
    # The sinusoid of Eqn. 3.7 falls with the circular distance from psi*, so its best
    # feasible point is the nearest feasible psi: the closed form of feasible.py.
    assert s.arm_angle == pytest.approx(feas[k], abs=1e-12)
    assert 0.0 <= s.objective <= 6.0
    # No other GC's limit-avoiding choice scores better.
    assert s.objective == min(c.objective for c in s.candidates)
    with pytest.raises(TypeError, match="SpaceRobot"):
        solve(robot.arm, pose)


def test_attitude_feasible_sets_against_sampling(robot):
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    bound = 0.09
    sets = attitude_feasible_arm_angles(robot, pose, q0, bound)
    fsets = feasible_arm_angles(robot.arm, pose)
    for gc, att in sets.items():
        fs = fsets[gc]
        if fs.is_empty:
            assert att.is_empty
            continue
        grid = fs.grid(np.radians(0.05))
        c = robot.disturbance_curve(pose, q0, grid, gc)
        inside = att.contains(grid, tol=1e-9)
        # Members meet the bound; samples well within the bound are members.
        assert (c.delta_q_norm[inside] <= bound + 1e-9).all()
        assert inside[c.delta_q_norm < bound - 1e-9].all()
        # Endpoints inside the feasible set's interior are roots of |dq| = bound.
        for lo, hi in att:
            for e in (lo, hi):
                if np.abs(fs.intervals - e).min() > 1e-9:
                    val = robot.disturbance_curve(pose, q0, [e], gc).delta_q_norm[0]
                    assert abs(val - bound) < 1e-9


def test_attitude_bound_in_solve(robot):
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    s = solve(robot, pose, q0, "joint_limits", attitude_bound=0.09)
    assert float(robot.base_disturbance(q0, s.q)) <= 0.09 + 1e-9
    best = solve(robot, pose, q0)
    with pytest.raises(AttitudeBoundError, match="smallest reachable") as err:
        solve(robot, pose, q0, attitude_bound=0.5 * best.objective)
    assert err.value.smallest == pytest.approx(best.objective, abs=1e-12)


def test_empty_feasible_set_names_joints(robot):
    with pytest.raises(armangle.EmptyFeasibleSetError, match="joints 4"):
        solve(robot, models.zhou2015_target(), gcs=[(1, -1, 1), (1, -1, -1)])
    with pytest.raises(ValueError, match="objective"):
        solve(robot, models.zhou2015_target(), objective="fastest")


@pytest.mark.slow
def test_remapped_joint_coordinates_give_the_same_optimum(robot):
    """The same physical robot with joint signs and offsets (as a URDF import makes):
    the optimum is the same arm angle and objective, in the remapped coordinates."""
    arm = robot.arm
    sign = np.array([1.0, -1.0, 1.0, 1.0, -1.0, 1.0, 1.0])
    off = np.array([0.3, 0.0, 0.0, 0.0, -0.5, 0.0, 0.2])
    lo = np.where(sign > 0, arm.lower - off, off - arm.upper)
    hi = np.where(sign > 0, arm.upper - off, off - arm.lower)
    remapped = robot.replace(arm=arm.replace(lower=lo, upper=hi, joint_sign=sign, joint_offset=off))
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    q0r = sign * (q0 - off)
    a, b = solve(robot, pose, q0), solve(remapped, pose, q0r)
    assert b.gc == a.gc and b.arm_angle == pytest.approx(a.arm_angle, abs=1e-9)
    assert b.objective == pytest.approx(a.objective, abs=1e-12)
    np.testing.assert_allclose(sign * b.q + off, a.q, atol=1e-9)
