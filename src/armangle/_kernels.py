r"""Compiled per-pose kernels of the arm-angle parameterization and the exact feasible sets.

What they compute (the math is documented where it is used: :func:`armangle.kinematics.arm_plane`,
:func:`armangle.kinematics.base_coefficients`, :func:`armangle.validation.pose_defects` and the
module docstring of :mod:`armangle.feasible`):

* :func:`pose_defects`: NaN/inf, orthonormality and bottom-row checks of each pose.
* :func:`arm_plane`: those checks, the map of the tool pose into the DH frame
  (``base^-1 @ pose @ tool^-1``), the shoulder-wrist vector, theta_4 and the matrices
  (A, B, C) of ``R_s(psi)`` and ``R_w(psi)`` for both GC4; :func:`wrist_distance` is
  its first part, for error messages.
* :func:`base_coefficients`: the ``a sin + b cos + c`` coefficients of the six
  psi-dependent joints, picked from those matrices.
* :func:`feasible_range`: for a range of poses, the arm plane and coefficients (the
  same per-pose code as above), then per GC4 the roots of the boundary equations
  ``a sin(psi) + b cos(psi) = k``, each joint's pieces with their midpoint tests, the
  merged sweep over the boundaries for all 8 GCs with its zero-width pieces, and the
  algorithmic singular points. Each GC's intervals leave it as bit masks of the
  pieces that start and end one; :func:`feasible_intervals` turns those into
  endpoints and binding joints once the largest count K is known, so that no
  (n, 8, 13, 2) scratch is needed. :func:`feasible_sets` chains allocation, one range
  over all poses and the intervals in one call (less dispatch for a single pose).

Why compiled: the work per pose is a few hundred scalar operations, which numpy can only
express as ~150 array calls of a few microseconds each, whatever the batch size; one pose
took ~600 us and a batch ran at ~3.5e4 poses/s. A compiled loop over poses does the same
arithmetic in ~10 us per pose, and the GIL is released (``nogil``), so
:func:`armangle.feasible.feasible_batch` splits large batches over threads. Every kernel
takes a stack of poses (n, 4, 4); the callers reshape their batch axes.

The first call in a fresh environment compiles the kernels it uses: about 15 s in all
(measured: 12 s for the first feasible set, 1 s more for the threaded batch path,
1.3 s for IK's :func:`arm_plane` and :func:`base_coefficients`). ``cache=True`` stores
the machine code in ``__pycache__`` next to this file; later processes load it in
about 0.2 s. Editing this file invalidates the cache.

Status codes are those of :class:`armangle.kinematics.IKStatus`. Tolerances and joint
tables are passed in by the calling modules, which define them.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_OK, _UNREACHABLE, _NONFINITE, _INVALID_ROTATION = 0, 1, 2, 3
_TWO_PI = 2.0 * math.pi
#: The 25 pieces between -pi, the 24 sorted boundaries of one GC4 and pi, as bits.
_PIECES = (1 << 25) - 1

#: Where each psi-dependent joint's numerator and denominator come from, for
#: GC2 = GC6 = +1 (Eqns. 2.4, 2.5): matrix (0 = R_s, 1 = R_w), row, column, sign.
#: Sign 0 marks the unused denominator of a cos-type joint.
_SRC = np.array([[0, 0], [0, 0], [0, 0], [1, 1], [1, 1], [1, 1]])
_ROW = np.array([[1, 0], [2, 0], [2, 2], [1, 0], [2, 0], [2, 2]])
_COL = np.array([[1, 1], [1, 0], [2, 0], [2, 2], [2, 0], [1, 0]])
_SGN = np.array([[-1.0, -1.0], [-1.0, 0.0], [1.0, -1.0], [1.0, 1.0], [1.0, 0.0], [1.0, -1.0]])

#: error_model="numpy": a float division by zero gives inf/NaN instead of raising (none
#: is expected; the kernels guard their divisions), and the zero checks are not compiled in.
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


@_jit
def _mod(x, m):
    """x mod m (m > 0) with numpy's sign convention, in [0, m]."""
    r = np.fmod(x, m)
    if r < 0.0:
        r += m
    elif r == 0.0:
        r = 0.0
    return r


