"""The attitude-feasible sets from Chebyshev interpolants (armangle.search.attitude), checked
against a dense evaluation of the full objective, and the colleague-matrix roots they rest on."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import chebyshev as cheb

import armangle
from armangle import presets
from armangle.arm.plane import arm_plane
from armangle.search import solver
from armangle.search.attitude import chebyshev_attitude_sets, piece_roots
from armangle.search.disturbance import RESOLUTIONS
from armangle.search.grid import XTOL
from armangle.search.solver import attitude_feasible_arm_angles_all, solve
from armangle.space.disturbance import DEFAULT_STEPS
from armangle.space.objective import ArmAngleObjective

from .helpers import examples

RES = RESOLUTIONS["disturbance"]


@pytest.fixture(scope="module")
def robot():
    return presets.zhou2015_space()


def _task(robot, seed):
    q0 = presets.zhou2015_q_start()
    if seed < 0:
        pose = presets.zhou2015_target()
    else:
        rng = np.random.default_rng(seed)
        pose = armangle.fk(robot.arm, rng.uniform(robot.arm.lower, robot.arm.upper))
    plane = arm_plane(robot.arm, pose)
    ev = ArmAngleObjective(robot, plane, q0)
    return ev, plane, armangle.feasible_arm_angles_all(robot.arm, pose)


def _dense(ev, feasible, step=1e-3):
    """(psi, GC index, f) on every feasible interval, ``step`` apart, ends included."""
    psi, col = [], []
    for k, gc in enumerate(armangle.GCS):
        for lo, hi in feasible[gc]:
            g = np.linspace(lo, hi, max(int(np.ceil((hi - lo) / step)), 1) + 1)
            psi.append(g)
            col.append(np.full(g.size, k))
    p, c = np.concatenate(psi), np.concatenate(col)
    return p, c, ev(p, c, DEFAULT_STEPS, False)[0]


@pytest.mark.parametrize("seed", [-1, 3, 11])
def test_sets_against_dense_evaluation(robot, seed):
    """Against the full objective at 1e-3 rad over every feasible interval, for bounds at
    quantiles of its values and just above its sampled local minima (near-tangent
    crossings): every member is within the bound and every non-member above it, to the
    value that the boundaries' tolerance XTOL admits (|f'| XTOL, below 1e-8 here); every
    boundary inside a feasible interval is a root of |delta_q| = bound to 1e-8."""
    ev, plane, feasible = _task(robot, seed)
    psi, col, f = _dense(ev, feasible)
    inner = np.flatnonzero((f[1:-1] < f[:-2]) & (f[1:-1] < f[2:]) & (col[1:-1] == col[:-2])
                           & (col[1:-1] == col[2:])) + 1
    bounds = [*np.sqrt(np.quantile(f, [0.05, 0.5, 0.95])), *(np.sqrt(f[i] * (1 + 1e-6)) for i in inner[:3])]
    for bound in bounds:
        sets = chebyshev_attitude_sets(ev, plane, feasible, bound, RES, DEFAULT_STEPS, XTOL)
        inside = np.zeros(psi.size, bool)
        for k, gc in enumerate(armangle.GCS):
            sel = col == k
            inside[sel] = sets[gc].contains(psi[sel], tol=1e-12)
            for lo, hi in sets[gc]:
                for e in (lo, hi):
                    if np.abs(feasible[gc].intervals - e).min() > 1e-9:
                        (v,) = ev(np.array([e]), np.array([k]), DEFAULT_STEPS, False)
                        assert abs(np.sqrt(v[0]) - bound) < 1e-8, (gc, e)
        b2 = bound**2
        assert (f[inside] <= b2 + 1e-8).all()
        assert (f[~inside] >= b2 - 1e-8).all()


def test_edge_bounds_and_agreement_with_the_grid(robot):
    """A bound above every value (or inf) admits the whole feasible sets, zero admits
    nothing; a bad bound is refused; on the paper's task both searches give the same sets
    to XTOL."""
    ev, plane, feasible = _task(robot, -1)
    for loose in (10.0, np.inf):
        sets = chebyshev_attitude_sets(ev, plane, feasible, loose, RES, DEFAULT_STEPS, XTOL)
        for gc, fs in feasible.items():
            assert sets[gc].isclose(fs) if not fs.is_empty else sets[gc].is_empty
    tight = chebyshev_attitude_sets(ev, plane, feasible, 0.0, RES, DEFAULT_STEPS, XTOL)
    assert all(s.is_empty for s in tight.values())
    for bad in (-0.1, np.nan):
        with pytest.raises(ValueError, match="attitude_bound"):
            chebyshev_attitude_sets(ev, plane, feasible, bad, RES, DEFAULT_STEPS, XTOL)
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    best = solve(robot, pose, q0).objective
    for bound in (1.05 * best, 1.5 * best, 3 * best):
        a = attitude_feasible_arm_angles_all(robot, pose, q0, bound)
        b = attitude_feasible_arm_angles_all(robot, pose, q0, bound, search="grid")
        for gc in a:
            assert a[gc].isclose(b[gc], tol=1e-7), gc
    with pytest.raises(ValueError, match="search"):
        attitude_feasible_arm_angles_all(robot, pose, q0, 0.1, search="dense")


def test_solve_with_a_bound_by_either_search(robot):
    """solve's attitude bound holds with both searches; an unmet bound reports the least
    |delta_q|, which is solve's own optimum."""
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    best = solve(robot, pose, q0)
    for search in ("chebyshev", "grid"):
        s = solve(robot, pose, q0, "joint_limits", attitude_bound=1.5 * best.objective, search=search)
        assert float(armangle.attitude_disturbance(robot, q0, s.q)) <= 1.5 * best.objective + 1e-9
    with pytest.raises(armangle.AttitudeBoundError) as err:
        solve(robot, pose, q0, attitude_bound=0.5 * best.objective)
    assert err.value.smallest == pytest.approx(best.objective, abs=1e-12)


