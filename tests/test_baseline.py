"""The full 7-joint IPOPT baseline."""

from __future__ import annotations

import numpy as np
import pytest

from armangle import models
from armangle.baseline import build_nlp, constraint_violation, ipopt_full


@pytest.fixture(scope="module")
def robot():
    return models.zhou2015_space()


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["exact", "limited-memory"])
def test_solutions_meet_constraints_and_report_failures(robot, mode):
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    res = ipopt_full(robot, pose, q0, 4, rng=np.random.default_rng(0), hessian=mode)
    assert len(res.runs) == 5 and res.hessian == mode
    assert res.best >= 0
    for run in res.runs:
        # IPOPT's own g and our independent check agree on the violation.
        assert constraint_violation(robot, pose, run.q) == pytest.approx(run.constraint_violation, abs=1e-9)
        if run.success:
            assert run.constraint_violation <= 1e-8
            assert float(robot.base_disturbance(q0, run.q)) == pytest.approx(run.objective, abs=1e-12)
        else:
            assert run.status != "Solve_Succeeded" or run.constraint_violation > 1e-8
    best = res.best_run
    assert best is not None and best.objective == min(r.objective for r in res.runs if r.success)


def test_orientation_constraint_rejects_half_turns(robot):
    """A joint vector whose tool is turned 180 deg about its own z axis has a zero
    skew residual but violates trace >= 1."""
    arm = robot.arm
    q = arm.mid_range.copy()
    pose = arm.fk(q)
    flipped = pose.copy()
    flipped[:3, :3] = pose[:3, :3] @ np.diag([-1.0, -1.0, 1.0])
    assert constraint_violation(robot, flipped, q) == pytest.approx(2.0, abs=1e-9)
    assert constraint_violation(robot, pose, q) < 1e-12


def test_build_is_cached_and_validates(robot):
    assert build_nlp(robot, "limited-memory") is build_nlp(robot, "limited-memory")
    with pytest.raises(ValueError, match="hessian"):
        build_nlp(robot, "newton")
    with pytest.raises(ValueError, match="rng"):
        ipopt_full(robot, models.zhou2015_target(), models.zhou2015_q0(), 3)


def test_time_to_an_objective():
    from armangle.baseline import BaselineResult, StartResult

    def run(obj, ok, t):
        return StartResult(np.zeros(7), np.zeros(7), obj, 0.0, 1, "s", ok, t)

    res = BaselineResult((run(0.3, True, 1.0), run(0.1, False, 2.0), run(0.2, True, 4.0)), 2, "exact")
    assert res.total_time == 7.0
    assert res.time_to(0.25) == 7.0 and res.time_to(0.3) == 1.0
    assert res.time_to(0.15) is None  # the 0.1 run failed
