"""The full 7-joint IPOPT baseline: one NLP for every robot, checked independently."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.space.baseline import (
    BaselineResult,
    StartResult,
    build_nlp,
    constraint_violation,
    ipopt_full,
    solve_nlp,
)

#: A successful run meets the pose and the limits to this (IPOPT's tolerances are
#: 1e-10; success is declared at a violation of 1e-8) [m, rad, 1].
SOLUTION_TOL = 1e-8


@pytest.fixture(scope="module")
def robot():
    return presets.zhou2015_space()


def _check_solution(robot, pose, q_start, run, limits=None):
    """A successful run checked without IPOPT's report: FK against the pose,
    the limits, the violation recomputed, and the objective evaluated directly."""
    lim = robot.arm.joint_limits if limits is None else limits
    assert np.abs(armangle.fk(robot.arm, run.q) - pose).max() < SOLUTION_TOL
    assert (run.q >= lim.lower - SOLUTION_TOL).all() and (run.q <= lim.upper + SOLUTION_TOL).all()
    assert constraint_violation(robot, pose, run.q) <= SOLUTION_TOL
    objective = float(armangle.attitude_disturbance(robot, q_start, run.q))
    assert objective == pytest.approx(run.objective, abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["exact", "limited-memory"])
def test_solutions_meet_constraints_and_report_failures(robot, mode):
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    res = ipopt_full(robot, pose, q0, initial_guesses=4, rng=np.random.default_rng(0), hessian=mode)
    assert len(res.runs) == 5 and res.hessian == mode
    assert res.best >= 0
    # The first run starts from q_start, the others from guesses within the limits.
    np.testing.assert_array_equal(res.runs[0].initial_guess, q0)
    assert all(robot.arm.within_limits(r.initial_guess) for r in res.runs)
    assert len({tuple(r.initial_guess) for r in res.runs}) == 5
    for run in res.runs:
        # IPOPT's own g and our independent check agree on the violation.
        assert constraint_violation(robot, pose, run.q) == pytest.approx(run.constraint_violation, abs=1e-9)
        if run.success:
            _check_solution(robot, pose, q0, run)
        else:
            assert run.status != "Solve_Succeeded" or run.constraint_violation > SOLUTION_TOL
    best = res.best_run
    assert best is not None and best.objective == min(r.objective for r in res.runs if r.success)


@pytest.mark.slow
def test_one_nlp_serves_every_robot_and_limits(robot):
    """build_nlp has no robot: the robot's numbers, the pose and q_start are
    parameters. From the arm-angle optimum of each robot, IPOPT stays there (a KKT
    point) with that robot's own objective; a payload changes the objective of the
    same joints; narrowed limits are respected. No NLP is rebuilt."""
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    nlp = build_nlp("exact")
    heavy = robot.replace(link_mass=robot.link_mass + np.r_[np.zeros(6), 50.0])
    for r in (robot, heavy):
        s = armangle.solve(r, pose, q0)
        run = solve_nlp(nlp, r, pose, q0, s.q)
        assert run.success, run.status
        _check_solution(r, pose, q0, run)
        # IPOPT started at the arm-angle optimum stays there: a KKT point of the full NLP.
        assert run.objective == pytest.approx(s.objective, abs=1e-9)
        np.testing.assert_allclose(run.q, s.q, atol=1e-5)
    # The same joints disturb the heavy robot's satellite differently.
    q = armangle.solve(robot, pose, q0).q
    light_run = solve_nlp(nlp, robot, pose, q0, q)
    heavy_run = solve_nlp(nlp, heavy, pose, q0, q)
    assert abs(heavy_run.objective - light_run.objective) > 1e-3
    # Narrowed limits (a margin of 0.2 rad) bind on the solution and are met.
    lim = robot.arm.joint_limits.inward(0.2)
    start = np.clip(q, lim.lower, lim.upper)
    run = solve_nlp(nlp, robot, pose, q0, start, limits=lim)
    assert run.success, run.status
    _check_solution(robot, pose, q0, run, limits=lim)
    assert np.minimum(run.q - lim.lower, lim.upper - run.q).min() < 1e-6
    assert run.objective >= light_run.objective - 1e-12
    assert build_nlp("exact") is nlp


def test_orientation_constraint_rejects_half_turns(robot):
    """A joint vector whose tool is turned 180 deg about its own z axis has a zero
    skew residual but violates trace >= 1."""
    arm = robot.arm
    q = arm.mid_range.copy()
    pose = armangle.fk(arm, q)
    flipped = pose.copy()
    flipped[:3, :3] = pose[:3, :3] @ np.diag([-1.0, -1.0, 1.0])
    assert constraint_violation(robot, flipped, q) == pytest.approx(2.0, abs=1e-9)
    assert constraint_violation(robot, pose, q) < 1e-12


def test_build_is_cached_and_validates(robot):
    assert build_nlp("limited-memory") is build_nlp("limited-memory")
    assert build_nlp("limited-memory").hessian == "limited-memory"
    with pytest.raises(ValueError, match="hessian"):
        build_nlp("newton")
    with pytest.raises(ValueError, match="rng"):
        ipopt_full(robot, presets.zhou2015_target(), presets.zhou2015_q_start(), 3)


def test_time_to_an_objective():
    def run(obj, ok, t):
        return StartResult(np.zeros(7), np.zeros(7), obj, 0.0, 1, "s", ok, t)

    res = BaselineResult((run(0.3, True, 1.0), run(0.1, False, 2.0), run(0.2, True, 4.0)), 2, "exact")
    assert res.total_time == 7.0
    assert res.time_to(0.25) == 7.0 and res.time_to(0.3) == 1.0
    assert res.time_to(0.15) is None  # the 0.1 run failed
