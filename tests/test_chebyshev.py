"""The Chebyshev 1-D global search (armangle.search.chebyshev), against dense evaluation.

Tolerances: a dense grid at 1e-5 rad overestimates a smooth minimum by at most
max|f''| h^2 / 8 (~1e-10 here), so the search, which polishes on the objective itself, must
be at or below the dense minimum plus 1e-12.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import chebyshev as cheb

import armangle
import armangle.search.solver
from armangle import presets
from armangle.arm.plane import arm_plane
from armangle.search.chebyshev import START_DEGREE, chebyshev_minimize
from armangle.search.disturbance import MODEL_RTOL, MODEL_TOL
from armangle.space.disturbance import DEFAULT_STEPS
from armangle.space.objective import ArmAngleObjective

from .helpers import examples
from .oracles import chebyshev as oracle
from .oracles.chebyshev import coefficients, piece_bounds


def test_coefficients_are_the_interpolant():
    rng = np.random.default_rng(0)
    for n in (2, 8, 33, 128):
        c = rng.normal(size=n + 1)
        x = np.cos(np.pi * np.arange(n + 1) / n)
        np.testing.assert_allclose(coefficients(cheb.chebval(x, c)), c, atol=1e-13)


def _dense_min(f, lo, hi, g):
    grids = [np.arange(a, b, 1e-5) for a, b in zip(lo, hi, strict=True)]
    return min(f(p, np.full(p.size, k)).min() for p, k in zip(grids, g, strict=True))


@settings(max_examples=examples(40))
@given(st.floats(-3.0, 3.0), st.floats(0.1, 0.5), st.floats(0.35, 0.8), st.integers(0, 7))
def test_a_narrow_minimum_is_found_every_time(center, width_deg, depth, gc):
    """A Gaussian dip of standard deviation 0.1-0.5 deg at a random arm angle on a smooth
    background (deeper than the background's range 0.3, so the dip holds the minimum), with
    the first samples at most 0.1 deg apart: found, to the dense minimum."""
    w = np.radians(width_deg)

    def f(psi, g):
        return 1.0 + 0.3 * np.sin(psi + 0.2 * g) ** 2 - depth * np.exp(-(((psi - center) / w) ** 2))

    lo, hi, g = np.array([-np.pi, center - 0.4]), np.array([center - 0.5, np.pi]), np.array([gc, gc])
    res = chebyshev_minimize(f, lo, hi, g, resolution=np.radians(0.1))
    assert res.value <= _dense_min(f, lo, hi, g) + 1e-12
    assert abs(res.arm_angle - center) < 3 * w  # the dip, not the background
    assert res.unresolved == 0 and res.degree >= START_DEGREE


def test_error_estimate_and_degree_of_a_smooth_objective():
    def f(psi, g):
        return np.cos(3 * psi) + 0.1 * psi**2

    res = chebyshev_minimize(f, np.array([-2.0]), np.array([2.5]), np.array([0]))
    assert res.unresolved == 0 and res.error < 1e-12
    assert res.value <= _dense_min(f, [-2.0], [2.5], [0]) + 1e-12


def test_a_jump_is_reported_unresolved_and_still_minimized():
    def f(psi, g):
        return np.where(psi < 0.3, 1.0, 0.5) + 0.01 * psi**2

    res = chebyshev_minimize(f, np.array([-1.0]), np.array([1.0]), np.array([0]))
    assert res.unresolved >= 1
    assert res.value <= _dense_min(f, [-1.0], [1.0], [0]) + 1e-12


def test_cuts_split_the_pieces_at_a_kink():
    """|psi - 0.4| has a kink that no polynomial resolves; cut there, both pieces are smooth."""
    def f(psi, g):
        return np.abs(psi - 0.4) + 0.2 * np.sin(psi)

    res = chebyshev_minimize(f, np.array([-1.0]), np.array([1.5]), np.array([0]), cuts=[np.array([0.4])])
    assert res.unresolved == 0 and res.pieces >= 2
    assert res.value <= _dense_min(f, [-1.0], [1.5], [0]) + 1e-12


def test_disturbance_objective_agrees_with_solve():
    """The paper's example: the Chebyshev minimum of |delta_q|^2 over every feasible interval
    equals solve()'s (bracketing grid and root refinement) to 1e-12 in |delta_q|^2, and is no
    worse than 0.1 deg samples of the full objective."""
    robot = presets.zhou2015_space()
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    sol = armangle.solve(robot, pose, q0)
    ev = ArmAngleObjective(robot, arm_plane(robot.arm, pose), q0)
    lo, hi, g = [], [], []
    for gc, s in sol.feasible.items():
        for a, b in s:
            lo.append(a)
            hi.append(b)
            g.append(armangle.arm.configurations.gc_index(gc))
    lo_a, hi_a, g_a = np.array(lo), np.array(hi), np.array(g)

    def f(psi, gci):
        return ev(psi, gci, DEFAULT_STEPS, False)[0]

    res = chebyshev_minimize(f, lo_a, hi_a, g_a)
    assert res.value <= sol.objective ** 2 + 1e-12
    assert res.value >= sol.objective ** 2 - 1e-12
    grid = [np.linspace(a, b, max(int((b - a) / np.radians(0.1)), 2)) for a, b in zip(lo, hi, strict=True)]
    dense = min(f(p, np.full(p.size, k)).min() for p, k in zip(grid, g, strict=True))
    assert res.value <= dense + 1e-15


def test_bad_arguments():
    def f(psi, g):
        return psi**2

    with pytest.raises(armangle.InvalidArgumentError, match="intervals"):
        chebyshev_minimize(f, np.zeros(0), np.zeros(0), np.zeros(0, np.int64))
    with pytest.raises(armangle.InvalidArgumentError, match="tol"):
        chebyshev_minimize(f, np.array([0.0]), np.array([1.0]), np.array([0]), tol=0.0)
    with pytest.raises(armangle.InvalidArgumentError, match="resolution"):
        chebyshev_minimize(f, np.array([0.0]), np.array([1.0]), np.array([0]), resolution=-1.0)
    with pytest.raises(armangle.InvalidArgumentError, match="finite"):
        chebyshev_minimize(lambda p, g: np.full(p.shape, np.nan), np.array([0.0]), np.array([1.0]),
                           np.array([0]))


def test_solve_with_the_chebyshev_search_equals_the_grid_search():
    robot = presets.zhou2015_space()
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    grid = armangle.solve(robot, pose, q0)
    cheb_sol = armangle.solve(robot, pose, q0, search="chebyshev")
    assert cheb_sol.objective <= grid.objective + 1e-12
    assert cheb_sol.gc == grid.gc and abs(cheb_sol.arm_angle - grid.arm_angle) < 1e-6
    assert cheb_sol.stats.degree >= START_DEGREE and cheb_sol.stats.unresolved == 0
    # the model's interpolants to MODEL_TOL relative to the largest |delta_q|^2 (at most 1)
    assert cheb_sol.stats.interpolation_error < MODEL_TOL
    np.testing.assert_allclose(armangle.fk(robot.arm, cheb_sol.q), pose, atol=1e-10)


@settings(max_examples=examples(12))
@given(st.floats(0.0, 1.0), st.floats(0.1, 0.5))
def test_a_custom_objective_with_a_narrow_minimum(share, width_deg):
    """A joint-space objective with a dip of 0.1-0.5 deg (standard deviation, in joint 1) at a
    joint-1 value some arm angle of the feasible set reaches: solve finds it, to the minimum of
    a 1e-4 rad dense sampling of psi over all 8 GCs (which overestimates it by up to
    f'' h^2 / 8 ~ 1e-4 here)."""
    robot = presets.zhou2015_space()
    arm, pose = robot.arm, presets.zhou2015_target()
    psi = np.arange(-np.pi, np.pi, 1e-4)
    sol = armangle.ik_all(arm, pose, psi)
    q1 = sol.q[..., 0][sol.within_limits]
    target = float(np.quantile(q1, share))
    w = np.radians(width_deg)

    def dip(q):
        return 1.0 - 0.5 * np.exp(-(((q[:, 0] - target) / w) ** 2)) + 0.01 * (q**2).sum(axis=1)

    res = armangle.solve(arm, pose, objective=dip, resolution=np.radians(0.1))
    q_all = sol.q[sol.within_limits]
    assert res.objective <= dip(q_all).min() + 1e-12
    assert abs(res.q[0] - target) < 3 * w
    assert res.objective_name == "dip"


def test_solve_search_arguments():
    robot = presets.zhou2015_space()
    pose = presets.zhou2015_target()
    with pytest.raises(armangle.InvalidArgumentError, match="search"):
        armangle.solve(robot, pose, search="random")
    with pytest.raises(armangle.InvalidArgumentError, match="returned"):
        armangle.solve(robot.arm, pose, objective=lambda q: np.zeros(2))
    with pytest.raises(armangle.InvalidArgumentError, match="resolution"):
        armangle.solve(robot, pose, search="chebyshev", resolution=0.0)


def test_a_casadi_objective_equals_the_same_python_one():
    """Manipulability-free example: the squared joint change from q_start weighted per joint,
    as a CasADi Function of (q_start, q), as one of q alone, and as a numpy callable: the same
    optimum to 1e-12."""
    import casadi as ca

    robot = presets.zhou2015_space()
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    w = np.arange(1.0, 8.0)
    qs, q = ca.SX.sym("q_start", 7), ca.SX.sym("q", 7)
    two = ca.Function("weighted_change", [qs, q], [ca.sum1(w * (q - qs) ** 2)])
    one = ca.Function("weighted_change_fixed", [q], [ca.sum1(w * (q - q0) ** 2)])
    a = armangle.solve(robot, pose, q0, objective=two)
    b = armangle.solve(robot, pose, q0, objective=one)
    c = armangle.solve(robot, pose, q0, objective=lambda qq: ((qq - q0) ** 2 * w).sum(axis=1))
    assert a.objective == pytest.approx(c.objective, abs=1e-12)
    assert b.objective == pytest.approx(c.objective, abs=1e-12)
    assert a.objective_name == "weighted_change"
    bad = ca.Function("vector", [q], [q])
    with pytest.raises(armangle.InvalidArgumentError, match="scalar output"):
        armangle.solve(robot, pose, q0, objective=bad)


@pytest.mark.parametrize("name", ["disturbance", "joint_limits"])
def test_the_built_in_objectives_are_instances_of_the_interface(name):
    """solve with builtin_objective(robot, name) (a CasADi Function of (q_start, q), or a
    callable on joint batches, searched as any user objective) finds the optimum of the name:
    the same arm angle to 1e-6 rad and the same value to 1e-9."""
    robot = presets.zhou2015_space()
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    by_name = armangle.solve(robot, pose, q0, objective=name)
    fun = armangle.search.solver.builtin_objective(robot, name)
    assert callable(fun) or fun.name() == name
    as_user = armangle.solve(robot, pose, q0, objective=fun)
    assert as_user.gc == by_name.gc
    assert as_user.arm_angle == pytest.approx(by_name.arm_angle, abs=1e-6)
    assert as_user.objective == pytest.approx(by_name.objective, abs=1e-9)
    with pytest.raises(armangle.InvalidArgumentError):
        armangle.search.solver.builtin_objective(robot, "nope")
    with pytest.raises(armangle.InvalidArgumentError):
        armangle.search.solver.builtin_objective(robot.arm, "disturbance")


@settings(max_examples=examples(60))
@given(st.integers(2, 64), st.floats(0.0, 3.0), st.integers(0, 2**31 - 1))
def test_piece_bounds_are_below_the_polynomial(n, decay, seed):
    """The bound of piece_bounds is below the interpolant everywhere on [-1, 1] (checked at
    20001 points; the sampled least value lies above the bound), for coefficients from
    undecayed to fast-decaying."""
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(3, n + 1)) * np.exp(-decay * np.arange(n + 1))
    bound, least, where = piece_bounds(c)
    t = np.linspace(-1.0, 1.0, 20001)
    vals = cheb.chebval(t, c.T)  # (3, 20001)
    assert (vals.min(axis=1) >= bound - 1e-12 * np.abs(c).sum(axis=1)).all()
    assert (least >= bound).all()
    np.testing.assert_allclose(cheb.chebval(where, c.T).diagonal(), least, rtol=0, atol=1e-12)


def test_a_model_within_its_bound_and_one_that_breaks_it():
    """Interpolating a model that is within 0.5% of the objective with a 1% bound: the
    objective's own minimum (dense), and a measured deviation within the bound. A model off by
    5% is reported above it."""
    def f(psi, g):
        return 1.0 + (psi - 0.7) ** 2 + 0.1 * np.sin(3 * psi)

    lo, hi, g = np.array([-1.0, 1.2]), np.array([1.0, 2.5]), np.array([0, 1])
    dense = _dense_min(f, lo, hi, g)
    for wobble, within in ((0.005, True), (0.05, False)):
        def model(psi, gg, w=wobble):
            return f(psi, gg) * (1 + w * np.sin(7 * psi))

        res = oracle.chebyshev_minimize(f, lo, hi, g, model=model, model_rtol=0.01)
        assert (res.model_deviation <= 0.01) == within
        if within:
            assert res.value <= dense + 1e-12
    with pytest.raises(armangle.InvalidArgumentError, match="model_rtol"):
        oracle.chebyshev_minimize(f, lo, hi, g, model=f, model_rtol=1.0)


def test_the_disturbance_search_on_random_tasks_equals_the_grid_search():
    """Three random reachable targets: the Chebyshev search (model interpolants, bounds,
    derivative refinement) reaches the grid search's |delta_q| to 1e-12 or below, drops
    pieces by their bounds, and its model stays within MODEL_RTOL."""
    robot = presets.zhou2015_space()
    q0 = presets.zhou2015_q_start()
    rng = np.random.default_rng(7)
    for q in rng.uniform(robot.arm.lower, robot.arm.upper, size=(3, 7)):
        pose = armangle.fk(robot.arm, q)
        grid = armangle.solve(robot, pose, q0)
        res = armangle.solve(robot, pose, q0, search="chebyshev")
        assert res.objective <= grid.objective + 1e-12
        assert res.stats.excluded > 0 and res.stats.model_deviation <= MODEL_RTOL
        np.testing.assert_allclose(armangle.fk(robot.arm, res.q), pose, atol=1e-10)


def test_a_model_that_breaks_its_bound_is_replaced_by_the_objective(monkeypatch):
    """With the bound tightened to 1e-5 (the 2-step model is ~1e-3 off near the paper's
    optimum) the search measures a deviation above it and repeats on interpolants of the
    objective itself: the grid search's optimum to 1e-12, with more evaluations."""
    import armangle.search.disturbance as search_module

    robot = presets.zhou2015_space()
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    grid = armangle.solve(robot, pose, q0)
    plain = armangle.solve(robot, pose, q0, search="chebyshev")
    monkeypatch.setattr(search_module, "MODEL_RTOL", 1e-5)
    res = armangle.solve(robot, pose, q0, search="chebyshev")
    assert res.stats.model_deviation > 1e-5
    assert res.stats.evaluations > plain.stats.evaluations
    assert abs(res.objective - grid.objective) <= 1e-12


@settings(max_examples=examples(40))
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.0, 1e-6, 1e-3, 0.3]))
def test_joint_rates_are_the_joints_derivatives(seed, near):
    """joint_rates equals the largest central difference of the IK joints in psi (step 1e-7,
    error ~ h^2 |q'''| plus round-off 1e-16 / h), for every GC, at poses whose theta_2 comes
    within ``near`` of 0 (the joints whirl there: rates up to ~1 / near)."""
    from armangle.arm.configurations import GC4_INDEX, GCS
    from armangle.arm.plane import joint_rates

    arm = presets.zhou2015()
    rng = np.random.default_rng(seed)
    q = rng.uniform(arm.lower, arm.upper)
    q[1] = near if near else q[1]
    pose = armangle.fk(arm, q)
    plane = arm_plane(arm, pose)
    psi = rng.uniform(-np.pi, np.pi, 5)
    h = 1e-7
    for k, gc in enumerate(GCS):
        rate = joint_rates(plane, psi, GC4_INDEX[k])
        qa, qb = armangle.ik(arm, pose, psi + h, gc).q, armangle.ik(arm, pose, psi - h, gc).q
        diff = np.abs(np.angle(np.exp(1j * (qa - qb)))).max(axis=1) / (2 * h)
        ok = np.isfinite(rate) & (rate < 1e3)  # far enough from an exact singular point
        np.testing.assert_allclose(diff[ok], rate[ok], rtol=1e-4, atol=1e-6)


