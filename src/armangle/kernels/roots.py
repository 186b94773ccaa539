"""Compiled helpers of the boundary roots (see :mod:`armangle.kernels`): the closed-form
roots of ``a sin(psi) + b cos(psi) = k``, their sort, and the test of a joint touching a
limit."""

from __future__ import annotations

import math

from .plane import jit
from .singular import RUN_TOL

__all__ = ["joint_roots", "sort8", "touching", "trig_roots"]

_TWO_PI = 2.0 * math.pi


@jit
def trig_roots(a, b, k, tangent_tol, scale=0.0):
    """Both roots of a sin(psi) + b cos(psi) = k in [-pi, pi], NaN where none. Where ``|k|``
    exceeds ``r = hypot(a, b)`` by at most ``tangent_tol (r + scale)`` (round-off: ``scale``
    is the size of the terms whose difference k is) the root is the tangent one."""
    r = math.hypot(a, b)
    if not (r > 0.0 and abs(k) <= r + tangent_tol * (r + scale)):
        return math.nan, math.nan
    ratio = k / r
    ratio = min(max(ratio, -1.0), 1.0)
    phi = math.atan2(a, b)
    delta = math.acos(ratio)
    r1, r2 = phi + delta, phi - delta
    # atan2 and acos put phi +- delta in [-2 pi, 2 pi]: one shift wraps it.
    # A root at pi itself is -pi: pi pads the sorted boundary lists (and is the same point).
    if r1 >= math.pi:
        r1 -= _TWO_PI
    elif r1 < -math.pi:
        r1 += _TWO_PI
    if r2 >= math.pi:
        r2 -= _TWO_PI
    elif r2 < -math.pi:
        r2 += _TWO_PI
    return r1, r2


@jit
def sort8(r):
    """Sort the 8 values of r in place (insertion sort: most are pi padding, in order)."""
    for k in range(1, 8):
        v = r[k]
        m = k - 1
        while m >= 0 and r[m] > v:
            r[m + 1] = r[m]
            m -= 1
        r[m + 1] = v


@jit
def joint_roots(ea, eb, ec, tangent_tol, skip, rj, e, scale):
    """Both roots of ea sin + eb cos + ec = 0 into rj[2e], rj[2e + 1] (pi where none or ``skip``);
    ``scale`` as in :func:`trig_roots`."""
    r1, r2 = trig_roots(ea, eb, -ec, tangent_tol, scale)
    rj[2 * e] = math.pi if math.isnan(r1) or skip else r1
    rj[2 * e + 1] = math.pi if math.isnan(r2) or skip else r2


@jit
def touching(ok_g, roots_g, j, k):
    """Joint j is out of its limits on both sides of its run of boundaries (at most RUN_TOL
    apart) through k and k + 1, for one sign of its GC entry: it touches a limit there.
    ``ok_g`` (2, 6, 9) are the pieces' flags, ``roots_g`` (6, 8) the boundaries."""
    lo, hi = k, k + 1
    while lo > 0 and roots_g[j, lo - 1] >= roots_g[j, lo] - RUN_TOL:
        lo -= 1
    while hi < 7 and roots_g[j, hi + 1] <= roots_g[j, hi] + RUN_TOL and roots_g[j, hi + 1] < math.pi:
        hi += 1
    # At -pi the piece before is the last one (through the wrap; padding pieces repeat it).
    before = 8 if roots_g[j, lo] <= -math.pi + RUN_TOL else lo
    for s in range(2):
        if not ok_g[s, j, before] and not ok_g[s, j, hi + 1]:
            return True
    return False
