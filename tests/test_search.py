"""The 1-D search internals (armangle.search.grid): the batched root refinement and the
grid minimizer against known roots and minima, and the grid, extrema and attitude sets
of the disturbance objective against direct evaluation."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
import armangle.arm.configurations
from armangle import presets
from armangle.arm.intervals import IntervalSet
from armangle.arm.plane import arm_plane
from armangle.search.grid import (
    GRID_STEP,
    GRID_STEPS,
    REFINE_STEPS,
    XTOL,
    attitude_sets,
    grid_minimize,
    local_extrema,
    minimize_over_sets,
    refine_roots,
    sample_sets,
)
from armangle.space.disturbance import DEFAULT_STEPS
from armangle.space.objective import ArmAngleObjective

# -- refine_roots ------------------------------------------------------------------

#: Functions with one simple root in their bracket [a, b], f(a) < 0 < f(b).
SIMPLE = [
    (lambda x: x**3 - 2.0, 1.0, 2.0, 2.0 ** (1.0 / 3.0)),
    (lambda x: -np.cos(x), 1.0, 2.0, np.pi / 2),
    (lambda x: np.exp(x) - 3.0, 0.0, 2.0, np.log(3.0)),
    (lambda x: np.tanh(10.0 * (x - 0.3)), -1.0, 1.0, 0.3),  # steep: secant overshoots
    (lambda x: x - 0.25, 0.0, 1.0, 0.25),
    (lambda x: np.arctan(x + 2.5), -3.0, 3.0, -2.5),  # root near one end
]


class _Batch:
    """fun(points, which) over the brackets of SIMPLE, recording the calls."""

    def __init__(self, funcs):
        self.funcs, self.calls = funcs, []

    def __call__(self, points, which):
        assert points.shape == which.shape
        self.calls.append(which.copy())
        return np.array([self.funcs[w](x) for x, w in zip(points, which, strict=True)])

    def at(self, x):
        return np.array([f(v) for f, v in zip(self.funcs, x, strict=True)])


def _brackets(cases, frac=0.6):
    a = np.array([c[1] for c in cases])
    b = np.array([c[2] for c in cases])
    return a, b, a + frac * (b - a), np.array([c[3] for c in cases])


@pytest.mark.parametrize("xtol", [1e-8, 1e-12])
def test_refine_roots_finds_known_roots_in_one_batch(xtol):
    """All brackets at once: every root to xtol, superlinearly (a handful of rounds
    where bisection alone would need log2(width / xtol) = 27-42), and each round
    evaluates only the brackets still active, once each."""
    fun = _Batch([c[0] for c in SIMPLE])
    a, b, x0, roots = _brackets(SIMPLE)
    da, db, dx = fun.at(a), fun.at(b), fun.at(x0)
    assert (da < 0).all() and (db > 0).all()
    x, rounds = refine_roots(fun, a, b, da, db, x0, dx, xtol)
    np.testing.assert_allclose(x, roots, rtol=0, atol=xtol)
    assert rounds == len(fun.calls) and rounds <= 12
    for prev, cur in zip(fun.calls[:-1], fun.calls[1:], strict=True):
        assert np.unique(cur).size == cur.size and set(cur) <= set(prev)
    # The inputs are not modified in place.
    np.testing.assert_array_equal(a, _brackets(SIMPLE)[0])


def test_refine_roots_stops_at_an_exact_root_and_at_a_narrow_bracket():
    """A first iterate with value 0 is the root; a bracket already narrower than xtol
    is not refined; neither costs an evaluation."""
    r = 0.4 + 5e-13
    fun = _Batch([lambda x: x - 0.5, lambda x: x - r])
    a, b = np.array([0.0, 0.4]), np.array([1.0, 0.4 + 1e-12])
    x0 = np.array([0.5, 0.4 + 2.5e-13])
    da, db, dx = fun.at(a), fun.at(b), fun.at(x0)
    assert dx[0] == 0.0 and da[1] < 0 < db[1]
    x, rounds = refine_roots(fun, a, b, da, db, x0, dx, 1e-10)
    assert x[0] == 0.5 and abs(x[1] - r) <= 1e-12
    assert rounds == 0 and fun.calls == []


def test_refine_roots_meets_xtol_at_a_triple_root():
    """At a triple root the secant steps converge only linearly; the bisection that
    the docstring promises when the bracket fails to halve in two rounds would still
    bring the bracket of width 1 below 1e-10 within 2 * 34 rounds."""
    f = lambda x: (x - 0.7) ** 3  # noqa: E731
    fun = _Batch([f])
    a, b, x0 = np.array([0.0]), np.array([1.0]), np.array([0.6])
    x, rounds = refine_roots(fun, a, b, fun.at(a), fun.at(b), x0, fun.at(x0), 1e-10)
    assert abs(x[0] - 0.7) <= 1e-10 and rounds <= 2 * 34 + 2


# -- grid_minimize -----------------------------------------------------------------


def test_grid_minimize_interior_minimum_among_local_minima():
    """(psi - 0.3)^2 + 0.2 sin^2(4 (psi - 0.3)) is zero only at 0.3 and has further
    local minima near 0.3 + k pi / 4: from a fine and from a coarse (10 deg) grid the
    global one is found and refined far below the grid step. The argmin of a smooth
    minimum is fixed by function values only to ~sqrt(eps) relative, hence 1e-8."""
    cost = lambda p: (p - 0.3) ** 2 + 0.2 * np.sin(4 * (p - 0.3)) ** 2  # noqa: E731
    for step in (np.radians(0.5), np.radians(10.0)):
        psi, value = grid_minimize(cost, IntervalSet.full(), step)
        assert abs(psi - 0.3) < 1e-8 and 0.0 <= value < 1e-15
        assert value == float(cost(np.array([psi]))[0])
    # A trigonometric cost with a known minimum at psi = 2: -1.5 there, others above.
    trig = lambda p: -np.cos(p - 2.0) - 0.5 * np.cos(3 * (p - 2.0))  # noqa: E731
    psi, value = grid_minimize(trig, IntervalSet.full(), np.radians(2.0))
    assert abs(psi - 2.0) < 1e-8 and value == pytest.approx(-1.5, abs=1e-15)


def test_grid_minimize_endpoints_and_gaps():
    two = IntervalSet([(-1.0, -0.5), (0.2, 1.0)])
    # Minimum in the gap: the nearer endpoint, exactly (grids include endpoints).
    assert grid_minimize(lambda p: p**2, two, 0.05) == (0.2, pytest.approx(0.04, abs=1e-16))
    # Interior minimum of the second interval.
    psi, value = grid_minimize(lambda p: (p - 0.7) ** 2, two, 0.1)
    assert abs(psi - 0.7) < 1e-8 and value < 1e-15
    # The best grid point -0.2 has 0.1 as its right neighbour: the bounded refinement
    # between them finds -0.1 in the gap, which is no member and is rejected.
    gap = IntervalSet([(-1.0, -0.2), (0.1, 1.0)])
    psi, value = grid_minimize(lambda p: (p + 0.1) ** 2, gap, 0.05)
    assert psi == -0.2 and value == pytest.approx(0.01, abs=1e-16)
    # A monotonic cost: the interval end.
    assert grid_minimize(np.cos, IntervalSet([(-3.0, 3.0)]), 0.1)[0] in (-3.0, 3.0)


def test_grid_minimize_beats_every_sample_of_a_dense_grid():
    rng = np.random.default_rng(3)
    for _ in range(20):
        c = rng.normal(size=(3, 2))
        cost = lambda p, c=c: sum(a * np.sin((k + 1) * p) + b * np.cos((k + 1) * p)  # noqa: E731
                                  for k, (a, b) in enumerate(c))
        ends = np.sort(rng.uniform(-np.pi, np.pi, 4))
        s = IntervalSet([(ends[0], ends[1]), (ends[2], ends[3])])
        psi, value = grid_minimize(cost, s, np.radians(1.0))
        assert psi in s
        dense = s.grid(np.radians(0.01))
        assert value <= cost(dense).min() + 1e-12


# -- the disturbance objective's grid, extrema and attitude sets ---------------------


@pytest.fixture(scope="module")
def robot():
    return presets.zhou2015_space()


def _problem(robot, pose, q_start):
    ev = ArmAngleObjective(robot, arm_plane(robot.arm, pose), q_start)
    sets = {g: s for g, s in armangle.feasible_arm_angles_all(robot.arm, pose).items() if not s.is_empty}
    return ev, sets


def _poses(robot, n=3, seed=8):
    rng = np.random.default_rng(seed)
    arm = robot.arm
    return np.concatenate([presets.zhou2015_target()[None],
                           armangle.fk(arm, rng.uniform(arm.lower, arm.upper, size=(n, 7)))])


def _local_minima(f, first, last):
    """Interior strict-left / weak-right local minima of samples (as the search defines them)."""
    left, right = np.r_[np.inf, f[:-1]], np.r_[f[1:], np.inf]
    return np.flatnonzero(~first & ~last & (f < left) & (f <= right))


def test_sample_sets_cover_every_interval_and_bracket_like_the_full_objective(robot):
    """Every interval is sampled from end to end at most grid_step apart. The cheap
    GRID_STEPS objective is |delta_q|^2 of the IK joints (checked against
    armangle.attitude_disturbance), within 1e-2 relative; the decision it is used for,
    which samples are local minima, is the same as with the full integrator."""
    q0 = presets.zhou2015_q_start()
    for pose in _poses(robot):
        ev, sets = _problem(robot, pose, q0)
        grid = sample_sets(ev, sets, GRID_STEP)
        assert len(grid.intervals) == sum(len(s) for s in sets.values())
        for j, (gc, lo, hi) in enumerate(grid.intervals):
            pts = grid.psi[grid.ivi == j]
            assert pts[0] == lo and pts[-1] == hi and (np.diff(pts) > 0).all()
            assert np.diff(pts).max() <= GRID_STEP + 1e-15 and pts.size >= 3
            assert (grid.gci[grid.ivi == j] == armangle.arm.configurations.gc_index(gc)).all()
        full = armangle.attitude_disturbance(robot, q0, ev.joints(grid.psi, grid.gci)) ** 2
        (ref,) = ev(grid.psi, grid.gci, DEFAULT_STEPS, False)
        np.testing.assert_allclose(ref, full, rtol=1e-12, atol=0)
        np.testing.assert_allclose(grid.f, full, rtol=1e-2, atol=0)
        np.testing.assert_array_equal(_local_minima(grid.f, grid.first, grid.last),
                                      _local_minima(full, grid.first, grid.last))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_local_extrema_are_stationary_points_in_their_brackets(robot, sign):
    """Refined minima (sign 1) and maxima (-1) lie between the bracketing samples,
    have a vanishing derivative (REFINE_STEPS objective), and are the extremum of the
    full objective on a 1e-6 rad grid within 1e-4 rad of them."""
    q0 = presets.zhou2015_q_start()
    seen = 0
    for pose in _poses(robot):
        ev, sets = _problem(robot, pose, q0)
        grid = sample_sets(ev, sets, GRID_STEP)
        i, roots, rounds = local_extrema(ev, grid, XTOL, sign)
        assert i.size == roots.size and rounds <= 80
        if not i.size:
            continue
        k = grid.gci[i]
        # The bracket: the two cells around an interior sample, or an interval's end cell.
        lo = grid.psi[np.where(grid.first[i], i, i - 1)]
        hi = grid.psi[np.where(grid.last[i], i, np.minimum(i + 1, grid.psi.size - 1))]
        assert (roots > lo).all() and (roots < hi).all()
        # Within XTOL of a root of the derivative (REFINE_STEPS objective): the derivative
        # changes sign (or vanishes) across [root - XTOL, root + XTOL].
        _, d_lo = ev(roots - XTOL, k, REFINE_STEPS, True)
        _, d_hi = ev(roots + XTOL, k, REFINE_STEPS, True)
        assert (sign * d_lo <= 0).all() and (sign * d_hi >= 0).all()
        for r, g in zip(roots, k, strict=True):
            d = r + np.linspace(-1e-4, 1e-4, 201)
            (v,) = ev(d, np.full(d.size, g), DEFAULT_STEPS, False)
            (vr,) = ev(np.array([r]), np.array([g]), DEFAULT_STEPS, False)
            assert sign * vr[0] <= (sign * v).min() + 1e-15
            seen += 1
    assert seen > 0


def test_minimize_over_sets_counts_and_best_points(robot):
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    ev, sets = _problem(robot, pose, q0)
    best, n_grid, n_brackets, rounds = minimize_over_sets(ev, sets, GRID_STEP, XTOL, DEFAULT_STEPS)
    grid = sample_sets(ev, sets, GRID_STEP)
    assert n_grid == grid.psi.size and n_brackets == local_extrema(ev, grid, XTOL)[0].size
    assert [(b.gc, b.interval) for b in best] == [(gc, (lo, hi)) for gc, lo, hi in grid.intervals]
    for b in best:
        lo, hi = b.interval
        assert lo <= b.arm_angle <= hi and b.at_endpoint == (b.arm_angle in (lo, hi))
        q = armangle.ik(robot.arm, pose, b.arm_angle, b.gc).q
        objective = float(armangle.attitude_disturbance(robot, q0, q))
        assert objective == pytest.approx(b.objective, rel=0, abs=1e-14)


def test_attitude_sets_edge_bounds(robot):
    """A bound above every value admits the whole feasible sets; a bound of zero
    admits nothing (a minimum touching it is an isolated point, dropped); the best
    points are those of minimize_over_sets; a negative or NaN bound is refused."""
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    ev, sets = _problem(robot, pose, q0)
    feasible = armangle.feasible_arm_angles_all(robot.arm, pose)
    loose, best = attitude_sets(ev, feasible, 10.0, GRID_STEP, XTOL, DEFAULT_STEPS)
    assert set(loose) == set(feasible)
    for gc, fs in feasible.items():
        assert loose[gc].isclose(fs) if not fs.is_empty else loose[gc].is_empty
    ref, *_ = minimize_over_sets(ev, sets, GRID_STEP, XTOL, DEFAULT_STEPS)
    assert best == ref
    tight, _ = attitude_sets(ev, feasible, 0.0, GRID_STEP, XTOL, DEFAULT_STEPS)
    assert all(s.is_empty for s in tight.values())
    for bad in (-0.1, np.nan):
        with pytest.raises(ValueError, match="attitude_bound"):
            attitude_sets(ev, feasible, bad, GRID_STEP, XTOL, DEFAULT_STEPS)


def test_grid_steps_constants():
    """The cheap integrators are cheaper than the full one they stand in for."""
    assert 1 <= GRID_STEPS < REFINE_STEPS < DEFAULT_STEPS