@_jit
def _pose_check(p, tol):
    """(nonfinite, bad, deviation) of one 4x4 pose; see validation.pose_defects."""
    for i in range(4):
        for j in range(4):
            if not math.isfinite(p[i, j]):
                return True, False, 0.0
    dev = 0.0
    for i in range(3):
        for j in range(3):
            g = abs(p[0, i] * p[0, j] + p[1, i] * p[1, j] + p[2, i] * p[2, j] - (1.0 if i == j else 0.0))
            if g > dev or math.isnan(g):  # NaN (overflowing entries) sticks, as in numpy's max
                dev = g
    det = (p[0, 0] * (p[1, 1] * p[2, 2] - p[1, 2] * p[2, 1])
           - p[0, 1] * (p[1, 0] * p[2, 2] - p[1, 2] * p[2, 0])
           + p[0, 2] * (p[1, 0] * p[2, 1] - p[1, 1] * p[2, 0]))
    bottom = max(abs(p[3, 0]), abs(p[3, 1]), abs(p[3, 2]), abs(p[3, 3] - 1.0))
    bad = dev > tol or det <= 0.0 or bottom > tol or math.isnan(dev)
    return False, bad, dev


@_jit
def pose_defects(pose, tol):
    """Per-pose (nonfinite, bad_rotation, deviation) of poses (n, 4, 4)."""
    n = pose.shape[0]
    nonfinite = np.zeros(n, dtype=np.bool_)
    bad = np.zeros(n, dtype=np.bool_)
    dev = np.zeros(n)
    for i in range(n):
        nonfinite[i], bad[i], dev[i] = _pose_check(pose[i], tol)
    return nonfinite, bad, dev


@_jit
def _mm3(a, b, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@_jit
def _dh_rot(theta, ca, sa, out):
    """Rz(theta) Rx(alpha) from cos/sin of alpha (as kinematics._dh_rotations)."""
    c, s = math.cos(theta), math.sin(theta)
    out[0, 0], out[0, 1], out[0, 2] = c, -s * ca, s * sa
    out[1, 0], out[1, 1], out[1, 2] = s, c * ca, -c * sa
    out[2, 0], out[2, 1], out[2, 2] = 0.0, sa, ca


@_jit
def _dh_pose(p, base_inv, tool_inv, use_base, use_tool, out, tmp):
    """DH frame 7 in DH frame 0: base^-1 @ p @ tool^-1 (either factor skipped)."""
    out[:, :] = p
    if use_base:
        for i in range(4):
            for j in range(4):
                tmp[i, j] = (base_inv[i, 0] * out[0, j] + base_inv[i, 1] * out[1, j]
                             + base_inv[i, 2] * out[2, j] + base_inv[i, 3] * out[3, j])
        out[:, :] = tmp
    if use_tool:
        for i in range(4):
            for j in range(4):
                tmp[i, j] = (out[i, 0] * tool_inv[0, j] + out[i, 1] * tool_inv[1, j]
                             + out[i, 2] * tool_inv[2, j] + out[i, 3] * tool_inv[3, j])
        out[:, :] = tmp


@_jit
def _wrist(t07, d_bs, d_wt, x_sw):
    """Shoulder-to-wrist vector (into x_sw) and its length."""
    for i in range(3):
        x_sw[i] = t07[i, 3] - d_wt * t07[i, 2]
    x_sw[2] -= d_bs
    return math.sqrt((x_sw[0] * x_sw[0] + x_sw[1] * x_sw[1]) + x_sw[2] * x_sw[2])


@_jit
def _plane_work():
    """Work arrays of _plane: two 4x4, seven 3x3."""
    return (np.empty((4, 4)), np.empty((4, 4)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)),
            np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)))


