r"""A 1-D global minimization over unions of intervals that carries its own evidence:
adaptive Chebyshev interpolation of the objective on every piece, and every critical point
of the interpolant from its derivative's colleague-matrix eigenvalues.

On a feasible interval that contains no singular point the arm-angle objectives are analytic
in psi, so their Chebyshev coefficients decay geometrically. :func:`chebyshev_minimize`

1. splits every interval at the algorithmic singular points inside it (where theta_1 and
   theta_3 jump by pi within one GC, so the objective is not smooth there), and into pieces
   short enough that the first samples are no farther apart than ``resolution``: the one
   a-priori assumption, that no feature of the objective is narrower than that;
2. samples each piece at ``n + 1`` Chebyshev points of the second kind (``n`` = 16, 32, ...,
   :data:`MAX_DEGREE`; the points nest, so doubling ``n`` evaluates only the new ones), all
   pieces in one batched call per round, and takes the coefficients by a discrete cosine
   transform;
3. accepts a piece when its last three coefficients are all below ``tol`` times the largest
   objective value met (the plateau test of adaptive Chebyshev methods); a piece that does not
   decay by :data:`MAX_DEGREE` is halved, up to :data:`MAX_DEPTH` times (then it is kept with
   its larger tail reported);
4. takes every real root of the interpolant's derivative in the piece (the eigenvalues of the
   derivative's colleague matrix, ``numpy.polynomial.chebyshev.chebroots``) and the piece's
   ends as candidates, evaluates the objective itself at every candidate whose interpolated
   value is within twice the error estimate of the best, and polishes the interior ones by a
   batched golden-section search on the objective itself within one Chebyshev spacing.

The error estimate of a piece is the sum of the magnitudes of its last three coefficients: for
a geometric decay ``rho^-k`` the neglected tail is at most that sum times ``1 / (1 - 1/rho)``,
and the accepted tails are at most ``tol`` relative. The result reports the largest estimate
and the largest degree used. Any minimum of the objective, however narrow, is a root of the
interpolant's derivative once the interpolant resolves it, which the coefficient test checks.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import NDArray

from .exceptions import InvalidArgumentError

__all__ = ["MAX_DEGREE", "MAX_DEPTH", "RESOLUTION", "START_DEGREE", "TOL", "ChebyshevResult",
           "chebyshev_minimize", "coefficients", "piece_bounds", "split_at"]

Piece = tuple[float, float, int, NDArray[np.float64]]

#: First degree per piece.
START_DEGREE = 16
#: Largest degree before a piece is halved.
MAX_DEGREE = 256
#: Most halvings of one interval.
MAX_DEPTH = 14
#: Default tolerance of the trailing coefficients, relative to the largest objective value.
TOL = 1e-13
#: Default largest spacing of the first samples [rad]: a feature of the objective narrower
#: than this can fall between them and be missed (the evidence of the coefficients is about
#: the samples taken); wider ones are resolved.
RESOLUTION = np.radians(1.0)
#: Golden-section steps of the polish: the bracket (one Chebyshev spacing) shrinks by
#: 0.618^40 ~ 4e-9 of itself.
POLISH_STEPS = 40
_INV_PHI = (np.sqrt(5.0) - 1.0) / 2.0
_ENDS = np.array([-1.0, 1.0])

Objective = Callable[[NDArray[np.float64], NDArray[np.int64]], NDArray[np.float64]]


class ChebyshevResult(NamedTuple):
    """Result of :func:`chebyshev_minimize`.

    Attributes:
        arm_angle: The best psi [rad].
        gc_index: Its GC (index into ``GCS``).
        value: The objective there.
        piece: The piece (lo, hi) [rad] it lies in.
        degree: Largest degree used over the pieces.
        error: Largest error estimate over the pieces (objective units).
        pieces: Number of pieces after splitting and halving.
        evaluations: Objective evaluations.
        unresolved: Pieces kept at MAX_DEPTH without meeting the tolerance.
        candidates: (psi, GC index, value) of every candidate evaluated on the objective itself.
        excluded: Pieces dropped by their bounds (their least possible value is above a value
            the samples guarantee).
        model_deviation: With a model: the largest measured ``(|fun - p| - error) / |fun|``
            at the candidates (p the model's interpolant; at most ``model_rtol`` when the
            model keeps its bound), else 0.
    """

    arm_angle: float
    gc_index: int
    value: float
    piece: tuple[float, float]
    degree: int
    error: float
    pieces: int
    evaluations: int
    unresolved: int
    candidates: tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]
    excluded: int = 0
    model_deviation: float = 0.0


def coefficients(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Chebyshev coefficients (..., n + 1) of the interpolant through values (..., n + 1) at
    the second-kind points ``cos(pi j / n)``, j = 0..n (a discrete cosine transform)."""
    n = values.shape[-1] - 1
    ext = np.concatenate([values, values[..., -2:0:-1]], axis=-1)
    c = np.fft.rfft(ext, axis=-1).real / n
    c[..., 0] /= 2
    c[..., n] /= 2
    return np.asarray(c)


