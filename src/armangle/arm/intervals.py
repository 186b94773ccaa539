"""Sets of arm angles: finite unions of closed intervals on the circle (-pi, pi].

An :class:`IntervalSet` holds sorted, disjoint closed intervals ``[lo, hi]`` with
``-pi <= lo <= hi <= pi``, less a finite set of isolated excluded points. The angles
-pi and pi are the same point: an arc that passes through pi is stored as the two
pieces ``[lo, pi]`` and ``[-pi, hi]``, and :meth:`IntervalSet.arcs` joins them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.exceptions import InvalidArgumentError

__all__ = ["MEMBER_TOL", "TWO_PI", "IntervalSet", "grid_minimize", "member", "wrap_angle"]

#: A full turn [rad].
TWO_PI = 2.0 * np.pi
#: Default tolerance of membership tests [rad]: interval endpoints are roots of
#: a sin + b cos = k computed to a few ulps; 1e-9 rad is far above that and far
#: below anything a joint could resolve.
MEMBER_TOL = 1e-9


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Angles [rad] moved by multiples of 2 pi into (-pi, pi]."""
    a = np.asarray(angle, dtype=float)
    out = np.mod(a + np.pi, TWO_PI) - np.pi
    return np.where(out == -np.pi, np.pi, out)


_Set = TypeVar("_Set", bound="IntervalSet")


def _circ_dist(a: NDArray[np.float64], b: NDArray[np.float64] | float) -> NDArray[np.float64]:
    return np.abs(wrap_angle(a - b))