@_jit
def _plane(p, base_inv, tool_inv, use_base, use_tool, geom, ca, sa, orth_tol, reach_tol,
           x_sw, theta4, shoulder, wrist, work):
    """The arm plane of one pose into x_sw (3), theta4 (2), shoulder and wrist
    (2, 3, 3, 3); returns (status, distance). See kinematics.arm_plane."""
    t07, tmp, rs0, r1, r2, m, ux, uu, m2 = work
    d_bs, d_se, d_ew, d_wt, lo_reach, hi_reach = geom[0], geom[1], geom[2], geom[3], geom[4], geom[5]
    nonfinite, bad, _ = _pose_check(p, orth_tol)
    status = _NONFINITE if nonfinite else (_INVALID_ROTATION if bad else _OK)
    if status == _OK:
        _dh_pose(p, base_inv, tool_inv, use_base, use_tool, t07, tmp)
    else:  # a finite placeholder: the identity pose
        t07[:, :] = 0.0
        for i in range(4):
            t07[i, i] = 1.0
        _dh_pose(t07, base_inv, tool_inv, use_base, use_tool, t07, tmp)
    dist = _wrist(t07, d_bs, d_wt, x_sw)
    cos4 = (dist * dist - d_se * d_se - d_ew * d_ew) / (2.0 * d_se * d_ew)  # Eqn. 2.3 (acos of this).
    if status == _OK and (dist > hi_reach * (1 + reach_tol) or dist < lo_reach * (1 - reach_tol)
                          or dist < 1e-9):
        status = _UNREACHABLE
    if status == _OK:
        cos4 = min(max(cos4, -1.0), 1.0)
    else:
        cos4 = 0.0
        x_sw[0], x_sw[1], x_sw[2] = 0.0, 0.0, 1.0
        dist = 1.0
    t4 = math.acos(cos4)
    theta4[0], theta4[1] = t4, -t4

    rho = math.hypot(x_sw[0], x_sw[1])
    theta1 = math.atan2(x_sw[1], x_sw[0])
    elev = math.atan2(-x_sw[2], rho)
    ux[:, :] = 0.0
    u0, u1, u2 = x_sw[0] / dist, x_sw[1] / dist, x_sw[2] / dist
    ux[0, 1], ux[0, 2], ux[1, 0], ux[1, 2], ux[2, 0], ux[2, 1] = -u2, u1, u2, -u0, -u1, u0
    for i in range(3):
        for j in range(3):
            uu[i, j] = x_sw[i] / dist * (x_sw[j] / dist)
    _mm3(ux, ux, m2)
    for g in range(2):
        th4 = theta4[g]
        # Reference plane: theta_3 = 0, theta_1 = atan2(y_sw, x_sw); in frame 1 the
        # wrist is at (rho, -z, 0) and the elbow chain puts it at Rz(theta2) v.
        vx = d_ew * math.sin(th4)
        vy = -d_se - d_ew * math.cos(th4)
        theta2 = _mod(elev - math.atan2(vy, vx) + math.pi, _TWO_PI) - math.pi
        _dh_rot(theta1, ca[0], sa[0], r1)
        _dh_rot(theta2, ca[1], sa[1], r2)
        _mm3(r1, r2, m)
        _dh_rot(0.0, ca[2], sa[2], r1)
        _mm3(m, r1, rs0)
        sh = shoulder[g]
        _mm3(ux, rs0, sh[0])
        _mm3(m2, rs0, sh[1])
        _mm3(uu, rs0, sh[2])
        for i in range(3):
            for j in range(3):
                sh[1, i, j] = -sh[1, i, j]
        _dh_rot(th4, ca[3], sa[3], r2)  # R34; R_w = R34^T R_s^T R_tip
        for k in range(3):
            for i in range(3):
                for j in range(3):
                    m[i, j] = r2[0, i] * sh[k, j, 0] + r2[1, i] * sh[k, j, 1] + r2[2, i] * sh[k, j, 2]
            for i in range(3):
                for j in range(3):
                    wrist[g, k, i, j] = m[i, 0] * t07[0, j] + m[i, 1] * t07[1, j] + m[i, 2] * t07[2, j]
    return status, dist


