"""The small native helpers of the feasible-set kernel that replace library calls on the
one-pose hot path, each against the call it replaces: the midpoint test without the angle
(``midpoint_flags`` of cpp/singular.hpp) against atan2 / acos and the arc test,
``wrap_mod``'s fast path against ``fmod``, and ``lowest_bit`` against the powers of two.

Tolerance: the angle-free test decides as the angle test does except where the angle is
within 1e-12 rad of a boundary of the widened arc (the two round differently there: the
cross products and cosines are exact to ~1e-16 relative, acos and atan2 to an ulp, and
near |v| = 1 acos turns a 1e-16 change of v into ~1e-8 of angle, so the cos-type
comparison is made in v: within 1e-15 of a bound's cosine), or, for a plain arc, within
1e-12 of +-pi (the plain comparison does not wrap there; the arc test, which the
angle-free one is, does), and so also where an end of a plain arc, widened by the tolerance,
passes +-pi: the part of the slack beyond the seam, which the arc test takes from the other
side of it (found: the arc [-pi, -pi + 1e-12] and the direction at pi - 9.9e-11, within the
slack below -pi). The sweep decides a tan-type joint by the plain comparison only where its
direction is (0, 0) and has no angle (else by the angle-free test, or by the wrapping one for
the sum rows), so that difference decides nothing there.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from armangle import _core
from armangle.arm.feasible import MIDPOINT_TOL

from .helpers import examples

midpoint_bounds = _core.midpoint_bounds
wrap_mod = _core.wrap_mod
lowest_bit = _core.lowest_bit


def midpoint_flags(bounds, cos_type, v_n, v_d, width, tol):
    """The native midpoint test of one joint: (+theta passes, -theta passes)."""
    out = _core.midpoint_flags(np.asarray(bounds, dtype=float)[None], np.array([bool(cos_type)]),
                               np.array([float(v_n)]), np.array([float(v_d)]), np.array([float(width)]),
                               tol)[0]
    return bool(out[0]), bool(out[1])


def _arc(theta, start, width, margin, plain, tol):
    return _core.arc_tests(np.array([float(theta)]), np.array([float(start)]), np.array([float(width)]),
                           np.array([float(margin)]), bool(plain), tol)[0]


def in_limits(theta, start, width, plain, tol):
    return bool(_arc(theta, start, width, 0.0, plain, tol)[1])


def off_singular(theta, margin, tol):
    return bool(_arc(theta, 0.0, 1.0, margin, True, tol)[2])

TOL = MIDPOINT_TOL
#: Where the two tests may round differently [rad] (module docstring).
NEAR = 1e-12

SETTINGS = settings(max_examples=examples(300))


def _near(t, edges):
    return any(abs(math.remainder(t - e, 2.0 * math.pi)) < NEAR for e in edges)


def _past_the_seam(t, start, width):
    """Whether t lies in the part of a plain arc's widened slack beyond +-pi (module docstring)."""
    lo, hi = start - TOL, start + width + TOL
    return ((lo < -math.pi and t >= lo + 2.0 * math.pi - NEAR)
            or (hi > math.pi and t <= hi - 2.0 * math.pi + NEAR))


# Angles aimed at the special set: exact 0 and +-pi, the limits, the limits widened by the
# tolerance, and a hair either side of those.
def _angles(lo, hi):
    specials = [0.0, math.pi, -math.pi, lo, hi, lo - TOL, hi + TOL]
    return st.one_of(st.floats(-math.pi, math.pi),
                     st.sampled_from(specials).flatmap(
                         lambda a: st.sampled_from([a, a + 1e-13, a - 1e-13, a + 2e-10, a - 2e-10])))


@st.composite
def tan_cases(draw):
    start = draw(st.one_of(st.floats(-math.pi, math.pi), st.sampled_from([-math.pi, 0.0, math.pi / 2])))
    width = draw(st.one_of(st.floats(0.0, 2.0 * math.pi + 0.1),
                           st.sampled_from([0.0, math.pi - 2 * TOL, math.pi, math.pi + 1e-9,
                                            2 * math.pi - 2 * TOL, 2 * math.pi])))
    phi = draw(_angles(start, start + width))
    radius = draw(st.sampled_from([1.0, 1e-6, 3.7, 1e-150]))
    return start, width, phi, radius


