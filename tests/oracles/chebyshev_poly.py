"""Chebyshev polynomials on [-1, 1] for :mod:`armangle.search.chebyshev`: coefficients from values at
the second-kind points, a rigorous lower bound of an interpolant, and the points where it can
have its least value; and the split of intervals into pieces at given points."""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import NDArray

__all__ = ["CandidateRows", "candidate_minima", "candidate_rows", "coefficients", "curvature_matrix",
           "dense_points", "new_points", "piece_bounds", "sample_points", "split_at"]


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


def sample_points(n: int) -> NDArray[np.float64]:
    """The n + 1 second-kind points ``cos(pi j / n)`` of an interpolant of degree n."""
    return np.cos(np.pi * np.arange(n + 1) / n)


def new_points(n: int) -> NDArray[np.float64]:
    """The points of degree n that degree n / 2 lacks: the odd ones, ``cos(pi j / n)``."""
    return np.cos(np.pi * np.arange(1, n, 2) / n)


@functools.cache
def curvature_matrix(n: int) -> NDArray[np.float64]:
    """(n + 1, 4 n + 1): coefficients of degree n times it are the second derivative at the
    points of :func:`dense_points`."""
    d2 = cheb.chebder(np.eye(n + 1), 2)  # (n - 1, n + 1): column k is T_k''
    return np.ascontiguousarray(d2.T @ cheb.chebvander(dense_points(n)[0], n - 2).T)


class CandidateRows(NamedTuple):
    """:func:`candidate_rows` of k interpolants of one degree n, each (k, 4 n + 1) over the
    ascending points ``t``.

    Attributes:
        t: The points, ascending, (4 n + 1,).
        mask: Where a candidate is: both ends and the samples' local minima.
        inner: The local minima (a candidate that is not an end).
        est: The sample less its row's bound slack.
        left: The candidate's basin's left end (the nearest local maximum before it).
        right: Its right end.
        curvature: The second derivative there (zeros for n < 2).
    """

    t: NDArray[np.float64]
    mask: NDArray[np.bool_]
    inner: NDArray[np.bool_]
    est: NDArray[np.float64]
    left: NDArray[np.float64]
    right: NDArray[np.float64]
    curvature: NDArray[np.float64]


def candidate_rows(c: NDArray[np.float64]) -> CandidateRows:
    """Where the interpolants with coefficients c (k, n + 1) can have their least values on
    [-1, 1]: the ends and the local minima of their :func:`piece_bounds` samples (no point of
    a polynomial is below the least of them by more than the bound's slack), all rows at
    once (:class:`CandidateRows`)."""
    k, n = c.shape[0], c.shape[1] - 1
    t, vander, markov = dense_points(n)
    v = (c @ vander)[:, ::-1]
    m = v.shape[1]
    col = np.arange(m)
    inner = np.zeros(v.shape, bool)
    inner[:, 1:-1] = (v[:, 1:-1] < v[:, :-2]) & (v[:, 1:-1] <= v[:, 2:])
    top = np.ones(v.shape, bool)
    top[:, 1:-1] = (v[:, 1:-1] >= v[:, :-2]) & (v[:, 1:-1] > v[:, 2:])
    # The nearest local maximum strictly before each column (the first column at column 0)
    # and the first at or after it (the last column is one).
    before = np.zeros(v.shape, np.int64)
    before[:, 1:] = np.maximum.accumulate(np.where(top, col, 0), axis=1)[:, :-1]
    after = np.minimum.accumulate(np.where(top, col, m - 1)[:, ::-1], axis=1)[:, ::-1]
    mask = inner.copy()
    mask[:, [0, -1]] = True
    ts = t[::-1]
    slack = (np.pi / (4 * n)) ** 2 / 8 * (np.abs(c) @ markov)
    curv = (c @ curvature_matrix(n))[:, ::-1] if n >= 2 else np.zeros((k, m))
    return CandidateRows(ts, mask, inner, v - slack[:, None], np.minimum(ts[before], ts),
                         np.maximum(ts[after], ts), curv)


def candidate_minima(c: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """:func:`candidate_rows` of one interpolant c (n + 1,), its candidates only: t
    (ascending), whether each is interior, its value less the slack, and its basin."""
    r = candidate_rows(c[None, :])
    j = np.flatnonzero(r.mask[0])
    return r.t[j], r.inner[0, j], r.est[0, j], r.left[0, j], r.right[0, j]


def split_at(lo: NDArray[np.float64], hi: NDArray[np.float64], gci: NDArray[np.int64],
             points: list[NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                         NDArray[np.int64]]:
    """The pieces (lo, hi, GC) with every point of ``points[i]`` strictly inside piece i as a
    boundary (psi [rad])."""
    n = lo.size
    if not n:
        return np.zeros(0), np.zeros(0), np.zeros(0, np.int64)
    if len(points) != n:
        raise ValueError("one array of points per piece")
    width = max((p.size for p in points), default=0)
    pts = np.full((n, width), np.nan)
    for i, p in enumerate(points):
        pts[i, :p.size] = p
    inside = (pts > lo[:, None] + 1e-12) & (pts < hi[:, None] - 1e-12)
    inner = np.sort(np.where(inside, pts, np.nan), axis=1)  # NaN last
    count = inside.sum(axis=1)
    edges = np.concatenate([lo[:, None], inner, np.full((n, 1), np.nan)], axis=1)
    edges[np.arange(n), count + 1] = hi
    valid = np.arange(width + 1)[None, :] <= count[:, None]
    return edges[:, :-1][valid], edges[:, 1:][valid], np.repeat(gci, count + 1).astype(np.int64)