@_jit
def arm_plane(pose, base_inv, tool_inv, use_base, use_tool, geom, ca, sa, orth_tol, reach_tol):
    """kinematics.arm_plane of poses (n, 4, 4): (x_sw, distance, theta4, shoulder, wrist, status)."""
    n = pose.shape[0]
    x_sw = np.empty((n, 3))
    dist = np.empty(n)
    theta4 = np.empty((n, 2))
    shoulder = np.empty((n, 2, 3, 3, 3))
    wrist = np.empty((n, 2, 3, 3, 3))
    status = np.empty(n, dtype=np.int8)
    work = _plane_work()
    for i in range(n):
        status[i], dist[i] = _plane(pose[i], base_inv, tool_inv, use_base, use_tool, geom, ca, sa,
                                    orth_tol, reach_tol, x_sw[i], theta4[i], shoulder[i], wrist[i], work)
    return x_sw, dist, theta4, shoulder, wrist, status


@_jit
def wrist_distance(pose, base_inv, tool_inv, use_base, use_tool, geom):
    """|x_sw| [m] of poses (n, 4, 4), also where the pose is unreachable."""
    n = pose.shape[0]
    out = np.empty(n)
    t07, tmp, x_sw = np.empty((4, 4)), np.empty((4, 4)), np.empty(3)
    for i in range(n):
        _dh_pose(pose[i], base_inv, tool_inv, use_base, use_tool, t07, tmp)
        out[i] = _wrist(t07, geom[0], geom[3], x_sw)
    return out


@_jit
def _coefficients(shoulder, wrist, out):
    """base_coefficients of one pose: (2, 6, 2, 3) from shoulder/wrist (2, 3, 3, 3)."""
    for g in range(2):
        for j in range(6):
            for e in range(2):
                mat = shoulder[g] if _SRC[j, e] == 0 else wrist[g]
                r, c, sg = _ROW[j, e], _COL[j, e], _SGN[j, e]
                for k in range(3):
                    out[g, j, e, k] = mat[k, r, c] * sg


@_jit
def base_coefficients(shoulder, wrist):
    """kinematics.base_coefficients of (n, 2, 3, 3, 3) arrays: shape (n, 2, 6, 2, 3)."""
    n = shoulder.shape[0]
    out = np.empty((n, 2, 6, 2, 3))
    for i in range(n):
        _coefficients(shoulder[i], wrist[i], out[i])
    return out


@_jit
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


@_jit
def _sort4(r):
    """Sort 4 values in place with a 5-comparator network."""
    a, b, c, d = r[0], r[1], r[2], r[3]
    a, b = min(a, b), max(a, b)
    c, d = min(c, d), max(c, d)
    a, c = min(a, c), max(a, c)
    b, d = min(b, d), max(b, d)
    b, c = min(b, c), max(b, c)
    r[0], r[1], r[2], r[3] = a, b, c, d


@_jit
def _in_limits(theta, start, width, plain, tol):
    """theta within the arc [start, start + width] (plain: the arc lies in [-pi, pi])."""
    if plain:
        return theta >= start - tol and theta <= start + width + tol
    d = _mod(theta - start, _TWO_PI)
    return d <= width + tol or d >= _TWO_PI - tol or width >= _TWO_PI


