"""Compiled closed-form IK (see :mod:`armangle.kinematics`, which documents the formulas):
the joints of one GC at one arm angle from the arm plane's coefficients, with the
well-conditioned forms near theta_2 (theta_6) = 0 or pi and the split of the joint sum at
singular arm angles (:mod:`armangle.kernels.singular`), and the map into the arm's joint
coordinates with its limit test. One entry is a (pose, arm angle) pair; consecutive entries
of the same pose share its arm plane, so one pose at many arm angles costs one plane."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..configurations import GC_SIGNS
from .plane import (
    PlaneArgs,
    borrow_plane_args,
    borrow_plane_work,
    borrowed,
    coefficients_range,
    inline_jit,
    jit,
    plane_range,
    plane_work,
    wrap_mod,
)
from .plane import fk as fk_kernel
from .singular import SINGULAR_TOL, SNAP_TOL, lin, singular_range, split_coefficients_range

__all__ = [
    "D_AT", "LIMIT_TOL", "NEAR_SINGULAR", "OFFSET_AT", "PACK_SIZE", "PLANE_PACK_SIZE", "SPLIT_TOL",
    "JointArgs", "borrow_joint_args", "fk_packed", "fk_single", "ik_from_planes", "ik_packed", "ik_poses",
    "ik_range", "ik_single", "joints_at", "pack_args", "to_joints", "unpack_args",
    "unpack_plane",
]

#: Within this of 0 or pi [rad], theta_2 and theta_6 (and the joints around them) come from
#: the well-conditioned forms: acos(cos b) errs by ~sqrt(eps) / abs(b) relative there,
#: 1e-6 rad at b = 1e-2, and the separate atan2s of theta_1 and theta_3 by ~eps / abs(sin b).
NEAR_SINGULAR = 1e-2
#: Tolerance of the limit check on returned joints [rad]: a joint computed exactly at a
#: limit (an interval endpoint) lands within a few ulps of it.
LIMIT_TOL = 1e-10
#: Slack [rad] of the arc tests that pick a split at a singular point.
SPLIT_TOL = 1e-12

_OK = 0
_TWO_PI = 2.0 * math.pi
_GC_SIGNS = GC_SIGNS.copy()


class JointArgs(NamedTuple):
    """An arm's joint map and a set of limits for the IK kernels (see
    ``armangle.kinematics.joint_args``).

    Attributes:
        sign: Joint signs, (7,).
        offset: DH angle at q = 0 [rad], (7,).
        lower: Lower limits [rad], (7,).
        upper: Upper limits [rad], (7,).
        start: Start of each joint's arc of DH angle [rad], (7,).
        width: Its width [rad], (7,).
        identity: The map DH angle -> q needs no 2 pi shift (``SRSArm.joints_are_dh``).
    """

    sign: NDArray[np.float64]
    offset: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    start: NDArray[np.float64]
    width: NDArray[np.float64]
    identity: bool


@jit
def _wrap(x):
    return wrap_mod(x + math.pi, _TWO_PI) - math.pi


@jit
def _arc(x, start, width):
    d = wrap_mod(x - start, _TWO_PI)
    return width >= _TWO_PI or d <= width + SPLIT_TOL or d >= _TWO_PI - SPLIT_TOL


@jit
def _nearest_split(target, a0, aw, c0, cw):
    """The point of arc A within arc C nearest ``target`` (the target or an arc end);
    the target itself where A and C do not meet."""
    best, dist = target, math.inf
    for k in range(5):
        c = target if k == 0 else (a0 if k == 1 else (a0 + aw if k == 2 else (c0 if k == 3 else c0 + cw)))
        if _arc(c, a0, aw) and _arc(c, c0, cw):
            d = abs(_wrap(c - target))
            if d < dist:
                best, dist = c, d
    return best


@jit
def _rep(x, start, width, near):
    """The representative of angle x in the arc [start, start + width] (wider than 2 pi:
    of those in it, the one nearest ``near``)."""
    if width >= _TWO_PI:
        # Into the arc, then the in-arc one of r - 2 pi, r, r + 2 pi nearest ``near``.
        r = start + wrap_mod(x - start, _TWO_PI)
        best = r
        for alt in (r + _TWO_PI, r - _TWO_PI):
            if start <= alt <= start + width and abs(alt - near) < abs(best - near):
                best = alt
        return best
    d = wrap_mod(x - start, _TWO_PI)
    return start + (d if d <= width + SPLIT_TOL else d - _TWO_PI)


@inline_jit
def _seeded_split(total, kind, sa, sb, a0, aw, b0, bw, c0):
    """The split (theta_a, with theta_b = total - theta_a for kind 1, theta_a - total for
    kind 2) within both joints' arcs nearest the seed (sa, sb) in joint space: the joints
    turn within their arcs, not through them, so a split whose theta_b is just past pi from
    the seed's is the whole arc away. Candidates: the optimum of each 2 pi branch of the
    sum (difference) and the arcs' ends."""
    other = total - sb if kind == 1 else total + sb
    base = sa + _wrap(other - sa) / 2.0
    best, dist = math.nan, math.inf
    for k in range(9):
        if k < 5:
            c = base + (k - 2) * math.pi
        else:
            c = a0 if k == 5 else (a0 + aw if k == 6 else (c0 if k == 7 else c0 + bw))
        if not (_arc(c, a0, aw) and _arc(c, c0, bw)):
            continue
        b = total - c if kind == 1 else c - total
        da = _rep(c, a0, aw, sa) - sa
        db = _rep(b, b0, bw, sb) - sb
        d = da * da + db * db
        if d < dist:
            best, dist = c, d
    return base if math.isnan(best) else best


