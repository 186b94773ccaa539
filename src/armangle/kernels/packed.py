"""Feasible-set kernels of one call with the arm's constants and limits packed in one
float64 array (see :mod:`armangle.kernels`): one argument to unbox instead of two named
tuples of 21 fields, and one pose's results returned in two flat arrays, for the
one-pose hot path; and the closed-form limit-avoiding arm angle of the same sweep."""

from __future__ import annotations

import math

import numpy as np

from ..configurations import GC_SIGNS
from ..exceptions import IKStatus
from .bounds import merge_gaps, row_intervals
from .ik import PLANE_PACK_SIZE, unpack_plane
from .plane import (
    borrow_plane_args,
    borrow_plane_work,
    borrowed,
    carved,
    coefficients_range,
    inline_jit,
    jit,
    plane_range,
    plane_work,
)
from .singular import singular_range, split_coefficients_range
from .sweep import (
    FeasibleArrays,
    LimitArgs,
    borrow_feasible_arrays,
    borrow_limit_args,
    clear_gcs,
    feasible_arrays,
    sweep_gc4,
)

__all__ = [
    "LIMIT_PACK_SIZE",
    "MAX_INTERVALS",
    "MID_PACK_SIZE",
    "ONE_SIZES",
    "avoidance_coefficients",
    "avoiding_one",
    "avoiding_range",
    "capability_range",
    "carve_sweep_work",
    "FLAT_FIXED",
    "INT_FIXED",
    "feasible_flat",
    "nearest_member",
    "pack_limits",
    "unpack_limits",
]

#: Entries of the packed LimitArgs after the plane's.
LIMIT_PACK_SIZE = 84
#: Fixed leading entries of :func:`feasible_flat`'s float array (roots 96, singular 8)
#: and of its integer array (status, K, count 8, theta4_ok 8, bits 24, degenerate 4).
FLAT_FIXED = 104
INT_FIXED = 46
#: Entries after those: the mid-range shoulder and wrist rotations (3, 3) each.
MID_PACK_SIZE = 18
_GC_SIGNS = GC_SIGNS.copy()
_OK = int(IKStatus.OK)
_TWO_PI = 2.0 * math.pi


def pack_limits(lim: LimitArgs) -> np.ndarray:
    """LimitArgs as one float64 array (the layout :func:`unpack_limits` reads)."""
    return np.concatenate([
        lim.start, lim.width, np.ravel(lim.cos_end), np.ravel(lim.sin_end),
        [float(lim.plain), lim.start4, lim.width4],
        lim.margin, lim.cos_margin, [lim.margin4], np.ravel(lim.split_start), np.ravel(lim.split_width),
        np.ravel(lim.mid_bounds),
    ]).astype(np.float64)


@jit
def unpack_limits(p):
    """The LimitArgs of a :func:`pack_limits` array."""
    return LimitArgs(p[0:6], p[6:12], p[12:24].reshape((6, 2)), p[24:36].reshape((6, 2)), p[36] != 0.0,
                     p[37], p[38], p[39:45], p[45:51], p[51], p[52:56].reshape((2, 2)),
                     p[56:60].reshape((2, 2)), p[60:84].reshape((6, 4)))


@jit
def _pose_work(pack):
    """What :func:`_plane_pose` and :func:`_sweep_plane` read and write besides the pose:
    the plane and limit arguments unpacked from ``pack`` and the work arrays, built once
    per call of a batch kernel (a view or an allocation per pose costs atomic reference
    counts and a malloc): (args, lim, work, x_sw, theta4, coef, split, sing, deg, ok)."""
    return (unpack_plane(pack), unpack_limits(pack[PLANE_PACK_SIZE:PLANE_PACK_SIZE + LIMIT_PACK_SIZE]),
            plane_work(), np.empty(3), np.empty(2), np.empty((2, 6, 2, 3)), np.empty((2, 6, 2, 3)),
            np.empty((2, 4)), np.empty((2, 2), dtype=np.int8), np.empty((2, 2, 6, 9), dtype=np.bool_))


#: Sizes of the four buffers of :func:`carve_sweep_work` (float64, int8, bool, int64).
ONE_SIZES = (496, 105, 224, 112)


