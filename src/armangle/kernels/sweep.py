"""Compiled kernels of the exact feasible sets: the boundary roots, the sweep over them
and the intervals (see :mod:`armangle.kernels`)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..configurations import COS_TYPE, GC_SIGNS, PSI_JOINTS
from ..exceptions import IKStatus
from .bounds import feasible_intervals
from .plane import borrowed, coefficients_one, inline_jit, jit, plane_one, plane_work
from .roots import joint_roots, merge_order, sort8, touching
from .singular import (
    RUN_TOL,
    circle_distance,
    in_arc,
    in_limits,
    in_window,
    isolated_points,
    lin,
    midpoint_flags,
    off_singular,
    singular_one,
    split_coefficients_one,
)

__all__ = [
    "MIDPOINT_TOL",
    "TANGENT_TOL",
    "FeasibleArrays",
    "LimitArgs",
    "borrow_feasible_arrays", "borrow_limit_args",
    "feasible_arrays",
    "feasible_intervals",
    "feasible_range",
    "feasible_sets",
    "clear_gcs",
    "sweep_gc4",
    "sweep_one",
    "sweep_range",
]

#: Slack of the midpoint membership test [rad]. Midpoints sit half a piece away from
#: any boundary, so only pieces narrower than ~2e-10 rad are affected.
MIDPOINT_TOL = 1e-10
#: A tangent root (k = +-sqrt(a^2 + b^2)) perturbed by round-off is still a root.
TANGENT_TOL = 1e-12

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
        margin: Singularity margin of each psi joint [rad] (0 but for theta_2, theta_6), (6,).
        cos_margin: Its cosine, (6,).
        margin4: The elbow's singularity margin [rad].
        split_start: Start [rad] of the arc of theta_1 + theta_3 and theta_1 - theta_3
            (shoulder) and of theta_5 + theta_7 and theta_5 - theta_7 (wrist): the sum and
            difference of the two joints' arcs, (2, 2).
        split_width: Their widths [rad], (2, 2).
        mid_bounds: What the midpoint test compares with, (6, 4)
            (:func:`~armangle.kernels.singular.midpoint_bounds` with :data:`MIDPOINT_TOL`).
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
    split_start: NDArray[np.float64]
    split_width: NDArray[np.float64]
    mid_bounds: NDArray[np.float64]


class FeasibleArrays(NamedTuple):
    """Per-pose outputs of :func:`sweep_range` / :func:`feasible_range` for n poses.

    Attributes:
        status: (n,) int8 status codes.
        roots: (n, 2, 6, 8) sorted boundary candidates per GC4 and psi joint [rad].
        bits: (n, 2, 2, 6) piece bits per GC4, sign of the joint's GC entry and joint.
        singular: (n, 2, 4) algorithmic singular points per GC4 [rad] (shoulder at
            theta_2 = 0, at pi, wrist at theta_6 = 0, at pi), NaN where none.
        degenerate: (n, 2, 2) per GC4 and side: 1 (2) where theta_2 (theta_6) is 0 (pi)
            at every arm angle, else 0.
        theta4_ok: (n, 8) whether each GC's elbow angle is within its limits.
        order: (n, 2, 48) the boundaries of each GC4 in increasing order.
        starts: (n, 8) bit masks of the pieces that start an interval.
        ends: (n, 8) bit masks of the pieces that end an interval.
        count: (n, 8) number of intervals, isolated points included.
        points: (n, 8, 4) isolated members per GC [rad], NaN-padded.
        point_joints: (n, 8, 4, 2) the 1-based joints whose boundaries meet at each.
    """

    status: NDArray[np.int8]
    roots: NDArray[np.float64]
    bits: NDArray[np.int64]
    singular: NDArray[np.float64]
    degenerate: NDArray[np.int8]
    theta4_ok: NDArray[np.bool_]
    order: NDArray[np.int8]
    starts: NDArray[np.int64]
    ends: NDArray[np.int64]
    count: NDArray[np.int64]  # type: ignore[assignment]  # the field shadows tuple.count by design
    points: NDArray[np.float64]
    point_joints: NDArray[np.int64]


@jit
def sweep_one(coef, split, sing, deg, theta4, status, lim, out, i, ok):
    """:func:`sweep_gc4` of both GC4."""
    sweep_gc4(coef, split, sing, deg, theta4, status, lim, out, i, ok, 0, 2)


@jit
def sweep_gc4(coef, split, sing, deg, theta4, status, lim, out, i, ok, g_lo, g_hi):
    """Feasible sets of pose i, for the GC4 indices g_lo..g_hi-1 (nothing of the other GC4
    is written: :func:`clear_gcs` empties its sets), from its coefficients (2, 6, 2, 3), split coefficients
    (2, 6, 2, 3), singular points (2, 4) and degenerate sides (2, 2) (see
    :mod:`armangle.kernels.singular`); see feasible.feasible_batch.

    The limits of psi joint j are the arc [start[j], start[j] + width[j]] of ``lim``
    (:class:`LimitArgs`), less its singularity margin for a cos-type joint. On a
    degenerate side the first tan-type joint stands for the sum (difference) of the
    two, with the arcs' sum as its limits, and the other two joints are constant. The
    singular points are boundaries of both tan-type joints of their side, and their
    limit roots within their singular window (singular.in_window) are moved onto them,
    so that each singular point is a
    run of equal boundaries with zero-width pieces between them; a singular point that
    no interval reaches but some split makes feasible becomes the interval [p, p].

    Writes, into row i of ``out`` (:class:`FeasibleArrays`), roots (2, 6, 8), bits
    (2, 2, 6), singular (2, 4), degenerate (2, 2), theta4_ok (8), the order (2, 48) of
    the boundaries of each GC4 (flat index j * 8 + k into roots), and per GC the pieces
    (bits of 49: piece p runs from boundary p - 1 to p, with -pi and pi at the ends)
    that start and end an interval, and the number of intervals. ``ok`` (2, 2, 6, 9) is
    work space.
    """
    js, jw, cos_lim, sin_lim, plain = lim.start, lim.width, lim.cos_end, lim.sin_end, lim.plain
    # Every field read once here: a field read in a loop costs a reference count per pass.
    margins, cos_margins = lim.margin, lim.cos_margin
    split_start, split_width, mid_bounds = lim.split_start, lim.split_width, lim.mid_bounds
    start4, width4, margin4 = lim.start4, lim.width4, lim.margin4
    cos_type, gc_signs = _COS_TYPE, _GC_SIGNS
    midpoint_tol, tangent_tol = MIDPOINT_TOL, TANGENT_TOL
    roots, bits, theta4_ok = out.roots[i], out.bits[i], out.theta4_ok[i]
    order, starts, ends, count = out.order[i], out.starts[i], out.ends[i], out.count[i]
    points, point_joints = out.points[i], out.point_joints[i]
    out.status[i] = status
    out.singular[i, :, :] = sing
    out.degenerate[i, :, :] = deg
    # One allocation: the merge's heads (6), then per GC4 and sign the shoulder's and the
    # wrist's piece masks (2 x 2 each, from 6 and 10), the non-zero pieces (2, from 14) and
    # whether runs of boundaries are candidates of isolated points (2, from 16).
    w = np.zeros(18, dtype=np.int64)
    heads = w[0:6]
    for g in range(g_lo, g_hi):
        for j in range(6):
            side = 0 if j < 3 else 1
            kind = int(deg[g, side])
            lo, width = js[j], jw[j]
            a_n, b_n, c_n = coef[g, j, 0, 0], coef[g, j, 0, 1], coef[g, j, 0, 2]
            a_d, b_d, c_d = coef[g, j, 1, 0], coef[g, j, 1, 1], coef[g, j, 1, 2]
            jplain = plain
            # Only a side with a singular point has a singular window (its tilt is least there).
            windowed = not (math.isnan(sing[g, 2 * side]) and math.isnan(sing[g, 2 * side + 1]))
            virtual = kind > 0 and j == 3 * side
            constant = kind > 0 and j != 3 * side
            if virtual:  # the sum (difference) of the side's tan-type joints
                row = split[g, 3 * side + kind - 1]
                a_n, b_n, c_n = row[0, 0], row[0, 1], row[0, 2]
                a_d, b_d, c_d = row[1, 0], row[1, 1], row[1, 2]
                lo, width = split_start[side, kind - 1], split_width[side, kind - 1]
                jplain = False
            full = width >= _TWO_PI or constant
            rj = roots[g, j]
            margin = margins[j]
            # A cos-type joint's four equations share (a_n, b_n), so their polar form.
            r_n, phi_n = (math.hypot(a_n, b_n), math.atan2(a_n, b_n)) if cos_type[j] else (-1.0, 0.0)
            for e in range(2):  # the limit equations
                if virtual:
                    end = lo if e == 0 else lo + width
                    cl, sl = math.cos(end), math.sin(end)
                else:
                    cl, sl = cos_lim[j, e], sin_lim[j, e]
                # A cos-type joint's constant term is a difference of terms of this size: its
                # round-off, not the amplitude's, decides whether a tangent root is still a
                # root (the amplitude is small where the elbow is nearly stretched).
                if cos_type[j]:
                    r1, r2 = joint_roots(a_n, b_n, c_n - cl, tangent_tol, full, abs(c_n) + abs(cl),
                                         r_n, phi_n)
                else:
                    r1, r2 = joint_roots(a_n * cl - a_d * sl, b_n * cl - b_d * sl, c_n * cl - c_d * sl,
                                         tangent_tol, full, 0.0)
                rj[2 * e], rj[2 * e + 1] = r1, r2
            if cos_type[j]:  # the singularity margin: |theta| = margin or pi - margin
                skip = not (margin > 0.0) or constant
                cm = cos_margins[j]
                rj[4], rj[5] = joint_roots(a_n, b_n, c_n - cm, tangent_tol, skip, abs(c_n) + cm, r_n, phi_n)
                rj[6], rj[7] = joint_roots(a_n, b_n, c_n + cm, tangent_tol, skip, abs(c_n) + cm, r_n, phi_n)
            else:  # the side's singular points, and the roots that belong to them
                for tp in range(2):
                    p = sing[g, 2 * side + tp]
                    rj[4 + tp] = math.pi if math.isnan(p) or kind > 0 else p
                    rj[6 + tp] = math.pi
                    if math.isnan(p) or kind > 0:
                        continue
                    for k in range(4):
                        if (rj[k] != math.pi and circle_distance(rj[k], p) < 1e-6
                                and in_window(split[g, 3 * side + 2], rj[k])):
                            rj[k] = p
            sort8(rj)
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
                if constant:
                    if cos_type[j]:
                        value = 0.0 if kind == 1 else math.pi
                        off = off_singular(value, margin, midpoint_tol)
                        ok[g, 0, j, p] = in_limits(value, lo, width, plain, midpoint_tol) and off
                        ok[g, 1, j, p] = in_limits(-value, lo, width, plain, midpoint_tol) and off
                    else:
                        ok[g, 0, j, p] = True
                        ok[g, 1, j, p] = True
                elif windowed and not cos_type[j] and in_window(split[g, 3 * side + 2], 0.5 * (e1 + e0)):
                    # In the side's singular window IK splits the sum (difference): the
                    # pair is within limits where some split is.
                    mid = 0.5 * (e1 + e0)
                    sm, cm = math.sin(mid), math.cos(mid)
                    w_kind = 1 if lin(coef[g, 3 * side + 1, 0], sm, cm) > 0.0 else 2
                    row = split[g, 3 * side + w_kind - 1]
                    total = math.atan2(lin(row[0], sm, cm), lin(row[1], sm, cm))
                    ok_w = in_arc(total, split_start[side, w_kind - 1], split_width[side, w_kind - 1],
                                  midpoint_tol)
                    ok[g, 0, j, p] = ok_w
                    ok[g, 1, j, p] = ok_w
                else:
                    mid = 0.5 * (e1 + e0)
                    sm, cm = math.sin(mid), math.cos(mid)
                    v_n = a_n * sm + b_n * cm + c_n
                    v_d = a_d * sm + b_d * cm + c_d
                    if not (virtual or math.isnan(mid_bounds[j, 0]) or (v_n == 0.0 and v_d == 0.0)):
                        # Without the angle (a third of the kernel's time went to atan2 and acos).
                        ok[g, 0, j, p], ok[g, 1, j, p] = midpoint_flags(mid_bounds[j], cos_type[j], v_n, v_d,
                                                                        width, midpoint_tol)
                    else:
                        if cos_type[j]:
                            t = math.acos(min(max(v_n, -1.0), 1.0))
                            t_plus, t_minus = t, -t
                        else:
                            t = math.atan2(v_n, v_d)
                            t_plus, t_minus = t, (t if virtual else (t - math.pi if t > 0 else t + math.pi))
                        ok[g, 0, j, p] = (in_limits(t_plus, lo, width, jplain, midpoint_tol)
                                          and off_singular(t_plus, margin, midpoint_tol))
                        ok[g, 1, j, p] = (in_limits(t_minus, lo, width, jplain, midpoint_tol)
                                          and off_singular(t_minus, margin, midpoint_tol))
                b_plus |= int(ok[g, 0, j, p]) << p
                b_minus |= int(ok[g, 1, j, p]) << p
            bits[g, 0, j], bits[g, 1, j] = b_plus, b_minus

        # All boundaries of one GC4 in order (a stable merge of the six sorted runs)...
        nz, n_real = merge_order(roots[g], heads, order[g])
        w[14 + g] = nz
        # Whether boundaries of two joints are within RUN_TOL, or two of one joint out of
        # its limits on both sides (touching them): candidates of isolated members (not the
        # equal roots of one joint's two equations where it crosses a limit, as of a cos-type
        # joint with symmetric limits).
        w[16 + g] = 0
        v_prev = roots[g, order[g, 0] // 8, order[g, 0] % 8]
        for m in range(1, 48):
            v = roots[g, order[g, m] // 8, order[g, m] % 8]
            if v >= math.pi:
                break
            a, b = order[g, m], order[g, m - 1]
            if v - v_prev <= RUN_TOL and (a // 8 != b // 8 or touching(ok[g], roots[g], a // 8, b % 8)):
                w[16 + g] = 1
                break
            v_prev = v
        # ... swept: the number of shoulder (wrist) joints within limits changes by
        # ok[k+1] - ok[k] at each joint's k-th boundary; by nothing at the padding (a
        # padding piece repeats the one before), so the counts after n_real hold to pi.
        tail = _PIECES & ~((1 << (n_real + 1)) - 1)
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
            for m in range(n_real):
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
            if csh == 3:
                msh |= tail
            if cwr == 3:
                mwr |= tail
            w[6 + 2 * g + s], w[10 + 2 * g + s] = msh, mwr

    for gc in range(8):
        i2 = 0 if gc_signs[gc, 0] > 0 else 1
        i4 = 0 if gc_signs[gc, 1] > 0 else 1
        i6 = 0 if gc_signs[gc, 2] > 0 else 1
        if i4 < g_lo or i4 >= g_hi:  # left as they are (clear_gcs empties them)
            continue
        ok4 = (status == _OK and in_limits(theta4[i4], start4, width4, False, midpoint_tol)
               and off_singular(theta4[i4], margin4, 0.0))
        theta4_ok[gc] = ok4
        # Piece p is bit p; a zero-width piece never stands alone but does not split a run either.
        nz = w[14 + i4]
        raw = w[6 + 2 * i4 + i2] & w[10 + 2 * i4 + i6] & nz if ok4 else 0
        tot = raw | (~nz & (raw << 1) & (raw >> 1) & _PIECES)
        pts = points[gc]
        pts[:] = math.nan
        n_pts = 0
        if ok4 and w[16 + i4]:
            n_pts = isolated_points(coef[i4], split[i4], sing[i4], deg[i4], gc_signs[gc, 0], gc_signs[gc, 2],
                                    roots[i4], order[i4], tot, lim, _PSI_JOINTS, pts, point_joints[gc])
        starts[gc] = tot & ~(tot << 1)
        ends[gc] = tot & ~(tot >> 1)
        n_iv, rest = 0, starts[gc]
        while rest:  # its set bits
            rest &= rest - 1
            n_iv += 1
        count[gc] = n_iv + n_pts


@inline_jit
def borrow_limit_args(lim):
    """A :class:`LimitArgs` of :func:`~armangle.kernels.plane.borrowed` views of ``lim``'s arrays."""
    return LimitArgs(borrowed(lim.start), borrowed(lim.width), borrowed(lim.cos_end), borrowed(lim.sin_end),
                     lim.plain, lim.start4, lim.width4, borrowed(lim.margin), borrowed(lim.cos_margin),
                     lim.margin4, borrowed(lim.split_start), borrowed(lim.split_width),
                     borrowed(lim.mid_bounds))