@jit
def _lin_at(a, j, r, s, co):
    """lin of the row a[j, r] without taking it as a view (a view costs a reference count)."""
    return a[j, r, 0] * s + a[j, r, 1] * co + a[j, r, 2]


@inline_jit
def joints_at(coef, split, sing, deg, theta4, g2, g6, psi, ja, seed, has_seed, theta):
    """DH angles (7,) of one GC (signs g2, g6; its GC4's coefficients (6, 2, 3), split
    coefficients (6, 2, 3), singular points (4,), degenerate sides (2,), theta4) at psi."""
    s, c = math.sin(psi), math.cos(psi)
    for side in range(2):
        g = g2 if side == 0 else g6
        j0, d0 = 3 * side, 4 * side  # psi-joint and DH index of the side's first joint
        n0, dd0 = g * _lin_at(coef, j0, 0, s, c), g * _lin_at(coef, j0, 1, s, c)
        f = _lin_at(coef, j0 + 1, 0, s, c)
        n2, dd2 = g * _lin_at(coef, j0 + 2, 0, s, c), g * _lin_at(coef, j0 + 2, 1, s, c)
        first = math.atan2(n0, dd0)
        t = g * math.acos(min(max(f, -1.0), 1.0))
        third = math.atan2(n2, dd2)
        windowed = False
        if abs(t) < NEAR_SINGULAR or abs(t) > math.pi - NEAR_SINGULAR:
            tilt = math.hypot(_lin_at(split, 3 * side + 2, 0, s, c), _lin_at(split, 3 * side + 2, 1, s, c))
            windowed = tilt <= SINGULAR_TOL  # kernels.singular.in_window, sin and cos reused
            t = g * math.atan2(tilt, f)
            if math.cos(t) > 0:
                total = math.atan2(_lin_at(split, 3 * side, 0, s, c), _lin_at(split, 3 * side, 1, s, c))
                third = _wrap(total - first)
            else:
                row1 = 3 * side + 1
                diff = math.atan2(_lin_at(split, row1, 0, s, c), _lin_at(split, row1, 1, s, c))
                third = _wrap(first - diff)
        # The split at a singular arm angle or on a degenerate side.
        kind = int(deg[side])
        if kind == 0:
            for u in range(2):
                p = sing[2 * side + u]
                if not math.isnan(p) and abs(_wrap(psi - p)) <= SNAP_TOL:
                    kind = u + 1
        if kind == 0 and windowed:
            kind = 1 if math.cos(t) > 0 else 2
        if kind > 0:
            row = split[3 * side + kind - 1]
            total = math.atan2(lin(row[0], s, c), lin(row[1], s, c))
            a0, aw = ja.start[d0], ja.width[d0]
            b0, bw = ja.start[d0 + 2], ja.width[d0 + 2]
            c0 = total - b0 - bw if kind == 1 else total + b0
            if has_seed:
                first = _seeded_split(total, kind, seed[d0], seed[d0 + 2], a0, aw, b0, bw, c0)
            else:
                # theta_a just below psi: atan2 of minus the derivatives of its N and D.
                dn = g * (coef[j0, 0, 0] * c - coef[j0, 0, 1] * s)
                dd = g * (coef[j0, 1, 0] * c - coef[j0, 1, 1] * s)
                none = math.hypot(dn, dd) < SINGULAR_TOL or deg[side] > 0
                below = 0.0 if none else math.atan2(-dn, -dd)
                first = _nearest_split(below, a0, aw, c0, bw)
                above = below + math.pi
                if (not none and abs(_wrap(first - below)) > SPLIT_TOL and _arc(above, a0, aw)
                        and _arc(above, c0, bw)):
                    first = above
            third = total - first if kind == 1 else first - total
            first, third = _wrap(first), _wrap(third)
        theta[d0], theta[d0 + 1], theta[d0 + 2] = first, t, third
    theta[3] = theta4