@inline_jit
def carve_sweep_work(f, i8, bl, i64):
    """The work arrays of one pose's plane and sweep, carved (no reference counts) from four
    buffers of at least :data:`ONE_SIZES`, one per dtype, that live in the caller: thirty-odd
    arrays cost a malloc, a free and a meminfo each (~40 ns), ordinary views as much.
    Returns (plane work, x_sw, theta4, coef, split, sing, deg, ok, a
    :func:`~armangle.kernels.sweep.feasible_arrays` of one row, shoulder, wrist)."""
    i64[48:112] = 0  # point_joints is zeros (feasible_arrays)
    m4, m3, c = (4, 4), (3, 3), carved
    work = (c(f, 0, m4), c(f, 16, m4), c(f, 32, m3), c(f, 41, m3), c(f, 50, m3), c(f, 59, m3), c(f, 68, m3),
            c(f, 77, m3), c(f, 86, m3))
    out = FeasibleArrays(c(i8, 4, (1,)), c(f, 360, (1, 2, 6, 8)), c(i64, 0, (1, 2, 2, 6)),
                         c(f, 456, (1, 2, 4)), c(i8, 5, (1, 2, 2)), c(bl, 216, (1, 8)), c(i8, 9, (1, 2, 48)),
                         c(i64, 24, (1, 8)), c(i64, 32, (1, 8)), c(i64, 40, (1, 8)), c(f, 464, (1, 8, 4)),
                         c(i64, 48, (1, 8, 4, 2)))
    return (work, c(f, 95, (3,)), c(f, 98, (2,)), c(f, 100, (2, 6, 2, 3)), c(f, 172, (2, 6, 2, 3)),
            c(f, 244, (2, 4)), c(i8, 0, (2, 2)), c(bl, 0, (2, 2, 6, 9)), out, c(f, 252, (2, 3, 3, 3)),
            c(f, 306, (2, 3, 3, 3)))


@inline_jit
def _carve_one(pack, f, i8, bl, i64):
    """:func:`_pose_work`'s tuple, a one-row FeasibleArrays, shoulder and wrist, carved from
    the buffers (:func:`carve_sweep_work`): (pw, out, shoulder, wrist)."""
    work, x_sw, theta4, coef, split, sing, deg, ok, out, shoulder, wrist = carve_sweep_work(f, i8, bl, i64)
    pw = (borrow_plane_args(unpack_plane(pack)),
          borrow_limit_args(unpack_limits(pack[PLANE_PACK_SIZE:PLANE_PACK_SIZE + LIMIT_PACK_SIZE])),
          work, x_sw, theta4, coef, split, sing, deg, ok)
    return pw, out, shoulder, wrist


@inline_jit
def _borrow_work(pw):
    """:func:`_pose_work`'s arrays as :func:`~armangle.kernels.plane.borrowed` views (valid
    while ``pw`` lives in a caller): the per-pose calls then take no reference counts."""
    args, lim, work, x_sw, theta4, coef, split, sing, deg, ok = pw
    return (borrow_plane_args(args),
            borrow_limit_args(lim),
            borrow_plane_work(work), borrowed(x_sw), borrowed(theta4), borrowed(coef), borrowed(split),
            borrowed(sing), borrowed(deg), borrowed(ok))


@inline_jit
def _plane_pose(pose, bw, shoulder, wrist, g_lo, g_hi):
    """The arm plane of one pose (4, 4) for GC4 g_lo..g_hi-1 (``bw`` from
    :func:`_borrow_work`); returns its status."""
    st, _ = plane_range(pose, bw[0], bw[3], bw[4], shoulder, wrist, bw[2], g_lo, g_hi)
    return st


@jit
def _sweep_plane(st, bw, shoulder, wrist, out, g_lo, g_hi):
    """The sweep of the plane of a pose of status st (``bw``, shoulder, wrist from
    :func:`_plane_pose`) into row 0 of ``out`` for GC4 g_lo..g_hi-1."""
    _, lim, _, _, theta4, coef, split, sing, deg, ok = bw
    sing[:, :] = math.nan
    deg[:, :] = 0
    coefficients_range(shoulder, wrist, coef, g_lo, g_hi)
    split_coefficients_range(shoulder, wrist, split, g_lo, g_hi)
    singular_range(coef, split, sing, deg, g_lo, g_hi)
    sweep_gc4(coef, split, sing, deg, theta4, st, lim, out, 0, ok, g_lo, g_hi)
    clear_gcs(out, 0, g_lo, g_hi)


