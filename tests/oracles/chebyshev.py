r"""The numpy oracle of the native search (:mod:`armangle.search.chebyshev`), kept for the tests' parity
checks: a 1-D global minimization over unions of intervals that carries its own evidence:
adaptive Chebyshev interpolation on every piece, a rigorous lower bound of every interpolant,
and every local minimum of the interpolants that can hold the least value.

On a feasible interval without singular points the arm-angle objectives are analytic in psi,
so their Chebyshev coefficients decay geometrically. :func:`chebyshev_minimize`

1. splits every interval at the given cut points (singular points, where the objective is
   not smooth) and into pieces whose samples are no farther apart than ``resolution`` (and,
   with ``spacing``, than it asks for locally): the one a-priori assumption, that no feature
   of the objective is narrower than the samples' spacing;
2. samples each piece at ``n + 1`` Chebyshev points of the second kind (``n`` = 16, 32, ...,
   :data:`MAX_DEGREE`; the points nest, so doubling ``n`` evaluates only the new ones), all
   pieces in one batched call per round, coefficients by a discrete cosine transform;
3. accepts a piece when its last three coefficients are below ``tol`` times the largest value
   met (the plateau test) and its spacing is met; a piece that does not decay by
   :data:`MAX_DEGREE` is halved, up to :data:`MAX_DEPTH` times (then kept and reported);
4. bounds every interpolant from below (:func:`piece_bounds`, rigorous for the polynomial),
   widened by its error estimate, and drops the pieces whose bound is above a value that a
   sample guarantees;
5. takes, on the other pieces, the ends and the local minima of the bound's samples (no
   point of the polynomial is below the least of them by more than the bound's slack), keeps
   those whose value can be the least, and refines and evaluates them on the objective itself.

The error estimate of a piece is the sum of the magnitudes of its last three coefficients: for
a geometric decay ``rho^-k`` the neglected tail is at most that sum times ``1 / (1 - 1/rho)``.
The result reports the largest estimate and degree, the pieces dropped and, with a cheaper
model of the objective interpolated instead, the model's measured deviation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle import _core
from armangle.exceptions import InvalidArgumentError

from .chebyshev_poly import candidate_rows, coefficients, new_points, piece_bounds, sample_points, split_at

__all__ = ["MAX_DEGREE", "MAX_DEPTH", "RESOLUTION", "START_DEGREE", "TOL", "ChebyshevResult",
           "Interpolants", "chebyshev_interpolants", "chebyshev_minimize", "chebyshev_minimize_tasks",
           "coefficients", "piece_bounds", "split_at"]

Piece = tuple[float, float, int, NDArray[np.float64]]

#: First degree per piece, largest degree before a piece is halved, most halvings of one
#: interval (the native loop's, from the core: one source).
_, START_DEGREE, MAX_DEPTH, MAX_DEGREE, *_rest = _core.search_constants()
#: Default tolerance of the trailing coefficients, relative to the largest objective value.
TOL = 1e-13
#: Default largest spacing of the samples [rad]: a narrower feature of the objective can fall
#: between them and be missed (the coefficients speak of the samples taken).
RESOLUTION = np.radians(1.0)
#: Golden-section steps of the polish: the bracket (one Chebyshev spacing) shrinks by
#: 0.618^40 ~ 4e-9 of itself.
POLISH_STEPS = _core.search_constants()[6]
_INV_PHI = (np.sqrt(5.0) - 1.0) / 2.0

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
        model_deviation: With a model: the largest measured ``|fun - model| / |fun|`` at
            the candidates (at most ``model_rtol`` when the model keeps its bound), else 0.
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


class _Counted:
    """The objective, counting its evaluations per task (the task of a column ``gci // per``)."""

    def __init__(self, fun: Objective, per: int, tasks: int) -> None:
        self.fun, self.per, self.count = fun, per, np.zeros(tasks, np.int64)

    def __call__(self, psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        self.count += np.bincount(gci.ravel() // self.per, minlength=self.count.size)
        out = np.asarray(self.fun(psi.ravel(), gci.ravel()), dtype=float).reshape(psi.shape)
        if not np.isfinite(out).all():
            raise InvalidArgumentError("objective", "non-finite values",
                                       "finite values at every arm angle of the feasible set")
        return out


def _resolve(fun: _Counted, lo: NDArray[np.float64], hi: NDArray[np.float64], gci: NDArray[np.int64],
             tol: float, resolution: float, spacing: Spacing | None) -> tuple[list[Piece], list[int]]:
    """Pieces and their coefficients, each meeting the tolerance and its spacing (or at
    MAX_DEPTH)."""
    done: list[Piece] = []
    scale = np.zeros(fun.count.size)  # per task: the largest value met
    unresolved: list[int] = []  # indices into done
    depth = 0
    # Pieces no wider than START_DEGREE Chebyshev spacings of ``resolution`` (the largest
    # spacing, at the middle, is half-width * pi / n).
    width = 2.0 * START_DEGREE * resolution / np.pi
    lo, hi, gci = _chop(lo, hi, gci, width)
    while lo.size:
        n = START_DEGREE
        x = sample_points(n)
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        pts = mid[:, None] + half[:, None] * x
        vals = fun(pts, np.repeat(gci[:, None], n + 1, axis=1))
        pending = np.arange(lo.size)
        halve: list[int] = []
        while pending.size:
            task = gci[pending] // fun.per
            np.maximum.at(scale, task, np.abs(vals).max(axis=1))
            c = coefficients(vals)
            tail = np.abs(c[:, -3:]).max(axis=1)
            ok = tail <= tol * np.maximum(scale[task], 1e-300)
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
                        unresolved.append(len(done))
                        done.append((float(lo[i]), float(hi[i]), int(gci[i]), c[row]))
                    else:
                        halve.append(i)
                break
            pending, vals, pts = pending[~ok], vals[~ok], pts[~ok]
            if not pending.size:
                break
            n *= 2  # the new points are the odd ones of the finer grid
            x_new = new_points(n)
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
    return done, unresolved


def _checked_cuts(lo: NDArray[np.float64], hi: NDArray[np.float64], gci: NDArray[np.int64],
                  cuts: list[NDArray[np.float64]] | None, tol: float,
                  resolution: float) -> list[NDArray[np.float64]]:
    """The cuts as flat arrays, one per interval, after checking the searches' arguments."""
    if not (np.isfinite(tol) and tol > 0):
        raise InvalidArgumentError("tol", tol, "a positive number")
    if not (np.isfinite(resolution) and resolution > 0):
        raise InvalidArgumentError("resolution", resolution, "a positive number of radians")
    cut_list = [np.zeros(0)] * lo.size if cuts is None else [np.asarray(c, dtype=float).ravel() for c in cuts]
    if not (lo.shape == hi.shape == gci.shape == (len(cut_list),)):
        raise InvalidArgumentError("intervals", (lo.shape, hi.shape, gci.shape, len(cut_list)),
                                   "lo, hi, gci and cuts of one length")
    return cut_list


class Interpolants(NamedTuple):
    """Result of :func:`chebyshev_interpolants`: the pieces of one task and their interpolants.

    Attributes:
        lo: Each piece's left end [rad].
        hi: Its right end [rad].
        gci: Its column (GC index).
        coefficients: Its Chebyshev coefficients on [-1, 1] (degree + 1 each).
        error: Its error estimate (objective units): the sum of the last three magnitudes.
        unresolved: Whether it was kept at MAX_DEPTH without meeting the tolerance.
        points: Intervals of zero width: their psi [rad] (they have no interpolant).
        point_gci: Their columns.
        evaluations: Objective evaluations.
    """

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    gci: NDArray[np.int64]
    coefficients: list[NDArray[np.float64]]
    error: NDArray[np.float64]
    unresolved: NDArray[np.bool_]
    points: NDArray[np.float64]
    point_gci: NDArray[np.int64]
    evaluations: int


def chebyshev_interpolants(fun: Objective, lo: NDArray[np.float64], hi: NDArray[np.float64],
                           gci: NDArray[np.int64], cuts: list[NDArray[np.float64]] | None = None,
                           tol: float = TOL, resolution: float = RESOLUTION, *,
                           spacing: Spacing | None = None) -> Interpolants:
    """Steps 1-3 of the module docstring for one task: every interval [lo, hi] of column
    ``gci``, split at ``cuts[i]``, as pieces whose interpolants meet ``tol`` (relative to the
    largest value met) at samples no farther apart than ``resolution`` [rad] and
    ``spacing`` (:class:`Interpolants`). The objective is not evaluated at zero-width
    intervals.

    Raises:
        InvalidArgumentError: A tolerance or resolution that is not positive, intervals
            of different lengths, or an objective that returns non-finite values.
    """
    cut_list = _checked_cuts(lo, hi, gci, cuts, tol, resolution)
    counted = _Counted(fun, max(int(gci.max(initial=0)) + 1, 1), 1)
    p_lo, p_hi, p_g = split_at(lo, hi, gci, cut_list)
    wide = p_hi - p_lo > 0
    done, unresolved = _resolve(counted, p_lo[wide], p_hi[wide], p_g[wide], tol, resolution, spacing)
    flags = np.zeros(len(done), bool)
    flags[unresolved] = True
    coef = [d[3] for d in done]
    return Interpolants(np.array([d[0] for d in done]), np.array([d[1] for d in done]),
                        np.array([d[2] for d in done], dtype=np.int64), coef,
                        np.array([float(np.abs(c[-3:]).sum()) for c in coef]), flags,
                        p_lo[~wide], p_g[~wide], int(counted.count[0]))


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


#: ``spacing(points (pieces, m) [rad], gci (pieces,))``: the largest spacing next to each sample.
Spacing = Callable[[NDArray[np.float64], NDArray[np.int64]], NDArray[np.float64]]
#: ``refine(x, a, b, gci, curvature [1/rad^2])``: minima from first iterates x in [a, b].
Refine = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int64],
                   NDArray[np.float64]], NDArray[np.float64]]


