"""The compiled online walk of ``armangle.track`` for the nearest-step cost: pose by pose,
the limits narrowed to ``q_prev +- step`` (the same arcs as ``armangle.feasible.limit_args``
and ``armangle.kinematics.joint_args`` build, without margins), the nearest in-limit solution
under them (:func:`armangle.kernels.nearest.nearest_range`), and its step checked on the
computed joints, in one call for the whole path."""

from __future__ import annotations

import math

import numpy as np

from .ik import JointArgs
from .nearest import nearest_range
from .plane import jit
from .singular import midpoint_bounds
from .sweep import MIDPOINT_TOL, LimitArgs

__all__ = ["narrowed_args", "walk_nearest"]

_PSI = np.array([0, 1, 2, 4, 5, 6])


@jit
def narrowed_args(sign, offset, lower, upper, q, step):
    """(ok, LimitArgs, JointArgs) of the limits intersected with ``q +- step``; ok is False
    where some joint's intersection is empty (``JointLimits.around``)."""
    lo = np.maximum(lower, q - step)
    hi = np.minimum(upper, q + step)
    ok = True
    for j in range(7):
        if not lo[j] < hi[j]:
            ok = False
    a = sign * lo + offset
    b = sign * hi + offset
    start = np.minimum(a, b)
    width = hi - lo
    js, jw = start[_PSI], width[_PSI]
    plain = True
    for m in range(6):
        if js[m] < -math.pi or js[m] + jw[m] > math.pi:
            plain = False
    ends = np.empty((6, 2))
    ends[:, 0], ends[:, 1] = js, js + jw
    split_start = np.array([[start[0] + start[2], start[0] - start[2] - width[2]],
                            [start[4] + start[6], start[4] - start[6] - width[6]]])
    split_width = np.array([[width[0] + width[2], width[0] + width[2]],
                            [width[4] + width[6], width[4] + width[6]]])
    lim = LimitArgs(js, jw, np.cos(ends), np.sin(ends), plain, start[3], width[3], np.zeros(6), np.ones(6),
                    0.0, split_start, split_width, midpoint_bounds(js, jw, np.zeros(6), plain, MIDPOINT_TOL))
    identity = True
    for j in range(7):
        if sign[j] != 1.0 or offset[j] != 0.0 or lo[j] < -math.pi or hi[j] > math.pi:
            identity = False
    ja = JointArgs(sign, offset, lo, hi, start, width, identity)
    return ok, lim, ja


@jit
def walk_nearest(pose, q0, step, sign, offset, lower, upper, args, q_out, psi_out, gc_out):
    """Walk poses (n, 4, 4) from q0 (7,) with the nearest solution within ``step`` (7,) each
    step: joints into q_out (n, 7), arm angles into psi_out, GC indices into gc_out. Returns
    how many poses were reached (the walk stops at the first pose with none, or whose nearest
    solution fails the step or limit check on its joints)."""
    q_prev = q0.copy()
    d2 = np.empty(1)
    for k in range(pose.shape[0]):
        ok, lim, ja = narrowed_args(sign, offset, lower, upper, q_prev, step)
        if not ok:
            return k
        seed = np.empty((1, 7))
        seed[0] = q_prev
        seed_dh = sign * seed + offset
        nearest_range(pose[k:k + 1], seed, seed_dh, args, lim, ja, math.inf, q_out[k:k + 1], gc_out[k:k + 1],
                      psi_out[k:k + 1], d2, 0, 1)
        if gc_out[k] < 0:
            return k
        for j in range(7):
            v = q_out[k, j]
            if not (abs(v - q_prev[j]) <= step[j] and lower[j] <= v <= upper[j]):
                return k
        q_prev = q_out[k].copy()
    return pose.shape[0]