@_jit
def _sweep_one(coef, theta4, status, js, jw, cos_lim, sin_lim, plain, start4, width4, cos_type, gc_signs,
               midpoint_tol, tangent_tol, singular_rel_tol, roots, bits, singular, theta4_ok,
               order, starts, ends, count, ok):
    """Feasible sets of one pose from its coefficients (2, 6, 2, 3); see feasible.feasible_batch.

    The limits of psi joint j are the arc [js[j], js[j] + jw[j]]; cos_lim and sin_lim
    (6, 2) hold the cosine and sine of its two ends. Writes roots (2, 6, 4), bits
    (2, 2, 6), singular (2, 8), theta4_ok (8), the order (2, 24) of the boundaries of
    each GC4 (flat index j * 4 + k into roots), and per GC the pieces (bits of 25:
    piece p runs from boundary p - 1 to p, with -pi and pi at the ends) that start and
    end an interval, and the number of intervals. ``ok`` (2, 2, 6, 5) is work space.
    """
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
            for e in range(2):
                cl, sl = cos_lim[j, e], sin_lim[j, e]
                if cos_type[j]:
                    ea, eb, ec = a_n, b_n, c_n - cl
                else:
                    ea, eb, ec = a_n * cl - a_d * sl, b_n * cl - b_d * sl, c_n * cl - c_d * sl
                r1, r2 = _roots(ea, eb, -ec, tangent_tol)
                rj[2 * e] = math.pi if math.isnan(r1) or full else r1
                rj[2 * e + 1] = math.pi if math.isnan(r2) or full else r2
            _sort4(rj)
            # Each joint's own pieces: theta at the midpoints, for both signs of its GC entry.
            b_plus, b_minus = 0, 0
            for p in range(5):
                e0 = -math.pi if p == 0 else rj[p - 1]
                e1 = math.pi if p == 4 else rj[p]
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
                ok[g, 0, j, p] = _in_limits(t_plus, lo, width, plain, midpoint_tol)
                ok[g, 1, j, p] = _in_limits(t_minus, lo, width, plain, midpoint_tol)
                b_plus |= int(ok[g, 0, j, p]) << p
                b_minus |= int(ok[g, 1, j, p]) << p
            bits[g, 0, j], bits[g, 1, j] = b_plus, b_minus

        # All boundaries of one GC4 in order (a stable merge of the six sorted runs)...
        heads[:] = 0
        prev = -math.pi
        nz = 0
        for m in range(24):
            best = -1
            for j in range(6):
                if heads[j] < 4 and (best < 0 or roots[g, j, heads[j]] < roots[g, best, heads[best]]):
                    best = j
            value = roots[g, best, heads[best]]
            order[g, m] = best * 4 + heads[best]
            heads[best] += 1
            if value > prev:
                nz |= 1 << m
            prev = value
        if math.pi > prev:
            nz |= 1 << 24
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
            for m in range(24):
                j, k = order[g, m] // 4, order[g, m] % 4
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
        ok4 = status == _OK and _in_limits(theta4[i4], start4, width4, False, 0.0)
        theta4_ok[gc] = ok4
        # Piece p is bit p; a zero-width piece never stands alone but does not split a run either.
        nz = nz_mask[i4]
        raw = sh_mask[i4, i2] & wr_mask[i4, i6] & nz if ok4 else 0
        tot = raw | (~nz & (raw << 1) & (raw >> 1) & _PIECES)
        starts[gc] = tot & ~(tot << 1)
        ends[gc] = tot & ~(tot >> 1)
        n_iv = 0
        for p in range(25):
            n_iv += starts[gc] >> p & 1
        count[gc] = n_iv


