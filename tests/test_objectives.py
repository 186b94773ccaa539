"""The registry of objectives (armangle.objectives): one row wires an objective into solve,
solve_batch, the disturbance maps and plan_path; the built-in rows; the preset registry that
the command line reads."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import objectives, presets
from armangle.exceptions import InvalidArgumentError
from armangle.paths.costs import CallableCost, LengthCost, LimitCost

Q_START = np.radians([10, 30, -20, 70, 20, -40, 20])


def _joint1(q):
    """Distance of joint 1 from 0.3 rad, on joint batches (q_4 would not do: it is the same at
    every arm angle of a pose)."""
    return np.abs(np.asarray(q)[:, 0] - 0.3)


def _joint1_step(q_from, q_to):
    return np.abs(np.asarray(q_to)[:, 0] - 0.3)


@pytest.fixture
def joint1_row():
    row = objectives.Objective("joint1_test", lambda robot, n_steps: _joint1,
                               path_cost=lambda robot: CallableCost(_joint1_step), summary="|q_1 - 0.3|")
    objectives.register_objective(row)
    yield row
    objectives.unregister_objective("joint1_test")
    assert "joint1_test" not in objectives.objective_names()


@pytest.fixture(scope="module")
def case():
    arm = presets.iiwa14()
    q = np.radians([20, 40, -30, 80, 10, -50, 30])
    return arm, armangle.fk(arm, q)


def test_one_row_wires_solve(joint1_row, case):
    arm, pose = case
    by_name = armangle.solve(arm, pose, Q_START, "joint1_test")
    by_callable = armangle.solve(arm, pose, Q_START, _joint1)
    assert by_name.objective_name == "joint1_test"
    assert by_name.arm_angle == by_callable.arm_angle and by_name.objective == by_callable.objective
    # the row's model at the answer is the reported value; no feasible psi (dense samples) is lower
    assert abs(_joint1(by_name.q[None])[0] - by_name.objective) < 1e-12
    psi = np.linspace(-np.pi, np.pi, 20001)
    sols = armangle.ik_all(arm, pose, psi)
    values = np.where(sols.within_limits, np.abs(sols.q[..., 0] - 0.3), np.inf)
    assert values.max() > values.min() + 0.1  # the objective varies over the sets
    # dense samples every 3e-4 rad: |q_1 - 0.3| is Lipschitz in psi, so the samples' least value is
    # within about 3e-4 * |dq_1/dpsi| of the true minimum, and the search may not be above it
    assert by_name.objective <= values.min() + 1e-9
    # the grid search evaluates the compiled objective only: a row without it takes the Chebyshev one
    assert armangle.solve(arm, pose, Q_START, "joint1_test", search="grid").arm_angle == by_name.arm_angle


def test_one_row_wires_solve_batch(joint1_row, case):
    arm, pose = case
    far = pose.copy()
    far[:3, 3] = 5.0  # out of reach: reported, not raised
    res = armangle.solve_batch(arm, np.stack([pose, far]), Q_START, "joint1_test")
    one = armangle.solve(arm, pose, Q_START, "joint1_test")
    assert res.solved.tolist() == [True, False]
    assert res.arm_angle[0] == one.arm_angle and res.objective[0] == one.objective
    np.testing.assert_array_equal(res.q[0], one.q)
    assert tuple(res.gc[0]) == one.gc and "reach" in res.reason[1]
    assert np.isnan(res.arm_angle[1])


def test_one_row_wires_plan_path(joint1_row, case):
    arm, _ = case
    path = armangle.fk(arm, Q_START + np.linspace(0, 0.3, 6)[:, None] * np.array([1, -1, 1, 0.5, 1, -1, 1]))
    by_name = armangle.plan_path(arm, path, Q_START, max_step=0.3, cost="joint1_test")
    direct = armangle.plan_path(arm, path, Q_START, max_step=0.3, cost=CallableCost(_joint1_step))
    np.testing.assert_array_equal(by_name.q, direct.q)
    assert by_name.cost == direct.cost
    assert np.isclose(by_name.cost, _joint1(by_name.q).sum(), rtol=1e-12)


def test_one_row_wires_the_disturbance_map_values(joint1_row):
    from armangle.maps.values import disturbance_values

    robot = presets.zhou2015_space()
    target = presets.zhou2015_target()
    got = disturbance_values(robot, target[None, :3, 3], target[None, :3, :3], Q_START, None, "joint1_test")
    sol = armangle.solve(robot, target, Q_START, "joint1_test")
    assert got["delta_q"][0, 0] == np.float32(sol.objective)
    assert got["arm_angle"][0, 0] == np.float32(sol.arm_angle)


def test_registry_checks_rows_and_names(joint1_row, case):
    arm, pose = case
    with pytest.raises(InvalidArgumentError, match="a new name"):
        objectives.register_objective(joint1_row)
    objectives.register_objective(joint1_row, replace=True)
    with pytest.raises(InvalidArgumentError, match="identifier"):
        objectives.register_objective(objectives.Objective("not a name", lambda r, n: _joint1))
    with pytest.raises(InvalidArgumentError, match="built in"):
        objectives.unregister_objective("disturbance")
    with pytest.raises(InvalidArgumentError, match="joint1_test"):  # the error lists the rows
        armangle.solve(arm, pose, Q_START, "nope")
    with pytest.raises(InvalidArgumentError, match="SpaceRobot"):
        armangle.solve_batch(arm, pose[None], Q_START, "disturbance")
    no_path = objectives.Objective("no_path_test", lambda r, n: _joint1)
    objectives.register_objective(no_path)
    try:
        with pytest.raises(InvalidArgumentError, match="path cost"):
            armangle.plan_path(arm, pose[None], Q_START, cost="no_path_test")
    finally:
        objectives.unregister_objective("no_path_test")


def test_builtin_rows():
    assert objectives.OBJECTIVES == ("disturbance", "joint_limits", "length")
    arm = presets.iiwa14()
    assert isinstance(objectives.path_cost("joint_limits", arm), LimitCost)
    assert isinstance(objectives.path_cost("length", arm), LengthCost)
    assert objectives.get_objective("disturbance").compiled
    assert objectives.get_objective("joint_limits").closed_form is not None


def test_length_objective_is_the_certified_nearest_distance(case):
    """solve(objective="length") searches ||q - q_start|| over the exact sets of all GCs;
    ik_nearest certifies the least such distance (gap 1e-9 rad). Independent methods: the
    Chebyshev search on the model, a branch and bound in the native core."""
    arm, pose = case
    for seed in (Q_START, Q_START + 0.3, arm.mid_range):
        sol = armangle.solve(arm, pose, seed, "length")
        near = armangle.ik_nearest(arm, pose, seed)
        assert abs(np.linalg.norm(sol.q - seed) - sol.objective) < 1e-12
        # the Chebyshev search refines its candidates to xtol in psi: the distance agrees to ~1e-9
        assert abs(sol.objective - float(near.distance)) < 1e-7, (sol.objective, near.distance)


def test_every_preset_row_builds_and_the_cli_reads_the_registry():
    from armangle.cli.commands import build_parser

    for name, row in presets.PRESETS.items():
        assert row.name == name and presets.get(name) is row
        arm = row.arm()
        q = arm.mid_range
        np.testing.assert_allclose(armangle.fk(arm, armangle.ik(arm, armangle.fk(arm, q), 0.3).q),
                                   armangle.fk(arm, q), atol=1e-9)
        if row.space_robot is not None:
            assert row.robot().arm.name == arm.name and row.target is not None and row.q_start is not None
    with pytest.raises(InvalidArgumentError, match="iiwa14"):
        presets.get("nope")
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    models = {cmd: next(a.choices for a in p._actions if a.dest == "model")
              for cmd, p in sub.choices.items() if any(a.dest == "model" for a in p._actions)}
    assert models["ik"] == presets.names() and models["view"] == presets.names()
    assert models["animate"] == presets.names(space_robot=True)
