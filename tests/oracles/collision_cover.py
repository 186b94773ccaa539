r"""The numpy oracle of the certified collision-free sets (frozen): the covering loop of
:mod:`armangle.collision.free` as it was before the native port, with the rate bounds and
body speeds it used, round by round over all open gaps at once. The distances, frames and
scene arrays are the package's own (:mod:`armangle.collision.model`), as is the IK.

Certificate: a pair at distance d at the midpoint psi_0 of a gap with g = d - clearance stays
farther than the clearance for ``|psi - psi_0| < (g - SLACK) / (v_a + v_b)`` when every pair
has g > SLACK (a free ball), and closer for ``|psi - psi_0| < (-g - SLACK) / (v_a + v_b)``
when one pair has g < -SLACK (a colliding ball); the rest of the gap is queried on, a gap
next to something not free down to ``tol``, a gap between free arcs down to FLOOR x tol, for
MAX_ROUNDS rounds at most.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armangle.arm.configurations import GC4_INDEX
from armangle.arm.feasible import FeasibleArmAngles
from armangle.arm.intervals import TWO_PI
from armangle.arm.kinematics import ik_from_plane
from armangle.arm.plane import ArmPlane, arm_plane
from armangle.collision.model import SceneArrays, pair_distances, scene_arrays, world_frames
from armangle.collision.scene import CollisionScene
from armangle.robots import SRSArm

__all__ = ["DISTANCE_SLACK", "FLOOR", "MAX_ROUNDS", "RATE_SLACK", "body_speeds", "cover", "joint_rate_bounds"]

_F = NDArray[np.float64]

DISTANCE_SLACK = 1e-12
FLOOR = 1e-3
MAX_ROUNDS = 200
RATE_SLACK = 1e-12


def sinusoid_range(a: _F, b: _F, c: _F, lo: _F, hi: _F) -> tuple[_F, _F]:
    """(min, max) of ``a sin + b cos + c`` over the arcs [lo, hi], widened by RATE_SLACK."""
    amp = np.hypot(a, b)
    top = np.arctan2(a, b)
    f_lo = a * np.sin(lo) + b * np.cos(lo) + c
    f_hi = a * np.sin(hi) + b * np.cos(hi) + c
    width = hi - lo
    has_max = np.mod(top - lo, TWO_PI) <= width
    has_min = np.mod(top + np.pi - lo, TWO_PI) <= width
    fmin = np.where(has_min, c - amp, np.minimum(f_lo, f_hi))
    fmax = np.where(has_max, c + amp, np.maximum(f_lo, f_hi))
    slack = RATE_SLACK * (amp + np.abs(c))
    return fmin - slack, fmax + slack


def _absmax(r: tuple[_F, _F]) -> _F:
    return np.maximum(np.abs(r[0]), np.abs(r[1]))


def _minsq(r: tuple[_F, _F]) -> _F:
    return np.where((r[0] <= 0.0) & (r[1] >= 0.0), 0.0, np.minimum(r[0] ** 2, r[1] ** 2))


def joint_rate_bounds(plane: ArmPlane, gc4: NDArray[np.int64], lo: _F, hi: _F) -> _F:
    """Bounds of |d theta / d psi| of joints 1, 2, 3, 5, 6, 7 over the arcs, shape (n, 6)."""
    coef = np.asarray(plane.coefficients).reshape(2, 6, 2, 3)[gc4]
    a, b, c = coef[..., 0], coef[..., 1], coef[..., 2]
    lo2, hi2 = lo[:, None, None], hi[:, None, None]
    val = sinusoid_range(a, b, c, lo2, hi2)
    der = sinusoid_range(-b, a, np.zeros_like(c), lo2, hi2)
    num_abs, den_abs = _absmax((val[0][..., 0], val[1][..., 0])), _absmax((val[0][..., 1], val[1][..., 1]))
    dnum, dden = _absmax((der[0][..., 0], der[1][..., 0])), _absmax((der[0][..., 1], der[1][..., 1]))
    floor = _minsq((val[0][..., 0], val[1][..., 0])) + _minsq((val[0][..., 1], val[1][..., 1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        tan = np.where(floor > 0.0, (dnum * den_abs + num_abs * dden) / floor, np.inf)
        top = np.minimum(num_abs ** 2, 1.0)
        cos = np.where(top < 1.0, dnum / np.sqrt(1.0 - top), np.inf)
    out = tan.copy()
    out[:, [1, 4]] = cos[:, [1, 4]]
    return out


def body_speeds(arrays: SceneArrays, rates: _F, hull: _F, frames: _F) -> _F:
    """Each body's speed bound [m/rad] over an arc, shape (n, n_bodies)."""
    factor = np.zeros((len(rates), 9))
    factor[:, 1] = rates[:, 0]
    factor[:, 2] = rates[:, 0] + rates[:, 1]
    factor[:, 5] = rates[:, 4] + rates[:, 5]
    factor[:, 6] = rates[:, 5]
    f = factor[:, arrays.frame]
    with np.errstate(invalid="ignore"):
        speed = np.where(arrays.rho > 0.0, f * arrays.rho, 0.0)
    turning = np.isin(arrays.frame, (3, 4))
    if turning.any():
        s, w = frames[:, 1, :3, 3], frames[:, 5, :3, 3]
        u = w - s
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        pts = hull[:, turning]
        rel = pts - s[:, None, None, :]
        along = np.einsum("nkpi,ni->nkp", rel, u)
        dist = np.sqrt(np.maximum(np.einsum("nkpi,nkpi->nkp", rel, rel) - along ** 2, 0.0))
        speed[:, turning] = dist.max(axis=-1) + arrays.radius[turning]
    return speed


