r"""Bounds of the joints' rates in the arm angle over an arc, from the arm plane's coefficients.

Every psi joint is ``atan2(N, D)`` (tan type) or ``g acos(w)`` (cos type), where N, D and
w are sinusoids :math:`a \sin\psi + b \cos\psi + c` (:mod:`armangle.arm.plane`). Over an
arc [lo, hi] a sinusoid's range is exact in closed form: its values at the ends, and
:math:`c \pm \sqrt{a^2 + b^2}` where the arc holds a stationary point. Then

* tan type: :math:`|\dot\theta| = |N' D - N D'| / (N^2 + D^2) \le
  (\max|N'| \max|D| + \max|N| \max|D'|) / (\min N^2 + \min D^2)`,
* cos type: :math:`|\dot\theta| = |w'| / \sqrt{1 - w^2} \le \max|w'| / \sqrt{1 - \max w^2}`,

with ``min X^2`` zero where X's range holds 0 and the bound infinite where a denominator's
bound is zero (near an algorithmic singular point, where the joint does turn fast). The
bounds tighten as the arc shrinks. The signs of GC2 and GC6 change no magnitude.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armangle.arm.intervals import TWO_PI
from armangle.arm.plane import ArmPlane

__all__ = ["RATE_SLACK", "joint_rate_bounds", "sinusoid_range"]

_F = NDArray[np.float64]
#: Relative widening of each sinusoid's range for round-off (the coefficients are exact to
#: a few ulps; 1e-12 of their size is far above that).
RATE_SLACK = 1e-12


def sinusoid_range(a: _F, b: _F, c: _F, lo: _F, hi: _F) -> tuple[_F, _F]:
    """(min, max) of ``a sin + b cos + c`` over the arcs [lo, hi] (hi - lo <= 2 pi), widened by
    :data:`RATE_SLACK` of the coefficients' size."""
    amp = np.hypot(a, b)
    top = np.arctan2(a, b)  # a sin + b cos = amp cos(psi - top)
    f_lo = a * np.sin(lo) + b * np.cos(lo) + c
    f_hi = a * np.sin(hi) + b * np.cos(hi) + c
    width = hi - lo
    has_max = np.mod(top - lo, TWO_PI) <= width
    has_min = np.mod(top + np.pi - lo, TWO_PI) <= width
    fmin = np.where(has_min, c - amp, np.minimum(f_lo, f_hi))
    fmax = np.where(has_max, c + amp, np.maximum(f_lo, f_hi))
    slack = RATE_SLACK * (amp + np.abs(c))
    return fmin - slack, fmax + slack


def _absmax(r: tuple[_F, _F]) -> _F:
    return np.maximum(np.abs(r[0]), np.abs(r[1]))


def _minsq(r: tuple[_F, _F]) -> _F:
    return np.where((r[0] <= 0.0) & (r[1] >= 0.0), 0.0, np.minimum(r[0] ** 2, r[1] ** 2))


def joint_rate_bounds(plane: ArmPlane, gc4: NDArray[np.int64], lo: _F, hi: _F) -> _F:
    """Upper bounds of ``|d theta_i / d psi|`` of the six psi joints over arcs [lo, hi].

    Args:
        plane: The arm plane of one pose.
        gc4: Elbow index (0: GC4 = +1, 1: -1) per arc, shape (n,).
        lo: The arcs' starts [rad], shape (n,).
        hi: Their ends [rad], shape (n,).

    Returns:
        Shape (n, 6): joints 1, 2, 3, 5, 6, 7 (inf where no finite bound holds).
    """
    coef = np.asarray(plane.coefficients).reshape(2, 6, 2, 3)[gc4]  # (n, 6, 2, 3)
    a, b, c = coef[..., 0], coef[..., 1], coef[..., 2]  # (n, 6, 2)
    lo2, hi2 = lo[:, None, None], hi[:, None, None]
    val = sinusoid_range(a, b, c, lo2, hi2)
    der = sinusoid_range(-b, a, np.zeros_like(c), lo2, hi2)  # d/dpsi: a cos - b sin
    num_abs, den_abs = _absmax((val[0][..., 0], val[1][..., 0])), _absmax((val[0][..., 1], val[1][..., 1]))
    dnum, dden = _absmax((der[0][..., 0], der[1][..., 0])), _absmax((der[0][..., 1], der[1][..., 1]))
    floor = _minsq((val[0][..., 0], val[1][..., 0])) + _minsq((val[0][..., 1], val[1][..., 1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        tan = np.where(floor > 0.0, (dnum * den_abs + num_abs * dden) / floor, np.inf)
        top = np.minimum(num_abs ** 2, 1.0)
        cos = np.where(top < 1.0, dnum / np.sqrt(1.0 - top), np.inf)
    out = tan.copy()
    out[:, [1, 4]] = cos[:, [1, 4]]
    return out
