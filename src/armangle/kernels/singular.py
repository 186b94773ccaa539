r"""Compiled kernels of the algorithmic singular set: where theta_2 (theta_6) is 0 or pi,
theta_1 and theta_3 (theta_5 and theta_7) are not separately defined, only their sum
(at 0) or difference (at pi) (see :mod:`armangle.kernels` and :mod:`armangle.feasible`).

With ``M = Rz(a) Ry(b) Rz(c)`` (the shoulder's ``R_s Rx(alpha_3)^T`` and the wrist's
``R_w``, whose twists make each a ZYZ product):

* :math:`M_{10} - M_{01} = (1 + \cos b) \sin(a + c)`, :math:`M_{00} + M_{11} = (1 + \cos b) \cos(a + c)`,
* :math:`-(M_{10} + M_{01}) = (1 - \cos b) \sin(a - c)`,
  :math:`-(M_{00} - M_{11}) = (1 - \cos b) \cos(a - c)`,
* :math:`(M_{02}, M_{12}) = \sin b\,(\cos a, \sin a)`, the *tilt*, whose length is :math:`|\sin b|`.

Each entry is linear in (sin psi, cos psi, 1), so the sum, the difference and the tilt
have coefficients like the joints'. The tilt's length is known to full absolute
precision everywhere, unlike ``acos`` of the cos-type joint's argument, so it is what
decides whether a side is singular:

* degenerate: the tilt is below :data:`DEGENERATE_TOL` for every psi (elbow stretched
  or folded with the wrist on the joint-1 axis, or the tool axis along a stretched
  forearm): theta_2 is 0 (or pi) at every arm angle, and the side's only constraint is
  that the sum (difference) lies in the sum (difference) of the two joints' arcs;
* singular points: otherwise the cos-type argument ``f = c + r cos(psi - phi)`` is
  largest (theta nearest 0) at ``phi = atan2(a, b)`` and smallest at ``phi + pi``; a
  point whose tilt is below :data:`SINGULAR_TOL` is an algorithmic singular point.
"""

from __future__ import annotations

import math

import numpy as np

from ..configurations import COS_TYPE
from .plane import coefficients_one, inline_jit, jit, plane_one, plane_work, wrap_mod

__all__ = [
    "DEGENERATE_TOL",
    "LIMIT_TOL",
    "RUN_TOL",
    "SINGULAR_TOL",
    "SNAP_TOL",
    "arm_plane",
    "circle_distance",
    "in_arc",
    "in_limits",
    "in_window",
    "lin",
    "isolated_points",
    "midpoint_bounds",
    "midpoint_flags",
    "off_singular",
    "point_ok",
    "singular_one",
    "singular_range",
    "split_coefficients_one",
    "split_coefficients_range",
]

#: Tilt ``|sin theta_2|`` (``|sin theta_6|``) below which a point is singular: the tilt is
#: computed to ~1e-16 absolute; at 1e-12, taking any split of the sum instead of the
#: true theta_1, theta_3 moves the tool by at most pi * 1e-12 times the arm's length.
SINGULAR_TOL = 1e-12
#: A side whose tilt is below this for every arm angle (bounded by the sum of its
#: coefficients' norms) is degenerate.
DEGENERATE_TOL = 2e-12
#: Arm angles within this [rad] of a singular point are that point in IK (a safety net
#: for the window test, which decides: within a side's singular window, where its tilt
#: is at most SINGULAR_TOL, boundary roots of theta_1, theta_3 (theta_5, theta_7) are the
#: singular point, whose equations all vanish there, round-off spreading their roots).
SNAP_TOL = 1e-14

#: Slack [rad] of the limit tests at an isolated member (evaluated exactly there).
LIMIT_TOL = 1e-10
#: Boundaries at most this far apart [rad] are one candidate point for the
#: isolated-member test (a root of a joint crossing its limit at slope k is known to
#: ~1e-16 / k rad).
RUN_TOL = 1e-9

_TWO_PI = 2.0 * math.pi
_COS_TYPE = COS_TYPE.copy()
#: Within this [rad] of 0 or pi a cosine cannot resolve an angle to the midpoint test's slack
#: (1 - cos t ~ t^2 / 2 is below an ulp of 1 for t < 1.5e-8): a bound there takes the angle.
_FLAT = 1e-7


@jit
def circle_distance(a, b):
    """``|a - b|`` on the circle [rad], in [0, pi]."""
    return abs(wrap_mod(a - b + math.pi, _TWO_PI) - math.pi)