@settings(max_examples=examples(60))
@given(st.integers(2, 64), st.floats(0.0, 3.0), st.integers(0, 2**31 - 1))
def test_the_candidates_hold_the_least_value_to_the_slack(n, decay, seed):
    """candidate_minima's candidates (ends and the samples' local minima, each less the bound's slack)
    are never above the polynomial's least value on [-1, 1] (checked at 20001 points), and
    every basin holds its candidate."""
    from .oracles.chebyshev_poly import candidate_minima

    rng = np.random.default_rng(seed)
    c = rng.normal(size=n + 1) * np.exp(-decay * np.arange(n + 1))
    t, inner, est, left, right = candidate_minima(c)
    fine = cheb.chebval(np.linspace(-1.0, 1.0, 20001), c)
    assert est.min() <= fine.min() + 1e-12 * np.abs(c).sum()
    assert t[0] == -1.0 and t[-1] == 1.0 and not inner[0] and not inner[-1]
    assert ((left <= t) & (t <= right)).all()


def test_derivative_roots_reach_the_grid_search_optimum():
    """From a first iterate 0.02 rad off the paper's optimum, with a curvature 30% off: the
    Newton and secant steps reach the grid search's arm angle to 1e-7 rad."""
    from .oracles.disturbance_search import derivative_roots

    robot = presets.zhou2015_space()
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    sol = armangle.solve(robot, pose, q0, search="grid")
    ev = ArmAngleObjective(robot, arm_plane(robot.arm, pose), q0)
    k = np.array([armangle.arm.configurations.gc_index(sol.gc)])
    x = np.array([sol.arm_angle])
    h = 1e-4
    f = ev(np.r_[x - h, x, x + h], np.repeat(k, 3), DEFAULT_STEPS, False)[0]
    curv = (f[0] - 2 * f[1] + f[2]) / h**2
    out = derivative_roots(ev, x + 0.02, x - 0.2, x + 0.2, k, 1e-10, np.array([1.3 * curv]))
    assert abs(out[0] - sol.arm_angle) < 1e-7