class IntervalSet:
    """A union of closed intervals of arm angles in (-pi, pi], less isolated points.

    Iterating gives the sorted ``(lo, hi)`` pairs in radians.

    Args:
        intervals: Pairs (lo, hi) with -pi <= lo <= hi <= pi, in any order; they are
            sorted and overlapping or touching ones are merged.
        excluded: Isolated points removed from the set [rad].

    Examples:
        >>> import numpy as np
        >>> from armangle import IntervalSet
        >>> s = IntervalSet([(-1.0, -0.5), (0.25, 1.0)])
        >>> print(s, f'{s.measure:.2f}')
        IntervalSet(deg [-57.296, -28.648] U [14.324, 57.296]; measure 71.620 deg) 1.25
        >>> print(0.5 in s, 0.0 in s, s.nearest(0.0))
        True False 0.25
    """

    __slots__ = ("_iv", "_ex")

    def __init__(self, intervals: ArrayLike | Iterable[tuple[float, float]] = (),
                 excluded: ArrayLike = ()) -> None:
        if not isinstance(intervals, np.ndarray):
            # any other input is an iterable of pairs (a scalar fails here as before)
            intervals = list(cast("Iterable[tuple[float, float]]", intervals))
        iv = np.asarray(intervals, dtype=float)
        iv = iv.reshape(-1, 2)
        if iv.size:
            if not np.isfinite(iv).all():
                raise InvalidArgumentError("intervals", iv.tolist(), "finite endpoints")
            if (iv[:, 0] > iv[:, 1]).any():
                raise InvalidArgumentError("intervals", iv[iv[:, 0] > iv[:, 1]].tolist(),
                                           "lo <= hi in each interval")
            if (iv < -np.pi - 1e-12).any() or (iv > np.pi + 1e-12).any():
                raise InvalidArgumentError("intervals", iv.tolist(),
                                           "endpoints in [-pi, pi] (from_arcs takes wrapped arcs)")
            iv = np.clip(iv, -np.pi, np.pi)
            iv = _merge(iv[np.argsort(iv[:, 0], kind="stable")])
        ex = np.unique(wrap_angle(np.asarray(excluded, dtype=float).ravel()))
        self._iv = iv
        self._iv.setflags(write=False)
        # Only points inside the intervals matter.
        self._ex = ex[member(iv, ex, 0.0)] if ex.size else ex
        self._ex.setflags(write=False)

    @classmethod
    def from_sorted(cls: type[_Set], intervals: NDArray[np.float64], excluded: NDArray[np.float64]) -> _Set:
        """Build from already sorted, merged, in-range arrays, taking them as they are
        (no checks, no copies: for the library's own exact results)."""
        obj = cls.__new__(cls)
        obj._iv = intervals
        obj._ex = excluded
        return obj

    @classmethod
    def full(cls) -> IntervalSet:
        """The whole circle."""
        return cls([(-np.pi, np.pi)])

    @classmethod
    def empty(cls) -> IntervalSet:
        """The empty set."""
        return cls()

    @classmethod
    def from_arcs(cls, arcs: Iterable[tuple[float, float]]) -> IntervalSet:
        """Build from arcs (start, end) traversed counter-clockwise, so that
        ``start > end`` (after wrapping) means an arc through pi."""
        pieces = []
        for start, end in arcs:
            s, e = float(wrap_angle(start)), float(wrap_angle(end))
            if s <= e:
                pieces.append((s, e))
            else:
                pieces += [(s, np.pi), (-np.pi, e)]
        return cls(pieces)

    # -- views -----------------------------------------------------------
    @property
    def intervals(self) -> NDArray[np.float64]:
        """The intervals, shape (k, 2) [rad] (read-only)."""
        return self._iv

    @property
    def excluded(self) -> NDArray[np.float64]:
        """Isolated excluded points inside the intervals [rad] (read-only)."""
        return self._ex

    def __iter__(self) -> Iterator[tuple[float, float]]:
        return ((float(lo), float(hi)) for lo, hi in self._iv)

    def __len__(self) -> int:
        return len(self._iv)

    def __bool__(self) -> bool:
        return self.measure > 0.0 or len(self._iv) > 0

    @property
    def is_empty(self) -> bool:
        """True when the set has no member."""
        return len(self._iv) == 0

    @property
    def is_full(self) -> bool:
        """True when the set is the whole circle (excluded points aside)."""
        return len(self._iv) == 1 and self._iv[0, 0] == -np.pi and self._iv[0, 1] == np.pi

    @property
    def measure(self) -> float:
        """Total length [rad]."""
        return float((self._iv[:, 1] - self._iv[:, 0]).sum())

    def arcs(self) -> list[tuple[float, float]]:
        """The set as maximal arcs on the circle: like iteration, but an arc through
        pi is one pair (start, end) with start > end."""
        pieces = list(self)
        if len(pieces) >= 2 and pieces[0][0] == -np.pi and pieces[-1][1] == np.pi:
            return [(pieces[-1][0], pieces[0][1])] + pieces[1:-1]
        return pieces

    def degrees(self) -> list[tuple[float, float]]:
        """The intervals in degrees [deg]."""
        return [(float(np.degrees(lo)), float(np.degrees(hi))) for lo, hi in self]

    # -- membership --------------------------------------------------------
    def contains(self, arm_angle: ArrayLike, tol: float = MEMBER_TOL) -> NDArray[np.bool_]:
        """Vectorized membership of angles [rad] (any real values; wrapped first), within
        ``tol`` [rad]."""
        psi = wrap_angle(arm_angle)
        inside = member(self._iv, psi, tol)
        if self._ex.size:
            near_ex = (_circ_dist(psi[..., None], self._ex) <= tol).any(axis=-1)
            inside &= ~near_ex
        return inside

    def __contains__(self, arm_angle: object) -> bool:
        return bool(self.contains(float(arm_angle)))  # type: ignore[arg-type]

    def nearest(self, arm_angle: float) -> float:
        """The member nearest to ``arm_angle`` [rad] along the circle.

        An excluded point is never returned: at one, the nearest member is taken
        1e-6 rad to its side (the infimum itself is not a member).

        Raises:
            ValueError: The set is empty.
        """
        if self.is_empty:
            raise InvalidArgumentError("set", "empty", "a non-empty IntervalSet for nearest()")
        psi = float(wrap_angle(arm_angle))
        if member(self._iv, np.array(psi), 0.0):
            best = psi
        else:
            ends = self._iv.ravel()
            best = float(ends[np.argmin(_circ_dist(ends, psi))])
        if self._ex.size and (_circ_dist(self._ex, best) < 1e-6).any():
            for cand in (best + 1e-6, best - 1e-6):
                if self.contains(cand, tol=0.0):
                    return float(wrap_angle(cand))
        return best

    # -- algebra -------------------------------------------------------------
    def union(self, other: IntervalSet) -> IntervalSet:
        """Union; a point excluded from one set stays out only if the other lacks it."""
        iv = np.concatenate([self._iv, other._iv])
        ex = [p for p in self._ex if not other.contains(p, tol=0.0)]
        ex += [p for p in other._ex if not self.contains(p, tol=0.0)]
        return IntervalSet(iv, ex)

    def intersection(self, other: IntervalSet) -> IntervalSet:
        """Intersection; excluded points of either set stay excluded."""
        a, b = self._iv, other._iv
        if not len(a) or not len(b):
            return IntervalSet()
        lo = np.maximum(a[:, None, 0], b[None, :, 0])
        hi = np.minimum(a[:, None, 1], b[None, :, 1])
        keep = lo <= hi
        return IntervalSet(np.stack([lo[keep], hi[keep]], -1), np.concatenate([self._ex, other._ex]))

    def complement(self) -> IntervalSet:
        """Closure of the complement on the circle (excluded points are ignored)."""
        if self.is_empty:
            return IntervalSet.full()
        ends = np.concatenate([[-np.pi], self._iv.ravel(), [np.pi]]).reshape(-1, 2)
        return IntervalSet(ends[ends[:, 0] < ends[:, 1]])

    __or__ = union
    __and__ = intersection

    def isclose(self, other: IntervalSet, tol: float = MEMBER_TOL) -> bool:
        """Same intervals (endpoints within ``tol`` [rad]) and same excluded points."""
        return (
            self._iv.shape == other._iv.shape
            and bool(np.allclose(self._iv, other._iv, rtol=0.0, atol=tol))
            and self._ex.shape == other._ex.shape
            and bool(np.allclose(self._ex, other._ex, rtol=0.0, atol=tol))
        )

    def grid(self, step: float) -> NDArray[np.float64]:
        """Points in the set [rad] spaced at most ``step`` [rad] apart, endpoints included.

        Raises:
            InvalidArgumentError: ``step`` is not a positive finite number.
        """
        if not (np.isfinite(step) and step > 0):
            raise InvalidArgumentError("step", step, "a positive finite number of radians")
        pts = []
        for lo, hi in self._iv:
            n = max(int(np.ceil((hi - lo) / step)), 1)
            pts.append(np.linspace(lo, hi, n + 1))
        if not pts:
            return np.empty(0)
        out = np.concatenate(pts)
        return out[self.contains(out, tol=0.0)] if self._ex.size else out

    def __repr__(self) -> str:
        if self.is_empty:
            return f"{type(self).__name__}(empty)"
        body = " U ".join(f"[{np.degrees(lo):.3f}, {np.degrees(hi):.3f}]" for lo, hi in self._iv)
        ex = ""
        if self._ex.size:
            ex = ", excluding " + ", ".join(f"{np.degrees(p):.3f}" for p in self._ex)
        return f"{type(self).__name__}(deg {body}{ex}; measure {np.degrees(self.measure):.3f} deg)"


