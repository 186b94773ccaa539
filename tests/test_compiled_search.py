"""The native search loop (armangle.search.native, armangle.search.chebyshev) against the numpy
search kept as its oracle (tests/oracles): the same decisions (evaluations, pieces, pieces
dropped, candidates, GC) and the same optimum, for every kind of objective it serves: the
built-in one through the generated C, the built-in one through CasADi callbacks (other step
counts, compiling off), a model that breaks its bound, users' Python callables and CasADi
Functions; and the library's errors raised from inside the loop.

Tolerances. The loop's coefficients and dense samples are sums in another order than numpy's
FFT and matrix products (~1e-16 relative of the values), so a value is compared to 1e-12
relative and an arm angle to xtol (1e-8, the refinement's tolerance: a root refined from
brackets 1e-16 apart stops anywhere within xtol of the root) rather than bit for bit; the
decisions are compared exactly. Where the arithmetic is the same (the generated C on the 61
tasks) tests/test_native_search.py compares digests bit for bit."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.paths.graph import joints_at
from armangle.search import solver
from armangle.search.disturbance import RESOLUTIONS
from armangle.search.joint_objectives import joint_objective
from armangle.search.native import disturbance_minimum, sets_minimum

from .oracles.chebyshev import chebyshev_minimize as oracle_minimize
from .oracles.disturbance_search import disturbance_search, joint_spacing, search_intervals

RES = RESOLUTIONS["disturbance"]


@pytest.fixture(scope="module")
def robot():
    return presets.zhou2015_space()


def _problem(robot, q, q_start=None):
    pose = presets.zhou2015_target() if q is None else armangle.fk(robot.arm, q)
    start = presets.zhou2015_q_start() if q_start is None else q_start
    prob = solver._Problem(robot, pose, start, None, 0.0, None)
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


def _same(got, ref, xtol=1e-8):
    assert got is not None and ref is not None
    assert (got.evaluations, got.pieces, got.excluded, got.unresolved, got.gc_index, got.degree) == (
        ref.evaluations, ref.pieces, ref.excluded, ref.unresolved, ref.gc_index, ref.degree)
    assert got.candidates[0].size == ref.candidates[0].size
    np.testing.assert_array_equal(got.candidates[1], ref.candidates[1])
    assert abs(got.value - ref.value) <= 1e-12 * abs(ref.value)
    assert abs(got.arm_angle - ref.arm_angle) <= xtol
    assert got.piece == pytest.approx(ref.piece, abs=1e-12)
    assert got.model_deviation == pytest.approx(ref.model_deviation, rel=1e-9, abs=1e-15)


def test_the_same_decisions_and_optimum_as_the_numpy_search(robot):
    """The paper's task, 24 random ones and 8 at or near theta_2 = 0 or theta_6 = 0, through
    the generated C: the oracle's decisions, and its optimum (module docstring)."""
    for q in _tasks(robot, 24, 3):
        prob, live = _problem(robot, q)
        ref = disturbance_search(prob.objective, prob.plane, [live], RES, 12, 1e-8)[0]
        got = disturbance_minimum(prob.objective, prob.plane, live, RES, 12, 1e-8)
        _same(got, ref)


@pytest.mark.parametrize("n_steps", [20, 12])
def test_casadi_callbacks_serve_the_same_loop(robot, n_steps, monkeypatch):
    """20 Magnus steps (not compiled in: the objective through CasADi, called back by the
    loop) and 12 with compiling off (every kind through CasADi's virtual machine): the
    oracle's decisions and optimum on 6 tasks, and the objective's column count grown by as
    much."""
    if n_steps == 12:
        monkeypatch.setenv("ARMANGLE_COMPILE", "0")
    for q in _tasks(robot, 5, 8)[:6]:
        prob, live = _problem(robot, q)
        ev = prob.objective
        c0 = ev.count
        ref = disturbance_search(ev, prob.plane, [live], RES, n_steps, 1e-8)[0]
        c1 = ev.count
        got = disturbance_minimum(ev, prob.plane, live, RES, n_steps, 1e-8)
        assert ev.count - c1 == c1 - c0 > 0
        _same(got, ref)


def test_a_model_that_breaks_its_bound_is_replaced_as_the_oracle_does(robot, monkeypatch):
    """A model bound of 1e-5 (broken on the paper's task): the search repeated on the
    objective's own interpolants, with the first deviation reported, as the oracle does."""
    import armangle.search.disturbance as dsearch

    prob, live = _problem(robot, None)
    monkeypatch.setattr(dsearch, "MODEL_RTOL", 1e-5)
    import tests.oracles.disturbance_search as odsearch

    monkeypatch.setattr(odsearch, "MODEL_RTOL", 1e-5)
    ref = odsearch.disturbance_search(prob.objective, prob.plane, [live], RES, 12, 1e-8)[0]
    got = disturbance_minimum(prob.objective, prob.plane, live, RES, 12, 1e-8)
    assert ref.model_deviation > 1e-5
    _same(got, ref)


def test_it_counts_the_columns_as_the_numpy_search_does(robot):
    """The objective's column count (solve_batch reports it) grows by as much on either path,
    derivative columns included."""
    prob, live = _problem(robot, None)
    ev = prob.objective
    c0 = ev.count
    disturbance_search(ev, prob.plane, [live], RES, 12, 1e-8)
    c1 = ev.count
    disturbance_minimum(ev, prob.plane, live, RES, 12, 1e-8)
    assert ev.count - c1 == c1 - c0 > 0