@inline_jit
def to_joints(theta, ja, q):
    """Joint coordinates of DH angles (7,) into q; returns whether all are within limits."""
    ok = True
    # Each field read once (a field read in the loop costs a reference count per pass).
    sign, offset, lower, upper, identity = ja.sign, ja.offset, ja.lower, ja.upper, ja.identity
    for j in range(7):
        v = sign[j] * (theta[j] - offset[j])
        lo, hi = lower[j], upper[j]
        if not identity:
            shifted = lo + wrap_mod(v - lo, _TWO_PI)
            below = shifted - _TWO_PI
            v = below if shifted > hi and (lo - below) < (shifted - hi) else shifted
        q[j] = v
        ok = ok and lo - LIMIT_TOL <= v <= hi + LIMIT_TOL
    return ok


@jit
def _solve_entry(coef, split, sing, deg, theta4, status, psi, gcs, ja, seed, has_seed, q, within, theta):
    for k in range(gcs.shape[0]):
        gc = gcs[k]
        i4 = 0 if _GC_SIGNS[gc, 1] > 0 else 1
        if status != _OK:
            q[k, :] = math.nan
            within[k] = False
            continue
        joints_at(coef[i4], split[i4], sing[i4], deg[i4], theta4[i4], _GC_SIGNS[gc, 0], _GC_SIGNS[gc, 2],
                psi, ja, seed, has_seed, theta)
        within[k] = to_joints(theta, ja, q[k])


@jit
def _g4_range(gcs):
    """The GC4 indices (lo, hi) that the GCs ``gcs`` need."""
    need0, need1 = False, False
    for k in range(gcs.shape[0]):
        if _GC_SIGNS[gcs[k], 1] > 0:
            need0 = True
        else:
            need1 = True
    return (0 if need0 else 1), (2 if need1 else 1)


@inline_jit
def borrow_joint_args(ja):
    """A :class:`JointArgs` of :func:`~armangle.kernels.plane.borrowed` views of ``ja``'s arrays."""
    return JointArgs(borrowed(ja.sign), borrowed(ja.offset), borrowed(ja.lower), borrowed(ja.upper),
                     borrowed(ja.start), borrowed(ja.width), ja.identity)


@jit
def ik_range(pose, pose_idx, psi, gcs, args, ja, seed, has_seed, q, status, within, first, stop):
    """IK of entries first..stop-1, k = (pose pose_idx[k] of (n, 4, 4), arm angle psi[k]),
    for the GC indices ``gcs`` (G,), into q (m, G, 7) [rad], status (m,), within (m, G).
    ``seed`` is (m, 7) DH angles when ``has_seed``. Consecutive entries of one pose share
    its plane, which is computed for the GC4 the GCs need only. Disjoint ranges may run in
    parallel threads (the GIL is released)."""
    wk = (plane_work(), np.empty(3), np.empty(2), np.empty((2, 3, 3, 3)), np.empty((2, 3, 3, 3)),
          np.empty((2, 6, 2, 3)), np.empty((2, 6, 2, 3)), np.empty((2, 4)), np.empty((2, 2), dtype=np.int8),
          np.empty(7))
    _ik_rows(pose, pose_idx, psi, gcs, args, ja, seed, has_seed, q, status, within, first, stop, wk)