def _merge(iv: NDArray[np.float64]) -> NDArray[np.float64]:
    """Merge sorted intervals that overlap or touch."""
    out = [list(iv[0])]
    for lo, hi in iv[1:]:
        if lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return np.array(out, dtype=float)


def member(iv: NDArray[np.float64], psi: NDArray[np.float64], tol: float) -> NDArray[np.bool_]:
    """psi (in [-pi, pi], [rad]) in any interval of iv [rad] within ``tol`` [rad], with -pi
    and pi identified.

    ``iv`` has shape (..., K, 2), NaN-padded rows never match; its leading axes
    broadcast against psi's.
    """
    psi = np.asarray(psi, dtype=float)
    if iv.shape[-2] == 0:
        return np.zeros(np.broadcast_shapes(psi.shape, iv.shape[:-2]), dtype=bool)
    p = psi[..., None]
    inside = ((p >= iv[..., 0] - tol) & (p <= iv[..., 1] + tol)).any(axis=-1)
    # The same point seen from the other end of (-pi, pi].
    alt = np.where(psi > 0, psi - TWO_PI, psi + TWO_PI)[..., None]
    inside |= ((alt >= iv[..., 0] - tol) & (alt <= iv[..., 1] + tol)).any(axis=-1)
    # a 0-d result is a numpy bool, which acts as a 0-d array wherever this is used
    return cast("NDArray[np.bool_]", inside)


def grid_minimize(cost: Callable[[NDArray[np.float64]], NDArray[np.float64]], admissible: IntervalSet,
                  step: float, xtol: float = 1e-10) -> tuple[float, float]:
    """The minimum over ``admissible`` of a vectorized cost of psi: the best point of a
    grid no coarser than ``step`` (endpoints included), refined by a bounded scalar
    search between its grid neighbours; a refined point is kept only when it is better
    and a member of the set.

    Args:
        cost: psi (n,) [rad] -> cost (n,).
        admissible: A non-empty set of arm angles.
        step: Grid spacing [rad].
        xtol: Tolerance of the refinement [rad].

    Returns:
        (psi, cost) of the best point found.
    """
    grid = admissible.grid(step)
    values = cost(grid)
    i = int(np.argmin(values))
    best, best_f = float(grid[i]), float(values[i])
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    if hi > lo:
        from scipy.optimize import minimize_scalar  # here: importing scipy.optimize costs 0.3 s

        res = minimize_scalar(lambda p: float(cost(np.array([p]))[0]), bounds=(lo, hi), method="bounded",
                              options={"xatol": xtol})
        if res.fun < best_f and admissible.contains(res.x, tol=0.0):
            best, best_f = float(res.x), float(res.fun)
    return best, best_f