@jit
def _sweep_pose(pose, pw, g_lo, g_hi, out, shoulder, wrist):
    """Arm plane and sweep of one pose (4, 4) into row 0 of ``out`` for GC4 g_lo..g_hi-1,
    with the caller's :func:`_pose_work` ``pw`` (every array here is an argument, alive in
    the caller for the call, so borrowed views of them are valid)."""
    bw = _borrow_work(pw)
    shoulder, wrist = borrowed(shoulder), borrowed(wrist)
    st = _plane_pose(pose, bw, shoulder, wrist, g_lo, g_hi)
    _sweep_plane(st, bw, shoulder, wrist, borrow_feasible_arrays(out), g_lo, g_hi)
    return st


@jit
def feasible_flat(pose, pack, g_lo, g_hi):
    """The feasible sets of one pose (4, 4) for the GC4 indices g_lo..g_hi-1, the same
    arithmetic as :func:`armangle.kernels.sweep.feasible_sets`, as two flat arrays (two
    arrays cost less to return than nine): float64 of roots (2, 6, 8), singular (2, 4),
    then intervals (8, K, 2) from FLAT_FIXED; int64 of status, K, merged count (8),
    theta4_ok (8), bits (2, 2, 6), degenerate (2, 2), then binding (8, K, 2) from
    INT_FIXED. The GCs of a GC4 outside the range have empty sets, its roots and singular
    points are NaN and its bits 0."""
    f_w, i8_w = np.empty(ONE_SIZES[0]), np.empty(ONE_SIZES[1], dtype=np.int8)
    bl_w, i64_w = np.empty(ONE_SIZES[2], dtype=np.bool_), np.empty(ONE_SIZES[3], dtype=np.int64)
    return _feasible_flat(pose, pack, g_lo, g_hi, f_w, i8_w, bl_w, i64_w)


@jit
def _feasible_flat(pose, pack, g_lo, g_hi, f_w, i8_w, bl_w, i64_w):
    """:func:`feasible_flat` with its work buffers (arguments: alive for the call)."""
    pw, out, shoulder, wrist = _carve_one(pack, f_w, i8_w, bl_w, i64_w)
    out.roots[:] = math.nan
    out.bits[:] = 0
    st = _sweep_pose(pose, pw, g_lo, g_hi, out, shoulder, wrist)
    # The intervals straight into the flat arrays (feasible_intervals' arithmetic), K the
    # count before merging; rows are compacted to the merged K where a gap was merged.
    k = 1
    for gc in range(8):
        k = max(k, out.count[0, gc])
    f = np.empty(FLAT_FIXED + 16 * k)
    n = np.empty(INT_FIXED + 16 * k, dtype=np.int64)
    f[FLAT_FIXED:] = math.nan
    n[INT_FIXED:] = 0
    iv = f[FLAT_FIXED:].reshape((8, k, 2))
    binding = n[INT_FIXED:].reshape((8, k, 2))
    kept = 1
    # Borrowed views (out, f and n stay in use below, so their buffers outlive these).
    ob, ivb, bb = borrow_feasible_arrays(out), borrowed(iv), borrowed(binding)
    for gc in range(8):
        n[2 + gc] = merge_gaps(ivb[gc], bb[gc], row_intervals(ob, 0, gc, ivb[gc], bb[gc]))
        kept = max(kept, n[2 + gc])
    if kept < k:
        f2 = np.empty(FLAT_FIXED + 16 * kept)
        n2 = np.empty(INT_FIXED + 16 * kept, dtype=np.int64)
        f2[FLAT_FIXED:] = iv[:, :kept].copy().ravel()
        n2[INT_FIXED:] = binding[:, :kept].copy().ravel()
        n2[2:10] = n[2:10]
        f, n, k = f2, n2, kept
    f[0:96] = out.roots.ravel()
    f[96:104] = out.singular.ravel()
    n[0], n[1] = st, k
    for gc in range(8):
        n[10 + gc] = 1 if out.theta4_ok[0, gc] else 0
    n[18:42] = out.bits.ravel()
    deg = out.degenerate.ravel()
    for j in range(4):
        n[42 + j] = deg[j]
    return f, n