def test_an_interval_within_the_gaps_is_searched_as_a_point(robot):
    """An interval all within the gaps around an excluded point: both searches keep its end as
    a point and agree."""
    prob, live = _problem(robot, None)
    g = next(iter(live))
    a = live[g].intervals[0, 0]
    tiny = {g: armangle.IntervalSet([(a, a + 1.5e-7)], excluded=[a + 0.75e-7])}
    ref = disturbance_search(prob.objective, prob.plane, [tiny], RES, 12, 1e-8)[0]
    got = disturbance_minimum(prob.objective, prob.plane, tiny, RES, 12, 1e-8)
    assert got is not None and ref is not None
    assert got.arm_angle == ref.arm_angle == a and got.value == ref.value


def _user_objectives(robot):
    """A Python callable (its least joint motion from a start, with a narrow dip) and the same
    as a CasADi Function of (q_start, q)."""
    q0 = presets.zhou2015_q_start()

    def motion(q):
        return ((q - q0) ** 2).sum(axis=1) - 0.3 * np.exp(-(((q[:, 0] - 0.2) / 0.05) ** 2))

    a, b = ca.SX.sym("q_start", 7), ca.SX.sym("q", 7)
    fn = ca.Function("motion", [a, b], [ca.sumsqr(b - a) - 0.3 * ca.exp(-(((b[0] - 0.2) / 0.05) ** 2))])
    return motion, fn


@pytest.mark.parametrize("which", [0, 1])
def test_users_objectives_follow_the_oracle(robot, which):
    """A user's Python callable and CasADi Function on the paper's task and 9 random ones (the
    arm of the benchmark robot and of an offset arm): the native loop, called back on its
    batches, makes the oracle's decisions and finds its optimum (module docstring); solve
    reports it."""
    from .test_native_search import _offset_robots

    for r in (robot, _offset_robots()[1]):
        user = joint_objective(_user_objectives(r)[which], presets.zhou2015_q_start())
        for q in _tasks(r, 4, 21)[:5]:
            prob, live = _problem(r, q)

            def fun(psi, gci, prob=prob, user=user):
                qq, _ = joints_at(prob.arm, prob.plane, np.zeros(psi.size, np.int64), psi, gci, prob.limits)
                return np.asarray(user(qq), dtype=float)

            step = RESOLUTIONS["custom"]
            lo, hi, col, cuts = search_intervals(prob.plane, [live])
            ref = oracle_minimize(fun, lo, hi, col, cuts, resolution=step[0],
                                  spacing=joint_spacing(prob.plane, *step))
            got = sets_minimum(fun, prob.plane, live, step)
            _same(got, ref)
            sol = armangle.solve(r, prob.pose, presets.zhou2015_q_start(),
                                 objective=_user_objectives(r)[which])
            assert sol.objective == got.value and sol.arm_angle == got.arm_angle


def test_errors_from_inside_the_loop(robot):
    """A user's objective with non-finite values: InvalidArgumentError, as the oracle raises;
    one that raises: its own exception, through the native loop; one of the wrong size: the
    library's error naming it."""
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    with pytest.raises(armangle.InvalidArgumentError, match="non-finite"):
        armangle.solve(robot, pose, q0, objective=lambda q: np.where(q[:, 0] > 0.3, np.nan, 1.0))

    class Boom(RuntimeError):
        pass

    def boom(q):
        raise Boom("from the objective")

    with pytest.raises(Boom, match="from the objective"):
        armangle.solve(robot, pose, q0, objective=boom)
    with pytest.raises(armangle.InvalidArgumentError, match="objective"):
        armangle.solve(robot, pose, q0, objective=lambda q: np.zeros(len(q) + 1))


def test_an_unreachable_pose_is_reported_before_other_arguments(robot):
    """The error order of before the hot path's feasible sets: an unreachable pose is
    UnreachablePoseError even with a singularity margin that the sets would refuse."""
    far = np.eye(4)
    far[:3, 3] = [10.0, 0.0, 0.0]
    with pytest.raises(armangle.UnreachablePoseError):
        armangle.solve(robot, far, presets.zhou2015_q_start(), singularity_margin=[1.0, 2.0])


def test_concurrent_solves_with_callbacks_and_c(robot):
    """Python threads solving at once, some with a Python callable (the loop takes the GIL
    around each call) and some through the generated C (the GIL released): every answer is the
    one solved alone, bit for bit."""
    from concurrent.futures import ThreadPoolExecutor

    motion, _ = _user_objectives(robot)
    q0 = presets.zhou2015_q_start()
    rng = np.random.default_rng(4)
    poses = list(armangle.fk(robot.arm, rng.uniform(robot.arm.lower, robot.arm.upper, size=(6, 7))))
    jobs = [(p, obj) for p in poses for obj in ("disturbance", motion)]

    def run(job):
        sol = armangle.solve(robot, job[0], q0, objective=job[1])
        return sol.arm_angle, sol.objective, sol.gc

    alone = [run(j) for j in jobs]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(run, jobs * 2))
    assert together == alone * 2
