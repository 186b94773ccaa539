r"""A 1-D global minimization over unions of intervals that carries its own evidence, run by the
native core (``cpp/cheb_resolve.hpp``, ``cpp/cheb_select.hpp``: ``_core.chebyshev_search``):
adaptive Chebyshev interpolation on every piece, a rigorous lower bound of every interpolant,
and every local minimum of the interpolants that can hold the least value.

On a feasible interval without singular points the arm-angle objectives are analytic in psi,
so their Chebyshev coefficients decay geometrically. The search

1. splits every interval at the given cut points (singular points, where the objective is
   not smooth) and into pieces whose samples are no farther apart than ``resolution`` (and,
   with an arm plane, than the joint resolution over the joints' largest rate): the one
   a-priori assumption, that no feature of the objective is narrower than the samples' spacing;
2. samples each piece at ``n + 1`` Chebyshev points of the second kind (``n`` = 16, 32,
   :data:`MAX_DEGREE`; the points nest, so doubling ``n`` evaluates only the new ones);
3. accepts a piece when its last three coefficients are below ``tol`` times the largest value
   met (the plateau test) and its spacing is met; a piece that does not decay by
   :data:`MAX_DEGREE` is halved, up to :data:`MAX_DEPTH` times (then kept and reported);
4. bounds every interpolant from below (its least dense sample less a bound of its dip between
   samples from ``max|T_k''|``), widened by its error estimate (the sum of its last three
   coefficients' magnitudes), and drops the pieces whose bound is above a value that a sample
   guarantees;
5. takes, on the other pieces, the ends and the local minima of the dense samples, keeps those
   whose value can be the least, refines them (on the derivative, or by a golden-section
   search within one Chebyshev spacing) and evaluates them on the objective itself.

The loop is native for every objective; it asks for its values in batches of columns (arm
angle, column index) of one kind (the model, its derivative, the objective), each answered by
the generated C of the built-in objective or by a Python callable (the GIL is taken only
around the call). Its decisions are those of the numpy search kept as the tests' oracle
(``tests/oracles``), with the same batches; the constants of the loop come from
``_core.search_constants()``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, cast

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import NDArray

from armangle import _core
from armangle.exceptions import InvalidArgumentError

__all__ = [
    "LEVELS",
    "MAX_DEGREE",
    "MAX_DEPTH",
    "POLISH_STEPS",
    "RESOLUTION",
    "SECANT_STEPS",
    "START_DEGREE",
    "TOL",
    "ChebyshevResult",
    "Interpolants",
    "MAX_ITER",
    "chebyshev_interpolants",
    "chebyshev_minimize",
    "native_search",
    "tables",
]

#: Levels of degree, first degree, most halvings, largest degree, secant steps, bracketed
#: rounds and golden-section steps of the native loop (one source: the core).
LEVELS, START_DEGREE, MAX_DEPTH, MAX_DEGREE, SECANT_STEPS, MAX_ITER, POLISH_STEPS = _core.search_constants()
#: Default tolerance of the trailing coefficients, relative to the largest objective value.
TOL = 1e-13
#: Default largest spacing of the samples [rad]: a narrower feature of the objective can fall
#: between them and be missed.
RESOLUTION = np.radians(1.0)
#: Statuses of ``_core.chebyshev_search``.
_NOT_FINITE, _NO_PIECES, MODEL_BROKEN, _BAD_RESOLUTION = 2, 3, 4, 5

#: ``values(psi (n,), column (n,)) -> (n,)``: one kind of value at a batch of columns.
Values = Callable[[NDArray[np.float64], NDArray[np.int64]], NDArray[np.float64]]


class ChebyshevResult(NamedTuple):
    """Result of the search of one task.

    Attributes:
        arm_angle: The best psi [rad].
        gc_index: Its column (GC index).
        value: The objective there.
        piece: The piece (lo, hi) [rad] it lies in.
        degree: Largest degree used over the pieces.
        error: Largest error estimate over the pieces (objective units).
        pieces: Number of pieces after splitting and halving.
        evaluations: Objective (and model) evaluations.
        unresolved: Pieces kept at MAX_DEPTH without meeting the tolerance.
        candidates: (psi, column, value) of every candidate evaluated on the objective itself.
        excluded: Pieces dropped by their bounds.
        model_deviation: With a model: the largest measured ``|fun - model| / |fun|`` at the
            candidates, else 0.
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


class Interpolants(NamedTuple):
    """The pieces of one task and their interpolants (steps 1-3 of the module docstring).

    Attributes:
        lo: Each piece's left end [rad].
        hi: Its right end [rad].
        gci: Its column.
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


def _coefficients(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Chebyshev coefficients of the interpolants through values (..., n + 1) at the
    second-kind points (a discrete cosine transform)."""
    n = values.shape[-1] - 1
    ext = np.concatenate([values, values[..., -2:0:-1]], axis=-1)
    c = np.fft.rfft(ext, axis=-1).real / n
    c[..., 0] /= 2
    c[..., n] /= 2
    return np.asarray(c)