@SETTINGS
@given(tan_cases())
# Found by the exploring profile: the direction within the slack below -pi, seen from +pi.
@example(case=(-3.141592653589793, 1e-12, -3.141592653688793, 1.0))
def test_the_tan_type_midpoint_test_is_the_arc_test_of_atan2(case):
    start, width, phi, radius = case
    v_d, v_n = radius * math.cos(phi), radius * math.sin(phi)
    if v_d == 0.0 and v_n == 0.0:  # the kernel takes the angle there
        return
    plain = start >= -math.pi and start + width <= math.pi
    starts, widths = np.full(6, start), np.full(6, width)
    bounds = midpoint_bounds(starts, widths, np.zeros(6), plain, TOL)[0]
    plus, minus = midpoint_flags(bounds, False, v_n, v_d, width, TOL)
    t = math.atan2(v_n, v_d)
    t_minus = t - math.pi if t > 0 else t + math.pi
    edges = [start - TOL, start + width + TOL] + ([math.pi] if plain else [])
    for got, angle in ((plus, t), (minus, t_minus)):
        if not _near(angle, edges) and not (plain and _past_the_seam(angle, start, width)):
            assert got == in_limits(angle, start, width, plain, TOL), (angle, got)


@st.composite
def cos_cases(draw):
    lo = draw(st.one_of(st.floats(-math.pi, math.pi), st.sampled_from([-math.pi, 0.0, math.pi])))
    width = draw(st.one_of(st.floats(0.0, math.pi - lo), st.just(math.pi - lo), st.just(0.0)))
    margin = draw(st.one_of(st.just(0.0), st.floats(0.0, 1.5), st.just(1e-3)))
    t = draw(_angles(lo, lo + width).map(abs))
    v = draw(st.one_of(st.just(math.cos(t)), st.sampled_from([1.0, -1.0, 0.0, 1.0 + 1e-12, -1.5])))
    return lo, width, margin, v


@SETTINGS
@given(cos_cases())
def test_the_cos_type_midpoint_test_is_the_limit_and_margin_test_of_acos(case):
    lo, width, margin, v = case
    starts, widths, margins = np.full(6, lo), np.full(6, width), np.full(6, margin)
    bounds = midpoint_bounds(starts, widths, margins, True, TOL)[1]
    if np.isnan(bounds[0]):  # a bound within 1e-7 of 0 or pi: the kernel takes the angle
        return
    plus, minus = midpoint_flags(bounds, True, v, 0.0, width, TOL)
    t = math.acos(min(max(v, -1.0), 1.0))
    edges = [lo - TOL, lo + width + TOL, -(lo - TOL), -(lo + width + TOL)]
    if margin > 0.0:
        edges += [margin - TOL, math.pi - margin + TOL]
    vc = min(max(v, -1.0), 1.0)
    near_v = any(abs(vc - math.cos(e)) < 1e-15 for e in edges)
    for got, angle in ((plus, t), (minus, -t)):
        if not (_near(angle, edges) or near_v):
            want = in_limits(angle, lo, width, True, TOL) and off_singular(angle, margin, TOL)
            assert got == want, (angle, got)


def test_a_cos_type_joint_of_an_arc_that_is_not_plain_takes_the_angle():
    bounds = midpoint_bounds(np.full(6, 2.0), np.full(6, 2.5), np.zeros(6), False, TOL)
    assert np.isnan(bounds[[1, 4]]).all() and np.isfinite(bounds[[0, 2, 3, 5]]).all()


@pytest.mark.parametrize("margin, lo, width",
                         [(1e-8, -2.0, 4.0), (0.0, 1e-9, 2.0), (0.0, -2.0, 2.0 + math.pi - 1e-9)])
def test_a_cos_type_bound_next_to_0_or_pi_takes_the_angle(margin, lo, width):
    """cos t = 1 - t^2 / 2 rounds to 1 below t ~ 1.5e-8: a margin or limit there cannot be a
    range of cos theta (with margin 1e-8 the exact singular point theta_2 = 0 would pass)."""
    bounds = midpoint_bounds(np.full(6, lo), np.full(6, width), np.full(6, margin), True, TOL)
    assert np.isnan(bounds[[1, 4]]).all()


@SETTINGS
@given(st.one_of(st.floats(-20.0, 20.0),
                 st.sampled_from([0.0, -0.0, 2 * math.pi, -2 * math.pi, math.pi, 4 * math.pi, math.nan,
                                  np.nextafter(2 * math.pi, 0.0), -np.nextafter(2 * math.pi, 0.0)])))
def test_wrap_mod_is_fmod_with_numpy_signs(x):
    m = 2.0 * math.pi
    r = np.fmod(x, m)
    want = r + m if r < 0.0 else (0.0 if r == 0.0 else r)
    got = wrap_mod(x, m)
    assert (math.isnan(got) and math.isnan(want)) or (got == want and math.copysign(1, got) == 1.0)


def test_lowest_bit_is_the_index_of_a_power_of_two():
    assert [lowest_bit(int(np.int64(1) << k)) for k in range(63)] == list(range(63))
