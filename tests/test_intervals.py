"""IntervalSet algebra against pointwise membership on a dense grid."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armangle.arm.intervals import IntervalSet, wrap_angle

from .helpers import examples

GRID = np.linspace(-np.pi, np.pi, 4001)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
pairs = st.lists(st.tuples(angle, angle).map(sorted).map(tuple), max_size=5)


def _mask(pieces):
    m = np.zeros(GRID.shape, bool)
    for lo, hi in pieces:
        m |= (GRID >= lo) & (GRID <= hi)
    return m


@settings(max_examples=examples(200))
@given(pairs, pairs)
def test_union_intersection_match_pointwise(a, b):
    sa, sb = IntervalSet(a), IntervalSet(b)
    ma, mb = _mask(a), _mask(b)
    np.testing.assert_array_equal(sa.contains(GRID, tol=0.0), _closed(ma))
    union, inter = sa | sb, sa & sb
    np.testing.assert_array_equal(union.contains(GRID, tol=0.0), _closed(ma | mb))
    np.testing.assert_array_equal(inter.contains(GRID, tol=0.0), _closed(ma & mb))
    assert union.measure == pytest.approx(sum(h - lo for lo, h in union))
    assert union.measure <= sa.measure + sb.measure + 1e-12
    assert inter.measure <= min(sa.measure, sb.measure) + 1e-12


def _wrap_mask(m):
    out = np.zeros_like(m)
    out[0] = out[-1] = m[0] or m[-1]  # -pi and pi are one point
    return out


def _closed(m):
    return m | _wrap_mask(m)


@settings(max_examples=examples(200))
@given(pairs, angle)
def test_nearest_is_a_member_and_nearest(a, psi):
    s = IntervalSet(a)
    if s.is_empty:
        with pytest.raises(ValueError, match="empty"):
            s.nearest(psi)
        return
    best = s.nearest(psi)
    assert s.contains(best, tol=1e-12)
    members = GRID[s.contains(GRID, tol=0.0)]
    if members.size:
        dist = np.abs(wrap_angle(members - psi)).min()
        assert abs(wrap_angle(best - psi)) <= dist + 1e-12


def test_wrap_identification_and_arcs():
    s = IntervalSet.from_arcs([(3.0, -3.0)])  # through pi
    assert list(s) == [(-np.pi, -3.0), (3.0, np.pi)]
    assert s.arcs() == [(3.0, -3.0)]
    assert np.pi in s and -np.pi in s and 0.0 not in s
    assert 3.1 + 2 * np.pi in s  # angles are wrapped first
    assert s.measure == pytest.approx(2 * (np.pi - 3.0))


def test_excluded_points_and_complement():
    s = IntervalSet([(-1.0, 1.0)], excluded=[0.0, 2.0])
    assert s.excluded.tolist() == [0.0]  # 2.0 is outside anyway
    assert 0.0 not in s and 0.5 in s
    assert s.nearest(0.0) == pytest.approx(1e-6)
    comp = s.complement()
    assert list(comp) == [(-np.pi, -1.0), (1.0, np.pi)]
    assert IntervalSet.full().complement().is_empty and IntervalSet().complement().is_full


def test_validation_and_repr():
    with pytest.raises(ValueError, match="lo <= hi"):
        IntervalSet([(1.0, 0.0)])
    with pytest.raises(ValueError, match="from_arcs"):
        IntervalSet([(0.0, 4.0)])
    with pytest.raises(ValueError, match="finite"):
        IntervalSet([(0.0, np.nan)])
    assert repr(IntervalSet()) == "IntervalSet(empty)"
    r = repr(IntervalSet([(0.0, np.pi / 2)], excluded=[0.1]))
    assert "[0.000, 90.000]" in r and "excluding 5.730" in r
    merged = IntervalSet([(0.0, 1.0), (0.5, 2.0), (2.0, 2.5)])
    assert list(merged) == [(0.0, 2.5)]
    g = merged.grid(0.1)
    assert g[0] == 0.0 and g[-1] == 2.5 and np.diff(g).max() <= 0.1 + 1e-12
