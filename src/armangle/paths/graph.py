r"""The discretized band of a path (:mod:`armangle.paths.band`) as a graph, and the exact one-step
admissible sets that refine it (used by :func:`armangle.paths.plan.plan_path` and
:func:`armangle.track`).

* **States.** Every feasible interval of every pose and GC is sampled, endpoints included,
  no coarser than ``resolution`` in psi; then every pair of neighbouring samples whose joints
  differ by more than ``joint_resolution`` (any joint) gets its midpoint, repeatedly, up to
  ``depth`` times, so that near a singular join, where the joints turn fast, the states are
  dense in joint space too. A joint whose range exceeds 2 pi contributes each of its in-limit
  representatives as its own state.
* **Splits.** Where theta_2 (theta_6) is singular only the sum (difference) of theta_1 and
  theta_3 (theta_5, theta_7) is fixed: a state there stands for a segment of joint vectors
  at one arm angle, and up to :data:`SPLITS` of them become states.
* **Edges.** Between consecutive poses, every pair of states whose joints differ by at most
  the step bound, joint by joint (tested exactly on the computed joints; no tolerance). A GC
  change within the bound is a continuous move of the joints, which happens only near the
  joins of the band; no other family switch can satisfy the bound.
* **Exact step sets.** From one joint vector, the arm angles of a pose admissible within the
  bound are the feasible set with each joint's limits narrowed to ``q_prev +- step``: a
  closed form (:func:`armangle.arm.feasible.feasible_from_plane`), so whether a pose can follow
  a state is decided exactly, and the smallest bound that admits it is found by bisection on
  exact sets.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle import _core
from armangle.arm.configurations import GC4_INDEX
from armangle.arm.feasible import feasible_from_plane
from armangle.arm.intervals import TWO_PI, IntervalSet
from armangle.arm.kinematics import joint_args
from armangle.arm.plane import ArmPlane
from armangle.paths.band import FeasibleBand
from armangle.robots import JointLimits, SRSArm

__all__ = [
    "DEPTH",
    "JOINT_RESOLUTION",
    "RESOLUTION",
    "SPLITS",
    "States",
    "MARGIN_TOL",
    "admissible_states",
    "best_per_target",
    "clear_of_singular",
    "joints_at",
    "min_step_factor",
    "sample_band",
    "step_pairs",
]

#: Default psi spacing of the states [rad].
#: The native IK's limit-check slack and the singular-point tolerance [rad] (cpp/ik.hpp,
#: cpp/singular.hpp).
LIMIT_TOL = float(_core.ik_constants()["LIMIT_TOL"])
SINGULAR_TOL = float(_core.singular_constants()["SINGULAR_TOL"])
RESOLUTION = np.radians(0.5)
#: Default joint spacing of neighbouring states, as a share of the step bound.
JOINT_RESOLUTION = 0.25
#: Default number of midpoint rounds.
DEPTH = 16
#: Most splits of a singular state (:func:`_split_variants`).
SPLITS = 64
#: The GC indices of each GC4 (elbow sign).
_GCS_OF_GC4 = tuple(tuple(int(g) for g in np.flatnonzero(GC4_INDEX == e)) for e in (0, 1))
#: Most split states per pose and side (:func:`_split_variants`).
SPLIT_BUDGET = 4096
#: Pairs examined at once in :func:`step_pairs` (memory bound).
_CHUNK = 4_000_000


class States(NamedTuple):
    """Sampled states: pose index, GC index (into ``GCS``), psi [rad] and joints [rad]."""

    pose: NDArray[np.int64]
    gc: NDArray[np.int64]
    psi: NDArray[np.float64]
    q: NDArray[np.float64]

    @property
    def size(self) -> int:
        """Number of states."""
        return int(self.psi.shape[0])

    def take(self, idx: NDArray[np.int64] | NDArray[np.bool_]) -> States:
        """The states at ``idx``."""
        return States(self.pose[idx], self.gc[idx], self.psi[idx], self.q[idx])

    @staticmethod
    def concat(parts: list[States]) -> States:
        """The states of all parts, in order."""
        if not parts:
            return States(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 7)))
        return States(*(np.concatenate([getattr(p, f) for p in parts]) for f in States._fields))


def joints_at(arm: SRSArm, plane: ArmPlane, idx: NDArray[np.int64], psi: NDArray[np.float64],
              gci: NDArray[np.int64], limits: JointLimits | None = None,
              seed: NDArray[np.float64] | None = None) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Joints [rad] (M, 7) at entries (plane ``idx``, psi, GC index) and whether each is
    within ``limits`` (which also pick a wide joint's representative), one kernel call per GC.
    ``seed`` (7,) [rad] picks the split of theta_1 +- theta_3 at singular points (the one
    nearest it; default the rule of :func:`armangle.arm.kinematics.ik_from_plane`)."""
    f = np.ascontiguousarray
    arrays = (f(plane.coefficients).reshape(-1, 2, 6, 2, 3),
              f(plane.split_coefficients).reshape(-1, 2, 6, 2, 3),
              f(plane.singular).reshape(-1, 2, 4), f(plane.degenerate).reshape(-1, 2, 2),
              f(plane.theta4).reshape(-1, 2), f(plane.status).reshape(-1))
    q, within = np.empty((len(psi), 7)), np.zeros(len(psi), dtype=bool)
    ja = joint_args(arm, limits)
    seeds = np.zeros((1, 7)) if seed is None else arm.dh_from_joints(seed)[None]
    for g in np.unique(gci):
        m = np.flatnonzero(gci == g)
        qg, _, wg = _core.ik_from_planes(*arrays, f(idx[m], dtype=np.int64), f(psi[m], dtype=float),
                                         np.array([g], dtype=np.int64), *ja,
                                         f(np.repeat(seeds, m.size, axis=0)), seed is not None)
        q[m], within[m] = qg[:, 0], wg[:, 0]
    return q, within