@settings(max_examples=examples(20))
@given(st.sampled_from([0.0, 1e-12, 1e-9, 1e-6, 1e-3, -1e-6]), st.sampled_from([1, 5]),
       st.integers(0, 2**31 - 1))
def test_near_singular_targets_are_solved_at_least_as_well_as_by_the_grid(theta2, joint, seed):
    """Targets whose theta_2 (or theta_6) is 0 or comes within 1e-12 .. 1e-3 of it (theta_1
    and theta_3, or theta_5 and theta_7, whirl there): both searches return finite joints
    that reach the pose (1e-10) and a |delta_q| equal to the full objective recomputed at
    them (to its conditioning, below), and the default's is never above the grid search's by
    more than 1e-12 (near the whirl the grid misses minima narrower than its step: ours was
    lower by up to 6e-3 on such targets)."""
    robot = presets.zhou2015_space()
    arm, q0 = robot.arm, presets.zhou2015_q_start()
    rng = np.random.default_rng(seed)
    q = rng.uniform(arm.lower, arm.upper)
    q[joint] = theta2  # theta_2 or theta_6
    pose = armangle.fk(arm, q)
    grid = armangle.solve(robot, pose, q0, search="grid")
    res = armangle.solve(robot, pose, q0)
    for sol in (grid, res):
        assert np.isfinite(sol.q).all()
        np.testing.assert_allclose(armangle.fk(arm, sol.q), pose, atol=1e-10)
        again = float(armangle.attitude_disturbance(robot, q0, sol.q))
        # theta_1 and theta_3 (theta_5, theta_7) are conditioned as 1 / sin(theta_2)
        # (theta_6): round-off of 1e-16 in the plane moves them by 1e-16 / sin, and
        # |delta_q| by less (its slope in the joints is below 1).
        s = np.abs(np.sin(sol.q[[1, 5]])).min()
        assert abs(again - sol.objective) <= 1e-12 + 1e-16 / s
    assert res.objective <= grid.objective + 1e-12