def _lower(v: NDArray[np.float64], rtol: float) -> NDArray[np.float64]:
    """The least objective value a model value v admits under ``|f - m| <= rtol |f|`` (with
    ``-rtol``: the largest)."""
    return np.where(v >= 0, v / (1 + rtol), v / (1 - rtol))


def chebyshev_minimize(fun: Objective, lo: NDArray[np.float64], hi: NDArray[np.float64],
                       gci: NDArray[np.int64], cuts: list[NDArray[np.float64]] | None = None,
                       tol: float = TOL, resolution: float = RESOLUTION, *, model: Objective | None = None,
                       model_rtol: float = 0.0, refine: Refine | None = None,
                       spacing: Spacing | None = None) -> ChebyshevResult:
    """The global minimum of ``fun(psi, gc_index) -> values`` (batched) over the intervals
    [lo, hi] (each of GC ``gci``), split at ``cuts[i]`` (module docstring); no first sample
    is farther than ``resolution`` [rad] from the next, nor than ``spacing(points, gci)``
    asks for at two neighbouring samples (points (pieces, m) [rad] -> (pieces, m)).

    With ``model`` the interpolants are of the model, a cheaper function with ``|fun -
    model| <= model_rtol |fun|``, and the pieces' bounds are widened by that much; ``fun``
    is evaluated at the candidates and at the least sample of every dropped piece that a
    model four times as far off would keep, and ``model_deviation`` is the largest ``|fun -
    model| / |fun|`` there: a model that breaks its bound is seen.
    ``refine(x, a, b, gci, curvature)`` moves interior candidates x inside [a, b] to a
    minimum of ``fun`` (default: a golden-section search within one Chebyshev spacing).

    Raises:
        InvalidArgumentError: No intervals, a tolerance that is not positive, a model bound
            outside [0, 1), or an objective that returns non-finite values.
    """
    if not lo.size:
        raise InvalidArgumentError("intervals", "none", "at least one feasible interval")
    res = chebyshev_minimize_tasks(fun, lo, hi, gci, cuts, tol, resolution, model=model,
                                   model_rtol=model_rtol, refine=refine, spacing=spacing,
                                   per_task=max(int(gci.max()) + 1, 1))
    assert res[0] is not None
    return res[0]