@jit
def _ik_rows(pose, pose_idx, psi, gcs, args, ja, seed, has_seed, q, status, within, first, stop, wk):
    """:func:`ik_range` with its work arrays ``wk``: every array here is an argument, alive
    in the caller for the call, so the per-entry calls get borrowed views (no reference
    counts)."""
    g_lo, g_hi = _g4_range(gcs)
    work, x_sw, theta4, shoulder, wrist, coef, split, sing, deg, theta = wk
    work, args, ja = borrow_plane_work(work), borrow_plane_args(args), borrow_joint_args(ja)
    x_sw, theta4, shoulder, wrist = borrowed(x_sw), borrowed(theta4), borrowed(shoulder), borrowed(wrist)
    coef, split, sing, deg = borrowed(coef), borrowed(split), borrowed(sing), borrowed(deg)
    theta = borrowed(theta)
    pose, seed, q, within = borrowed(pose), borrowed(seed), borrowed(q), borrowed(within)
    last, st = -1, 0
    for k in range(first, stop):
        i = pose_idx[k]
        if i != last:
            st, _ = plane_range(pose[i], args, x_sw, theta4, shoulder, wrist, work, g_lo, g_hi)
            coefficients_range(shoulder, wrist, coef, g_lo, g_hi)
            split_coefficients_range(shoulder, wrist, split, g_lo, g_hi)
            singular_range(coef, split, sing, deg, g_lo, g_hi)
            last = i
        status[k] = st
        _solve_entry(coef, split, sing, deg, theta4, st, psi[k], gcs, ja, seed[k] if has_seed else seed[0],
                     has_seed, q[k], within[k], theta)


@jit
def ik_poses(pose, pose_idx, psi, gcs, args, ja, seed, has_seed):
    """:func:`ik_range` over all entries into new arrays: (q, status, within)."""
    m, ng = psi.shape[0], gcs.shape[0]
    q = np.empty((m, ng, 7))
    status = np.empty(m, dtype=np.int8)
    within = np.empty((m, ng), dtype=np.bool_)
    ik_range(pose, pose_idx, psi, gcs, args, ja, seed, has_seed, q, status, within, 0, m)
    return q, status, within


@jit
def ik_from_planes(coef, split, sing, deg, theta4, status, plane_idx, psi, gcs, ja, seed, has_seed):
    """:func:`ik_poses` from arm planes already computed (their arrays (n, ...) as in
    ``armangle.arm_plane.ArmPlane``), entries k = (plane plane_idx[k], psi[k])."""
    m, ng = psi.shape[0], gcs.shape[0]
    q = np.empty((m, ng, 7))
    out_status = np.empty(m, dtype=np.int8)
    within = np.empty((m, ng), dtype=np.bool_)
    theta = np.empty(7)
    for k in range(m):
        i = plane_idx[k]
        out_status[k] = status[i]
        _solve_entry(coef[i], split[i], sing[i], deg[i], theta4[i], status[i], psi[k], gcs, ja,
                     seed[k] if has_seed else seed[0], has_seed, q[k], within[k], theta)
    return q, out_status, within


#: Layout of the packed arm constants (:func:`pack_args`): offsets into one float64 array.
_DH0_INV, _TOOL_INV, _FLAGS, _GEOM, _CA, _SA, _TOLS = 0, 16, 32, 34, 40, 47, 54
_SIGN, _OFFSET, _LOWER, _UPPER, _START, _WIDTH, _IDENTITY = 56, 63, 70, 77, 84, 91, 98
_D, _DH0, _TOOL = 99, 106, 122
PACK_SIZE = 138
#: Where the joint offsets (7) start in the pack (JointArgs carries the sign, not the offset).
OFFSET_AT, D_AT = _OFFSET, _D


def pack_args(args, ja, d, dh0, tool):
    """PlaneArgs, JointArgs, the DH offsets d (7,) [m] and the dh0 and tool transforms
    (4, 4) as one float64 array: one argument to unbox per call."""
    return np.concatenate([
        np.ravel(args.dh0_inv), np.ravel(args.tool_inv), [float(args.use_dh0), float(args.use_tool)],
        args.geom, args.cos_alpha, args.sin_alpha, [args.orth_tol, args.reach_tol],
        ja.sign, ja.offset, ja.lower, ja.upper, ja.start, ja.width, [float(ja.identity)],
        d, np.ravel(dh0), np.ravel(tool),
    ]).astype(np.float64)