def test_the_grid_search_at_an_exact_singular_point_reports_its_own_joints():
    """theta_2 = 0 exactly with the optimum at the singular point, the interval's end: the grid
    search had reported the objective of the CasADi graph's split of theta_1 + theta_3
    (0.0076) but returned ik's joints (0.0634 there). Its samples now step 1e-7 off, and
    the reported |delta_q| is that of the returned joints to 1e-9 (1e-16 / sin(theta_2) at
    theta_2 ~ 1e-7)."""
    robot = presets.zhou2015_space()
    arm, q0 = robot.arm, presets.zhou2015_q_start()
    rng = np.random.default_rng(11)
    for _ in range(2):
        q = rng.uniform(arm.lower, arm.upper)
    q[1] = 0.0
    pose = armangle.fk(arm, q)
    for search in ("grid", "chebyshev"):
        sol = armangle.solve(robot, pose, q0, search=search)
        again = float(armangle.attitude_disturbance(robot, q0, sol.q))
        assert abs(again - sol.objective) <= 1e-9


def test_intervals_that_are_all_points_are_searched_as_points():
    """Every interval of zero width (isolated members only): the least of their values, no
    pieces (a regression: the candidates' reordering indexed an empty set of pieces)."""
    res = chebyshev_minimize(lambda x, g: np.cos(x) + 0.1 * g, np.array([0.3, 1.0]), np.array([0.3, 1.0]),
                             np.array([0, 1]))
    assert (res.arm_angle, res.gc_index, res.pieces) == (1.0, 1, 0)
    assert res.value == np.cos(1.0) + 0.1