def chebyshev_minimize_tasks(fun: Objective, lo: NDArray[np.float64], hi: NDArray[np.float64],
                             gci: NDArray[np.int64], cuts: list[NDArray[np.float64]] | None = None,
                             tol: float = TOL, resolution: float = RESOLUTION, *,
                             model: Objective | None = None, model_rtol: float = 0.0,
                             refine: Refine | None = None, spacing: Spacing | None = None,
                             per_task: int = 8) -> list[ChebyshevResult | None]:
    """:func:`chebyshev_minimize` of many tasks at once: the task of column ``gci`` is
    ``gci // per_task``, every task has its own bounds and minimum, and all tasks' samples
    go into the same calls of ``fun`` (and ``model``). Each task's result is the one it
    would get alone; None for a task without intervals."""
    if not 0.0 <= model_rtol < 1.0:
        raise InvalidArgumentError("model_rtol", model_rtol, "a relative bound in [0, 1)")
    cut_list = _checked_cuts(lo, hi, gci, cuts, tol, resolution)
    n_tasks = int(gci.max(initial=-1)) // per_task + 1
    counted = _Counted(fun, per_task, n_tasks)
    sampled = counted if model is None else _Counted(model, per_task, n_tasks)
    rho = model_rtol if model is not None else 0.0
    p_lo, p_hi, p_g = split_at(lo, hi, gci, cut_list)
    wide = p_hi - p_lo > 0
    done, unresolved = _resolve(sampled, p_lo[wide], p_hi[wide], p_g[wide], tol, resolution, spacing)
    # Bounds of every piece, grouped by degree: a piece whose least possible objective value
    # exceeds what some sample of its task guarantees cannot hold the minimum and is dropped.
    nd = len(done)
    bound, least, where = np.empty(nd), np.empty(nd), np.empty(nd)
    err = np.array([float(np.abs(c[-3:]).sum()) for *_, c in done])
    deg = np.array([c.size - 1 for *_, c in done], dtype=np.int64)
    task = np.array([g // per_task for _, _, g, _ in done], dtype=np.int64)
    for n in np.unique(deg):
        rows = np.flatnonzero(deg == n)
        bound[rows], least[rows], where[rows] = piece_bounds(np.stack([done[i][3] for i in rows]))
    z_lo, z_g = p_lo[~wide], p_g[~wide]  # zero-width intervals: points
    point = sampled(z_lo, z_g) if z_lo.size else np.zeros(0)

    def incumbent(r: float) -> NDArray[np.float64]:
        """Per task, the least value some sample guarantees under a model bound r."""
        inc = np.full(n_tasks, np.inf)
        np.minimum.at(inc, task, _lower(least + err, -r))
        np.minimum.at(inc, z_g // per_task, _lower(point, -r))
        return inc

    inc = incumbent(rho)
    is_live = _lower(bound - err, rho) <= inc[task]
    live = np.flatnonzero(is_live)
    # Dropped pieces that a model four times as far off would keep: the model is checked at
    # their least samples with the candidates (a piece dropped by a wide margin is not).
    rho4 = min(4 * rho, 0.99)
    close = (_lower(bound - err, rho4) <= incumbent(rho4)[task]) if rho else np.zeros(nd, bool)
    close[live] = False
    # Candidates of the live pieces: their ends and the minima of their interpolants, each
    # kept where the model admits a value at or below its task's incumbent.
    cx, cg, cin, ccurv, clo, chi, cp = [z_lo], [z_g], [np.zeros(z_lo.size, bool)], [np.zeros(z_lo.size)], \
        [z_lo], [z_lo], [np.full(z_lo.size, -1)]
    lo_d = np.array([d[0] for d in done])
    hi_d = np.array([d[1] for d in done])
    g_d = np.array([d[2] for d in done], dtype=np.int64)
    for n in np.unique(deg[live]):  # every live piece of one degree at once
        rows = live[deg[live] == n]
        cr = candidate_rows(np.stack([done[i][3] for i in rows]))
        mid, half = (0.5 * (lo_d[rows] + hi_d[rows]))[:, None], (0.5 * (hi_d[rows] - lo_d[rows]))[:, None]
        keep = cr.mask & (_lower(cr.est - err[rows, None], rho) <= inc[task[rows]][:, None])
        r, j = np.nonzero(keep)
        x_t = (mid + half * cr.t)[r, j]
        # Without a model the interpolant's minimum is the objective's to its error: polish
        # within one Chebyshev spacing. With one, the whole basin.
        reach = (half[:, 0] * np.pi / n)[r] if model is None else np.inf
        cx.append(x_t)
        cg.append(g_d[rows][r])
        cin.append(cr.inner[r, j])
        ccurv.append(cr.curvature[r, j] / half[r, 0] ** 2)
        clo.append(np.maximum((mid + half * cr.left)[r, j], x_t - reach))
        chi.append(np.minimum((mid + half * cr.right)[r, j], x_t + reach))
        cp.append(rows[r])
    for i in np.flatnonzero(close):
        lo_i, hi_i, g_i, _ = done[i]
        cx.append(np.array([0.5 * (lo_i + hi_i) + 0.5 * (hi_i - lo_i) * where[i]]))
        cg.append(np.array([g_i]))
        cin.append(np.zeros(1, bool))
        ccurv.append(np.zeros(1))
        clo.append(np.array([lo_i]))
        chi.append(np.array([hi_i]))
        cp.append(np.array([i]))
    piece = np.concatenate(cp).astype(np.int64)  # each candidate's piece (-1: a point)
    # Points, then the live pieces' in order of piece and psi, then the close pieces'.
    late = close[np.clip(piece, 0, None)] if nd else np.zeros(piece.size, bool)  # no pieces: points only
    order = np.argsort(np.where(piece < 0, -1, np.where(late, nd + piece, piece)), kind="stable")
    x, g = np.concatenate(cx)[order], np.concatenate(cg).astype(np.int64)[order]
    interior, curvature = np.concatenate(cin)[order], np.concatenate(ccurv)[order]
    own_lo, own_hi = np.concatenate(clo)[order], np.concatenate(chi)[order]  # each interior one's bracket
    piece = piece[order]
    if interior.any():
        a, b = own_lo[interior], own_hi[interior]
        if refine is None:
            x[interior] = _polish(counted, a, b, g[interior])[0]
        else:
            x[interior] = np.clip(refine(x[interior], a, b, g[interior], curvature[interior]), a, b)
    value = counted(x, g)
    own = g // per_task  # each candidate's task
    deviation = np.zeros(n_tasks)
    if model is not None:  # the model's own deviation at every candidate
        m_val = sampled(x, g)
        with np.errstate(divide="ignore", invalid="ignore"):
            dev = np.where(value != 0, np.abs(value - m_val) / np.abs(value), 0.0)
        np.maximum.at(deviation, own, dev)
    out: list[ChebyshevResult | None] = []
    for t_ in range(n_tasks):
        sel = np.flatnonzero(own == t_)
        if not sel.size:
            out.append(None)
            continue
        w = sel[int(np.argmin(value[sel]))]
        mine = task == t_
        span = (done[piece[w]][0], done[piece[w]][1]) if piece[w] >= 0 else (float(x[w]), float(x[w]))
        out.append(ChebyshevResult(
            float(x[w]), int(g[w]), float(value[w]), span, int(deg[mine].max(initial=0)),
            float(err[mine].max(initial=0.0)), int(mine.sum()),
            int(counted.count[t_] + (sampled.count[t_] if sampled is not counted else 0)),
            int(mine[unresolved].sum()), (x[sel], g[sel], value[sel]),
            int((mine & ~is_live).sum()),
            float(deviation[t_])))
    return out
