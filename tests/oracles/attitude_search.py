"""The numpy oracle of the attitude-bound sets (:func:`armangle.search.attitude.chebyshev_attitude_sets`):
the same sets from the numpy search's interpolants (the roots, polish and joins are the
package's own)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from armangle.arm.configurations import GC, gc_index
from armangle.arm.intervals import IntervalSet
from armangle.arm.plane import ArmPlane
from armangle.exceptions import InvalidArgumentError
from armangle.search.attitude import ATTITUDE_TOL, _joined, _polished, _sampled_roots, piece_roots
from armangle.space.objective import ArmAngleObjective

from .chebyshev import chebyshev_interpolants
from .disturbance_search import joint_spacing, search_intervals

__all__ = ["chebyshev_attitude_sets"]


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
    lo, hi, col, cuts = search_intervals(plane, [live])

    def fun(psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        return np.asarray(ev(psi, gci, n_steps, False)[0])

    ip = chebyshev_interpolants(fun, lo, hi, col, cuts, ATTITUDE_TOL, resolution[0],
                                spacing=joint_spacing(plane, *resolution))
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
