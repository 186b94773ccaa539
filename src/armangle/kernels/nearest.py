"""Compiled nearest-solution IK (see ``armangle.kinematics.ik_nearest``): per pose, the
exact feasible sets of all 8 GCs (:mod:`armangle.kernels.sweep`), then per GC the arm angle
of its set whose joints are nearest a seed, by a grid over the set's measure, its interval
ends, and Brent refinement of the best two; GCs are visited in the order of a lower
bound of their distance (theta_4 is fixed per GC4; theta_2 and theta_6 keep to an arc that the
GC's sign and the pose fix in closed form) and skipped once the bound exceeds the best."""

from __future__ import annotations

import math

import numpy as np

from ..configurations import GC_SIGNS
from .bounds import row_intervals
from .ik import borrow_joint_args, joints_at, to_joints
from .packed import ONE_SIZES, carve_sweep_work
from .plane import borrowed, carved, coefficients_one, jit, plane_one
from .roots import trig_roots
from .singular import SNAP_TOL, singular_one, split_coefficients_one
from .sweep import TANGENT_TOL, sweep_gc4

__all__ = ["GRID", "REFINE_RTOL", "REFINE_SHARE", "REFINE_STEPS", "REFINE_XTOL", "nearest_range"]

#: Grid points per GC over the measure of its feasible set (besides every interval end and
#: the arm angles where one joint equals the seed's).
GRID = 12
#: Brent's method refines the best two candidates, each over one grid step around it, to
#: ``REFINE_XTOL + REFINE_RTOL |psi|`` [rad] of arm angle (the distance is quadratic at its
#: minimum, so its round-off, 1e-16 relative, leaves psi uncertain by ~1e-8 anyway), in at
#: most REFINE_STEPS evaluations (golden-section steps alone would shrink the bracket by
#: 0.618^40 ~ 4e-9 of itself).
REFINE_XTOL = 1e-9
REFINE_RTOL = 1.5e-8
REFINE_STEPS = 40
#: ... and to at most this share of its bracket.
REFINE_SHARE = 1e-6

_TWO_PI = 2.0 * math.pi
_ULP4 = 4.0 * 2.220446049250313e-16
#: Candidates kept per GC for the brackets of the refinement (16 roots, 4 singular points, the grid and the
#: interval ends: at most 16 + GRID + 3 per interval, MAX_INTERVALS = 29 intervals).
_MAX_CAND = 20 + GRID + 3 * 29
#: Grid points of one interval at most (GRID + 1 inside and its ends).
_MAX_GRID = GRID + 3
#: Bisection steps of an interval end out of limits (from an interval's width to float
#: spacing at most).
_EDGE_STEPS = 64
_GC_SIGNS = GC_SIGNS.copy()
_GOLD = (3.0 - math.sqrt(5.0)) / 2.0
_PSI_DH = np.array([0, 1, 2, 4, 5, 6])
#: A side whose least tilt (|sin theta_2|, |sin theta_6|) is below this gets the split
#: candidates (:func:`_split_target`).
NEAR_TILT = 1e-3


@jit
def _distance(coef, split, sing, deg, theta4, g2, g6, psi, ja, seed, sdh, wide, theta, q):
    """Squared distance [rad^2] from the seed (joints ``seed``, DH angles ``sdh``) of the
    joints at psi (into q; at a singular point the split nearest the seed), each joint of a
    range wider than 2 pi taken as its representative nearest the seed; inf outside limits."""
    joints_at(coef, split, sing, deg, theta4, g2, g6, psi, ja, sdh, True, theta)
    if not to_joints(theta, ja, q):
        return math.inf
    d2 = 0.0
    for j in range(7):
        if wide[j]:
            best = q[j]
            for shift in (-_TWO_PI, _TWO_PI):
                alt = q[j] + shift
                if ja.lower[j] <= alt <= ja.upper[j] and abs(alt - seed[j]) < abs(best - seed[j]):
                    best = alt
            q[j] = best
        d = q[j] - seed[j]
        d2 += d * d
    return d2


