"""The nearest solution of a pose in the stretched (folded) elbow window over its bends
(docs/singular.md, "Inside the window"): :func:`window_nearest`."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from armangle import _core
from armangle.arm.configurations import GC_SIGNS
from armangle.arm.window import BEND_MAX, Window, cached_window
from armangle.robots import SRSArm

__all__ = ["NEAREST_STEPS", "NEAR_SPECIAL", "window_nearest"]


#: Golden-section steps of the bend of the nearest solution about the best table bend
#: (a bracket of two strips, 4.4e-8 rad, shrinks to ~1e-16 rad in 40; 1e-8 to 4e-17).
NEAREST_STEPS = 60
#: Offsets [rad] of the bends tried about a side-singular bend, 1e-16 .. 1e-8.
NEAR_SPECIAL = 10.0 ** np.arange(-16.0, -7.5, 0.5)


def _found_candidates(win: Window, seed: NDArray[np.float64], max_d2: float, gap: float) -> list[tuple]:
    """Kernel-like tuples of the solutions at the ends and midpoints of the pieces of each
    GC's set found between the table bends (:meth:`Window.sets`: corners and isolated
    members, which no table bend has), each at the oracle's bend."""
    win.sets()
    out: list[tuple] = []
    # the side-singular points of the special bends, at the split nearest the seed
    seed_dh = win.arm.dh_from_joints(seed)[None]
    for m in np.nonzero(np.isin(win.bends, win.special))[0]:
        for k in range(8):
            psi = win.planes.singular[m, 0 if GC_SIGNS[k][1] > 0 else 1]
            psi = psi[np.isfinite(psi)]
            if not len(psi):
                continue
            q = win.ik(win.planes, np.full(len(psi), m, dtype=np.int64), psi, k, seed_dh)
            d2 = ((q - seed) ** 2).sum(-1)
            for i in np.nonzero((win.margin(q) >= 0.0).all(-1) & (d2 <= max_d2))[0]:
                out.append((q[i], k, float(psi[i]), float(d2[i]), gap, 0, 0, 0))
    for k, iv in win.found.items():
        if not len(iv):
            continue
        psi = np.concatenate([iv[:, 0], iv[:, 1], iv.mean(axis=1)])
        ok, bend = win.oracle(psi, k)
        if not ok.any():
            continue
        q = win.at_bends(bend[ok], psi[ok], k)
        d2 = ((q - seed) ** 2).sum(-1)
        for i in np.nonzero(d2 <= max_d2)[0]:
            out.append((q[i], k, float(psi[ok][i]), float(d2[i]), gap, 0, 0, 0))
    return out


def window_nearest(arm: SRSArm, pose: NDArray[np.float64], seed: NDArray[np.float64],
                   pack: NDArray[np.float64], max_d2: float, gap: float, fpack: NDArray[np.float64],
                   ja: tuple) -> tuple:
    """The nearest solution of a window pose (4, 4) to a seed (7,) over the bends: the
    certified search over psi (``_core.nearest_certified_one``) at every table bend, the
    solutions of the pieces of the sets found between table bends (``fpack`` and ``ja``:
    the limits as :class:`Window` takes them), then a golden-section search of the bend
    between the best table bend's neighbours. Returns the
    kernel's tuple (q, GC index, psi, squared distance, gap, status, ...) of the best bend:
    the gap is that search's over psi at its bend; over the bend it is a search, not a
    certificate (docs/singular.md)."""
    win = cached_window(arm, pose, fpack, ja)
    table = win.bends
    runs = [_core.nearest_certified_one(pose, seed, pack, max_d2, gap, bend=float(b)) for b in table]
    runs += _found_candidates(win, seed, max_d2, gap)
    d2 = np.array([r[3] for r in runs])
    best = runs[int(np.argmin(d2))]
    m = int(np.argmin(d2[:len(table)]))
    if best[3] == 0.0:
        return best
    brackets = [(float(table[max(m - 1, 0)]), float(table[min(m + 1, len(table) - 1)]))]
    if not np.isfinite(d2[m]):
        brackets = []
    # near a side singular point theta_1 (theta_5) sweeps up to pi within ~1e-9 of its bend:
    # bends log-spaced about it, and the golden section between the best one's neighbours
    for t0 in win.special:
        offsets = np.concatenate([-NEAR_SPECIAL[::-1], [0.0], NEAR_SPECIAL])
        ts = np.clip(t0 + offsets, 0.0, BEND_MAX)
        near = [_core.nearest_certified_one(pose, seed, pack, max_d2, gap, bend=float(t)) for t in ts]
        i = int(np.argmin([r[3] for r in near]))
        if near[i][3] < best[3]:
            best = near[i]
        brackets.append((float(ts[max(i - 1, 0)]), float(ts[min(i + 1, len(ts) - 1)])))
    for a, b in brackets:
        r = _golden(lambda t: _core.nearest_certified_one(pose, seed, pack, max_d2, gap, bend=t), a, b)
        if r[3] < best[3]:
            best = r
    return best


def _golden(run: object, a: float, b: float) -> tuple:
    """The least (by squared distance) of the kernel's answers met by a golden-section
    search of ``run(t)`` (NEAREST_STEPS steps) on [a, b]."""
    ratio = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    rc, rd = run(c), run(d)  # type: ignore[operator]
    best = rc if rc[3] <= rd[3] else rd
    for _ in range(NEAREST_STEPS):
        if rc[3] < rd[3]:
            b, d, rd = d, c, rc
            c = b - ratio * (b - a)
            rc = run(c)  # type: ignore[operator]
        else:
            a, c, rc = c, d, rd
            d = a + ratio * (b - a)
            rd = run(d)  # type: ignore[operator]
        for r in (rc, rd):
            if r[3] < best[3]:
                best = r
    return best