@inline_jit
def avoidance_coefficients(shoulder, wrist, mid, g):
    """(a, b, c) of the mean trace objective of GC4 index g (see
    :mod:`armangle.limit_avoidance`) from the shoulder and wrist matrices (2, 3, 3, 3) and
    the mid-range rotations ``mid`` (18,: shoulder then wrist, row-major), summed in one
    fixed order."""
    out = np.empty(3)
    for k in range(3):
        t = 0.0
        for r in range(3):
            for c in range(3):
                t += shoulder[g, k, r, c] * mid[3 * r + c]
        for r in range(3):
            for c in range(3):
                t += wrist[g, k, r, c] * mid[9 + 3 * r + c]
        out[k] = 0.5 * t
    return out


@inline_jit
def nearest_member(iv, k, psi):
    """The member of the first k sorted intervals (K, 2) [rad] nearest to psi in
    (-pi, pi] along the circle (-pi and pi identified; the first of equally near ends),
    or NaN when k is 0."""
    if k == 0:
        return math.nan
    alt = psi - _TWO_PI if psi > 0 else psi + _TWO_PI
    best, dist = math.nan, math.inf
    for j in range(k):
        lo, hi = iv[j, 0], iv[j, 1]
        if (lo <= psi <= hi) or (lo <= alt <= hi):
            return psi
        for e in (lo, hi):
            d = abs((e - psi + math.pi) % _TWO_PI - math.pi)
            if d < dist:
                best, dist = e, d
    return best


#: Most intervals of one GC's set: 25 from the 49 pieces between 48 boundaries, and 4 isolated
#: members.
MAX_INTERVALS = 29


@jit
def _avoid_work(pack):
    """The mid-range rotations of an avoidance pack and the per-pose work arrays of
    :func:`avoiding_range` and :func:`capability_range`: (mid, out, shoulder, wrist,
    intervals, binding)."""
    mid = pack[PLANE_PACK_SIZE + LIMIT_PACK_SIZE:PLANE_PACK_SIZE + LIMIT_PACK_SIZE + MID_PACK_SIZE]
    return (mid, feasible_arrays(1), np.empty((2, 3, 3, 3)), np.empty((2, 3, 3, 3)),
            np.empty((MAX_INTERVALS, 2)), np.empty((MAX_INTERVALS, 2), dtype=np.int64))


@inline_jit
def _psi_star(shoulder, wrist, mid, g4):
    """(a, b, c) of GC4 index g4 and its maximizer psi* = atan2(a, b) in (-pi, pi] [rad]."""
    abc = avoidance_coefficients(shoulder, wrist, mid, g4)
    p = math.atan2(abc[0], abc[1])
    return abc, (math.pi if p == -math.pi else p)


@inline_jit
def _borrow_avoid(pw, out, shoulder, wrist, iv, binding):
    """The work arrays of :func:`_avoiding_rows` and :func:`_capability_rows` as borrowed views."""
    return (_borrow_work(pw), borrow_feasible_arrays(out), borrowed(shoulder), borrowed(wrist), borrowed(iv),
            borrowed(binding))


@jit
def avoiding_range(pose, pack, gcs, psi_star, psi_feasible, status):
    """The limit-avoiding arm angle of poses (n, 4, 4) for GC indices ``gcs`` (n,), -1
    for all 8: psi* (n, 8) [rad] of the mean trace objective and the nearest feasible
    member (NaN where the GC's set is empty), with each pose's status (n,). ``pack`` is
    the feasible pack followed by the MID_PACK_SIZE mid-range rotations. GCs not asked
    for are NaN."""
    mid, out, shoulder, wrist, iv, binding = _avoid_work(pack)
    _avoiding_rows(pose, gcs, psi_star, psi_feasible, status, mid, _pose_work(pack), out, shoulder, wrist, iv,
                   binding)