@jit
def _refine(coef, split, sing, deg, theta4, g2, g6, ja, seed, sdh, wide, lo, f_lo, hi, f_hi, x0, f0, theta,
            q):
    """Brent's minimization of the distance on [lo, hi] from the candidate x0 (distance f0)
    in it, the bracket's ends being candidates too (distances f_lo, f_hi): parabolic steps
    through the best three points (from the first step: the ends are two of them),
    golden-section steps where a parabola would leave the bracket or shrink it too slowly,
    to REFINE_XTOL + REFINE_RTOL ``|psi|``: (psi, squared distance), never worse than
    (x0, f0)."""
    a, b = lo, hi
    x, fx = x0, f0
    # The second and third best points: the better end, then the other.
    if f_lo <= f_hi:
        w, fw, v, fv = lo, f_lo, hi, f_hi
    else:
        w, fw, v, fv = hi, f_hi, lo, f_lo
    if not (fw < math.inf and fv < math.inf and w != x and v != x):
        w = v = x
        fw = fv = fx
    # A bracket between two close candidates (near a singular point the joints swing
    # within ~|sin theta_2| rad of arm angle) is resolved to a share of itself.
    share = REFINE_SHARE * (hi - lo)
    xtol = min(REFINE_XTOL, share)
    d = 0.0
    e = b - a if w != x else 0.0  # a parabola may step at once
    for _ in range(REFINE_STEPS):
        m = 0.5 * (a + b)
        # The relative term (float resolution, 1.5e-8 |psi|) would stop a narrow bracket at
        # once near |psi| = pi: it too is at most the bracket's share, above 4 ulp of x.
        tol1 = max(min(xtol + REFINE_RTOL * abs(x), share), _ULP4 * abs(x))
        tol2 = 2.0 * tol1
        if abs(x - m) <= tol2 - 0.5 * (b - a):
            break
        parabolic = False
        if abs(e) > tol1:
            r = (x - w) * (fx - fv)
            t = (x - v) * (fx - fw)
            p = (x - v) * t - (x - w) * r
            t = 2.0 * (t - r)
            if t > 0.0:
                p = -p
            t = abs(t)
            if abs(p) < abs(0.5 * t * e) and p > t * (a - x) and p < t * (b - x):  # NaN: False
                e, d = d, p / t
                parabolic = True
                u = x + d
                if u - a < tol2 or b - u < tol2:
                    d = tol1 if x < m else -tol1
        if not parabolic:
            e = (b - x) if x < m else (a - x)
            d = _GOLD * e
        u = x + (d if abs(d) >= tol1 else (tol1 if d > 0.0 else -tol1))
        fu = _distance(coef, split, sing, deg, theta4, g2, g6, u, ja, seed, sdh, wide, theta, q)
        if fu <= fx:
            if u < x:
                b = x
            else:
                a = x
            v, fv, w, fw, x, fx = w, fw, x, fx, u, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v, fv, w, fw = w, fw, u, fu
            elif fu <= fv or v == x or v == w:
                v, fv = u, fu
    return x, fx


@jit
def _isolated(sn, psi):
    """Whether IK at psi takes a singular point's split (within SNAP_TOL of one of ``sn``)."""
    for tp in range(4):
        d = abs(psi - sn[tp])  # NaN where none: no match
        if min(d, _TWO_PI - d) <= SNAP_TOL:
            return True
    return False


@jit
def _edge(coef, split, sing, deg, theta4, g2, g6, ja, seed, sdh, wide, bad, good, f_good, theta, q):
    """The feasible point nearest ``bad`` (out of limits) towards ``good`` (within, at
    squared distance f_good), by bisection to adjacent floats: (psi, squared distance)."""
    for _ in range(_EDGE_STEPS):
        mid = 0.5 * (bad + good)
        if mid == bad or mid == good:
            break
        f = _distance(coef, split, sing, deg, theta4, g2, g6, mid, ja, seed, sdh, wide, theta, q)
        if f < math.inf:
            good, f_good = mid, f
        else:
            bad = mid
    return good, f_good