@functools.cache
def tables() -> tuple[NDArray[np.float64], ...]:
    """The native search's tables, per level (degree 16, 32, 64), from numpy's Chebyshev
    routines: the sample points (level 0's 17, then the new ones of levels 1 and 2), the map of
    values to coefficients, the dense points' Vandermonde matrices, the bounds
    ``k^2 (k^2 - 1) / 3`` of ``|T_k''|``, the second-derivative matrices and the dense points
    ``cos(pi j / 4 n)``."""
    degrees = [START_DEGREE * 2**k for k in range(LEVELS)]
    first = np.cos(np.pi * np.arange(degrees[0] + 1) / degrees[0])
    nodes = np.concatenate([first] + [np.cos(np.pi * np.arange(1, n, 2) / n) for n in degrees[1:]])
    size, dense = degrees[-1] + 1, 4 * degrees[-1] + 1
    cmap, vander = np.zeros((LEVELS, size, size)), np.zeros((LEVELS, size, dense))
    markov, curvm = np.zeros((LEVELS, size)), np.zeros((LEVELS, size, dense))
    dense_t = np.zeros((LEVELS, dense))
    for lv, n in enumerate(degrees):
        cmap[lv, : n + 1, : n + 1] = _coefficients(np.eye(n + 1))  # row j: the coefficients of value j
        t = np.cos(np.pi * np.arange(4 * n + 1) / (4 * n))
        k = np.arange(n + 1, dtype=float)
        vander[lv, : n + 1, : 4 * n + 1] = cheb.chebvander(t, n).T
        markov[lv, : n + 1], dense_t[lv, : 4 * n + 1] = k**2 * (k**2 - 1) / 3, t
        d2 = cheb.chebder(np.eye(n + 1), 2)  # (n - 1, n + 1): column k is T_k''
        curvm[lv, : n + 1, : 4 * n + 1] = d2.T @ cheb.chebvander(t, n - 2).T
    for a in (nodes, cmap, vander, markov, curvm, dense_t):
        a.setflags(write=False)
    return nodes, cmap, vander, markov, curvm, dense_t


def checked_values(fun: Values) -> Values:
    """``fun`` answering the native loop: float64 values of the batch's shape (a wrong size
    raises numpy's ValueError, as the oracle's reshape does)."""

    def call(psi: NDArray[np.float64], col: NDArray[np.int64]) -> NDArray[np.float64]:
        return np.ascontiguousarray(np.asarray(fun(psi, col), dtype=float).reshape(psi.shape))

    return call


_NO_PLANE = (np.zeros((0, 4)), np.zeros((0, 6, 2, 3)))
_NO_EXCLUDED = np.full((8, 0), np.nan)


def native_search(
    evaluators: Sequence[Values | None],
    intervals: NDArray[np.float64],
    columns: NDArray[np.int64],
    *,
    cuts: NDArray[np.float64] | None = None,
    excluded: NDArray[np.float64] = _NO_EXCLUDED,
    plane: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    sets: bool = False,
    generated: tuple[object, ...] | None = None,
    resolution: float = RESOLUTION,
    joint_resolution: float = np.inf,
    tol: float = TOL,
    rtol: float = 0.0,
    xtol: float = 1e-8,
    gap: float = 0.0,
    model: bool = False,
    refine: bool = False,
    interpolate: bool = False,
) -> tuple[object, ...]:
    """One call of ``_core.chebyshev_search`` (its docstring): ``evaluators`` the (model,
    derivative, objective) callables, None where the generated C (``generated``) answers;
    ``plane`` the (singular (2, 4), coefficients (2, 6, 2, 3)) of one pose for the sets' pieces
    (``sets``) and the joint-rate spacing (a finite ``joint_resolution``). Raises the library's
    errors for a tolerance or resolution that is not positive and for non-finite values;
    returns the core's tuple otherwise."""
    if not (np.isfinite(tol) and tol > 0):
        raise InvalidArgumentError("tol", tol, "a positive number")
    if not (np.isfinite(resolution) and resolution > 0):
        raise InvalidArgumentError("resolution", resolution, "a positive number of radians")
    spacing = plane is not None and bool(np.isfinite(joint_resolution))
    if spacing and not joint_resolution > 0:
        raise InvalidArgumentError("joint_resolution", joint_resolution, "a positive number of radians")
    sing, pcoef = _NO_PLANE if plane is None else plane
    cut = np.zeros((len(columns), 0)) if cuts is None else cuts
    wrapped = tuple(None if f is None else checked_values(f) for f in evaluators)
    out = _core.chebyshev_search(
        intervals,
        columns,
        cut,
        excluded,
        sing,
        pcoef,
        sets,
        spacing,
        wrapped,
        generated,
        float(resolution),
        float(joint_resolution),
        float(tol),
        float(rtol),
        float(xtol),
        float(gap),
        model,
        int(refine),
        interpolate,
        *tables(),
    )
    if out[0] == _NOT_FINITE:
        raise InvalidArgumentError(
            "objective", "non-finite values", "finite values at every arm angle of the feasible set"
        )
    if out[0] == _BAD_RESOLUTION:
        raise InvalidArgumentError(
            "resolution", (resolution, joint_resolution), "positive numbers of radians"
        )
    return tuple(out)


