"""solve_batch: many tasks in one search, each equal to its own armangle.solve, with the
tasks that cannot be solved reported per pose."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.search.batch import solve_batch

from .helpers import random_joints


@pytest.fixture(scope="module")
def robot():
    return presets.zhou2015_space()


@pytest.mark.parametrize("search", ["chebyshev", "grid"])
def test_each_task_equals_its_own_solve(robot, search):
    """The same columns in a bigger batch: the same psi, GC, joints and |delta_q|, exactly,
    for both searches (the Chebyshev search's bounds and candidates are per task)."""
    rng = np.random.default_rng(41)
    arm = robot.arm
    q_end = random_joints(arm, rng, 6, 0.1)
    poses = armangle.fk(arm, q_end)
    starts = random_joints(arm, rng, 6, 0.2)
    poses = np.concatenate([poses, presets.zhou2015_target()[None]])
    starts = np.concatenate([starts, presets.zhou2015_q_start()[None]])
    res = solve_batch(robot, poses.reshape(7, 4, 4), starts, search=search)
    assert res.solved.all() and (res.reason == "").all()
    for t in range(7):
        one = armangle.solve(robot, poses[t], starts[t], search=search)
        assert res.arm_angle[t] == one.arm_angle
        assert res.objective[t] == one.objective
        assert tuple(res.gc[t]) == one.gc
        np.testing.assert_array_equal(res.q[t], one.q)
    assert res.evaluations > 0 and res.time_total > 0


def test_a_shared_start_and_batch_shape(robot):
    arm = robot.arm
    rng = np.random.default_rng(42)
    poses = armangle.fk(arm, random_joints(arm, rng, 4, 0.1)).reshape(2, 2, 4, 4)
    q0 = presets.zhou2015_q_start()
    res = solve_batch(robot, poses, q0)
    assert res.arm_angle.shape == (2, 2) and res.q.shape == (2, 2, 7) and res.gc.shape == (2, 2, 3)
    one = armangle.solve(robot, poses[1, 0], q0)
    assert res.arm_angle[1, 0] == one.arm_angle and res.objective[1, 0] == one.objective


def test_unsolvable_tasks_have_a_reason_and_the_rest_are_solved(robot):
    good = presets.zhou2015_target()
    far = good.copy()
    far[:3, 3] += 10.0
    nan = good.copy()
    nan[0, 0] = np.nan
    skew = good.copy()
    skew[:3, :3] *= 1.1
    res = solve_batch(robot, np.stack([far, good, nan, skew]), presets.zhou2015_q_start())
    assert res.solved.tolist() == [False, True, False, False]
    assert "reachable" in res.reason[0] and "NaN" in res.reason[2] and "orthonormal" in res.reason[3]
    assert np.isnan(res.arm_angle[[0, 2, 3]]).all() and np.isnan(res.q[[0, 2, 3]]).all()
    assert (res.gc[[0, 2, 3]] == 0).all()
    # theta_4 < 0 is outside the paper arm's elbow limits: only GC4 = -1 asked, nothing feasible.
    res = solve_batch(robot, good[None], presets.zhou2015_q_start(), gcs=[(1, -1, 1), (-1, -1, 1)])
    assert not res.solved[0] and "joints (4,)" in res.reason[0]


def test_bad_batches_raise(robot):
    q0 = presets.zhou2015_q_start()
    with pytest.raises(armangle.exceptions.ShapeError):
        solve_batch(robot, np.eye(3), q0)
    with pytest.raises(armangle.exceptions.ShapeError):
        solve_batch(robot, np.stack([np.eye(4)] * 3), np.zeros((2, 7)))
    with pytest.raises(armangle.InvalidArgumentError):
        solve_batch(robot.arm, np.eye(4)[None], q0)  # type: ignore[arg-type]
    with pytest.raises(armangle.exceptions.NonFiniteInputError):
        solve_batch(robot, np.eye(4)[None], np.full(7, np.nan))


def test_a_broken_model_bound_is_repeated_per_task(robot, monkeypatch):
    """With the model's bound tightened to 1e-6 the tasks whose model breaks it repeat on the
    objective itself, in the batch as alone: each still equal to its own solve."""
    import armangle.search.disturbance as search_module

    monkeypatch.setattr(search_module, "MODEL_RTOL", 1e-6)
    rng = np.random.default_rng(5)
    poses = armangle.fk(robot.arm, random_joints(robot.arm, rng, 4, 0.1))
    res = solve_batch(robot, poses, presets.zhou2015_q_start())
    repeated = 0
    for t in range(4):
        one = armangle.solve(robot, poses[t], presets.zhou2015_q_start())
        repeated += one.stats.model_deviation > 1e-6
        assert res.arm_angle[t] == one.arm_angle and res.objective[t] == one.objective
    assert repeated >= 1
