"""Compiled joint rates in the arm angle: the largest ``|d theta_i / d psi|`` over the psi
joints of one pose's arm plane at many arm angles (the local resolution of the Chebyshev
search, :mod:`armangle.solver`)."""

from __future__ import annotations

import math

from ..configurations import COS_TYPE
from .plane import jit

__all__ = ["joint_rates"]

_COS_TYPE = COS_TYPE.copy()  # a global array: numba freezes it into the kernel


@jit
def joint_rates(coef, psi, pose, gc4, out):
    """out[k] = max over the psi joints of ``|d theta / d psi|`` at psi[k] for the pose
    pose[k] and elbow gc4[k] of the plane coefficients ``coef`` (poses, 2, 6, 2, 3); tan
    type ``|u' v - u v'| / (u^2 + v^2)``, cos type ``|w'| / sqrt(1 - w^2)``; nan where one
    is 0 / 0 (an exact singular point)."""
    for k in range(psi.size):
        s, c = math.sin(psi[k]), math.cos(psi[k])
        g, p = gc4[k], pose[k]
        best = 0.0
        for j in range(6):
            u = coef[p, g, j, 0, 0] * s + coef[p, g, j, 0, 1] * c + coef[p, g, j, 0, 2]
            du = coef[p, g, j, 0, 0] * c - coef[p, g, j, 0, 1] * s
            if _COS_TYPE[j]:
                den = math.sqrt(max(1.0 - u * u, 0.0))
                num = abs(du)
            else:
                v = coef[p, g, j, 1, 0] * s + coef[p, g, j, 1, 1] * c + coef[p, g, j, 1, 2]
                dv = coef[p, g, j, 1, 0] * c - coef[p, g, j, 1, 1] * s
                num = abs(du * v - u * dv)
                den = u * u + v * v
            if den == 0.0:
                if num == 0.0:
                    best = math.nan
                    break
                best = math.inf
            elif num / den > best:
                best = num / den
        out[k] = best