def _representatives(arm: SRSArm, states: States, limits: JointLimits) -> States:
    """Each state once per in-limit 2 pi representative of its wide joints."""
    for j in np.flatnonzero(limits.upper - limits.lower > TWO_PI):
        parts = [states]
        turns = int(np.ceil((limits.upper[j] - limits.lower[j]) / TWO_PI))
        for shift in TWO_PI * np.array([k for k in range(-turns, turns + 1) if k]):
            v = states.q[:, j] + shift
            m = np.flatnonzero((v >= limits.lower[j]) & (v <= limits.upper[j]))
            if m.size:
                alt = states.take(m)
                alt.q[:, j] += shift
                parts.append(alt)
        states = States.concat(parts)
    return states


def _split_variants(arm: SRSArm, states: States, limits: JointLimits, spacing: float) -> States:
    """The states plus, where theta_2 or theta_6 is singular (|sin| <= SINGULAR_TOL), the other
    splits of the fixed sum theta_1 + theta_3 (difference at pi; likewise theta_5, theta_7)
    within ``limits``: up to :data:`SPLITS` of them (fewer where a pose has many singular
    states, :data:`SPLIT_BUDGET`), evenly over the admissible range and no farther apart than
    ``spacing`` where that allows. The pose is unchanged by a split but for
    the residual tilt (<= 1e-12 times the split's change)."""
    theta = arm.dh_from_joints(states.q)
    parts = [states]
    for a, b, c in ((0, 1, 2), (4, 5, 6)):
        idx = np.flatnonzero(np.abs(np.sin(theta[:, b])) <= SINGULAR_TOL)
        if not idx.size:
            continue
        flip = np.where(np.cos(theta[idx, b]) > 0, -1.0, 1.0)  # theta_c moves by flip * t
        # q_a moves by sign_a t, q_c by sign_c flip t; each within its limits.
        rate = np.stack([np.full(idx.size, arm.joint_sign[a]), arm.joint_sign[c] * flip], axis=1)
        room_lo = np.stack([limits.lower[a] - states.q[idx, a], limits.lower[c] - states.q[idx, c]], axis=1)
        room_hi = np.stack([limits.upper[a] - states.q[idx, a], limits.upper[c] - states.q[idx, c]], axis=1)
        t_lo = np.where(rate > 0, room_lo, -room_hi).max(axis=1)
        t_hi = np.where(rate > 0, room_hi, -room_lo).min(axis=1)
        keep = t_hi > t_lo
        idx, rate, t_lo, t_hi = idx[keep], rate[keep], t_lo[keep], t_hi[keep]
        if not idx.size:
            continue
        # At most SPLIT_BUDGET split states per pose and side: on a degenerate side (theta_2 = 0
        # at every arm angle) every state is singular, and psi already spans the family.
        _, inverse, counts = np.unique(states.pose[idx], return_inverse=True, return_counts=True)
        cap = np.clip(SPLIT_BUDGET // counts[inverse], 2, SPLITS)
        n = np.clip(np.ceil((t_hi - t_lo) / spacing).astype(np.int64) + 1, 2, cap)
        rows = np.repeat(np.arange(idx.size), n)
        pos = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        t = t_lo[rows] + (t_hi - t_lo)[rows] * pos / (n[rows] - 1)
        alt = states.take(idx[rows])
        alt.q[:, a] += rate[rows, 0] * t
        alt.q[:, c] += rate[rows, 1] * t
        parts.append(alt)
    return States.concat(parts)


def _jumps(q: NDArray[np.float64], wide: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Largest joint change between consecutive rows, a wide joint's modulo 2 pi, (M - 1,)."""
    d = np.diff(q, axis=0)
    d[:, wide] = np.remainder(d[:, wide] + np.pi, TWO_PI) - np.pi
    return np.asarray(np.abs(d).max(axis=1, initial=0.0))


def sample_band(arm: SRSArm, band: FeasibleBand, resolution: float, joint_resolution: float,
                depth: int = DEPTH, limits: JointLimits | None = None,
                reach: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
                slack: NDArray[np.float64] | float = 0.0) -> States:
    """The states of the band (module docstring), sorted by pose.

    With ``reach = (q_start, step)`` only states that a path from ``q_start`` with steps of at
    most ``step`` can reach are kept: at pose k every joint within ``(k + 1) step`` of its start
    value (a necessary condition, so no reachable state is lost), and midpoints are inserted
    only in cells with an end inside that box (widened by ``slack`` [rad], per joint or one,
    when the path may start anywhere within it)."""
    lim = limits or arm.joint_limits
    iv, count = band.sets.intervals, band.sets.count
    k_idx, g_idx, i_idx = np.nonzero(np.arange(iv.shape[-2]) < count[..., None])
    lo, hi = iv[k_idx, g_idx, i_idx, 0], iv[k_idx, g_idx, i_idx, 1]
    n = np.ceil((hi - lo) / resolution).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(lo)), n)
    pos = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    psi = lo[seg] + (hi - lo)[seg] * pos / np.maximum(n[seg] - 1, 1)
    # Every algorithmic singular point in a GC's set is a state (a segment of its own), whose
    # splits become states below: the grid rarely lands on one.
    pk, pe, ps = np.nonzero(np.isfinite(band.sets.singular))
    sk, sp = np.repeat(pk, 4), np.repeat(band.sets.singular[pk, pe, ps], 4)
    sg = np.array([g for e in pe for g in _GCS_OF_GC4[e]], dtype=np.int64)
    member = band.contains(sk, sp, sg) if sk.size else np.zeros(0, dtype=bool)
    k_idx = np.r_[k_idx, sk[member]]
    g_idx = np.r_[g_idx, sg[member]]
    seg = np.r_[seg, len(lo) + np.arange(int(member.sum()))]
    psi = np.r_[psi, sp[member]]
    q, _ = joints_at(arm, band.plane, k_idx[seg], psi, g_idx[seg], lim)
    wide = lim.upper - lim.lower > TWO_PI

    def inside(pose: NDArray[np.int64], q: NDArray[np.float64],
               joints: NDArray[np.bool_]) -> NDArray[np.bool_]:
        if reach is None:
            return np.ones(len(q), dtype=bool)
        radius = (pose[:, None] + 1.0) * reach[1] + slack
        return np.asarray((~joints | (np.abs(q - reach[0]) <= radius)).all(axis=1))

    for _ in range(depth):
        near = inside(k_idx[seg], q, ~wide)
        coarse = np.flatnonzero((seg[1:] == seg[:-1]) & (_jumps(q, wide) > joint_resolution)
                                & (np.diff(psi) > 1e-13) & (near[1:] | near[:-1]))
        if not coarse.size:
            break
        mid_seg, mid_psi = seg[coarse], 0.5 * (psi[coarse] + psi[coarse + 1])
        mid_q, _ = joints_at(arm, band.plane, k_idx[mid_seg], mid_psi, g_idx[mid_seg], lim)
        seg, psi, q = np.r_[seg, mid_seg], np.r_[psi, mid_psi], np.vstack([q, mid_q])
        order = np.lexsort((psi, seg))
        seg, psi, q = seg[order], psi[order], q[order]
    states = _split_variants(arm, States(k_idx[seg], g_idx[seg], psi, q), lim, joint_resolution)
    # At a singular point inside an interval the kernel's own split may leave the limits
    # (its in-limit splits are among the variants): such states go.
    within = (states.q >= lim.lower - LIMIT_TOL) & (states.q <= lim.upper + LIMIT_TOL)
    states = states.take(np.asarray(within.all(axis=1)))
    states = _representatives(arm, states, lim)
    states = states.take(inside(states.pose, states.q, np.ones(7, dtype=bool)))
    return states.take(np.argsort(states.pose, kind="stable"))