@jit
def in_arc(theta, start, width, tol):
    """theta within the arc [start, start + width] [rad] on the circle, to ``tol``."""
    if width >= _TWO_PI:
        return True
    d = wrap_mod(theta - start, _TWO_PI)
    return d <= width + tol or d >= _TWO_PI - tol


@jit
def in_limits(theta, start, width, plain, tol):
    """theta within the arc [start, start + width] (plain: the arc lies in [-pi, pi])."""
    if plain:
        return theta >= start - tol and theta <= start + width + tol
    return in_arc(theta, start, width, tol)


@jit
def off_singular(t, margin, tol):
    """``|t|`` at least ``margin`` from 0 and from pi (no margin: always)."""
    if margin <= 0.0:
        return True
    a = abs(t)
    return a >= margin - tol and a <= math.pi - margin + tol


@jit
def midpoint_bounds(start, width, margin, plain, tol):
    """What the sweep's midpoint test (:func:`midpoint_flags`) compares with, per psi joint
    (6, 4), from the joints' arcs (start, width (6,)), margins (6,), whether the arcs are
    plain and the test's slack ``tol`` [rad]. A tan-type joint (no margin): its arc widened
    by ``tol`` at both ends, as (cos, sin) of its start and of its end. A cos-type joint,
    theta = +-acos(v): the ranges of v in which +theta (first two) and -theta (last two)
    pass the limit and margin tests, (2, -2) where none; NaN where the arcs are not plain or a
    bound lies within 1e-7 of 0 or pi (the test takes the angle)."""
    out = np.empty((6, 4))
    for j in range(6):
        if not _COS_TYPE[j]:
            lo, hi = start[j] - tol, start[j] + width[j] + tol
            out[j, 0], out[j, 1] = math.cos(lo), math.sin(lo)
            out[j, 2], out[j, 3] = math.cos(hi), math.sin(hi)
            continue
        if not plain:
            out[j, :] = math.nan
            continue
        for s in range(2):
            sign = 1.0 if s == 0 else -1.0
            # sign * t in [start - tol, start + width + tol] for t in [0, pi]
            e0, e1 = sign * (start[j] - tol), sign * (start[j] + width[j] + tol)
            a, b = max(0.0, min(e0, e1)), min(math.pi, max(e0, e1))
            if margin[j] > 0.0:
                a, b = max(a, margin[j] - tol), min(b, math.pi - margin[j] + tol)
            if 0.0 < a < _FLAT or math.pi - _FLAT < b < math.pi:
                out[j, :] = math.nan  # cos is too flat there to tell the angle: take it
                break
            out[j, 2 * s], out[j, 2 * s + 1] = (math.cos(b), math.cos(a)) if a <= b else (2.0, -2.0)
    return out


@inline_jit
def midpoint_flags(bounds, cos_type, v_n, v_d, width, tol):
    """Whether +theta and -theta of a psi joint (the raw angle's two branches: for a
    tan-type joint theta = atan2(v_n, v_d) and theta -+ pi) pass its limit (and margin)
    tests, from its :func:`midpoint_bounds` row, without the angle: a cos-type joint by
    v_n against its ranges, a tan-type joint by the signs of the cross products of
    (v_d, v_n) with its arc's ends (an arc of at most pi holds the directions on the inner
    side of both ends, a wider arc those on the inner side of either)."""
    if cos_type:
        v = min(max(v_n, -1.0), 1.0)
        return bounds[0] <= v <= bounds[1], bounds[2] <= v <= bounds[3]
    w = width + 2.0 * tol
    if w >= _TWO_PI:
        return True, True
    cs = bounds[0] * v_n - bounds[1] * v_d
    ce = v_d * bounds[3] - v_n * bounds[2]
    if w <= math.pi:
        return cs >= 0.0 and ce >= 0.0, cs <= 0.0 and ce <= 0.0
    return cs >= 0.0 or ce >= 0.0, cs <= 0.0 or ce <= 0.0


@jit
def split_coefficients_one(shoulder, wrist, out):
    """:func:`split_coefficients_range` for both GC4."""
    split_coefficients_range(shoulder, wrist, out, 0, 2)


