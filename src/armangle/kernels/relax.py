"""Compiled relaxation of one step of the path planner's dynamic programme
(``armangle.paths``): for costs whose step part is the joint distance (or zero) and whose
node part is given per target, the least cost of each target over the sources within the
step bound, without materializing the pairs."""

from __future__ import annotations

import math

import numpy as np

from .plane import jit

__all__ = ["relax"]


@jit
def relax(q_from, c_from, order, keys, key, q_to, node_to, step, length_weight, best, back):
    """best[j] = min over sources i with ``|q_to[j] - q_from[i]| <= step`` (every joint) of
    ``c_from[i] + length_weight * |q_to[j] - q_from[i]| + node_to[j]``; back[j] the source (-1: none).
    ``order`` sorts the sources by joint ``key``, ``keys`` are those sorted values."""
    n_to = q_to.shape[0]
    for j in range(n_to):
        lo = np.searchsorted(keys, q_to[j, key] - step[key], side="left")
        hi = np.searchsorted(keys, q_to[j, key] + step[key], side="right")
        bj, ij = math.inf, -1
        for t in range(lo, hi):
            i = order[t]
            ci = c_from[i]
            if not ci < bj:  # inf sources and no-better ones (costs only grow)
                continue
            ok = True
            d2 = 0.0
            for m in range(7):
                d = q_to[j, m] - q_from[i, m]
                if abs(d) > step[m]:
                    ok = False
                    break
                d2 += d * d
            if ok:
                c = ci + length_weight * math.sqrt(d2) if length_weight != 0.0 else ci
                if c < bj:
                    bj, ij = c, i
        best[j] = bj + node_to[j] if ij >= 0 else math.inf
        back[j] = ij