def _initial_gaps(sets: list[FeasibleArmAngles], ks: list[int]) -> tuple[_F, ...]:
    rows = []
    for k, s in zip(ks, sets, strict=True):
        iv = s.intervals
        wraps = len(iv) > 0 and iv[0, 0] == -np.pi and iv[-1, 1] == np.pi
        for lo, hi in iv:
            cuts = [float(e) for e in s.excluded if lo < e < hi]
            ends = [float(lo), *cuts, float(hi)]
            for a, b in zip(ends[:-1], ends[1:], strict=True):
                left = 1.0 if (a == -np.pi and wraps and a == lo) else 0.0
                right = 1.0 if (b == np.pi and wraps and b == hi) else 0.0
                rows.append((k, a, b, left, right))
    arr = np.array(rows, dtype=float).reshape(-1, 5)
    return tuple(arr.T)


def cover(arm: SRSArm, scene: CollisionScene, pose: _F, sets: list[FeasibleArmAngles], ks: list[int],
          clearance: float, tol: float) -> tuple[dict[int, list[tuple[float, float]]], _F]:
    """The certified free pieces per GC index (unmerged) and the evaluations per GC index (8,)."""
    plane = arm_plane(arm, pose)
    arrays = scene_arrays(scene)
    pair_bodies = np.concatenate([arrays.cc, arrays.cb, arrays.cx])
    k_float, lo, hi, left, right = _initial_gaps(sets, ks)
    k = k_float.astype(np.int64)
    free: dict[int, list[tuple[float, float]]] = {kk: [] for kk in ks}
    evals = np.zeros(8)
    if not len(pair_bodies):
        for kk, s in zip(ks, sets, strict=True):
            free[kk] = [(float(a), float(b)) for a, b in s.intervals]
        return free, evals
    for _ in range(MAX_ROUNDS):
        if not len(k):
            break
        mid = 0.5 * (lo + hi)
        gcs = np.unique(k)
        sol = ik_from_plane(arm, plane, mid, [int(g) for g in gcs])
        q = sol.q[np.arange(len(k)), np.searchsorted(gcs, k)]
        frames = world_frames(scene, q)
        dist, hull = pair_distances(scene, frames)
        rates = joint_rate_bounds(plane, GC4_INDEX[k], lo, hi)
        speed = body_speeds(arrays, rates, hull, frames)
        v = speed[:, pair_bodies[:, 0]] + speed[:, pair_bodies[:, 1]]
        g = dist - clearance
        evals += np.bincount(k, minlength=8)
        is_free = (g > DISTANCE_SLACK).all(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            r_free = np.where(v > 0, (g - DISTANCE_SLACK) / v, np.inf).min(axis=1)
            hit = np.where(v > 0, (-g - DISTANCE_SLACK) / v, np.inf)
            r_hit = np.where(g < -DISTANCE_SLACK, hit, 0.0).max(axis=1)
        radius = np.where(is_free, r_free, r_hit)
        radius = np.where(np.isnan(radius), 0.0, radius)
        a, b = np.maximum(lo, mid - radius), np.minimum(hi, mid + radius)
        cls = is_free.astype(float)
        for kk, pa, pb in zip(k[is_free & (b > a)], a[is_free & (b > a)], b[is_free & (b > a)], strict=True):
            free[int(kk)].append((float(pa), float(pb)))
        k2 = np.concatenate([k, k])
        lo2, hi2 = np.concatenate([lo, b]), np.concatenate([a, hi])
        left2, right2 = np.concatenate([left, cls]), np.concatenate([cls, right])
        floor = np.where((left2 > 0) & (right2 > 0), FLOOR * tol, tol)
        keep = (hi2 - lo2) > floor
        k, lo, hi, left, right = k2[keep], lo2[keep], hi2[keep], left2[keep], right2[keep]
    return free, evals