@jit
def _avoiding_rows(pose, gcs, psi_star, psi_feasible, status, mid, pw, out, shoulder, wrist, iv, binding):
    """:func:`avoiding_range` with its work arrays, all arguments (alive in the caller for
    the call) and so borrowed here."""
    bw, out, shoulder, wrist, iv, binding = _borrow_avoid(pw, out, shoulder, wrist, iv, binding)
    for i in range(pose.shape[0]):
        gc = gcs[i]
        g_lo, g_hi = 0, 2
        if gc >= 0:
            g_lo = 0 if _GC_SIGNS[gc, 1] > 0 else 1
            g_hi = g_lo + 1
        st = _plane_pose(pose[i], bw, shoulder, wrist, g_lo, g_hi)
        _sweep_plane(st, bw, shoulder, wrist, out, g_lo, g_hi)
        status[i] = st
        for g in range(8):
            psi_star[i, g] = psi_feasible[i, g] = math.nan
            g4 = 0 if _GC_SIGNS[g, 1] > 0 else 1
            if (gc >= 0 and g != gc) or g4 < g_lo or g4 >= g_hi:
                continue
            _, p = _psi_star(shoulder, wrist, mid, g4)
            psi_star[i, g] = p
            k = merge_gaps(iv, binding, row_intervals(out, 0, g, iv, binding))
            psi_feasible[i, g] = nearest_member(iv, k, p)


@jit
def avoiding_one(pose, pack, gc):
    """:func:`avoiding_range` of one pose (4, 4) and GC index gc: (status, the feasible
    limit-avoiding arm angle [rad], NaN where the set is empty)."""
    psi_star, psi_feasible = np.empty((1, 8)), np.empty((1, 8))
    status = np.empty(1, dtype=np.int64)
    avoiding_range(pose.reshape((1, 4, 4)), pack, np.full(1, gc, dtype=np.int64), psi_star, psi_feasible,
                   status)
    return status[0], psi_feasible[0, gc]


@jit
def capability_range(pose, pack, count, measure, largest, value):
    """Per pose of (n, 4, 4) and GC, what a capability map stores (``armangle.map_values``):
    the number of intervals (n, 8), the feasible measure [rad] (n, 8), the longest arc
    [rad] (n, 8; an arc through +-pi counted whole) and the mean trace objective at the
    limit-avoiding feasible arm angle (n, 8; NaN where the set is empty), from one sweep per
    pose under the pack's limits (the :func:`avoiding_range` pack). Poses IK cannot take
    have empty sets."""
    mid, out, shoulder, wrist, iv, binding = _avoid_work(pack)
    _capability_rows(pose, count, measure, largest, value, mid, _pose_work(pack), out, shoulder, wrist, iv,
                     binding)


@jit
def _capability_rows(pose, count, measure, largest, value, mid, pw, out, shoulder, wrist, iv, binding):
    """:func:`capability_range` with its work arrays, all arguments (alive in the caller for
    the call) and so borrowed here."""
    bw, out, shoulder, wrist, iv, binding = _borrow_avoid(pw, out, shoulder, wrist, iv, binding)
    for i in range(pose.shape[0]):
        # A pose IK cannot take has empty sets, what its sweep would find at 30-40% of the
        # cost of a pose: its sweep is skipped (in a capability map a third of the poses).
        if _plane_pose(pose[i], bw, shoulder, wrist, 0, 2) != _OK:
            for g in range(8):
                count[i, g], measure[i, g], largest[i, g], value[i, g] = 0, 0.0, 0.0, math.nan
            continue
        _sweep_plane(_OK, bw, shoulder, wrist, out, 0, 2)
        # The objective and its maximizer depend on the GC4 only: once per GC4, not per GC.
        abc0, p0 = _psi_star(shoulder, wrist, mid, 0)
        abc1, p1 = _psi_star(shoulder, wrist, mid, 1)
        for g in range(8):
            k = merge_gaps(iv, binding, row_intervals(out, 0, g, iv, binding))
            count[i, g] = k
            total, longest = 0.0, 0.0
            for j in range(k):
                w = iv[j, 1] - iv[j, 0]
                total += w
                longest = max(longest, w)
            if k >= 2 and iv[0, 0] <= -math.pi and iv[k - 1, 1] >= math.pi:
                longest = max(longest, (iv[0, 1] - iv[0, 0]) + (iv[k - 1, 1] - iv[k - 1, 0]))
            measure[i, g], largest[i, g] = total, longest
            value[i, g] = math.nan
            if k > 0:
                abc, p = (abc0, p0) if _GC_SIGNS[g, 1] > 0 else (abc1, p1)
                p = nearest_member(iv, k, p)
                value[i, g] = abc[0] * math.sin(p) + abc[1] * math.cos(p) + abc[2]
