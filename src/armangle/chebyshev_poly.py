"""Chebyshev polynomials on [-1, 1] for :mod:`armangle.chebyshev`: coefficients from values at
the second-kind points, a rigorous lower bound of an interpolant, and the points where it can
have its least value."""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import NDArray

__all__ = ["candidate_minima", "coefficients", "dense_points", "piece_bounds"]


def coefficients(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Chebyshev coefficients (..., n + 1) of the interpolant through values (..., n + 1) at
    the second-kind points ``cos(pi j / n)``, j = 0..n (a discrete cosine transform)."""
    n = values.shape[-1] - 1
    ext = np.concatenate([values, values[..., -2:0:-1]], axis=-1)
    c = np.fft.rfft(ext, axis=-1).real / n
    c[..., 0] /= 2
    c[..., n] /= 2
    return np.asarray(c)


def piece_bounds(c: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                  NDArray[np.float64]]:
    """Lower bounds of the interpolants with coefficients ``c`` (pieces, n + 1) on [-1, 1],
    their least sampled values and where those lie (t in [-1, 1]).

    The interpolant is sampled at the ``4 n + 1`` points ``cos(pi j / 4 n)``, at most
    ``h = pi / 4 n`` apart; between two samples it lies above their chord minus
    ``h^2 / 8 max|p''|``, and ``max|T_k''| = k^2 (k^2 - 1) / 3`` on [-1, 1] bounds
    ``max|p''|`` by the coefficients. The bound is rigorous for the polynomial.
    """
    n = c.shape[1] - 1
    t, vander, markov = dense_points(n)
    vals = c @ vander
    j = np.argmin(vals, axis=1)
    least = vals[np.arange(c.shape[0]), j]
    return least - (np.pi / (4 * n)) ** 2 / 8 * (np.abs(c) @ markov), least, t[j]


@functools.cache
def dense_points(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The 4 n + 1 points of :func:`piece_bounds`, the transposed Vandermonde matrix of
    degree n there, and the bounds ``k^2 (k^2 - 1) / 3`` of ``|T_k''|``."""
    t = np.cos(np.pi * np.arange(4 * n + 1) / (4 * n))
    k = np.arange(n + 1, dtype=float)
    return t, np.ascontiguousarray(cheb.chebvander(t, n).T), k**2 * (k**2 - 1) / 3


def candidate_minima(c: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Where the interpolant with coefficients c can have its least value on [-1, 1]: the
    ends and the local minima of its :func:`piece_bounds` samples (no point of the polynomial
    is below the least of them by more than the bound's slack). Returns t (ascending), whether
    each is interior, its value less the slack, and its basin (the neighbouring local maxima)."""
    n = c.size - 1
    t, vander, markov = dense_points(n)
    v = (c @ vander)[::-1]
    t = t[::-1]
    inner = np.zeros(v.size, bool)
    inner[1:-1] = (v[1:-1] < v[:-2]) & (v[1:-1] <= v[2:])
    top = np.ones(v.size, bool)
    top[1:-1] = (v[1:-1] >= v[:-2]) & (v[1:-1] > v[2:])
    peak = np.flatnonzero(top)
    idx = np.flatnonzero(inner | (np.arange(v.size) % (v.size - 1) == 0))
    k = np.searchsorted(peak, idx)
    left, right = t[peak[np.maximum(k - 1, 0)]], t[peak[np.minimum(k, peak.size - 1)]]
    slack = (np.pi / (4 * n)) ** 2 / 8 * (np.abs(c) @ markov)
    return t[idx], inner[idx], v[idx] - slack, np.minimum(left, t[idx]), np.maximum(right, t[idx])
