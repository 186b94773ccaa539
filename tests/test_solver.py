"""The minimal-disturbance arm angle (armangle.solve): reproduction from its own joints,
global optimality against dense sampling and against IPOPT, the joint-limit objective
against an independent trace objective, margins, other robots, attitude bounds, errors."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.arm.intervals import IntervalSet
from armangle.search.solver import attitude_feasible_arm_angles_all, solve
from armangle.space.baseline import ipopt_full

from .helpers import POSE_TOL, random_joints

#: The refined optimum must not be worse than any sample of a 0.1 deg grid by more
#: than round-off of the objective (|delta_q| ~ 0.1 computed to ~1e-15).
OBJ_TOL = 1e-12
#: That grid [rad].
DENSE_STEP = np.radians(0.1)
#: "Never worse than IPOPT's best" (issue 4), in |delta_q|.
IPOPT_TOL = 1e-9
#: Standard-DH twists of the SRS core, written out here (not imported) for the
#: independent trace objective.
ALPHA = np.array([-np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0])


@pytest.fixture(scope="module")
def robot():
    return presets.zhou2015_space()


def _tasks(arm, n, seed):
    rng = np.random.default_rng(seed)
    return armangle.fk(arm, rng.uniform(arm.lower, arm.upper, size=(n, 7)))


def _dq(robot, q_start, q):
    """|delta_q| of one move, evaluated directly."""
    return float(armangle.attitude_disturbance(robot, q_start, q))


def _dense_min(robot, pose, q0, fs, gc, step=DENSE_STEP):
    grid = fs.grid(step)
    if not grid.size:
        return np.inf
    c = armangle.disturbance_curve(robot, pose, q0, grid, gc)
    return float(np.nanmin(c.delta_q_norm))


def _circ(a, b):
    """Circular distance of angles [rad]."""
    return np.abs(np.mod(np.asarray(a) - b + np.pi, 2 * np.pi) - np.pi)


def _dh_rot(theta):
    """Rz(theta_i) Rx(alpha_i) for DH angles (..., 7), shape (..., 7, 3, 3)."""
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = np.round(np.cos(ALPHA)), np.round(np.sin(ALPHA))
    z = np.zeros_like(c)
    return np.stack([np.stack([c, -s * ca, s * sa], -1),
                     np.stack([s, c * ca, -c * sa], -1),
                     np.stack([z, z + sa, z + ca], -1)], -2)


def _mean_trace(arm, pose, psi, gc):
    """(trace(R_s R_s^dT) + trace(R_w R_w^dT)) / 2 from the IK joints themselves, with
    R^d the rotations at mid-range (the sinusoid of Eqn. 3.7, evaluated directly)."""
    q = armangle.ik(arm, pose, psi, gc).q
    r = _dh_rot(arm.dh_from_joints(q))
    rd = _dh_rot(arm.dh_from_joints(arm.mid_range))
    rs = r[..., 0, :, :] @ r[..., 1, :, :] @ r[..., 2, :, :]
    rw = r[..., 4, :, :] @ r[..., 5, :, :] @ r[..., 6, :, :]
    rsd, rwd = rd[0] @ rd[1] @ rd[2], rd[4] @ rd[5] @ rd[6]
    return 0.5 * ((rs * rsd).sum(axis=(-1, -2)) + (rw * rwd).sum(axis=(-1, -2)))


def test_paper_case_reproduces_from_its_joints(robot):
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    s = solve(robot, pose, q0)
    assert s.objective_name == "disturbance" and s.gc in armangle.GCS
    assert np.abs(armangle.fk(robot.arm, s.q) - pose).max() < POSE_TOL
    assert robot.arm.within_limits(s.q, tol=1e-9)
    assert _dq(robot, q0, s.q) == pytest.approx(s.objective, rel=0, abs=1e-14)
    assert s.arm_angle in s.feasible[s.gc]
    # Global: no sample of a 0.1 deg grid of any non-empty GC's feasible set (computed
    # here afresh, not taken from the solution) is better by more than OBJ_TOL.
    seen = 0
    for gc, fs in armangle.feasible_arm_angles_all(robot.arm, pose).items():
        assert fs.isclose(s.feasible[gc])
        if fs.is_empty:
            continue
        seen += 1
        assert s.objective <= _dense_min(robot, pose, q0, fs, gc) + OBJ_TOL
    assert seen >= 2
    print(f"\npsi_opt = {np.degrees(s.arm_angle):.4f} deg, GC {s.gc}, |delta_q| = {s.objective:.6f}"
          f" (paper: -96.452 deg, 0.1556); {s.stats}")


@pytest.mark.parametrize("seed", [0, 1])
def test_global_over_dense_sampling(robot, seed):
    """On every GC and interval, no sample of a 0.1 deg grid beats the result."""
    q0 = presets.zhou2015_q_start()
    for pose in _tasks(robot.arm, 3, seed):
        s = solve(robot, pose, q0)
        for gc, fs in s.feasible.items():
            if fs.is_empty:
                continue
            assert s.objective <= _dense_min(robot, pose, q0, fs, gc) + OBJ_TOL
        for cand in s.candidates:
            lo, hi = cand.interval
            assert lo - 1e-7 <= cand.arm_angle <= hi + 1e-7
            sub = IntervalSet([cand.interval])
            assert cand.objective <= _dense_min(robot, pose, q0, sub, cand.gc) + OBJ_TOL


def test_interior_optimum_is_stationary(robot):
    """Where the best point of an interval is interior, d|dq|/dpsi vanishes there:
    a central difference of 1e-5 rad sees no descent beyond the second-order term."""
    q0 = presets.zhou2015_q_start()
    seen = 0
    for pose in _tasks(robot.arm, 6, 3):
        for c in solve(robot, pose, q0).candidates:
            if c.at_endpoint:
                continue
            h = 1e-5
            pts = [c.arm_angle - h, c.arm_angle + h]
            vals = armangle.disturbance_curve(robot, pose, q0, pts, c.gc).delta_q_norm
            assert (vals >= c.objective - 1e-13).all()
            seen += 1
    assert seen > 0


@pytest.mark.slow
def test_never_worse_than_ipopt(robot):
    """Paper case and random tasks: the arm-angle optimum is at most IPOPT's best
    (exact and limited-memory Hessian, q_start and 3 random initial guesses each).
    IPOPT must succeed from q_start on the paper case and at least once per pose and
    mode, so that the comparison is never vacuous."""
    q0 = presets.zhou2015_q_start()
    poses = np.concatenate([presets.zhou2015_target()[None], _tasks(robot.arm, 3, 4)])
    rng = np.random.default_rng(5)
    for p, pose in enumerate(poses):
        s = solve(robot, pose, q0)
        for mode in ("exact", "limited-memory"):
            res = ipopt_full(robot, pose, q0, initial_guesses=3, rng=rng, hessian=mode)
            assert len(res.runs) == 4
            if p == 0:
                assert res.runs[0].success, (mode, res.runs[0].status)
            ok = [run for run in res.runs if run.success]
            assert ok, (p, mode, [run.status for run in res.runs])
            for run in ok:
                # Independently of IPOPT's report: pose and limits hold at 1e-8.
                assert np.abs(armangle.fk(robot.arm, run.q) - pose).max() < 1e-8
                assert robot.arm.within_limits(run.q, tol=1e-8)
                assert s.objective <= run.objective + IPOPT_TOL


#: Joints of a random task (seed 99, draw 28) whose optimum lies 2 deg inside an end
#: of a 16 deg interval, between the end and the first grid sample after it.
Q_MIN_NEAR_END = np.array([0.1339477135245768, -0.7169396171664317, 1.1135571597497558, 2.104144712265646,
                           2.0439155470737225, -1.896537828658541, 0.9387039125987737])


@pytest.mark.parametrize("case", ["random task", "paper case, margin 0.05"])
def test_minimum_between_an_interval_end_and_the_next_sample(robot, case):
    """Random task: the result must not be worse than a 0.1 deg grid of its feasible
    sets (it is, by 6.8e-5: 0.048069 at the end 5.601 deg, 0.048001 at 7.60 deg).
    Paper case: the plain optimum keeps every joint 0.08 rad from its limits, so with
    a margin of 0.05 it is still feasible and still optimal (found: 0.073346 at the
    interval end 19.03 deg instead of 0.073305 at 20.61 deg)."""
    q0 = presets.zhou2015_q_start()
    if case == "random task":
        pose = armangle.fk(robot.arm, Q_MIN_NEAR_END)
        s = solve(robot, pose, q0)
        dense = min(_dense_min(robot, pose, q0, fs, gc) for gc, fs in s.feasible.items())
        assert s.objective <= dense + OBJ_TOL
    else:
        pose, m = presets.zhou2015_target(), 0.05
        plain = solve(robot, pose, q0)
        assert (plain.q >= robot.arm.lower + m).all() and (plain.q <= robot.arm.upper - m).all()
        assert solve(robot, pose, q0, margin=m).objective <= plain.objective + OBJ_TOL


def test_margin_keeps_joints_away_from_limits(robot):
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    m = np.radians(5.0)
    s = solve(robot, pose, q0, margin=m)
    assert (s.q >= robot.arm.lower + m - 1e-9).all() and (s.q <= robot.arm.upper - m + 1e-9).all()
    plain = solve(robot, pose, q0)
    assert s.objective >= plain.objective - 1e-15


def test_margin_is_an_arm_with_narrowed_limits(robot):
    """solve(..., margin=m) is the same problem as an arm whose limits are moved
    inward by m: same GC, arm angle, objective and joints, the joints within the
    narrowed limits; the searched sets are those of the narrowed arm. The poses have
    joints near their limits, and for some of them the margin moves the optimum (of
    both objectives), so that the comparison is not one of unchanged results."""
    m = 0.01
    arm = robot.arm
    narrow = robot.replace(arm=arm.replace(lower=arm.lower + m, upper=arm.upper - m))
    q0 = presets.zhou2015_q_start()
    near = armangle.fk(arm, random_joints(arm, np.random.default_rng(5), 3, near_limit_fraction=1.0))
    moved = {"disturbance": 0, "joint_limits": 0}
    for pose in np.concatenate([presets.zhou2015_target()[None], near]):
        for objective in moved:
            a = solve(robot, pose, q0, objective, margin=m)
            b = solve(narrow, pose, q0, objective)
            assert a.gc == b.gc
            assert a.arm_angle == pytest.approx(b.arm_angle, abs=1e-12)
            assert a.objective == pytest.approx(b.objective, rel=0, abs=1e-14)
            np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
            assert narrow.arm.within_limits(a.q, tol=1e-9)
            for gc in a.feasible:
                assert a.feasible[gc].isclose(b.feasible[gc], tol=1e-12)
            plain = solve(robot, pose, q0, objective)
            moved[objective] += abs(plain.arm_angle - a.arm_angle) > 1e-6
    assert min(moved.values()) >= 1, moved


def test_another_space_robot_shares_the_compiled_functions(robot):
    """A new SpaceRobot (a payload in link 7) solves with the same compiled functions
    and gets its own objective: different from the original robot's, equal to its own
    |delta_q| evaluated directly; the original robot's result is unchanged after."""
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    before = solve(robot, pose, q0)
    heavy = robot.replace(link_mass=robot.link_mass + np.r_[np.zeros(6), 50.0])
    s = solve(heavy, pose, q0)
    assert np.abs(armangle.fk(heavy.arm, s.q) - pose).max() < POSE_TOL
    assert _dq(heavy, q0, s.q) == pytest.approx(s.objective, rel=0, abs=1e-14)
    assert abs(s.objective - before.objective) > 1e-3
    # Its optimum is the heavy robot's, not the original's, on a dense grid too.
    for gc, fs in s.feasible.items():
        if not fs.is_empty:
            assert s.objective <= _dense_min(heavy, pose, q0, fs, gc) + OBJ_TOL
    after = solve(robot, pose, q0)
    assert after.objective == before.objective and after.arm_angle == before.arm_angle