@jit
def split_coefficients_range(shoulder, wrist, out, g_lo, g_hi):
    """Coefficients (2, 6, 2, 3) of the sum, difference and tilt per GC4 from the shoulder
    and wrist matrices (2, 3, 3, 3): rows shoulder sum, difference, tilt, then the same of
    the wrist; (numerator, denominator) or (x, y); (a, b, c)."""
    for g in range(g_lo, g_hi):
        for k in range(3):
            s, w = shoulder[g, k], wrist[g, k]
            # The shoulder's M = R_s Rx(pi/2) has columns (R_s[:, 0], R_s[:, 2], -R_s[:, 1]).
            m00, m01, m02, m10, m11, m12 = s[0, 0], s[0, 2], -s[0, 1], s[1, 0], s[1, 2], -s[1, 1]
            out[g, 0, 0, k], out[g, 0, 1, k] = m10 - m01, m00 + m11
            out[g, 1, 0, k], out[g, 1, 1, k] = -(m10 + m01), -(m00 - m11)
            out[g, 2, 0, k], out[g, 2, 1, k] = m02, m12
            m00, m01, m02, m10, m11, m12 = w[0, 0], w[0, 1], w[0, 2], w[1, 0], w[1, 1], w[1, 2]
            out[g, 3, 0, k], out[g, 3, 1, k] = m10 - m01, m00 + m11
            out[g, 4, 0, k], out[g, 4, 1, k] = -(m10 + m01), -(m00 - m11)
            out[g, 5, 0, k], out[g, 5, 1, k] = m02, m12


@jit
def lin(c, s, co):
    """``c[0] s + c[1] co + c[2]``: coefficients (3,) at s = sin(psi), co = cos(psi)."""
    return c[0] * s + c[1] * co + c[2]


@jit
def in_window(tilt, psi):
    """Whether psi lies in a singular window: the side's tilt (its coefficients (2, 3))
    is at most SINGULAR_TOL there."""
    s, c = math.sin(psi), math.cos(psi)
    return math.hypot(lin(tilt[0], s, c), lin(tilt[1], s, c)) <= SINGULAR_TOL


@jit
def singular_one(coef, split, singular, degenerate):
    """:func:`singular_range` for both GC4."""
    singular_range(coef, split, singular, degenerate, 0, 2)


@jit
def singular_range(coef, split, singular, degenerate, g_lo, g_hi):
    """Classify both sides of both GC4 of one pose from its joint coefficients
    (2, 6, 2, 3) and split coefficients (2, 6, 2, 3): ``singular`` (2, 4) gets the
    singular points [rad] (shoulder at 0, shoulder at pi, wrist at 0, wrist at pi;
    NaN where none), ``degenerate`` (2, 2) 0 for a regular side, 1 where theta is 0 at
    every arm angle, 2 where it is pi."""
    for g in range(g_lo, g_hi):
        for side in range(2):
            tilt = split[g, 3 * side + 2]
            bound = (math.hypot(tilt[0, 2], tilt[1, 2]) + math.hypot(tilt[0, 0], tilt[0, 1])
                     + math.hypot(tilt[1, 0], tilt[1, 1]))
            f = coef[g, 1 + 3 * side, 0]  # the cos-type joint's argument
            singular[g, 2 * side] = math.nan
            singular[g, 2 * side + 1] = math.nan
            if bound <= DEGENERATE_TOL:
                degenerate[g, side] = 1 if f[2] >= 0.0 else 2
                continue
            degenerate[g, side] = 0
            phi = math.atan2(f[0], f[1])
            for t in range(2):
                p = phi if t == 0 else phi + math.pi
                if p > math.pi:
                    p -= _TWO_PI
                s, c = math.sin(p), math.cos(p)
                right_side = lin(f, s, c) > 0.0 if t == 0 else lin(f, s, c) < 0.0
                if right_side and math.hypot(lin(tilt[0], s, c), lin(tilt[1], s, c)) <= SINGULAR_TOL:
                    if math.pi - abs(p) <= 1e-9 and in_window(tilt, -math.pi):
                        p = -math.pi
                    singular[g, 2 * side + t] = p
        # One point where the shoulder and the wrist are singular together: a shoulder
        # point within the wrist's singular window is the wrist's point too.
        for t in range(2):
            ps = singular[g, t]
            if math.isnan(ps):
                continue
            for u in range(2):
                if not math.isnan(singular[g, 2 + u]) and in_window(split[g, 5], ps):
                    singular[g, 2 + u] = ps