def split_at(lo: NDArray[np.float64], hi: NDArray[np.float64], gci: NDArray[np.int64],
             points: list[NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                         NDArray[np.int64]]:
    """The pieces (lo, hi, GC) with every point of ``points[i]`` strictly inside piece i as a
    boundary (psi [rad])."""
    out_lo, out_hi, out_g = [], [], []
    for a, b, g, cut in zip(lo, hi, gci, points, strict=True):
        inner = np.sort(cut[(cut > a + 1e-12) & (cut < b - 1e-12)])
        edges = np.concatenate(([a], inner, [b]))
        out_lo.append(edges[:-1])
        out_hi.append(edges[1:])
        out_g.append(np.full(edges.size - 1, g))
    if not out_lo:
        return np.zeros(0), np.zeros(0), np.zeros(0, np.int64)
    return np.concatenate(out_lo), np.concatenate(out_hi), np.concatenate(out_g).astype(np.int64)


class _Counted:
    def __init__(self, fun: Objective) -> None:
        self.fun, self.count = fun, 0

    def __call__(self, psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        self.count += psi.size
        out = np.asarray(self.fun(psi.ravel(), gci.ravel()), dtype=float).reshape(psi.shape)
        if not np.isfinite(out).all():
            raise InvalidArgumentError("objective", "non-finite values",
                                       "finite values at every arm angle of the feasible set")
        return out


def _resolve(fun: _Counted, lo: NDArray[np.float64], hi: NDArray[np.float64], gci: NDArray[np.int64],
             tol: float, resolution: float, spacing: Spacing | None) -> tuple[list[Piece], float, int]:
    """Pieces and their coefficients, each meeting the tolerance and its spacing (or at
    MAX_DEPTH)."""
    done: list[Piece] = []
    scale = 0.0
    unresolved = 0
    depth = 0
    # Pieces no wider than START_DEGREE Chebyshev spacings of ``resolution`` (the largest
    # spacing, at the middle, is half-width * pi / n).
    width = 2.0 * START_DEGREE * resolution / np.pi
    lo, hi, gci = _chop(lo, hi, gci, width)
    while lo.size:
        n = START_DEGREE
        x = np.cos(np.pi * np.arange(n + 1) / n)
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        pts = mid[:, None] + half[:, None] * x
        vals = fun(pts, np.repeat(gci[:, None], n + 1, axis=1))
        pending = np.arange(lo.size)
        halve: list[int] = []
        while pending.size:
            scale = max(scale, float(np.abs(vals).max(initial=0.0)))
            c = coefficients(vals)
            tail = np.abs(c[:, -3:]).max(axis=1)
            ok = tail <= tol * max(scale, 1e-300)
            if spacing is not None:  # neighbouring samples must be as close as both need
                need = spacing(pts, gci[pending])
                gaps = np.abs(np.diff(pts, axis=1))
                ok &= (gaps <= np.minimum(need[:, 1:], need[:, :-1])).all(axis=1)
            for row in np.flatnonzero(ok):
                i = int(pending[row])
                done.append((float(lo[i]), float(hi[i]), int(gci[i]), c[row]))
            if n >= MAX_DEGREE:
                for row in np.flatnonzero(~ok):
                    i = int(pending[row])
                    if depth >= MAX_DEPTH or hi[i] - lo[i] < 1e-9:
                        done.append((float(lo[i]), float(hi[i]), int(gci[i]), c[row]))
                        unresolved += 1
                    else:
                        halve.append(i)
                break
            pending, vals, pts = pending[~ok], vals[~ok], pts[~ok]
            if not pending.size:
                break
            n *= 2  # the new points are the odd ones of the finer grid
            x_new = np.cos(np.pi * np.arange(1, n, 2) / n)
            p_new = mid[pending, None] + half[pending, None] * x_new
            new = fun(p_new, np.repeat(gci[pending, None], x_new.size, axis=1))
            full = np.empty((pending.size, n + 1))
            full[:, 0::2], full[:, 1::2] = vals, new
            vals = full
            full = np.empty((pending.size, n + 1))
            full[:, 0::2], full[:, 1::2] = pts, p_new
            pts = full
        h = np.array(halve, dtype=np.int64)
        m = 0.5 * (lo[h] + hi[h])
        lo, hi, gci = np.concatenate((lo[h], m)), np.concatenate((m, hi[h])), np.concatenate((gci[h], gci[h]))
        depth += 1
    return done, scale, unresolved


def _chop(lo: NDArray[np.float64], hi: NDArray[np.float64], gci: NDArray[np.int64],
          width: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """The pieces cut into equal parts no wider than ``width``."""
    parts = np.maximum(np.ceil((hi - lo) / width).astype(np.int64), 1)
    row = np.repeat(np.arange(lo.size), parts)
    k = np.arange(int(parts.sum())) - np.repeat(np.cumsum(parts) - parts, parts)
    step = (hi - lo)[row] / parts[row]
    a = lo[row] + k * step
    b = np.where(k == parts[row] - 1, hi[row], a + step)
    return a, b, gci[row]


def _polish(fun: _Counted, a: NDArray[np.float64], b: NDArray[np.float64],
            gci: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Batched golden-section minima of the objective on [a, b] (every bracket at once)."""
    c = b - _INV_PHI * (b - a)
    d = a + _INV_PHI * (b - a)
    fc, fd = fun(c, gci), fun(d, gci)
    for _ in range(POLISH_STEPS):
        left = fc <= fd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        d_new = np.where(left, c, a + _INV_PHI * (b - a))
        c_new = np.where(left, b - _INV_PHI * (b - a), d)
        f_known = np.where(left, fc, fd)
        probe = np.where(left, c_new, d_new)
        fp = fun(probe, gci)
        fc, fd = np.where(left, fp, f_known), np.where(left, f_known, fp)
        c, d = c_new, d_new
    return np.where(fc <= fd, c, d), np.minimum(fc, fd)


#: ``spacing(points, gci)``: the largest spacing [rad] of samples next to each sample, at the
#: sample points (pieces, m) [rad] of pieces of GC indices gci (pieces,); shape (pieces, m).
Spacing = Callable[[NDArray[np.float64], NDArray[np.int64]], NDArray[np.float64]]
#: ``refine(x, a, b, gci, curvature)``: minima of the objective from first iterates x in the
#: brackets [a, b], with the interpolant's second derivative at x [1/rad^2].
Refine = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int64],
                   NDArray[np.float64]], NDArray[np.float64]]


def _lower(v: NDArray[np.float64], rtol: float) -> NDArray[np.float64]:
    """The least objective value a model value v admits under ``|f - m| <= rtol |f|``."""
    return np.where(v >= 0, v / (1 + rtol), v / (1 - rtol))


def _upper(v: NDArray[np.float64], rtol: float) -> NDArray[np.float64]:
    """The largest objective value a model value v admits under ``|f - m| <= rtol |f|``."""
    return np.where(v >= 0, v / (1 - rtol), v / (1 + rtol))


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
    t, vander, markov = _dense(n)
    vals = c @ vander
    j = np.argmin(vals, axis=1)
    least = vals[np.arange(c.shape[0]), j]
    return least - (np.pi / (4 * n)) ** 2 / 8 * (np.abs(c) @ markov), least, t[j]


@functools.cache
def _dense(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The 4 n + 1 points of :func:`piece_bounds`, the transposed Vandermonde matrix of
    degree n there, and the bounds ``k^2 (k^2 - 1) / 3`` of ``|T_k''|``."""
    t = np.cos(np.pi * np.arange(4 * n + 1) / (4 * n))
    k = np.arange(n + 1, dtype=float)
    return t, np.ascontiguousarray(cheb.chebvander(t, n).T), k**2 * (k**2 - 1) / 3


def _critical(c: NDArray[np.float64]) -> NDArray[np.float64]:
    """The real roots in [-1, 1] of the derivative of the interpolant with coefficients c."""
    if c.size < 3:
        return np.zeros(0)
    roots = cheb.chebroots(cheb.chebder(c))
    real = roots[np.abs(roots.imag) <= 1e-8].real
    return np.clip(real[np.abs(real) <= 1 + 1e-9], -1.0, 1.0)


def chebyshev_minimize(fun: Objective, lo: NDArray[np.float64], hi: NDArray[np.float64],
                       gci: NDArray[np.int64], cuts: list[NDArray[np.float64]] | None = None,
                       tol: float = TOL, resolution: float = RESOLUTION, *, model: Objective | None = None,
                       model_rtol: float = 0.0, refine: Refine | None = None,
                       spacing: Spacing | None = None) -> ChebyshevResult:
    """The global minimum of ``fun(psi, gc_index) -> values`` (batched) over the intervals
    [lo, hi] (each of GC ``gci``), split at ``cuts[i]`` (module docstring); no first sample
    is farther than ``resolution`` [rad] from the next.

    With ``model``, the interpolants are of the model, a cheaper function within
    ``|fun - model| <= model_rtol |fun|`` at every point, and the bounds of the pieces are
    widened by that much; ``fun`` is evaluated at the candidates only, and every candidate's
    deviation from the model is measured (``model_deviation``: the largest
    ``(|fun - p| - error) / |fun|``, with p the interpolant), so that a model that breaks its
    bound is seen. ``refine(x, a, b, gci, curvature)`` moves interior candidates x inside [a, b] to a
    minimum of ``fun`` (default: a golden-section search within one Chebyshev spacing).
    ``spacing(points, gci)`` narrows ``resolution`` locally: a piece is accepted only once
    every two neighbouring samples are within what ``spacing`` asks for at both.

    Raises:
        InvalidArgumentError: No intervals, a tolerance that is not positive, a model bound
            outside [0, 1), or an objective that returns non-finite values.
    """
    if not lo.size:
        raise InvalidArgumentError("intervals", "none", "at least one feasible interval")
    if not (np.isfinite(tol) and tol > 0):
        raise InvalidArgumentError("tol", tol, "a positive number")
    if not 0.0 <= model_rtol < 1.0:
        raise InvalidArgumentError("model_rtol", model_rtol, "a relative bound in [0, 1)")
    counted = _Counted(fun)
    sampled = counted if model is None else _Counted(model)
    rho = model_rtol if model is not None else 0.0
    cut_list = [np.zeros(0)] * lo.size if cuts is None else [np.asarray(c, dtype=float).ravel() for c in cuts]
    if not (lo.shape == hi.shape == gci.shape == (len(cut_list),)):
        raise InvalidArgumentError("intervals", (lo.shape, hi.shape, gci.shape, len(cut_list)),
                                   "lo, hi, gci and cuts of one length")
    p_lo, p_hi, p_g = split_at(lo, hi, gci, cut_list)
    wide = p_hi - p_lo > 0
    if not (np.isfinite(resolution) and resolution > 0):
        raise InvalidArgumentError("resolution", resolution, "a positive number of radians")
    done, _, unresolved = _resolve(sampled, p_lo[wide], p_hi[wide], p_g[wide], tol, resolution, spacing)
    # Bounds of every piece, grouped by degree: a piece whose least possible objective value
    # exceeds what some sample guarantees cannot hold the minimum and is dropped.
    bound, least, where = np.empty(len(done)), np.empty(len(done)), np.empty(len(done))
    err = np.array([float(np.abs(c[-3:]).sum()) for *_, c in done])
    deg = np.array([c.size - 1 for *_, c in done], dtype=np.int64)
    for n in np.unique(deg):
        rows = np.flatnonzero(deg == n)
        bound[rows], least[rows], where[rows] = piece_bounds(np.stack([done[i][3] for i in rows]))
    point = np.asarray([float(sampled(np.array([a]), np.array([g]))[0]) for a, g in
                        zip(p_lo[~wide], p_g[~wide], strict=True)])  # zero-width intervals
    incumbent = min(float(_upper(least + err, rho).min(initial=np.inf)),
                    float(_upper(point, rho).min(initial=np.inf)))
    live = np.flatnonzero(_lower(bound - err, rho) <= incumbent)
    # Excluded pieces that a model four times as far off would keep: the model is checked at
    # their least samples with the candidates (a piece dropped by a wide margin is not).
    rho4 = min(4 * rho, 0.99)
    close = (_lower(bound - err, rho4) <= _upper(least + err, rho4).min(initial=np.inf)) if rho else \
        np.zeros(len(done), bool)
    close[live] = False
    # Candidates of the live pieces: their ends and the derivative's real roots; each kept
    # where the model admits a value at or below the incumbent.
    cx, cg, cest, cin, ccurv, clo, chi = [p_lo[~wide]], [p_g[~wide]], [point], [np.zeros(point.size, bool)], \
        [np.zeros(point.size)], [p_lo[~wide]], [p_lo[~wide]]
    for i in live:
        lo_i, hi_i, g_i, c_i = done[i]
        # Ends and critical points in order; each interior one's basin runs to its neighbours.
        t = np.unique(np.concatenate((_ENDS, _critical(c_i))))
        left, right = np.concatenate((_ENDS[:1], t[:-1])), np.concatenate((t[1:], _ENDS[1:]))
        mid, half = 0.5 * (lo_i + hi_i), 0.5 * (hi_i - lo_i)
        est = np.asarray(cheb.chebval(t, c_i))
        curv = (np.asarray(cheb.chebval(t, cheb.chebder(c_i, 2))) / half**2 if c_i.size > 2
                else np.zeros(t.size))
        inner = np.abs(t) < 1.0
        # A minimum of the interpolant lies at an end or at a critical point where it curves
        # upwards: the others are dropped.
        keep = (_lower(est - err[i], rho) <= incumbent) & (~inner | (curv >= 0))
        # Without a model the interpolant's critical point is the objective's to its error:
        # polish within one Chebyshev spacing. With one, the whole basin.
        reach = half * np.pi / deg[i] if model is None else np.inf
        cx.append(mid + half * t[keep])
        cg.append(np.full(int(keep.sum()), g_i))
        cest.append(est[keep])
        cin.append(inner[keep])
        ccurv.append(curv[keep])
        clo.append(np.maximum(mid + half * left, mid + half * t - reach)[keep])
        chi.append(np.minimum(mid + half * right, mid + half * t + reach)[keep])
    for i in np.flatnonzero(close):
        lo_i, hi_i, g_i, c_i = done[i]
        t = np.array([where[i]])
        cx.append(0.5 * (lo_i + hi_i) + 0.5 * (hi_i - lo_i) * t)
        cg.append(np.array([g_i]))
        cest.append(np.array([least[i]]))
        cin.append(np.zeros(1, bool))
        ccurv.append(np.zeros(1))
        clo.append(np.array([lo_i]))
        chi.append(np.array([hi_i]))
    x, g = np.concatenate(cx), np.concatenate(cg).astype(np.int64)
    est, interior, curvature = np.concatenate(cest), np.concatenate(cin), np.concatenate(ccurv)
    own_lo, own_hi = np.concatenate(clo), np.concatenate(chi)  # each interior candidate's bracket
    if interior.any():
        a, b = own_lo[interior], own_hi[interior]
        if refine is None:
            x[interior] = _polish(counted, a, b, g[interior])[0]
        else:
            x[interior] = np.clip(refine(x[interior], a, b, g[interior], curvature[interior]), a, b)
    value = counted(x, g)
    deviation = 0.0
    if model is not None and len(done):
        checked = np.concatenate((live, np.flatnonzero(close)))
        at = np.array([_interpolant(xx, gg, done, checked) for xx, gg in zip(x, g, strict=True)])
        e_at = np.array([err[_owner(xx, gg, done, checked)] for xx, gg in zip(x, g, strict=True)])
        with np.errstate(divide="ignore", invalid="ignore"):
            dev = (np.abs(value - at) - e_at) / np.abs(value)
        deviation = float(np.nanmax(np.where(np.isfinite(at), dev, np.nan), initial=0.0))
    w = int(np.argmin(value))
    piece = _piece_of(float(x[w]), int(g[w]), done) if done else (float(x[w]), float(x[w]))
    return ChebyshevResult(float(x[w]), int(g[w]), float(value[w]), piece, int(deg.max(initial=0)),
                           float(err.max(initial=0.0)), len(done), counted.count + (
                               sampled.count if sampled is not counted else 0), unresolved,
                           (x, g, value), len(done) - live.size, deviation)


def _owner(x: float, g: int, done: list[Piece], live: NDArray[np.intp]) -> int:
    """Index of the live piece of GC g holding x (-1: none, a zero-width interval)."""
    for i in live:
        a, b, gg, _ = done[i]
        if gg == g and a - 1e-15 <= x <= b + 1e-15:
            return int(i)
    return -1


def _interpolant(x: float, g: int, done: list[Piece], live: NDArray[np.intp]) -> float:
    """The interpolant of x's live piece at x (nan where x lies in none)."""
    i = _owner(x, g, done, live)
    if i < 0:
        return float("nan")
    a, b, _, c = done[i]
    return float(cheb.chebval((2 * x - a - b) / (b - a), c))


def _piece_of(x: float, g: int, done: list[Piece]) -> tuple[float, float]:
    """The piece of GC g that contains x (x itself where none does: a zero-width piece)."""
    for a, b, gg, _ in done:
        if gg == g and a - 1e-15 <= x <= b + 1e-15:
            return a, b
    return x, x