@pytest.mark.parametrize("preset", ["zhou2015", "iiwa14"])
def test_joint_limit_objective(robot, preset):
    """The objective is 3 - (mean trace objective) of the returned joints, evaluated
    here from armangle.ik and mid-range rotations; the arm angle is the argmax of that
    trace objective over a 0.01 deg grid of every GC's feasible set.

    The trace objective depends only on GC4 (a GC2 or GC6 flip gives the same shoulder
    or wrist rotation), so GCs that differ only there tie: the grid argmax fixes the
    arm angle and the elbow sign, not GC2/GC6."""
    arm = getattr(presets, preset)()
    poses = [presets.zhou2015_target()] if preset == "zhou2015" else []
    poses += list(_tasks(arm, 3, 11))
    step = np.radians(0.01)
    for pose in poses:
        s = solve(arm, pose, objective="joint_limits")
        assert s.objective_name == "joint_limits"
        value = float(_mean_trace(arm, pose, s.arm_angle, s.gc))
        assert s.objective == pytest.approx(3.0 - value, rel=0, abs=1e-12)
        np.testing.assert_allclose(armangle.ik(arm, pose, s.arm_angle, s.gc).q, s.q, rtol=0, atol=1e-12)
        best, best_psi, best_gc = -np.inf, np.nan, None
        for gc, fs in armangle.feasible_arm_angles_all(arm, pose).items():
            if fs.is_empty:
                continue
            grid = fs.grid(step)
            f = _mean_trace(arm, pose, grid, gc)
            i = int(np.argmax(f))
            if f[i] > best:
                best, best_psi, best_gc = float(f[i]), float(grid[i]), gc
        # No grid point of any GC beats the result; the grid's best is within one step.
        assert best <= value + 1e-12
        assert _circ(best_psi, s.arm_angle) <= step
        assert best_gc[1] == s.gc[1]
        # No other GC's limit-avoiding choice scores better.
        assert s.objective == min(c.objective for c in s.candidates)
    with pytest.raises(TypeError, match="SpaceRobot"):
        solve(robot.arm, presets.zhou2015_target())