_root = st.one_of(st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0]),
                  st.floats(-1.0, 1.0, allow_nan=False))


@settings(max_examples=examples(200))
@given(st.lists(_root, min_size=1, max_size=6), st.booleans())
def test_piece_roots_find_every_simple_root(roots, double):
    """Series built from known roots (with exact 0, +-1/2, +-1, and a double root): every
    simple root 1e-6 inside (-1, 1) is found to its condition, 1e3 eps ||c||_1 / |p'(x)|
    (the value's rounding over the slope); every root returned is a root of the series to
    1e-9 of its scale (the backward error) and lies within 1e-2 of a true root."""
    r = np.array(roots + ([roots[0]] if double else []))
    c = cheb.chebfromroots(r)
    got = piece_roots(c, 0.0, 1e-14 * np.abs(c).max())
    eps, norm = np.finfo(float).eps, np.abs(c).sum()
    for x in np.unique(r):
        slope = abs(cheb.chebval(x, cheb.chebder(c)))
        if abs(x) < 1 - 1e-6 and (r == x).sum() == 1 and slope > 1e6 * eps * norm:
            assert np.abs(got - x).min(initial=np.inf) <= 1e3 * eps * norm / slope, (x, got)
    assert (np.abs(cheb.chebval(got, c)) <= 1e-9 * np.abs(c).max()).all()
    assert (np.abs(got[:, None] - r).min(axis=1, initial=np.inf) < 1e-2).all()
    assert (np.diff(got) >= 0).all() and (np.abs(got) < 1).all()
    # A level above the series' largest value on [-1, 1] has no roots.
    top = np.abs(c).sum() + 1.0
    assert piece_roots(c, top, 0.0).size == 0


def _whirl_task(robot):
    """A target with theta_2 = 1e-8 (the joints whirl near psi = 0, where GC (+,+,+)'s
    second feasible interval starts at 6.5e-9 rad)."""
    rng = np.random.default_rng(5)
    rng.uniform(robot.arm.lower, robot.arm.upper)
    q = rng.uniform(robot.arm.lower, robot.arm.upper)
    q[1] = 1e-8
    return armangle.fk(robot.arm, q)