@inline_jit
def borrow_feasible_arrays(o):
    """A :class:`FeasibleArrays` of :func:`~armangle.kernels.plane.borrowed` views of ``o``'s arrays."""
    b = borrowed
    return FeasibleArrays(b(o.status), b(o.roots), b(o.bits), b(o.singular), b(o.degenerate), b(o.theta4_ok),
                          b(o.order), b(o.starts), b(o.ends), b(o.count), b(o.points), b(o.point_joints))


@jit
def clear_gcs(out, i, g_lo, g_hi):
    """Empty sets, in row i of ``out``, for the GCs whose GC4 index is outside g_lo..g_hi-1."""
    for gc in range(8):
        i4 = 0 if _GC_SIGNS[gc, 1] > 0 else 1
        if i4 < g_lo or i4 >= g_hi:
            out.theta4_ok[i, gc] = False
            out.points[i, gc, :] = math.nan
            out.starts[i, gc] = out.ends[i, gc] = out.count[i, gc] = 0


@jit
def feasible_range(pose, args, lim, out, first, stop):
    """Feasible sets of poses first..stop-1 of (n, 4, 4): the arm plane (``args``,
    :class:`PlaneArgs`) and the sweep under the limits ``lim`` (:class:`LimitArgs`),
    pose by pose, into the rows of ``out`` (:class:`FeasibleArrays`). Disjoint ranges
    may run in parallel threads (the GIL is released)."""
    work = plane_work()
    x_sw, theta4 = np.empty(3), np.empty(2)
    shoulder, wrist = np.empty((2, 3, 3, 3)), np.empty((2, 3, 3, 3))
    coef, split = np.empty((2, 6, 2, 3)), np.empty((2, 6, 2, 3))
    sing, deg = np.empty((2, 4)), np.empty((2, 2), dtype=np.int8)
    ok = np.empty((2, 2, 6, 9), dtype=np.bool_)
    for i in range(first, stop):
        st, _ = plane_one(pose[i], args, x_sw, theta4, shoulder, wrist, work)
        coefficients_one(shoulder, wrist, coef)
        split_coefficients_one(shoulder, wrist, split)
        singular_one(coef, split, sing, deg)
        sweep_one(coef, split, sing, deg, theta4, st, lim, out, i, ok)


