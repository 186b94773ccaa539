"""The standard-DH chain of the SRS core (docs/conventions.md), as one formula.

``T_i = Rz(theta_i) Tz(d_i) Rx(alpha_i)`` with ``d = (d_bs, 0, d_se, 0, d_ew, 0, d_wt)``
and the twists :data:`DH_ALPHA`. :func:`dh_rotation` is the rotation part of one step
written on scalars of any array library: numpy (elementwise over batches) and CasADi
(symbolic) evaluate this one function, so the numeric and the symbolic chains cannot drift
apart; the native core's ``dh_rot`` (cpp/plane.hpp) writes the same products term for term
(held equal bit for bit by tests/test_native_plane.py).
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

__all__ = ["DH_ALPHA", "DH_COS_ALPHA", "DH_SIN_ALPHA", "Expr", "dh_rotation"]

#: A value of the array-generic formulas: a float or a numpy array (at run time also a
#: CasADi SX/MX expression, which the type check sees as untyped: pyproject.toml, mypy).
Expr: TypeAlias = float | NDArray[np.float64]

#: Standard-DH twist angles alpha_i of the SRS core [rad], shape (7,).
DH_ALPHA: NDArray[np.float64] = np.array(
    [-np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0])
#: cos(alpha_i), rounded to the exact 0 and +-1 they are (so that CasADi's graphs drop
#: the terms they multiply and numpy's products carry no 6e-17 residue), shape (7,).
DH_COS_ALPHA: NDArray[np.float64] = np.cos(DH_ALPHA).round()
#: sin(alpha_i), exactly +-1 or 0, shape (7,).
DH_SIN_ALPHA: NDArray[np.float64] = np.sin(DH_ALPHA).round()


def dh_rotation(c: Expr, s: Expr, cos_alpha: Expr, sin_alpha: Expr) -> tuple[tuple[Expr, Expr, Expr], ...]:
    """Rows of ``Rz(theta) Rx(alpha)`` from ``c = cos(theta)``, ``s = sin(theta)`` and the
    twist's cosine and sine: a 3-tuple of 3-tuples of the argument's type (numpy arrays
    broadcast, CasADi expressions, or floats in compiled code)."""
    zero = 0.0 * c
    return (
        (c, -s * cos_alpha, s * sin_alpha),
        (s, c * cos_alpha, -c * sin_alpha),
        (zero, zero + sin_alpha, zero + cos_alpha),
    )