def step_pairs(q_from: NDArray[np.float64], q_to: NDArray[np.float64],
               step: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Every pair (i, j) with ``|q_to[j] - q_from[i]| <= step`` joint by joint, sorted by j.

    The states ``q_from`` are sorted along the joint that spreads most relative to its
    bound; each target's window along that joint is found by bisection and only the pairs
    inside it are tested on all joints.
    """
    if not len(q_from) or not len(q_to):
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    key = int(np.argmax(np.ptp(q_from, axis=0) / step))
    order = np.argsort(q_from[:, key], kind="stable")
    keys = q_from[order, key]
    start = np.searchsorted(keys, q_to[:, key] - step[key], side="left")
    stop = np.searchsorted(keys, q_to[:, key] + step[key], side="right")
    width = stop - start
    ia_parts, ib_parts = [], []
    cum = np.cumsum(width)
    first = 0
    while first < len(q_to):  # chunks of targets with at most _CHUNK candidate pairs
        done = cum[first - 1] if first else 0
        last = max(int(np.searchsorted(cum, done + _CHUNK, side="right")), first + 1)
        w = width[first:last]
        jb = np.repeat(np.arange(first, last), w)
        offs = np.arange(int(w.sum())) - np.repeat(np.cumsum(w) - w, w)
        ia = order[np.repeat(start[first:last], w) + offs]
        ok = (np.abs(q_to[jb] - q_from[ia]) <= step).all(axis=1)
        ia_parts.append(ia[ok])
        ib_parts.append(jb[ok])
        first = last
    return np.concatenate(ia_parts).astype(np.int64), np.concatenate(ib_parts).astype(np.int64)


def best_per_target(ia: NDArray[np.int64], ib: NDArray[np.int64], cost: NDArray[np.float64],
                    n_to: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Per target j the least cost over its pairs and the source attaining it (-1, inf: none)."""
    best, back = np.full(n_to, np.inf), np.full(n_to, -1, dtype=np.int64)
    if ib.size:
        order = np.lexsort((cost, ib))
        first = order[np.r_[True, ib[order][1:] != ib[order][:-1]]]
        best[ib[first]], back[ib[first]] = cost[first], ia[first]
    return best, back


def _set_points(iv: NDArray[np.float64], count: NDArray[np.int64], resolution: float
                ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """(GC index, psi) on every interval of one pose's 8 sets: ends, midpoint, and a grid
    no coarser than ``resolution``."""
    g_all, p_all = [], []
    for g in np.flatnonzero(count):
        for lo, hi in iv[g, : count[g]]:
            pts = np.linspace(lo, hi, int(np.ceil((hi - lo) / resolution)) + 2) if hi > lo else np.array([lo])
            g_all.append(np.full(pts.size, g))
            p_all.append(pts)
    if not p_all:
        return np.zeros(0, np.int64), np.zeros(0)
    return np.concatenate(g_all).astype(np.int64), np.concatenate(p_all)


def admissible_states(arm: SRSArm, plane: ArmPlane, pose: int, q_prev: NDArray[np.float64],
                      step: NDArray[np.float64], limits: JointLimits, resolution: float,
                      margin: NDArray[np.float64] | float | None = None) -> States:
    """States of pose ``pose`` of ``plane`` that follow ``q_prev`` within ``step``: samples of
    the exact admissible sets of all 8 GCs (limits narrowed to ``q_prev +- step``, theta_2,
    theta_4, theta_6 kept ``margin`` from their singular values), each checked on its
    computed joints."""
    narrowed = limits.around(q_prev, step)
    if narrowed is None:
        return States.concat([])
    one = plane.at(pose)
    sets = feasible_from_plane(arm, one, narrowed, margin)
    g, psi = _set_points(sets.intervals, sets.count, resolution)
    q, within = joints_at(arm, one, np.zeros(len(psi), np.int64), psi, g, narrowed, q_prev)
    states = States(np.full(len(psi), pose, np.int64), g, psi, q).take(within)
    states = _split_variants(arm, states, narrowed, resolution)
    inside = ((states.q >= limits.lower) & (states.q <= limits.upper)).all(axis=1)
    inside &= clear_of_singular(arm, states.q, margin)
    return states.take(np.asarray((np.abs(states.q - q_prev) <= step).all(axis=1) & inside))


#: How far inside a singularity margin [rad] computed joints may lie: the margin's
#: boundary is a root of the exact sets, whose joints are computed to ~1e-12.
MARGIN_TOL = 1e-9


def clear_of_singular(arm: SRSArm, q: NDArray[np.float64],
                      margin: NDArray[np.float64] | float | None) -> NDArray[np.bool_]:
    """Whether theta_2, theta_4 and theta_6 of joints q (M, 7) keep ``margin`` (one, or 7
    per joint; None: none) from 0 and +-pi, to :data:`MARGIN_TOL`; shape (M,)."""
    if margin is None:
        return np.ones(len(q), dtype=bool)
    m = np.broadcast_to(np.asarray(margin, dtype=float), (7,))[[1, 3, 5]]
    a = np.abs(np.remainder(arm.dh_from_joints(q)[:, [1, 3, 5]] + np.pi, TWO_PI) - np.pi)
    return np.asarray((np.minimum(a, np.pi - a) >= m - MARGIN_TOL).all(axis=1))


def min_step_factor(arm: SRSArm, plane: ArmPlane, pose: int, q_prev: NDArray[np.float64],
                    step: NDArray[np.float64], limits: JointLimits, upper: float,
                    rtol: float = 1e-9,
                    margin: NDArray[np.float64] | float | None = None,
                    within: Sequence[IntervalSet] | None = None) -> tuple[float, States]:
    """The smallest factor f with which pose ``pose`` follows ``q_prev`` within ``f * step``,
    by bisection on exact admissible sets (empty at the lower end, non-empty at the upper),
    to relative tolerance ``rtol``; and the admissible states at the upper end (verified on
    their joints). ``upper`` must admit the pose. ``within``: per GC (the order of ``GCS``)
    the only arm angles allowed (a restricted band's sets, e.g. the collision-free ones)."""
    one = plane.at(pose)
    lo, hi = 0.0, float(upper)

    def admits(f: float) -> bool:
        narrowed = limits.around(q_prev, f * step)
        if narrowed is None:
            return False
        sets = feasible_from_plane(arm, one, narrowed, margin)
        if within is None:
            return bool((sets.count > 0).any())
        return any(not (IntervalSet(sets.intervals[g, : int(sets.count[g])]) & within[g]).is_empty
                   for g in range(8))

    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if admits(mid) else (mid, hi)
    def witness(f: float) -> States:
        s = admissible_states(arm, plane, pose, q_prev, f * step, limits, np.radians(0.01), margin)
        if within is None:
            return s
        return s.take(np.array([within[g].contains(p, tol=0.0) for g, p in zip(s.gc, s.psi, strict=True)],
                               dtype=bool))

    states = witness(hi)
    grow = 10 * rtol
    while not states.size and hi < upper:  # the set at hi may be a point the samples miss
        hi, grow = min(upper, hi * (1 + grow)), 2 * grow
        states = witness(hi)
    return hi, states