@jit
def _split_target(coef, split, side, sdh):
    """Near a singular point of the side (the tilt below NEAR_TILT at the argmax of cos
    theta_2, resp. theta_6), the theta_1 (theta_5) of the split of the joint sum there
    nearest the seed; NaN elsewhere."""
    f = coef[3 * side + 1, 0]
    p = math.atan2(f[0], f[1])
    s, c = math.sin(p), math.cos(p)
    tilt = split[3 * side + 2]
    tx = tilt[0, 0] * s + tilt[0, 1] * c + tilt[0, 2]
    if math.hypot(tx, tilt[1, 0] * s + tilt[1, 1] * c + tilt[1, 2]) > NEAR_TILT:
        return math.nan
    row = split[3 * side]
    total = math.atan2(row[0, 0] * s + row[0, 1] * c + row[0, 2], row[1, 0] * s + row[1, 1] * c + row[1, 2])
    a, b = sdh[4 * side], sdh[4 * side + 2]
    d = total - b - a
    d = d - _TWO_PI * math.floor((d + math.pi) / _TWO_PI)
    return a + 0.5 * d


@jit
def _keep_two(psi, f, m, b1, f1, i1, b2, f2, i2):
    """The best two (arm angle, squared distance, interval) with the candidate (psi, f, m)."""
    if f < f1:
        return psi, f, m, b1, f1, i1
    if f < f2:
        return b1, f1, i1, psi, f, m
    return b1, f1, i1, b2, f2, i2


@jit
def _arc_distance(t, lo, hi):
    """Distance along the circle [rad] from t to the arc [lo, hi] (hi - lo < 2 pi)."""
    d = (t - lo) % _TWO_PI
    if d <= hi - lo:
        return 0.0
    return min(d - (hi - lo), _TWO_PI - d)


@jit
def _lower_bound(gc, theta4, coef, seed_dh, wide):
    """A lower bound of the squared distance of any solution of GC index gc from the seed:
    theta_4 is fixed per GC4; theta_2 = g2 acos(f(psi)) (theta_6 likewise) with f a sinusoid
    in psi, so it stays in g2 [acos(max f), acos(min f)] at every arm angle, and every 2 pi
    representative of the joint is at least the circular distance from the seed to that arc."""
    i4 = 0 if _GC_SIGNS[gc, 1] > 0 else 1
    lb = 0.0
    if not wide[3]:
        # On the circle: joint 4's arc of DH angle may cross +-pi (a joint offset).
        d = _arc_distance(theta4[i4], seed_dh[3], seed_dh[3])
        lb += d * d
    for j, row, g in ((1, 1, _GC_SIGNS[gc, 0]), (5, 4, _GC_SIGNS[gc, 2])):
        f = coef[i4, row, 0]
        amp = math.hypot(f[0], f[1])
        a_lo = math.acos(min(max(f[2] + amp, -1.0), 1.0))
        a_hi = math.acos(min(max(f[2] - amp, -1.0), 1.0))
        lo, hi = (a_lo, a_hi) if g > 0 else (-a_hi, -a_lo)
        d = _arc_distance(seed_dh[j], lo, hi)
        lb += d * d
    return lb


@jit
def nearest_range(pose, seed_q, seed_dh, args, lim, ja, max_d2, q_out, gc_out, psi_out, d2_out, first, stop):
    """Nearest in-limit solutions of poses first..stop-1 (n, 4, 4) to the seeds
    ``seed_q`` (n, 7) [rad] (``seed_dh``: their DH angles), under the limits ``lim``
    (:class:`~armangle.kernels.sweep.LimitArgs`) and ``ja``
    (:class:`~armangle.kernels.ik.JointArgs`): joints into q_out (n, 7), the GC index into
    gc_out (-1: none within ``max_d2``, the squared distance bound), the arm angle [rad] into
    psi_out and the squared distance into d2_out (inf when none). The GIL is released."""
    # Every work array carved from four buffers (carve_sweep_work's, then this kernel's own).
    f, i8 = np.empty(ONE_SIZES[0] + _F_OWN), np.empty(ONE_SIZES[1], dtype=np.int8)
    bl = np.empty(ONE_SIZES[2] + 7, dtype=np.bool_)
    i64 = np.empty(ONE_SIZES[3] + 120 + _MAX_CAND, dtype=np.int64)
    _carved_rows(pose, seed_q, seed_dh, args, lim, ja, max_d2, q_out, gc_out, psi_out, d2_out, first, stop,
                 f, i8, bl, i64)