@jit
def sweep_range(coef, split, sing, deg, theta4, status, lim, out, first, stop):
    """Feasible sets of poses first..stop-1 from their arm planes (coefficients and split
    coefficients (n, 2, 6, 2, 3), singular points (n, 2, 4), degenerate sides (n, 2, 2),
    theta4 (n, 2), status (n,)) under the limits ``lim``, into ``out``."""
    ok = np.empty((2, 2, 6, 9), dtype=np.bool_)
    for i in range(first, stop):
        sweep_one(coef[i], split[i], sing[i], deg[i], theta4[i], status[i], lim, out, i, ok)


@jit
def feasible_arrays(n):
    """Uninitialized :class:`FeasibleArrays` for n poses."""
    return FeasibleArrays(np.empty(n, dtype=np.int8), np.empty((n, 2, 6, 8)),
                          np.empty((n, 2, 2, 6), dtype=np.int64), np.empty((n, 2, 4)),
                          np.empty((n, 2, 2), dtype=np.int8),
                          np.empty((n, 8), dtype=np.bool_), np.empty((n, 2, 48), dtype=np.int8),
                          np.empty((n, 8), dtype=np.int64), np.empty((n, 8), dtype=np.int64),
                          np.empty((n, 8), dtype=np.int64), np.empty((n, 8, 4)),
                          np.zeros((n, 8, 4, 2), dtype=np.int64))


@jit
def feasible_sets(pose, args, lim):
    """:func:`feasible_arrays`, :func:`feasible_range` over all poses and
    :func:`feasible_intervals` in one call: (intervals, binding, merged count, arrays)."""
    n = pose.shape[0]
    out = feasible_arrays(n)
    feasible_range(pose, args, lim, out, 0, n)
    intervals, binding, count = feasible_intervals(out)
    return intervals, binding, count, out