@pytest.mark.parametrize("offset", [1.5e-7, 1e-6])
def test_a_root_near_an_interval_end_stays_and_unresolved_pieces_are_sampled(robot, offset):
    """Regressions (both found in review): a boundary 1.5e-7 rad inside a feasible interval's
    end was moved to the end (where |delta_q| is 55% above the bound), and an unresolved piece's
    wobbling interpolant cut a member stretch out of the set. Now the set starts within
    1e-8 rad (XTOL) of the root at ``offset`` and holds the samples below the bound there."""
    pose, q0, g = _whirl_task(robot), presets.zhou2015_q_start(), (1, 1, 1)
    lo = armangle.feasible_arm_angles_all(robot.arm, pose)[g].intervals[1, 0]
    x = lo + offset
    bound = float(armangle.attitude_disturbance(robot, q0, armangle.ik(robot.arm, pose, x, g).q))
    s = attitude_feasible_arm_angles_all(robot, pose, q0, bound, gcs=[g])[g]
    start = s.intervals[np.searchsorted(s.intervals[:, 0], 0.0), 0]
    assert abs(start - x) < 1e-8
    psi = np.linspace(x + 1e-8, x + 2e-6, 50)
    dq = armangle.attitude_disturbance(robot, q0, armangle.ik(robot.arm, pose, psi, g).q)
    assert s.contains(psi[dq < bound - 1e-9], tol=0.0).all()


def test_an_interval_within_the_gaps_of_an_excluded_point(robot):
    """An interval 1.5e-7 rad wide around an excluded point lies all within the singular gaps:
    it is kept as its end (a regression: the search had no piece and solve raised IndexError);
    a loose bound admits the interval."""
    ev, plane, feasible = _task(robot, -1)
    g = next(gc for gc in armangle.GCS if not feasible[gc].is_empty)
    a = feasible[g].intervals[0, 0]
    tiny = {g: armangle.IntervalSet([(a, a + 1.5e-7)], excluded=[a + 0.75e-7])}
    sets = chebyshev_attitude_sets(ev, plane, tiny, 10.0, RES, DEFAULT_STEPS, XTOL)
    assert sets[g].isclose(tiny[g])


def test_the_native_interpolants_give_the_oracles_sets(robot):
    """8 random tasks, bounds 1.02, 1.5 and 3 times each task's least |delta_q|: the sets from
    the native loop's interpolants
    are the numpy oracle's, every interval count equal. The coefficients are sums in another
    order than numpy's FFT (~1e-16 of the values), so the interpolants' roots differ by ~1e-16;
    an end that is a root is then refined to xtol on the objective from brackets that differ,
    and the two refined roots lie within xtol of the root each, so within 2 xtol of each other
    (5e-9 rad measured); every other end (a feasible interval's) is the same to 1e-12 rad, and
    most ends are."""
    from .oracles.attitude_search import chebyshev_attitude_sets as oracle

    rng = np.random.default_rng(5)
    seen = close = 0
    for q in rng.uniform(robot.arm.lower, robot.arm.upper, size=(8, 7)):
        prob = solver._Problem(robot, armangle.fk(robot.arm, q), presets.zhou2015_q_start(), None, 0.0, None)
        least = solve(robot, prob.pose, presets.zhou2015_q_start()).objective
        for bound in (1.02 * least, 1.5 * least, 3 * least):
            got = chebyshev_attitude_sets(prob.objective, prob.plane, prob.feasible, bound, RES, 12, XTOL)
            ref = oracle(prob.objective, prob.plane, prob.feasible, bound, RES, 12, XTOL)
            for g in ref:
                assert got[g].intervals.shape == ref[g].intervals.shape
                np.testing.assert_allclose(got[g].intervals, ref[g].intervals, rtol=0, atol=2 * XTOL)
                seen += ref[g].intervals.size
                close += int((np.abs(got[g].intervals - ref[g].intervals) <= 1e-12).sum())
    assert seen > 20 and close >= 0.8 * seen