@jit
def point_ok(coef, split, singular, degenerate, g2, g6, psi, lim, tol):
    """Whether the GC with signs g2, g6 of one GC4 (its ``coef`` (6, 2, 3), ``split``
    (6, 2, 3), ``singular`` (4,), ``degenerate`` (2,)) has joints within the limits
    ``lim`` (:class:`~armangle.kernels.sweep.LimitArgs`, theta_4 aside) at psi: on a
    singular or degenerate side some split of the sum (difference) must lie within both
    joints' arcs, i.e. the sum within the arcs' sum; elsewhere each joint is evaluated."""
    s, c = math.sin(psi), math.cos(psi)
    for side in range(2):
        sign = g2 if side == 0 else g6
        kind = int(degenerate[side])
        j0 = 3 * side
        if kind == 0 and in_window(split[3 * side + 2], psi):
            kind = 1 if lin(coef[j0 + 1, 0], s, c) > 0.0 else 2
        if kind > 0:
            value = 0.0 if kind == 1 else math.pi
            if not (in_arc(sign * value, lim.start[j0 + 1], lim.width[j0 + 1], tol)
                    and off_singular(value, lim.margin[j0 + 1], tol)):
                return False
            row = split[3 * side + kind - 1]
            total = math.atan2(lin(row[0], s, c), lin(row[1], s, c))
            if not in_arc(total, lim.split_start[side, kind - 1], lim.split_width[side, kind - 1], tol):
                return False
            continue
        for j in range(j0, j0 + 3):
            v_n = lin(coef[j, 0], s, c)
            if j == j0 + 1:
                t_j = sign * math.acos(min(max(v_n, -1.0), 1.0))
                if not off_singular(t_j, lim.margin[j], tol):
                    return False
            else:
                v_d = lin(coef[j, 1], s, c)
                t_j = math.atan2(sign * v_n, sign * v_d)
            if not in_arc(t_j, lim.start[j], lim.width[j], tol):
                return False
    return True


@jit
def isolated_points(coef, split, sing, deg, g2, g6, roots, order, tot, lim, psi_joints, points, joints):
    """Isolated members of one GC of one GC4, into ``points`` (4,) [rad] and the 1-based
    joints of their boundaries ``joints`` (4, 2); returns how many. A candidate is a run
    of boundaries at most RUN_TOL apart (a singular point; the limits of two joints met at
    one arm angle, where one joint leaves its range as another enters, their roots apart by
    the round-off of a slow crossing; a joint touching its limit) that no interval of
    ``tot`` reaches (the sweep calls this only where such a run exists); it is
    a member where every joint is within the limits (:func:`point_ok`, tried at the run's
    middle, then at each of its boundaries; at a singular point, some split)."""
    found = 0
    m0 = 0
    while m0 < 47 and found < 4:
        o = order[m0]
        v0 = roots[o // 8, o % 8]
        if v0 >= math.pi:
            break  # the padding at pi
        m1 = m0
        while m1 < 47:
            o = order[m1 + 1]
            v = roots[o // 8, o % 8]
            if v >= math.pi or v - roots[order[m1] // 8, order[m1] % 8] > RUN_TOL:
                break
            m1 += 1
        if m1 > m0:
            v1 = roots[order[m1] // 8, order[m1] % 8]
            left = m0 if v0 > -math.pi else 48  # the piece that ends at the run (through the wrap)
            reached = (tot >> left) & 1
            for p in range(m0 + 1, m1 + 2):
                reached |= (tot >> p) & 1
            if not reached:
                for k in range(m0 - 1, m1 + 1):
                    psi = 0.5 * (v0 + v1) if k < m0 else roots[order[k] // 8, order[k] % 8]
                    if point_ok(coef, split, sing, deg, g2, g6, psi, lim, LIMIT_TOL):
                        points[found] = psi
                        joints[found, 0] = psi_joints[order[m0] // 8] + 1
                        joints[found, 1] = psi_joints[order[m1] // 8] + 1
                        found += 1
                        break
        m0 = m1 + 1
    return found


@jit
def arm_plane(pose, args):
    """The arm plane of poses (n, 4, 4): (x_sw, distance, theta4, shoulder, wrist,
    coefficients, split coefficients, singular points, degenerate sides, status); see
    armangle.arm_plane.arm_plane."""
    n = pose.shape[0]
    x_sw = np.empty((n, 3))
    dist = np.empty(n)
    theta4 = np.empty((n, 2))
    shoulder = np.empty((n, 2, 3, 3, 3))
    wrist = np.empty((n, 2, 3, 3, 3))
    coef = np.empty((n, 2, 6, 2, 3))
    split = np.empty((n, 2, 6, 2, 3))
    singular = np.empty((n, 2, 4))
    degenerate = np.empty((n, 2, 2), dtype=np.int8)
    status = np.empty(n, dtype=np.int8)
    work = plane_work()
    for i in range(n):
        status[i], dist[i] = plane_one(pose[i], args, x_sw[i], theta4[i], shoulder[i], wrist[i], work)
        coefficients_one(shoulder[i], wrist[i], coef[i])
        split_coefficients_one(shoulder[i], wrist[i], split[i])
        singular_one(coef[i], split[i], singular[i], degenerate[i])
    return x_sw, dist, theta4, shoulder, wrist, coef, split, singular, degenerate, status