#: This kernel's own float64 work entries: intervals (60, 2), theta, q, lbs, cand, cand_f,
#: grid_psi, grid_f, points.
_F_OWN = 120 + 7 + 7 + 8 + 2 * _MAX_CAND + 2 * _MAX_GRID + 20


@jit
def _carved_rows(pose, seed_q, seed_dh, args, lim, ja, max_d2, q_out, gc_out, psi_out, d2_out, first, stop,
                 f, i8, bl, i64):
    """:func:`nearest_range` with its buffers (arguments: alive for the call)."""
    work, x_sw, theta4, coef, split, sing, deg, ok, out, shoulder, wrist = carve_sweep_work(f, i8, bl, i64)
    o, b, n, c = ONE_SIZES[0], ONE_SIZES[2], ONE_SIZES[3], carved
    wide = c(bl, b, (7,))
    for j in range(7):
        wide[j] = ja.upper[j] - ja.lower[j] > _TWO_PI
    m, g = _MAX_CAND, _MAX_GRID
    wk = (c(f, o, (60, 2)), c(i64, n, (60, 2)), c(f, o + 120, (7,)), c(f, o + 127, (7,)), wide,
          c(f, o + 134, (8,)), c(f, o + 142, (m,)), c(i64, n + 120, (m,)), c(f, o + 142 + m, (m,)),
          c(f, o + 142 + 2 * m, (g,)), c(f, o + 142 + 2 * m + g, (g,)), c(f, o + 142 + 2 * m + 2 * g, (20,)))
    _nearest_rows(pose, seed_q, seed_dh, args, lim, ja, max_d2, q_out, gc_out, psi_out, d2_out, first, stop,
                  out, work, x_sw, theta4, shoulder, wrist, coef, split, sing, deg, ok, wk)


