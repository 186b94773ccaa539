"""The compiled Chebyshev search (armangle.compiled_search) against the numpy search it
follows: the same decisions (evaluations, pieces, pieces dropped, candidates, GC) and the same
optimum, on random tasks and on tasks at and near the singular set; and the cases where it
steps aside for the numpy search."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import compiled_search, presets, solver
from armangle.compiled_search import compiled_disturbance_search
from armangle.disturbance_search import RESOLUTIONS, disturbance_search
from armangle.native import compiling_enabled

pytestmark = pytest.mark.skipif(not compiling_enabled(), reason="ARMANGLE_COMPILE is off: nothing compiled")

RES = RESOLUTIONS["disturbance"]


@pytest.fixture(scope="module")
def robot():
    return presets.zhou2015_space()


def _problem(robot, q):
    pose = presets.zhou2015_target() if q is None else armangle.fk(robot.arm, q)
    prob = solver._Problem(robot, pose, presets.zhou2015_q_start(), None, 0.0, None)
    return prob, {g: s for g, s in prob.feasible.items() if not s.is_empty}


def _tasks(robot, n, seed):
    rng = np.random.default_rng(seed)
    qs = [None, *rng.uniform(robot.arm.lower, robot.arm.upper, size=(n, 7))]
    for theta in (0.0, 1e-9, 1e-6, 1e-3):  # theta_2 and theta_6 at and near 0
        for joint in (1, 5):
            q = rng.uniform(robot.arm.lower, robot.arm.upper)
            q[joint] = theta
            qs.append(q)
    return qs


def test_the_same_decisions_and_optimum_as_the_numpy_search(robot):
    """The paper's task, 24 random ones and 8 at or near theta_2 = 0 or theta_6 = 0: equal
    evaluations, pieces, dropped pieces, candidate counts and GC; the optimum to 1e-12
    relative (the coefficients and dense samples differ by ~1e-16 in rounding, and every
    final value comes from the same C function) and the arm angle to 1e-8 (xtol)."""
    for q in _tasks(robot, 24, 3):
        prob, live = _problem(robot, q)
        ref = disturbance_search(prob.objective, prob.plane, [live], RES, 12, 1e-8)[0]
        got = compiled_disturbance_search(prob.objective, prob.plane, live, RES, 12, 1e-8)
        assert got is not None
        assert (got.evaluations, got.pieces, got.excluded, got.unresolved, got.gc_index, got.degree) == (
            ref.evaluations, ref.pieces, ref.excluded, ref.unresolved, ref.gc_index, ref.degree)
        assert got.candidates[0].size == ref.candidates[0].size
        assert abs(got.value - ref.value) <= 1e-12 * ref.value
        assert abs(got.arm_angle - ref.arm_angle) <= 1e-8
        assert got.piece == pytest.approx(ref.piece, abs=1e-12)
        assert got.model_deviation == pytest.approx(ref.model_deviation, rel=1e-9, abs=1e-15)


def test_it_steps_aside_where_it_does_not_apply(robot, monkeypatch):
    """Arrays too small for the pieces or the candidates and a model that breaks its bound:
    None, and solve's answer is the numpy search's."""
    prob, live = _problem(robot, None)
    ref = disturbance_search(prob.objective, prob.plane, [live], RES, 12, 1e-8)[0]
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    for name in ("MAX_PIECES", "MAX_CANDIDATES"):
        with monkeypatch.context() as m:
            m.setattr(compiled_search, name, 2)
            assert compiled_disturbance_search(prob.objective, prob.plane, live, RES, 12, 1e-8) is None
            assert armangle.solve(robot, pose, q0).objective ** 2 == pytest.approx(ref.value, rel=1e-12)
    with monkeypatch.context() as m:
        import armangle.disturbance_search as dsearch

        m.setattr(dsearch, "MODEL_RTOL", 1e-5)
        assert compiled_disturbance_search(prob.objective, prob.plane, live, RES, 12, 1e-8) is None
    # An arm whose joints are not its DH angles is searched too (its joint offsets per column,
    # here the plain arm's zeros up to the rounding of the 2 pi representatives).
    prob.objective.plain = False
    other = compiled_disturbance_search(prob.objective, prob.plane, live, RES, 12, 1e-8)
    assert other is not None and abs(other.value - ref.value) <= 1e-12 * ref.value


def test_it_counts_the_columns_as_the_numpy_search_does(robot):
    """The objective's column count (solve_batch reports it) grows by as much on either path,
    derivative columns included."""
    prob, live = _problem(robot, None)
    ev = prob.objective
    c0 = ev.count
    disturbance_search(ev, prob.plane, [live], RES, 12, 1e-8)
    c1 = ev.count
    compiled_disturbance_search(ev, prob.plane, live, RES, 12, 1e-8)
    assert ev.count - c1 == c1 - c0 > 0


def test_an_interval_within_the_gaps_is_searched_as_a_point(robot):
    """An interval all within the gaps around an excluded point: both searches keep its end as
    a point and agree (before, neither had a piece and solve raised IndexError)."""
    prob, live = _problem(robot, None)
    g = next(iter(live))
    a = live[g].intervals[0, 0]
    tiny = {g: armangle.IntervalSet([(a, a + 1.5e-7)], excluded=[a + 0.75e-7])}
    ref = disturbance_search(prob.objective, prob.plane, [tiny], RES, 12, 1e-8)[0]
    got = compiled_disturbance_search(prob.objective, prob.plane, tiny, RES, 12, 1e-8)
    assert got is not None and ref is not None
    assert got.arm_angle == ref.arm_angle == a and got.value == ref.value


def test_an_unreachable_pose_is_reported_before_other_arguments(robot):
    """The error order of before the hot path's feasible sets: an unreachable pose is
    UnreachablePoseError even with a singularity margin that the sets would refuse."""
    far = np.eye(4)
    far[:3, 3] = [10.0, 0.0, 0.0]
    with pytest.raises(armangle.UnreachablePoseError):
        armangle.solve(robot, far, presets.zhou2015_q_start(), singularity_margin=[1.0, 2.0])
