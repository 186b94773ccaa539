"""armangle.space.manoeuvre: the runs of the viewer and the animation are the library's motions:
they start at q_start, end at the solver's, the comparison's and IPOPT's joints, and their
|delta_q| is the solver's objective."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.space.manoeuvre import IPOPT, OPTIMUM, base_poses, manoeuvre, run_frames
from armangle.space.motion import matrix_from_quaternion

#: |delta_q| of the run against solve's objective: the same sixth-order integrator at the
#: history's 200 steps and the objective's default steps agree to ~1e-10 on this motion.
OBJECTIVE_TOL = 1e-8


@pytest.fixture(scope="module")
def example():  # IPOPT's run included
    robot = presets.zhou2015_space()
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    comparison = {"psi 0": (0.0, (1, 1, 1))}
    return robot, pose, q0, manoeuvre(robot, pose, q0, comparisons=comparison)


@pytest.mark.slow
def test_runs_start_at_q_start_and_end_at_their_solutions(example) -> None:
    robot, pose, q0, runs = example
    assert [r.label for r in runs] == [OPTIMUM, "psi 0", IPOPT]
    best = armangle.solve(robot, pose, q0)
    assert np.abs(runs[0].q_end - best.q).max() < 1e-12
    assert runs[0].delta_q_norm == pytest.approx(best.objective, abs=OBJECTIVE_TOL)
    assert np.abs(runs[1].q_end - armangle.ik(robot.arm, pose, 0.0, (1, 1, 1)).q).max() < 1e-12
    assert runs[1].arm_angle == pytest.approx(0.0, abs=1e-9) and runs[1].gc == (1, 1, 1)
    for run in runs:
        assert np.abs(run.joints[0] - q0).max() < 1e-12 and np.abs(run.joints[-1] - run.q_end).max() < 1e-12
        assert np.array_equal(run.quaternions[0], [1.0, 0.0, 0.0, 0.0])
        tool = robot.arm.tool_transform
        end = run_frames(robot, run, -1)[0, 7] @ tool
        assert np.abs(end - base_poses(run.quaternions[-1]) @ robot.mount @ pose).max() < 1e-6
    # The optimum disturbs the satellite least, as solve says.
    assert runs[0].delta_q_norm <= min(r.delta_q_norm for r in runs) + OBJECTIVE_TOL


def test_base_poses_are_the_attitude() -> None:
    robot = presets.zhou2015_space()
    run = manoeuvre(robot, presets.zhou2015_target(), presets.zhou2015_q_start(), ipopt=False)[0]
    poses = base_poses(run.quaternions)
    assert np.abs(poses[:, :3, :3] - matrix_from_quaternion(run.quaternions)).max() == 0.0
    assert np.all(poses[:, :3, 3] == 0.0) and np.all(poses[:, 3] == [0, 0, 0, 1])


def test_ipopt_can_be_left_out() -> None:
    robot, pose, q0 = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    assert [r.label for r in manoeuvre(robot, pose, q0, ipopt=False)] == [OPTIMUM]
