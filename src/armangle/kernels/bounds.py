"""Compiled kernel that turns the sweep's bit masks into interval endpoints (see
:mod:`armangle.kernels`)."""

from __future__ import annotations

import math

import numpy as np
from numba.cpython.unsafe.numbers import trailing_zeros

from ..configurations import GC_SIGNS, PSI_JOINTS
from .plane import inline_jit, jit

__all__ = ["GAP_TOL", "feasible_intervals", "lowest_bit", "merge_gaps", "row_intervals"]

#: Intervals whose gap is at most this [rad] are one interval: such a gap is round-off
#: where a joint touches its limit (a tangent root computed as two, ~1e-16 apart). Kept
#: small: near a singular point the joints turn at up to ``1/|sin theta_2|`` rad per rad, and
#: a real gap there can be 1e-12 wide.
GAP_TOL = 1e-14

_GC_SIGNS = GC_SIGNS.copy()
_PSI_JOINTS = np.array(PSI_JOINTS, dtype=np.int64)


@jit
def lowest_bit(low):
    """The index of the one set bit of ``low`` (a power of two): its trailing zeros."""
    return trailing_zeros(low)  # type: ignore[call-arg]  # a numba intrinsic, typed when compiled


@inline_jit
def row_intervals(out, i, gc, intervals, binding):
    """The intervals of pose i and GC index gc of :class:`FeasibleArrays` into
    ``intervals`` (K, 2) [rad] and ``binding`` (K, 2), in order; returns how many (the
    count, isolated members included). An endpoint at -pi or pi has joint 0, any other
    the 1-based joint of its boundary; an isolated member p is the interval [p, p]."""
    roots, order, starts, ends = out.roots, out.order, out.starts, out.ends
    i4 = 0 if _GC_SIGNS[gc, 1] > 0 else 1
    pts = out.points[i, gc]
    k, q = 0, 0
    s_bits, e_bits = starts[i, gc], ends[i, gc]
    rest = s_bits | e_bits
    while rest:  # the set bits in increasing order (most of the 49 pieces are not ends)
        low = rest & -rest
        rest ^= low
        p = lowest_bit(low)
        if s_bits >> p & 1:
            lo = -math.pi
            if p > 0:
                o = order[i, i4, p - 1]
                lo = roots[i, i4, o // 8, o % 8]
            while q < 4 and not math.isnan(pts[q]) and pts[q] < lo:  # isolated points before
                intervals[k, 0] = intervals[k, 1] = pts[q]
                binding[k, 0], binding[k, 1] = out.point_joints[i, gc, q, 0], out.point_joints[i, gc, q, 1]
                k += 1
                q += 1
            intervals[k, 0] = lo
            binding[k, 0] = 0 if lo == -math.pi else _PSI_JOINTS[order[i, i4, p - 1] // 8] + 1
        if e_bits >> p & 1:
            if p < 48:
                o = order[i, i4, p]
                value = roots[i, i4, o // 8, o % 8]
                intervals[k, 1] = value
                binding[k, 1] = 0 if value == math.pi else _PSI_JOINTS[o // 8] + 1
            else:
                intervals[k, 1] = math.pi
            k += 1
    while q < 4 and not math.isnan(pts[q]):
        intervals[k, 0] = intervals[k, 1] = pts[q]
        binding[k, 0], binding[k, 1] = out.point_joints[i, gc, q, 0], out.point_joints[i, gc, q, 1]
        k += 1
        q += 1
    return k


@inline_jit
def merge_gaps(intervals, binding, k):
    """Join, in place, consecutive intervals of one row (K, 2) whose gap is at most
    GAP_TOL (the later one's upper end and binding are kept); returns the new count and
    NaN-pads (0-pads the binding of) the rows freed."""
    m = 0
    for j in range(1, k):
        if intervals[j, 0] - intervals[m, 1] <= GAP_TOL:
            intervals[m, 1] = max(intervals[m, 1], intervals[j, 1])
            binding[m, 1] = binding[j, 1]
        else:
            m += 1
            if m != j:
                intervals[m, 0], intervals[m, 1] = intervals[j, 0], intervals[j, 1]
                binding[m, 0], binding[m, 1] = binding[j, 0], binding[j, 1]
    m = m + 1 if k > 0 else 0
    for j in range(m, k):
        intervals[j, 0] = intervals[j, 1] = math.nan
        binding[j, 0] = binding[j, 1] = 0
    return m


@jit
def feasible_intervals(out):
    """Intervals (n, 8, K, 2) [rad], NaN-padded, their binding joints (n, 8, K, 2),
    0-padded, and their count (n, 8), from :class:`FeasibleArrays`: :func:`row_intervals`
    of every pose and GC with round-off gaps merged (:func:`merge_gaps`); K is the largest
    count (at least 1)."""
    count = out.count
    n = count.shape[0]
    kmax = 1
    for i in range(n):
        for gc in range(8):
            kmax = max(kmax, count[i, gc])
    intervals = np.full((n, 8, kmax, 2), np.nan)
    binding = np.zeros((n, 8, kmax, 2), dtype=np.int64)
    merged = np.empty((n, 8), dtype=np.int64)
    kept = 1
    for i in range(n):
        for gc in range(8):
            k = row_intervals(out, i, gc, intervals[i, gc], binding[i, gc])
            merged[i, gc] = merge_gaps(intervals[i, gc], binding[i, gc], k)
            kept = max(kept, merged[i, gc])
    return intervals[:, :, :kept], binding[:, :, :kept], merged