def result_of(out: tuple[object, ...]) -> ChebyshevResult | None:
    """The :class:`ChebyshevResult` of a search's tuple (None: no piece)."""
    if out[0] == _NO_PIECES:
        return None
    o = cast("tuple[Any, ...]", out)
    counts = o[1]
    return ChebyshevResult(float(o[2]), int(o[3]), float(o[4]), (float(o[5]), float(o[6])), int(o[7]),
                           float(o[8]), int(o[9]), int(counts[0] + counts[2]), int(o[10]),
                           (o[11], o[12], o[13]), int(o[14]), float(o[15]))


def interpolants_of(out: tuple[object, ...]) -> Interpolants:
    """The :class:`Interpolants` of an interpolating search's tuple."""
    _, counts, lo, hi, g, deg, coef, unres, z, zg = cast("tuple[Any, ...]", out)
    rows = [coef[i, : int(n) + 1].copy() for i, n in enumerate(deg)]
    err = np.array([float(np.abs(c[-3:]).sum()) for c in rows])
    return Interpolants(lo, hi, g, rows, err, unres, z, zg, int(counts[2]))


def _cut_array(n: int, cuts: list[NDArray[np.float64]] | None) -> NDArray[np.float64]:
    if cuts is None:
        return np.zeros((n, 0))
    if len(cuts) != n:
        raise InvalidArgumentError("intervals", (n, len(cuts)), "lo, hi, gci and cuts of one length")
    flat = [np.asarray(c, dtype=float).ravel() for c in cuts]
    out = np.full((n, max((c.size for c in flat), default=0)), np.nan)
    for i, c in enumerate(flat):
        out[i, : c.size] = c
    return out


def _intervals(
    lo: NDArray[np.float64], hi: NDArray[np.float64], gci: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    lo, hi, gci = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), np.asarray(gci, dtype=np.int64)
    if not (lo.shape == hi.shape == gci.shape and lo.ndim == 1):
        raise InvalidArgumentError(
            "intervals", (lo.shape, hi.shape, gci.shape), "lo, hi, gci and cuts of one length"
        )
    return np.stack((lo, hi), axis=1), gci


def chebyshev_minimize(
    fun: Values,
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    gci: NDArray[np.int64],
    cuts: list[NDArray[np.float64]] | None = None,
    tol: float = TOL,
    resolution: float = RESOLUTION,
) -> ChebyshevResult:
    """The global minimum of ``fun(psi, column) -> values`` (batched) over the intervals
    [lo, hi] (each of column ``gci``), split at ``cuts[i]`` (module docstring), interior
    candidates polished by a golden-section search within one Chebyshev spacing.

    Raises:
        InvalidArgumentError: No intervals, a tolerance or resolution that is not positive,
            intervals of different lengths, or an objective that returns non-finite values.
    """
    iv, g = _intervals(lo, hi, gci)
    if not iv.shape[0]:
        raise InvalidArgumentError("intervals", "none", "at least one feasible interval")
    out = native_search((fun, fun, fun), iv, g, cuts=_cut_array(len(g), cuts), resolution=resolution, tol=tol)
    res = result_of(out)
    assert res is not None
    return res


def chebyshev_interpolants(
    fun: Values,
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    gci: NDArray[np.int64],
    cuts: list[NDArray[np.float64]] | None = None,
    tol: float = TOL,
    resolution: float = RESOLUTION,
) -> Interpolants:
    """Steps 1-3 of the module docstring: every interval [lo, hi] of column ``gci``, split at
    ``cuts[i]``, as pieces whose interpolants meet ``tol`` (relative to the largest value met)
    at samples no farther apart than ``resolution`` [rad]. Zero-width intervals are points
    (not evaluated).

    Raises:
        InvalidArgumentError: As :func:`chebyshev_minimize` (no intervals is allowed here).
    """
    iv, g = _intervals(lo, hi, gci)
    if not iv.shape[0]:
        e = np.zeros(0)
        return Interpolants(
            e, e, np.zeros(0, np.int64), [], e, np.zeros(0, bool), e, np.zeros(0, np.int64), 0
        )
    out = native_search(
        (fun, fun, fun),
        iv,
        g,
        cuts=_cut_array(len(g), cuts),
        resolution=resolution,
        tol=tol,
        interpolate=True,
    )
    return interpolants_of(out)