def test_attitude_feasible_sets_against_sampling(robot):
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    bound = 0.09
    sets = attitude_feasible_arm_angles_all(robot, pose, q0, bound)
    fsets = armangle.feasible_arm_angles_all(robot.arm, pose)
    assert set(sets) == set(armangle.GCS)
    for gc, att in sets.items():
        fs = fsets[gc]
        if fs.is_empty:
            assert att.is_empty
            continue
        grid = fs.grid(np.radians(0.05))
        c = armangle.disturbance_curve(robot, pose, q0, grid, gc)
        inside = att.contains(grid, tol=1e-9)
        # Members meet the bound; samples well within the bound are members.
        assert (c.delta_q_norm[inside] <= bound + 1e-9).all()
        assert inside[c.delta_q_norm < bound - 1e-9].all()
        # Endpoints inside the feasible set's interior are roots of |dq| = bound.
        for lo, hi in att:
            for e in (lo, hi):
                if np.abs(fs.intervals - e).min() > 1e-9:
                    val = armangle.disturbance_curve(robot, pose, q0, [e], gc).delta_q_norm[0]
                    assert abs(val - bound) < 1e-9


def test_attitude_bound_in_solve(robot):
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    s = solve(robot, pose, q0, "joint_limits", attitude_bound=0.09)
    assert _dq(robot, q0, s.q) <= 0.09 + 1e-9
    best = solve(robot, pose, q0)
    with pytest.raises(armangle.AttitudeBoundError, match="smallest reachable") as err:
        solve(robot, pose, q0, attitude_bound=0.5 * best.objective)
    assert err.value.smallest == pytest.approx(best.objective, abs=1e-12)