@jit
def _nearest_rows(pose, seed_q, seed_dh, args, lim, ja, max_d2, q_out, gc_out, psi_out, d2_out, first, stop,
                  out, work, x_sw, theta4, shoulder, wrist, coef, split, sing, deg, ok, wk):
    """:func:`nearest_range` with its work arrays allocated (``wk``: intervals, binding, theta,
    q, wide, lbs, cand, cand_m, cand_f, grid_psi, grid_f, points). Every array here is an
    argument, alive in the caller for the call, so the ones passed to each distance
    evaluation (dozens per pose) are :func:`~armangle.kernels.plane.borrowed`: no reference
    counts (two atomic operations per array and call, 40% of the time before)."""
    intervals, binding, theta, q, wide, lbs, cand, cand_m, cand_f, grid_psi, grid_f, points = wk
    theta, q, wide = borrowed(theta), borrowed(q), borrowed(wide)
    ja = borrow_joint_args(ja)
    for i in range(first, stop):
        seed, sdh = borrowed(seed_q[i]), borrowed(seed_dh[i])
        gc_out[i], psi_out[i], d2_out[i] = -1, math.nan, math.inf
        q_out[i, :] = math.nan
        st, _ = plane_one(pose[i], args, x_sw, theta4, shoulder, wrist, work)
        coefficients_one(shoulder, wrist, coef)
        split_coefficients_one(shoulder, wrist, split)
        singular_one(coef, split, sing, deg)
        if st != 0:
            continue
        for gc in range(8):
            lbs[gc] = _lower_bound(gc, theta4, coef, sdh, wide)
        best = max_d2
        swept0, swept1 = False, False
        for _ in range(8):
            gc = int(np.argmin(lbs))
            lb = lbs[gc]
            lbs[gc] = math.inf
            if lb >= best:
                continue
            i4 = 0 if _GC_SIGNS[gc, 1] > 0 else 1
            # Each GC4's sets are swept when its first GC is visited: a GC4 whose bound
            # (theta_4 is fixed per GC4) exceeds the best found is never swept.
            if not (swept0 if i4 == 0 else swept1):
                sweep_gc4(coef, split, sing, deg, theta4, st, lim, out, 0, ok, i4, i4 + 1)
                if i4 == 0:
                    swept0 = True
                else:
                    swept1 = True
            if out.count[0, gc] == 0:
                continue
            g2, g6 = _GC_SIGNS[gc, 0], _GC_SIGNS[gc, 2]
            # The GC4's arrays as borrowed views, once per GC.
            cf, sp, sn, dg = borrowed(coef[i4]), borrowed(split[i4]), borrowed(sing[i4]), borrowed(deg[i4])
            t4 = theta4[i4]
            k = row_intervals(out, 0, gc, intervals, binding)
            measure = 0.0
            for m in range(k):
                measure += intervals[m, 1] - intervals[m, 0]
            step = measure / GRID
            # Candidates: where one joint equals the seed's (the same closed form as a limit's
            # boundary), the grid over the measure and every interval end; the best two refined.
            b1, f1, b2, f2 = 0.0, math.inf, 0.0, math.inf
            i1, i2 = -1, -1
            nc = 0
            bs, fs = 0.0, math.inf  # the best isolated value: at a singular point (below)
            n_pt = 0
            for j in range(8):
                # 6 and 7: near a singular point of the shoulder (wrist), where theta_1 and
                # theta_3 swing through pi within a narrow window of arm angles at a nearly
                # fixed sum, the arm angle where theta_1 (theta_5) takes the seed-optimal split
                # of that sum.
                row = cf[j if j < 6 else 3 * (j - 6)]
                dj = _PSI_DH[j] if j < 6 else 4 * (j - 6)
                sg = g2 if (j < 3 or j == 6) else g6
                target = sdh[dj] if j < 6 else _split_target(cf, sp, j - 6, sdh)
                if math.isnan(target):
                    continue
                if j == 1 or j == 4:
                    r1, r2 = trig_roots(row[0, 0], row[0, 1], math.cos(target) - row[0, 2], TANGENT_TOL)
                else:
                    cs, ss = math.cos(target), math.sin(target)
                    r1, r2 = trig_roots(sg * (row[0, 0] * cs - row[1, 0] * ss),
                                        sg * (row[0, 1] * cs - row[1, 1] * ss),
                                        -sg * (row[0, 2] * cs - row[1, 2] * ss), TANGENT_TOL)
                points[n_pt], points[n_pt + 1] = r1, r2
                n_pt += 2
            # The algorithmic singular points: there IK splits the joint sum nearest the seed,
            # a value that the arm angles around them (where the split swings by pi within
            # ~|sin theta_2| rad) need not come near. That value is isolated, not the limit of
            # its neighbours', so it is kept apart (bs, fs): no refinement starts from it, and
            # as a bracket end it carries no distance.
            for tp in range(4):
                points[n_pt] = sn[tp]
                n_pt += 1
            for c in range(n_pt):
                psi = points[c]
                if math.isnan(psi):
                    continue
                for m in range(k):
                    if intervals[m, 0] <= psi <= intervals[m, 1]:
                        f = _distance(cf, sp, sn, dg, t4, g2, g6, psi, ja, seed, sdh, wide, theta, q)
                        if _isolated(sn, psi):
                            bs, fs = (psi, f) if f < fs else (bs, fs)
                            f = math.inf
                        cand[nc], cand_m[nc], cand_f[nc] = psi, m, f
                        nc += 1
                        b1, f1, i1, b2, f2, i2 = _keep_two(psi, f, m, b1, f1, i1, b2, f2, i2)
                        break
            for m in range(k):
                lo, hi = intervals[m, 0], intervals[m, 1]
                # At least the midpoint: both ends of a narrow interval can be out of limits
                # by round-off (an end is a limit's root, its joint there on the limit).
                n_in = max(1, int((hi - lo) / step)) if step > 0.0 else 0
                n_pts = min(n_in + 2, _MAX_GRID)
                for t in range(n_pts):
                    psi = lo if t == 0 else (hi if t == n_pts - 1 else lo + (hi - lo) * t / (n_pts - 1))
                    grid_psi[t] = psi
                    grid_f[t] = _distance(cf, sp, sn, dg, t4, g2, g6, psi, ja,
                                          seed, sdh, wide, theta, q)
                # An end out of limits (near a singular point a joint turns at ~1/|sin theta_2|
                # rad per rad, so the root's round-off of ~1e-16 rad can put it 1e-8 rad past
                # the limit) is replaced by the feasible edge next to it, found by bisection.
                for t in (0, n_pts - 1):
                    inner = 1 if t == 0 else n_pts - 2
                    if n_pts > 1 and not grid_f[t] < math.inf and grid_f[inner] < math.inf:
                        grid_psi[t], grid_f[t] = _edge(cf, sp, sn, dg, t4,
                                                       g2, g6, ja, seed, sdh, wide, grid_psi[t],
                                                       grid_psi[inner], grid_f[inner], theta, q)
                for t in range(n_pts):
                    if _isolated(sn, grid_psi[t]):
                        if grid_f[t] < fs:
                            bs, fs = grid_psi[t], grid_f[t]
                        grid_f[t] = math.inf
                    if nc < _MAX_CAND:
                        cand[nc], cand_m[nc], cand_f[nc] = grid_psi[t], m, grid_f[t]
                        nc += 1
                    b1, f1, i1, b2, f2, i2 = _keep_two(grid_psi[t], grid_f[t], m, b1, f1, i1, b2, f2, i2)
            lo1, hi1 = 0.0, 0.0
            for r in range(2):
                psi0, f0, m = (b1, f1, i1) if r == 0 else (b2, f2, i2)
                # The second best is refined unless it bounds the best one's bracket (then
                # both are in one valley, which the first refinement searched).
                if m < 0 or not f0 < math.inf or (r == 1 and (i2 == i1 and lo1 <= b2 <= hi1)):
                    continue
                # Brent between the candidates next to it (a narrow valley, as near a singular
                # point, lies between two candidates where the joints cross the seed's).
                lo, hi = intervals[m, 0], intervals[m, 1]
                f_lo, f_hi = math.inf, math.inf
                for c in range(nc):
                    if cand_m[c] == m:
                        if lo < cand[c] < psi0 or (cand[c] == lo and cand_f[c] < f_lo):
                            lo, f_lo = cand[c], cand_f[c]
                        elif psi0 < cand[c] < hi or (cand[c] == hi and cand_f[c] < f_hi):
                            hi, f_hi = cand[c], cand_f[c]
                if r == 0:
                    lo1, hi1 = lo, hi
                if hi > lo:
                    psi_r, f_r = _refine(cf, sp, sn, dg, t4, g2, g6, ja, seed,
                                         sdh, wide, lo, f_lo, hi, f_hi, psi0, f0, theta, q)
                    if f_r < f0:
                        psi0, f0 = psi_r, f_r
                if f0 <= max_d2 and f0 < d2_out[i]:
                    _distance(cf, sp, sn, dg, t4, g2, g6, psi0, ja, seed, sdh,
                              wide, theta, q)
                    q_out[i, :] = q
                    gc_out[i], psi_out[i], d2_out[i] = gc, psi0, f0
                    best = min(best, f0)
            if fs <= max_d2 and fs < d2_out[i]:
                _distance(cf, sp, sn, dg, t4, g2, g6, bs, ja, seed, sdh, wide, theta, q)
                q_out[i, :] = q
                gc_out[i], psi_out[i], d2_out[i] = gc, bs, fs
                best = min(best, fs)
