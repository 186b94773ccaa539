"""Compiled helpers of the boundary roots (see :mod:`armangle.kernels`): the closed-form
roots of ``a sin(psi) + b cos(psi) = k``, their sort, and the test of a joint touching a
limit."""

from __future__ import annotations

import math

from .plane import inline_jit, jit
from .singular import RUN_TOL

__all__ = ["joint_roots", "merge_order", "polar_roots", "sort8", "touching", "trig_roots"]

_TWO_PI = 2.0 * math.pi


@jit
def trig_roots(a, b, k, tangent_tol, scale=0.0):
    """Both roots of a sin(psi) + b cos(psi) = k in [-pi, pi], NaN where none. Where ``|k|``
    exceeds ``r = hypot(a, b)`` by at most ``tangent_tol (r + scale)`` (round-off: ``scale``
    is the size of the terms whose difference k is) the root is the tangent one."""
    return polar_roots(math.hypot(a, b), math.atan2(a, b), k, tangent_tol, scale)


@jit
def polar_roots(r, phi, k, tangent_tol, scale=0.0):
    """:func:`trig_roots` with ``r = hypot(a, b)`` and ``phi = atan2(a, b)`` given: equations
    that share (a, b) share them."""
    if not (r > 0.0 and abs(k) <= r + tangent_tol * (r + scale)):
        return math.nan, math.nan
    ratio = k / r
    ratio = min(max(ratio, -1.0), 1.0)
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


@inline_jit
def sort8(r):
    """Sort the 8 values of r in place (insertion sort: most are pi padding, in order)."""
    for k in range(1, 8):
        v = r[k]
        m = k - 1
        while m >= 0 and r[m] > v:
            r[m + 1] = r[m]
            m -= 1
        r[m + 1] = v


@inline_jit
def joint_roots(ea, eb, ec, tangent_tol, skip, scale, r=-1.0, phi=0.0):
    """Both roots of ea sin + eb cos + ec = 0 (pi where none or ``skip``, which computes
    nothing); ``scale`` as in :func:`trig_roots`; ``r`` and ``phi``: hypot(ea, eb) and
    atan2(ea, eb) where the caller has them (r negative: computed here). Returned, not
    written into the caller's array: an array argument costs the caller two atomic
    reference counts per call."""
    if skip:
        return math.pi, math.pi
    if r < 0.0:
        r, phi = math.hypot(ea, eb), math.atan2(ea, eb)
    r1, r2 = polar_roots(r, phi, -ec, tangent_tol, scale)
    return (math.pi if math.isnan(r1) else r1), (math.pi if math.isnan(r2) else r2)


@inline_jit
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


@jit
def merge_order(roots_g, heads, order_g):
    """The 48 boundaries of one GC4 (6, 8), each joint's sorted, in increasing order: a
    stable merge (ties in joint order) into ``order_g`` (48,) as flat indices j * 8 + k;
    ``heads`` (6,) is work space. Returns the bits of the non-zero-width pieces (piece p
    runs from boundary p - 1 to p, -pi and pi at the ends) and how many boundaries come
    before the padding at pi."""
    heads[:] = 0
    prev = -math.pi
    nz = 0
    m = 0
    n_real = 48
    while m < 48:
        best = -1
        for j in range(6):
            if heads[j] < 8 and (best < 0 or roots_g[j, heads[j]] < roots_g[best, heads[best]]):
                best = j
        value = roots_g[best, heads[best]]
        if value == math.pi:  # only the padding at pi is left: its order among itself is free
            n_real = m
            for j in range(6):
                while heads[j] < 8:
                    order_g[m] = j * 8 + heads[j]
                    heads[j] += 1
                    if math.pi > prev:
                        nz |= 1 << m
                    prev = math.pi
                    m += 1
            break
        order_g[m] = best * 8 + heads[best]
        heads[best] += 1
        if value > prev:
            nz |= 1 << m
        prev = value
        m += 1
    if math.pi > prev:
        nz |= 1 << 48
    return nz, n_real