def test_empty_feasible_set_names_joints(robot):
    with pytest.raises(armangle.EmptyFeasibleSetError, match="joints 4"):
        solve(robot, presets.zhou2015_target(), gcs=[(1, -1, 1), (1, -1, -1)])
    with pytest.raises(ValueError, match="objective"):
        solve(robot, presets.zhou2015_target(), objective="fastest")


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
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    q0r = sign * (q0 - off)
    a, b = solve(robot, pose, q0), solve(remapped, pose, q0r)
    assert b.gc == a.gc and b.arm_angle == pytest.approx(a.arm_angle, abs=1e-9)
    assert b.objective == pytest.approx(a.objective, abs=1e-12)
    np.testing.assert_allclose(sign * b.q + off, a.q, atol=1e-9)


def test_singularity_margin_keeps_the_optimum_away_from_singular_joints():
    """With the paper's section-5 margins (theta_4 30 deg from 0 and 180, theta_2 and
    theta_6 10 deg from 0 and 180), the optimum's joints keep them, it is no better than
    the unconstrained optimum, and every GC's searched set lies inside its plain set."""
    robot, pose, q0 = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    margins = np.radians([0, 10, 0, 30, 0, 10, 0])
    free = armangle.solve(robot, pose, q0)
    kept = armangle.solve(robot, pose, q0, singularity_margin=margins)
    theta = np.abs(robot.arm.dh_from_joints(kept.q))
    for j in (1, 3, 5):
        assert margins[j] - 1e-9 <= theta[j] <= np.pi - margins[j] + 1e-9
    assert kept.objective >= free.objective - 1e-12
    for gc, fs in kept.feasible.items():
        assert (fs & free.feasible[gc]).isclose(fs, tol=1e-12)