#: Entries of the packed constants the plane reads (PlaneArgs), first in the pack.
PLANE_PACK_SIZE = 56


@jit
def unpack_plane(pack):
    """The PlaneArgs of a pack (:func:`pack_args`)."""
    return PlaneArgs(pack[_DH0_INV:_DH0_INV + 16].reshape((4, 4)),
                     pack[_TOOL_INV:_TOOL_INV + 16].reshape((4, 4)),
                     pack[_FLAGS] != 0.0, pack[_FLAGS + 1] != 0.0, pack[_GEOM:_GEOM + 6], pack[_CA:_CA + 7],
                     pack[_SA:_SA + 7], pack[_TOLS], pack[_TOLS + 1])


@jit
def unpack_args(pack):
    """The PlaneArgs and JointArgs of a pack (:func:`pack_args`)."""
    plane = unpack_plane(pack)
    joints = JointArgs(pack[_SIGN:_SIGN + 7], pack[_OFFSET:_OFFSET + 7], pack[_LOWER:_LOWER + 7],
                       pack[_UPPER:_UPPER + 7], pack[_START:_START + 7], pack[_WIDTH:_WIDTH + 7],
                       pack[_IDENTITY] != 0.0)
    return plane, joints


@jit
def ik_packed(pose, pose_idx, psi, gcs, pack, seed, has_seed, q, status, within, first, stop):
    """:func:`ik_range` with the arm's constants packed by :func:`pack_args`."""
    args, ja = unpack_args(pack)
    ik_range(pose, pose_idx, psi, gcs, args, ja, seed, has_seed, q, status, within, first, stop)


@jit
def ik_single(pose, psi, gcs, pack):
    """IK of one pose (4, 4) at one arm angle for the GC indices ``gcs``: q (G, 7) [rad],
    status, within (G,); the same arithmetic as :func:`ik_poses`."""
    args, ja = unpack_args(pack)
    args, ja = borrow_plane_args(args), borrow_joint_args(ja)  # views of the argument pack
    g_lo, g_hi = _g4_range(gcs)
    work = plane_work()
    x_sw, theta4 = np.empty(3), np.empty(2)
    shoulder, wrist = np.empty((2, 3, 3, 3)), np.empty((2, 3, 3, 3))
    coef, split = np.empty((2, 6, 2, 3)), np.empty((2, 6, 2, 3))
    sing, deg = np.empty((2, 4)), np.empty((2, 2), dtype=np.int8)
    st, _ = plane_range(pose, args, x_sw, theta4, shoulder, wrist, work, g_lo, g_hi)
    coefficients_range(shoulder, wrist, coef, g_lo, g_hi)
    split_coefficients_range(shoulder, wrist, split, g_lo, g_hi)
    singular_range(coef, split, sing, deg, g_lo, g_hi)
    q = np.empty((gcs.shape[0], 7))
    within = np.empty(gcs.shape[0], dtype=np.bool_)
    _solve_entry(coef, split, sing, deg, theta4, st, psi, gcs, ja, np.empty(7), False, q, within, np.empty(7))
    return q, st, within


@jit
def fk_packed(q, pack):
    """Tool poses (n, 4, 4) of joint vectors q (n, 7) [rad] (:func:`armangle.kernels.plane.fk`
    after the map q -> DH angle), the arm's constants packed by :func:`pack_args`."""
    theta = np.empty_like(q)
    for i in range(q.shape[0]):
        for j in range(7):
            theta[i, j] = pack[_SIGN + j] * q[i, j] + pack[_OFFSET + j]
    return fk_kernel(theta, pack[_D:_D + 7], pack[_CA:_CA + 7], pack[_SA:_SA + 7],
                     pack[_DH0:_DH0 + 16].reshape((4, 4)), pack[_TOOL:_TOOL + 16].reshape((4, 4)),
                     pack[_FLAGS] != 0.0, pack[_FLAGS + 1] != 0.0)


@jit
def fk_single(q, pack):
    """The tool pose (4, 4) of one joint vector q (7,) [rad], and whether q was finite."""
    for j in range(7):
        if not math.isfinite(q[j]):
            return np.full((4, 4), math.nan), False
    return fk_packed(q.reshape((1, 7)), pack)[0], True
