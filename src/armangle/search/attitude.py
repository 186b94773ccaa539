r"""The feasible arm angles whose attitude disturbance stays within a bound, from Chebyshev
interpolants of the objective itself (:func:`chebyshev_attitude_sets`).

The grid version (:func:`armangle.search.grid.attitude_sets`) finds the pieces where
``|delta_q|`` is monotonic from a 5 deg grid and its refined extrema, and can miss an
excursion across the bound narrower than the grid step. Here every feasible interval is cut
as in the Chebyshev search and ``f = |delta_q|^2`` with the full integrator is interpolated on
every piece to :data:`ATTITUDE_TOL` (relative to the largest value met) by the native loop
(:func:`armangle.search.native.sets_interpolants`: at the exact singular points and where
theta_2 and theta_6 come nearest 0 and pi, samples no farther apart than the (psi, joint)
resolutions). Then

1. every root of ``p - bound^2`` in the piece, p the interpolant, is an eigenvalue of its
   colleague matrix (``numpy.polynomial.chebyshev.chebroots``, on the coefficients trimmed to
   the tolerance; eigenvalues within :data:`ROOT_IMAG` of the real axis count as real, a
   spurious pair only adds an empty segment);
2. the roots cut the piece into segments, and each segment is in the set when ``f`` itself,
   evaluated at its middle, is within the bound (a minimum that only touches the bound is an
   isolated point and is dropped, as in the grid version);
3. every end of a segment that is a root is polished on ``f`` itself: bracketed within
   :data:`POLISH_HALF` of the interpolant's root where ``f - bound^2`` changes sign there,
   and refined to ``xtol`` (:func:`armangle.search.grid.value_roots`); where it does not (a
   crossing so flat that the interpolant's error moves it farther), the interpolant's root
   is kept;
4. two segments of one feasible interval whose ends are pieces' ends (not roots) within the
   gaps at an exact singular point (2 SINGULAR_GAP) are joined across it, and a segment whose
   end is a piece's end that near its feasible interval's end reaches the end; a root is
   never moved.

A piece left unresolved at MAX_DEPTH (its coefficients never reached the tolerance: near a
whirl of the joints, at most ~1e-4 rad wide) has no trustworthy interpolant: its roots are
the sign changes of ``f - bound^2`` between UNRESOLVED_SAMPLES + 1 equispaced samples of the
objective itself, polished the same way.

What the sets rest on: the resolutions (no feature of ``f`` narrower than the samples'
spacing) and the interpolants' tolerance, whose error estimates are small against every
crossing that is not a tangency.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import NDArray

from armangle.arm.configurations import GC, gc_index
from armangle.arm.intervals import IntervalSet
from armangle.arm.plane import ArmPlane
from armangle.exceptions import InvalidArgumentError
from armangle.search.grid import SINGULAR_GAP, value_roots
from armangle.search.native import sets_interpolants
from armangle.space.objective import ArmAngleObjective

__all__ = ["ATTITUDE_TOL", "POLISH_HALF", "ROOT_IMAG", "UNRESOLVED_SAMPLES", "chebyshev_attitude_sets",
           "piece_roots"]

#: Tolerance of the interpolants' trailing coefficients, relative to the largest value met:
#: it places the roots before polishing (to about error / ``|f'|``) and trims the
#: coefficients that the colleague matrix sees.
ATTITUDE_TOL = 1e-10
#: Eigenvalues of the colleague matrix within this of the real axis are roots.
ROOT_IMAG = 1e-6
#: Half-width of the bracket around an interpolant's root polished on the objective [rad].
POLISH_HALF = 1e-6
#: Samples of the objective on a piece left unresolved at MAX_DEPTH (at most ~1e-4 rad wide:
#: spaced under 1e-6 rad, within POLISH_HALF of every sign change they see).
UNRESOLVED_SAMPLES = 128


def piece_roots(c: NDArray[np.float64], level: float, trim: float) -> NDArray[np.float64]:
    """The roots in (-1, 1) of the Chebyshev series ``c`` minus ``level``, ascending: the real
    eigenvalues of its colleague matrix, after dropping trailing coefficients of magnitude at
    most ``trim`` (noise below the tolerance would make the matrix ill-conditioned), each
    polished by Newton steps on the series that lower its value (at a multiple root,
    Newton's step amplifies rounding)."""
    d = np.array(c, dtype=float)
    d[0] -= level
    keep = np.flatnonzero(np.abs(d) > trim)
    if keep.size == 0 or keep[-1] == 0:  # a constant: no isolated roots
        return np.zeros(0)
    d = d[: keep[-1] + 1]
    z = cheb.chebroots(d)
    t = np.sort(np.real(z[(np.abs(np.imag(z)) <= ROOT_IMAG) & (np.abs(np.real(z)) < 1.0 + ROOT_IMAG)]))
    if not t.size:
        return t
    dd = cheb.chebder(d)
    val = cheb.chebval(t, d)
    for _ in range(3):  # Newton on the series, each step kept only where it lowers |value|
        slope = cheb.chebval(t, dd)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(slope != 0, val / slope, 0.0)
        new = np.where(np.abs(step) < 1e-3, t - step, t)
        v_new = cheb.chebval(new, d)
        better = np.abs(v_new) < np.abs(val)
        t, val = np.where(better, new, t), np.where(better, v_new, val)
    return np.sort(t[np.abs(t) < 1.0 - 1e-12])


def chebyshev_attitude_sets(ev: ArmAngleObjective, plane: ArmPlane, feasible: Mapping[GC, IntervalSet],
                            bound: float, resolution: tuple[float, float], n_steps: int,
                            xtol: float) -> dict[GC, IntervalSet]:
    """The arm angles of ``feasible`` (one task's sets per GC) whose ``|delta_q|`` (with
    ``n_steps`` integrator steps) is at most ``bound``, per GC (module docstring);
    ``resolution`` is (psi, joint) [rad] as in the Chebyshev search.

    Raises:
        InvalidArgumentError: A bound that is negative or not a number.
    """
    if not (bound >= 0.0) or np.isnan(bound):
        raise InvalidArgumentError("attitude_bound", bound, "a non-negative number")
    out: dict[GC, IntervalSet] = {g: IntervalSet() for g in feasible}
    live = {g: s for g, s in feasible.items() if not s.is_empty}
    if not live:
        return out
    if np.isinf(bound):
        out.update({g: IntervalSet(s.intervals, excluded=s.excluded) for g, s in live.items()})
        return out
    b2 = float(bound) ** 2

    def fun(psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        return np.asarray(ev(psi, gci, n_steps, False)[0])

    ip = sets_interpolants(None, plane, live, resolution, ATTITUDE_TOL, ev, n_steps)
    scale = max((float(np.abs(c).max()) for c in ip.coefficients), default=0.0)
    # Every piece's roots, in psi, polished on the objective itself before they cut the piece
    # into segments: a segment is judged by the objective at its middle, which must lie on
    # its side of the crossing.
    roots, r_piece = [], []
    pieces = zip(ip.lo, ip.hi, ip.gci, ip.coefficients, ip.unresolved, strict=True)
    for i, (a, b, g, c, bad) in enumerate(pieces):
        t = _sampled_roots(fun, a, b, g, b2) if bad else piece_roots(c, b2, ATTITUDE_TOL * scale)
        roots.append(0.5 * (a + b) + 0.5 * (b - a) * t)
        r_piece.append(np.full(t.size, i))
    x = np.concatenate(roots) if roots else np.zeros(0)
    which = np.concatenate(r_piece).astype(np.int64) if r_piece else np.zeros(0, np.int64)
    x = _polished(ev, x, ip.gci[which], ip.lo[which], ip.hi[which], b2, xtol, n_steps)
    s_lo, s_hi, s_g, r_lo, r_hi = [], [], [], [], []
    for i, (a, b, g) in enumerate(zip(ip.lo, ip.hi, ip.gci, strict=True)):
        cut = np.sort(x[which == i])
        edges = np.concatenate(([a], cut, [b]))
        s_lo.append(edges[:-1])
        s_hi.append(edges[1:])
        s_g.append(np.full(edges.size - 1, g))
        root = np.r_[False, np.ones(cut.size, bool), False]
        r_lo.append(root[:-1])
        r_hi.append(root[1:])
    seg_lo, seg_hi = np.concatenate(s_lo + [ip.points]), np.concatenate(s_hi + [ip.points])
    seg_g = np.concatenate(s_g + [ip.point_gci]).astype(np.int64)
    root_lo = np.concatenate(r_lo + [np.zeros(ip.points.size, bool)])
    root_hi = np.concatenate(r_hi + [np.zeros(ip.points.size, bool)])
    inside = fun(0.5 * (seg_lo + seg_hi), seg_g) <= b2
    for gc, s in live.items():
        k = gc_index(gc)
        mine = np.flatnonzero(inside & (seg_g == k))
        out[gc] = _joined(seg_lo[mine], seg_hi[mine], root_lo[mine], root_hi[mine], s)
    return out


def _sampled_roots(fun: Callable[[NDArray[np.float64], NDArray[np.int64]], NDArray[np.float64]],
                   a: float, b: float, g: int, b2: float) -> NDArray[np.float64]:
    """For a piece whose interpolant is unresolved (kept at MAX_DEPTH: no degree reached the
    tolerance, near a whirl of the joints): where ``f - b2`` changes sign between
    UNRESOLVED_SAMPLES + 1 equispaced samples of the objective itself, as t in (-1, 1) (the
    middle of each pair, polished on the objective like every root). A double crossing
    between two samples, under 1e-6 rad apart on such a piece, is not seen."""
    x = np.linspace(a, b, UNRESOLVED_SAMPLES + 1)
    f = fun(x, np.full(x.size, g)) - b2
    j = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    return np.clip((x[j] + x[j + 1] - (a + b)) / (b - a), -1.0, 1.0)


def _polished(ev: ArmAngleObjective, x: NDArray[np.float64], g: NDArray[np.int64], lo: NDArray[np.float64],
              hi: NDArray[np.float64], b2: float, xtol: float, n_steps: int) -> NDArray[np.float64]:
    """The roots x (columns g) polished on the objective, each within POLISH_HALF of itself
    and inside its piece [lo, hi]; a root without a sign change of ``f - b2`` there stays."""
    if not x.size:
        return x
    a, b = np.maximum(x - POLISH_HALF, lo), np.minimum(x + POLISH_HALF, hi)
    (f,) = ev(np.concatenate((a, b)), np.tile(g, 2), n_steps, False)
    ga, gb = f[: x.size] - b2, f[x.size:] - b2
    ok = np.sign(ga) * np.sign(gb) < 0
    out = x.copy()
    out[ok] = value_roots(ev, g[ok], a[ok], b[ok], ga[ok], gb[ok], b2, xtol, n_steps)
    return out


def _joined(lo: NDArray[np.float64], hi: NDArray[np.float64], root_lo: NDArray[np.bool_],
            root_hi: NDArray[np.bool_], feasible: IntervalSet) -> IntervalSet:
    """The segments as a set. An end that is not a root is a piece's end: where two such ends
    of one feasible interval are within the gaps at a singular point (2 SINGULAR_GAP) the
    segments are joined across it, and where one is that near its feasible interval's end it
    reaches the end. A root is never moved."""
    if not lo.size:
        return IntervalSet()
    near = 2.0 * SINGULAR_GAP + 1e-12
    iv = feasible.intervals
    own = np.clip(np.searchsorted(iv[:, 0], 0.5 * (lo + hi), side="right") - 1, 0, len(iv) - 1)
    lo = np.where(~root_lo & (lo - iv[own, 0] <= near), iv[own, 0], lo)
    hi = np.where(~root_hi & (iv[own, 1] - hi <= near), iv[own, 1], hi)
    order = np.argsort(lo, kind="stable")
    lo, hi, own, root_lo, root_hi = lo[order], hi[order], own[order], root_lo[order], root_hi[order]
    join = (lo[1:] - hi[:-1] <= near) & (own[1:] == own[:-1]) & ~root_hi[:-1] & ~root_lo[1:]
    lo = np.concatenate((lo[:1], lo[1:][~join]))
    hi = np.concatenate((hi[:-1][~join], hi[-1:]))
    return IntervalSet(np.stack((lo, hi), axis=1), excluded=feasible.excluded)
