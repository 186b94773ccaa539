"""Compiled kernels of the exact feasible sets: the boundary roots, the sweep over them
and the intervals (see :mod:`armangle.kernels`)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..configurations import COS_TYPE, GC_SIGNS, PSI_JOINTS
from ..exceptions import IKStatus
from .plane import coefficients_one, jit, plane_one, plane_work, wrap_mod

__all__ = [
    "MIDPOINT_TOL",
    "SINGULAR_REL_TOL",
    "TANGENT_TOL",
    "FeasibleArrays",
    "LimitArgs",
    "feasible_arrays",
    "feasible_intervals",
    "feasible_range",
    "feasible_sets",
    "sweep_range",
]

#: Slack of the midpoint membership test [rad]. Midpoints sit half a piece away from
#: any boundary, so only pieces narrower than ~2e-10 rad are affected.
MIDPOINT_TOL = 1e-10
#: A tangent root (k = +-sqrt(a^2 + b^2)) perturbed by round-off is still a root.
TANGENT_TOL = 1e-12
#: ``|D| / (|a_d| + |b_d| + |c_d|)`` below this at a root of N marks a singular point.
SINGULAR_REL_TOL = 1e-9

_OK = int(IKStatus.OK)
_TWO_PI = 2.0 * math.pi
_COS_TYPE = COS_TYPE.copy()
_GC_SIGNS = GC_SIGNS.copy()
_PSI_JOINTS = np.array(PSI_JOINTS, dtype=np.int64)
#: The 49 pieces between -pi, the 48 sorted boundary candidates of one GC4 (8 per psi
#: joint: the two roots of each of up to four equations) and pi, as bits.
_PIECES = (1 << 49) - 1


class LimitArgs(NamedTuple):
    """Joint limits as arcs of DH angle, for :func:`sweep_range` (see
    ``armangle.feasible.limit_args``).

    Attributes:
        start: Start of each psi joint's arc [rad], (6,).
        width: Its width [rad], (6,).
        cos_end: Cosine of both ends of each arc, (6, 2).
        sin_end: Sine of both ends of each arc, (6, 2).
        plain: Every arc lies within [-pi, pi] (a plain comparison is the arc test).
        start4: Start of the elbow's arc [rad].
        width4: Its width [rad].
    """

    start: NDArray[np.float64]
    width: NDArray[np.float64]
    cos_end: NDArray[np.float64]
    sin_end: NDArray[np.float64]
    plain: bool
    start4: float
    width4: float
    margin: NDArray[np.float64]
    cos_margin: NDArray[np.float64]
    margin4: float


class FeasibleArrays(NamedTuple):
    """Per-pose outputs of :func:`sweep_range` / :func:`feasible_range` for n poses.

    Attributes:
        status: (n,) int8 status codes.
        roots: (n, 2, 6, 8) sorted boundary candidates per GC4 and psi joint [rad].
        bits: (n, 2, 2, 6) piece bits per GC4, sign of the joint's GC entry and joint.
        singular: (n, 2, 8) algorithmic singular points per GC4 [rad], NaN-padded.
        theta4_ok: (n, 8) whether each GC's elbow angle is within its limits.
        order: (n, 2, 48) the boundaries of each GC4 in increasing order.
        starts: (n, 8) bit masks of the pieces that start an interval.
        ends: (n, 8) bit masks of the pieces that end an interval.
        count: (n, 8) number of intervals.
    """

    status: NDArray[np.int8]
    roots: NDArray[np.float64]
    bits: NDArray[np.int64]
    singular: NDArray[np.float64]
    theta4_ok: NDArray[np.bool_]
    order: NDArray[np.int8]
    starts: NDArray[np.int64]
    ends: NDArray[np.int64]
    count: NDArray[np.int64]  # type: ignore[assignment]  # the field shadows tuple.count by design
@jit
def _roots(a, b, k, tangent_tol):
    """Both roots of a sin(psi) + b cos(psi) = k in [-pi, pi], NaN where none."""
    r = math.hypot(a, b)
    ratio = k / r if r > 0.0 else math.nan
    if not abs(ratio) <= 1.0 + tangent_tol:
        return math.nan, math.nan
    ratio = min(max(ratio, -1.0), 1.0)
    phi = math.atan2(a, b)
    delta = math.acos(ratio)
    r1, r2 = phi + delta, phi - delta
    # atan2 and acos put phi +- delta in [-2 pi, 2 pi]: one shift wraps it.
    if r1 > math.pi:
        r1 -= _TWO_PI
    elif r1 < -math.pi:
        r1 += _TWO_PI
    if r2 > math.pi:
        r2 -= _TWO_PI
    elif r2 < -math.pi:
        r2 += _TWO_PI
    return r1, r2


@jit
def _sort8(r):
    """Sort the 8 values of r in place (insertion sort: most are pi padding, in order)."""
    for k in range(1, 8):
        v = r[k]
        m = k - 1
        while m >= 0 and r[m] > v:
            r[m + 1] = r[m]
            m -= 1
        r[m + 1] = v


@jit
def _off_singular(t, margin, tol):
    """|t| at least ``margin`` from 0 and from pi (no margin: always)."""
    if margin <= 0.0:
        return True
    a = abs(t)
    return a >= margin - tol and a <= math.pi - margin + tol


@jit
def _in_limits(theta, start, width, plain, tol):
    """theta within the arc [start, start + width] (plain: the arc lies in [-pi, pi])."""
    if plain:
        return theta >= start - tol and theta <= start + width + tol
    d = wrap_mod(theta - start, _TWO_PI)
    return d <= width + tol or d >= _TWO_PI - tol or width >= _TWO_PI


@jit
def _sweep_one(coef, theta4, status, lim, out, i, ok):
    """Feasible sets of pose i from its coefficients (2, 6, 2, 3); see feasible.feasible_batch.

    The limits of psi joint j are the arc [start[j], start[j] + width[j]] of ``lim``
    (:class:`LimitArgs`), less its singularity margin for a cos-type joint. Writes, into
    row i of ``out`` (:class:`FeasibleArrays`), roots (2, 6, 8), bits (2, 2, 6), singular
    (2, 8), theta4_ok (8), the order (2, 48) of the boundaries of
    each GC4 (flat index j * 8 + k into roots), and per GC the pieces (bits of 49:
    piece p runs from boundary p - 1 to p, with -pi and pi at the ends) that start and
    end an interval, and the number of intervals. ``ok`` (2, 2, 6, 9) is work space.
    """
    js, jw, cos_lim, sin_lim, plain = lim.start, lim.width, lim.cos_end, lim.sin_end, lim.plain
    cos_type, gc_signs = _COS_TYPE, _GC_SIGNS
    midpoint_tol, tangent_tol, singular_rel_tol = MIDPOINT_TOL, TANGENT_TOL, SINGULAR_REL_TOL
    roots, bits, singular, theta4_ok = out.roots[i], out.bits[i], out.singular[i], out.theta4_ok[i]
    order, starts, ends, count = out.order[i], out.starts[i], out.ends[i], out.count[i]
    out.status[i] = status
    heads = np.zeros(6, dtype=np.int64)
    sh_mask = np.empty((2, 2), dtype=np.int64)
    wr_mask = np.empty((2, 2), dtype=np.int64)
    nz_mask = np.empty(2, dtype=np.int64)
    for g in range(2):
        for j in range(6):
            lo, width = js[j], jw[j]
            full = width >= _TWO_PI
            a_n, b_n, c_n = coef[g, j, 0, 0], coef[g, j, 0, 1], coef[g, j, 0, 2]
            a_d, b_d, c_d = coef[g, j, 1, 0], coef[g, j, 1, 1], coef[g, j, 1, 2]
            rj = roots[g, j]
            margin = lim.margin[j]
            for e in range(4):
                if e < 2:  # the limit equations
                    cl, sl = cos_lim[j, e], sin_lim[j, e]
                    if cos_type[j]:
                        ea, eb, ec = a_n, b_n, c_n - cl
                    else:
                        ea, eb, ec = a_n * cl - a_d * sl, b_n * cl - b_d * sl, c_n * cl - c_d * sl
                    r1, r2 = _roots(ea, eb, -ec, tangent_tol)
                    skip = full
                else:  # a cos-type joint's singularity margin: |theta| = margin or pi - margin
                    cm = lim.cos_margin[j] if e == 2 else -lim.cos_margin[j]
                    r1, r2 = _roots(a_n, b_n, -(c_n - cm), tangent_tol)
                    skip = not (cos_type[j] and margin > 0.0)
                rj[2 * e] = math.pi if math.isnan(r1) or skip else r1
                rj[2 * e + 1] = math.pi if math.isnan(r2) or skip else r2
            _sort8(rj)
            # Each joint's own pieces: theta at the midpoints, for both signs of its GC entry.
            b_plus, b_minus = 0, 0
            for p in range(9):
                e0 = -math.pi if p == 0 else rj[p - 1]
                e1 = math.pi if p == 8 else rj[p]
                if p > 0 and e0 == math.pi:  # padding at pi: a zero-width piece like the one before
                    ok[g, 0, j, p] = ok[g, 0, j, p - 1]
                    ok[g, 1, j, p] = ok[g, 1, j, p - 1]
                    b_plus |= int(ok[g, 0, j, p]) << p
                    b_minus |= int(ok[g, 1, j, p]) << p
                    continue
                mid = 0.5 * (e1 + e0)
                sm, cm = math.sin(mid), math.cos(mid)
                v_n = a_n * sm + b_n * cm + c_n
                if cos_type[j]:
                    t = math.acos(min(max(v_n, -1.0), 1.0))
                    t_plus, t_minus = t, -t
                else:
                    v_d = a_d * sm + b_d * cm + c_d
                    t = math.atan2(v_n, v_d)
                    t_plus, t_minus = t, (t - math.pi if t > 0 else t + math.pi)
                ok[g, 0, j, p] = (_in_limits(t_plus, lo, width, plain, midpoint_tol)
                                  and _off_singular(t_plus, margin, midpoint_tol))
                ok[g, 1, j, p] = (_in_limits(t_minus, lo, width, plain, midpoint_tol)
                                  and _off_singular(t_minus, margin, midpoint_tol))
                b_plus |= int(ok[g, 0, j, p]) << p
                b_minus |= int(ok[g, 1, j, p]) << p
            bits[g, 0, j], bits[g, 1, j] = b_plus, b_minus

        # All boundaries of one GC4 in order (a stable merge of the six sorted runs)...
        heads[:] = 0
        prev = -math.pi
        nz = 0
        m = 0
        while m < 48:
            best = -1
            for j in range(6):
                if heads[j] < 8 and (best < 0 or roots[g, j, heads[j]] < roots[g, best, heads[best]]):
                    best = j
            value = roots[g, best, heads[best]]
            if value == math.pi:  # only the padding at pi is left: its order among itself is free
                for j in range(6):
                    while heads[j] < 8:
                        order[g, m] = j * 8 + heads[j]
                        heads[j] += 1
                        if math.pi > prev:
                            nz |= 1 << m
                        prev = math.pi
                        m += 1
                break
            order[g, m] = best * 8 + heads[best]
            heads[best] += 1
            if value > prev:
                nz |= 1 << m
            prev = value
            m += 1
        if math.pi > prev:
            nz |= 1 << 48
        nz_mask[g] = nz
        # ... swept: the number of shoulder (wrist) joints within limits changes by
        # ok[k+1] - ok[k] at each joint's k-th boundary.
        for s in range(2):
            csh, cwr = 0, 0
            for j in range(6):
                if ok[g, s, j, 0]:
                    if j < 3:
                        csh += 1
                    else:
                        cwr += 1
            msh = 1 if csh == 3 else 0
            mwr = 1 if cwr == 3 else 0
            for m in range(48):
                j, k = order[g, m] // 8, order[g, m] % 8
                d = int(ok[g, s, j, k + 1]) - int(ok[g, s, j, k])
                if j < 3:
                    csh += d
                else:
                    cwr += d
                if csh == 3:
                    msh |= 1 << (m + 1)
                if cwr == 3:
                    mwr |= 1 << (m + 1)
            sh_mask[g, s], wr_mask[g, s] = msh, mwr

        # Algorithmic singular points: N = D = 0 of a tan-type joint.
        t = 0
        for j in range(6):
            if cos_type[j]:
                continue
            a_n, b_n, c_n = coef[g, j, 0, 0], coef[g, j, 0, 1], coef[g, j, 0, 2]
            a_d, b_d, c_d = coef[g, j, 1, 0], coef[g, j, 1, 1], coef[g, j, 1, 2]
            scale = max(abs(a_d) + abs(b_d) + abs(c_d), 1e-300)
            r1, r2 = _roots(a_n, b_n, -c_n, tangent_tol)
            for e in range(2):
                r = r1 if e == 0 else r2
                d = a_d * math.sin(r) + b_d * math.cos(r) + c_d
                singular[g, 2 * t + e] = r if abs(d) <= singular_rel_tol * scale else math.nan
            t += 1

    for gc in range(8):
        i2 = 0 if gc_signs[gc, 0] > 0 else 1
        i4 = 0 if gc_signs[gc, 1] > 0 else 1
        i6 = 0 if gc_signs[gc, 2] > 0 else 1
        ok4 = (status == _OK and _in_limits(theta4[i4], lim.start4, lim.width4, False, 0.0)
               and _off_singular(theta4[i4], lim.margin4, 0.0))
        theta4_ok[gc] = ok4
        # Piece p is bit p; a zero-width piece never stands alone but does not split a run either.
        nz = nz_mask[i4]
        raw = sh_mask[i4, i2] & wr_mask[i4, i6] & nz if ok4 else 0
        tot = raw | (~nz & (raw << 1) & (raw >> 1) & _PIECES)
        starts[gc] = tot & ~(tot << 1)
        ends[gc] = tot & ~(tot >> 1)
        n_iv = 0
        for p in range(49):
            n_iv += starts[gc] >> p & 1
        count[gc] = n_iv


@jit
def feasible_range(pose, args, lim, out, first, stop):
    """Feasible sets of poses first..stop-1 of (n, 4, 4): the arm plane (``args``,
    :class:`PlaneArgs`) and the sweep under the limits ``lim`` (:class:`LimitArgs`),
    pose by pose, into the rows of ``out`` (:class:`FeasibleArrays`). Disjoint ranges
    may run in parallel threads (the GIL is released)."""
    work = plane_work()
    x_sw, theta4 = np.empty(3), np.empty(2)
    shoulder, wrist = np.empty((2, 3, 3, 3)), np.empty((2, 3, 3, 3))
    coef = np.empty((2, 6, 2, 3))
    ok = np.empty((2, 2, 6, 9), dtype=np.bool_)
    for i in range(first, stop):
        st, _ = plane_one(pose[i], args, x_sw, theta4, shoulder, wrist, work)
        coefficients_one(shoulder, wrist, coef)
        _sweep_one(coef, theta4, st, lim, out, i, ok)


@jit
def sweep_range(coef, theta4, status, lim, out, first, stop):
    """Feasible sets of poses first..stop-1 from their arm planes (coefficients
    (n, 2, 6, 2, 3), theta4 (n, 2), status (n,)) under the limits ``lim``, into ``out``."""
    ok = np.empty((2, 2, 6, 9), dtype=np.bool_)
    for i in range(first, stop):
        _sweep_one(coef[i], theta4[i], status[i], lim, out, i, ok)


@jit
def feasible_arrays(n):
    """Uninitialized :class:`FeasibleArrays` for n poses."""
    return FeasibleArrays(np.empty(n, dtype=np.int8), np.empty((n, 2, 6, 8)),
                          np.empty((n, 2, 2, 6), dtype=np.int64), np.empty((n, 2, 8)),
                          np.empty((n, 8), dtype=np.bool_), np.empty((n, 2, 48), dtype=np.int8),
                          np.empty((n, 8), dtype=np.int64), np.empty((n, 8), dtype=np.int64),
                          np.empty((n, 8), dtype=np.int64))


@jit
def feasible_intervals(out):
    """Intervals (n, 8, K, 2) [rad], NaN-padded, and their binding joints (n, 8, K, 2),
    0-padded, from :class:`FeasibleArrays`; K is the largest count (at least 1).
    An endpoint at -pi or pi has joint 0, any other the 1-based joint of its boundary."""
    roots, order, starts, ends, count = out.roots, out.order, out.starts, out.ends, out.count
    gc_signs, psi_joints = _GC_SIGNS, _PSI_JOINTS
    n = roots.shape[0]
    kmax = 1
    for i in range(n):
        for gc in range(8):
            kmax = max(kmax, count[i, gc])
    intervals = np.full((n, 8, kmax, 2), np.nan)
    binding = np.zeros((n, 8, kmax, 2), dtype=np.int64)
    for i in range(n):
        for gc in range(8):
            i4 = 0 if gc_signs[gc, 1] > 0 else 1
            k = 0
            for p in range(49):
                if starts[i, gc] >> p & 1:
                    if p > 0:
                        o = order[i, i4, p - 1]
                        value = roots[i, i4, o // 8, o % 8]
                        intervals[i, gc, k, 0] = value
                        binding[i, gc, k, 0] = 0 if value == -math.pi else psi_joints[o // 8] + 1
                    else:
                        intervals[i, gc, k, 0] = -math.pi
                if ends[i, gc] >> p & 1:
                    if p < 48:
                        o = order[i, i4, p]
                        value = roots[i, i4, o // 8, o % 8]
                        intervals[i, gc, k, 1] = value
                        binding[i, gc, k, 1] = 0 if value == math.pi else psi_joints[o // 8] + 1
                    else:
                        intervals[i, gc, k, 1] = math.pi
                    k += 1
    return intervals, binding


@jit
def feasible_sets(pose, args, lim):
    """:func:`feasible_arrays`, :func:`feasible_range` over all poses and
    :func:`feasible_intervals` in one call: (intervals, binding, arrays)."""
    n = pose.shape[0]
    out = feasible_arrays(n)
    feasible_range(pose, args, lim, out, 0, n)
    intervals, binding = feasible_intervals(out)
    return intervals, binding, out