@_jit
def feasible_range(pose, base_inv, tool_inv, use_base, use_tool, geom, ca, sa, orth_tol, reach_tol,
                   js, jw, cos_lim, sin_lim, plain, start4, width4, cos_type, gc_signs,
                   midpoint_tol, tangent_tol, singular_rel_tol,
                   status, roots, bits, singular, theta4_ok, order, starts, ends, count,
                   first, stop):
    """The per-pose part of the feasible sets for poses first..stop-1 of (n, 4, 4),
    written into the arrays status (n,), roots (n, 2, 6, 4), bits (n, 2, 2, 6),
    singular (n, 2, 8), theta4_ok (n, 8), order (n, 2, 24), starts, ends and count
    (n, 8). Disjoint ranges may run in parallel threads (the GIL is released)."""
    work = _plane_work()
    x_sw, theta4 = np.empty(3), np.empty(2)
    shoulder, wrist = np.empty((2, 3, 3, 3)), np.empty((2, 3, 3, 3))
    coef = np.empty((2, 6, 2, 3))
    ok = np.empty((2, 2, 6, 5), dtype=np.bool_)
    for i in range(first, stop):
        st, _ = _plane(pose[i], base_inv, tool_inv, use_base, use_tool, geom, ca, sa, orth_tol, reach_tol,
                       x_sw, theta4, shoulder, wrist, work)
        status[i] = st
        _coefficients(shoulder, wrist, coef)
        _sweep_one(coef, theta4, st, js, jw, cos_lim, sin_lim, plain, start4, width4, cos_type, gc_signs,
                   midpoint_tol, tangent_tol, singular_rel_tol, roots[i], bits[i], singular[i], theta4_ok[i],
                   order[i], starts[i], ends[i], count[i], ok)


@_jit
def feasible_arrays(n):
    """Uninitialized outputs of feasible_range for n poses."""
    return (np.empty(n, dtype=np.int8), np.empty((n, 2, 6, 4)), np.empty((n, 2, 2, 6), dtype=np.int64),
            np.empty((n, 2, 8)), np.empty((n, 8), dtype=np.bool_), np.empty((n, 2, 24), dtype=np.int8),
            np.empty((n, 8), dtype=np.int64), np.empty((n, 8), dtype=np.int64),
            np.empty((n, 8), dtype=np.int64))


@_jit
def feasible_intervals(roots, order, starts, ends, count, gc_signs, psi_joints):
    """Intervals (n, 8, K, 2) [rad], NaN-padded, and their binding joints (n, 8, K, 2),
    0-padded, from the outputs of feasible_range; K is the largest count (at least 1).
    An endpoint at -pi or pi has joint 0, any other the 1-based joint of its boundary."""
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
            for p in range(25):
                if starts[i, gc] >> p & 1:
                    if p > 0:
                        o = order[i, i4, p - 1]
                        value = roots[i, i4, o // 4, o % 4]
                        intervals[i, gc, k, 0] = value
                        binding[i, gc, k, 0] = 0 if value == -math.pi else psi_joints[o // 4] + 1
                    else:
                        intervals[i, gc, k, 0] = -math.pi
                if ends[i, gc] >> p & 1:
                    if p < 24:
                        o = order[i, i4, p]
                        value = roots[i, i4, o // 4, o % 4]
                        intervals[i, gc, k, 1] = value
                        binding[i, gc, k, 1] = 0 if value == math.pi else psi_joints[o // 4] + 1
                    else:
                        intervals[i, gc, k, 1] = math.pi
                    k += 1
    return intervals, binding


@_jit
def feasible_sets(pose, base_inv, tool_inv, use_base, use_tool, geom, ca, sa, orth_tol, reach_tol,
                  js, jw, cos_lim, sin_lim, plain, start4, width4, cos_type, gc_signs,
                  midpoint_tol, tangent_tol, singular_rel_tol, psi_joints):
    """feasible_arrays, feasible_range over all poses and feasible_intervals in one call:
    (intervals, count, binding, status, theta4_ok, roots, bits, singular)."""
    n = pose.shape[0]
    status, roots, bits, singular, theta4_ok, order, starts, ends, count = feasible_arrays(n)
    feasible_range(pose, base_inv, tool_inv, use_base, use_tool, geom, ca, sa, orth_tol, reach_tol,
                   js, jw, cos_lim, sin_lim, plain, start4, width4, cos_type, gc_signs,
                   midpoint_tol, tangent_tol, singular_rel_tol,
                   status, roots, bits, singular, theta4_ok, order, starts, ends, count, 0, n)
    intervals, binding = feasible_intervals(roots, order, starts, ends, count, gc_signs, psi_joints)
    return intervals, count, binding, status, theta4_ok, roots, bits, singular
