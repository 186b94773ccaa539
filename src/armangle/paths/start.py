r"""Paths from a singular start: the start pose's self-motion before the first step.

Where the start joints have theta_2 (theta_6) at 0 or pi, joints 1 and 3 (5 and 7) are
coaxial and only their sum (difference) is fixed by the pose; the arm angle of the start is
undefined, and the self-motion of the start pose leaves it along the branches of every GC
that meets there (GC2, GC6 or both free, GC4 the start's), each entering with its own split
of the coaxial pair. A branch generally needs a different split than the start's (the paper's
start (0, 0, 0, 90, 0, 0, 0) deg needs joints 1 and 3, and 5 and 7, redistributed by 90 deg
before any arm angle away from it can be taken), which no single step within a small bound
makes. So :func:`armangle.plan_path` and :func:`armangle.track` let a singular start first
move along its own pose's self-motion, the tool held still:

1. **Redistribution.** The coaxial pairs turn against each other, theta_1 + t and
   theta_3 - t (theta_3 + t where theta_2 = pi), and likewise theta_5, theta_7 by u, straight
   in (t, u) in steps within the bound: the pose is unchanged exactly (Rz(a) Rz(b) =
   Rz(a + b)), to the branch's split at the singular arm angle (the representative of t and u
   nearest 0 with every joint in its limits).
2. **Along the branch.** Then along the branch's arm angle within its feasible set, sampled
   no coarser than the planner's resolution in psi and its joint resolution in the joints.

Every state of that motion is a candidate start, with the cost of the motion to it (the
path's own cost, :mod:`armangle.paths.costs`); the planner chooses among them with the rest of
the path, and the chosen motion is returned as the result's ``start_motion`` (its first row
the start, its last the state the first step leaves from), verified like the path: the tool
at the start pose (forward kinematics, 1e-9), the limits, every step within the bound. A
regular start has no self-motion (``start_motion`` is the start alone): its arm angle is
defined and the first step leaves from it. A ``singularity_margin`` applies to the poses of
the path, not to the start's self-motion, which begins inside it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle.arm.configurations import GCS
from armangle.arm.intervals import TWO_PI
from armangle.arm.kinematics import fk
from armangle.arm.plane import ArmPlane
from armangle.paths.band import feasible_band
from armangle.paths.costs import PathCost
from armangle.paths.graph import SINGULAR_TOL, States, joints_at
from armangle.robots import JointLimits, SRSArm

__all__ = ["BRANCH_ENTRY", "StartMotion", "singular_sides", "start_motion"]

#: How far from the singular arm angle [rad] a branch's first state lies: its joints there
#: are the branch's limit at the singular point to ~1e-9 rad (they turn at a finite rate).
BRANCH_ENTRY = 1e-9
#: Midpoint rounds that bring a branch's neighbouring states within the joint resolution.
_DEPTH = 16


class StartMotion(NamedTuple):
    """The candidate starts of a singular start's self-motion (module docstring).

    Attributes:
        states: The candidates (pose index -1), the start itself first.
        cost: The cost of the self-motion to each, shape (M,).
        branch: The branch of each (-1 for the start itself), shape (M,).
        row: Its row in that branch's path, shape (M,).
        paths: Each branch's joint path from the start [rad], shape (m_b, 7).
    """

    states: States
    cost: NDArray[np.float64]
    branch: NDArray[np.int64]
    row: NDArray[np.int64]
    paths: tuple[NDArray[np.float64], ...]

    def motion(self, i: int) -> NDArray[np.float64]:
        """The joint path [rad] from the start to candidate i, both included, shape (m, 7)."""
        b = int(self.branch[i])
        return self.states.q[:1].copy() if b < 0 else self.paths[b][: int(self.row[i]) + 1].copy()


def singular_sides(arm: SRSArm, q: NDArray[np.float64]) -> tuple[bool, bool]:
    """Whether theta_2 and theta_6 of joints q (7,) are singular (sin within the kernel's
    singular-point tolerance of 0)."""
    theta = arm.dh_from_joints(q)
    return bool(abs(np.sin(theta[1])) <= SINGULAR_TOL), bool(abs(np.sin(theta[5])) <= SINGULAR_TOL)


def _pair_rate(arm: SRSArm, theta: NDArray[np.float64], a: int, b: int, c: int) -> NDArray[np.float64]:
    """Joint rates (7,) that turn theta_a by 1 and theta_c against it, keeping the pose where
    theta_b is singular."""
    rate = np.zeros(7)
    rate[a] = arm.joint_sign[a]
    rate[c] = arm.joint_sign[c] * (-1.0 if np.cos(theta[b]) > 0 else 1.0)
    return rate


def _turn(want: float, have: float, q: NDArray[np.float64], rate: NDArray[np.float64],
          limits: JointLimits) -> float | None:
    """The turn t of theta (DH) from ``have`` to ``want`` modulo 2 pi nearest 0 with q + t rate
    within the limits, or None."""
    base = float(np.remainder(want - have + np.pi, TWO_PI) - np.pi)
    for t in sorted((base + k * TWO_PI for k in (-1, 0, 1)), key=abs):
        moved = q + t * rate
        if ((moved >= limits.lower) & (moved <= limits.upper)).all():
            return t
    return None


def _branch_psi(arm: SRSArm, plane_one: ArmPlane, g: int, psi0: float, d: float, hi: float,
                resolution: float, joint_resolution: float,
                limits: JointLimits) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """psi and joints of branch (GC g, direction d) from psi0 + d BRANCH_ENTRY to ``hi``,
    densified until neighbours differ by at most ``joint_resolution``; cut at the first
    state out of the limits."""
    span = abs(hi - psi0)
    n = max(2, int(np.ceil(span / resolution)) + 1)
    psi = psi0 + d * np.r_[BRANCH_ENTRY, np.linspace(BRANCH_ENTRY, span, n)[1:]]

    def at(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        return joints_at(arm, plane_one, np.zeros(p.size, np.int64), p, np.full(p.size, g, np.int64), limits)

    q, ok = at(psi)
    for _ in range(_DEPTH):
        jump = np.abs(np.diff(q, axis=0)).max(axis=1)
        coarse = np.flatnonzero(jump > joint_resolution)
        if not coarse.size:
            break
        mid = 0.5 * (psi[coarse] + psi[coarse + 1])
        mq, mok = at(mid)
        order = np.argsort(np.r_[np.abs(psi - psi0), np.abs(mid - psi0)], kind="stable")
        psi, q, ok = np.r_[psi, mid][order], np.vstack([q, mq])[order], np.r_[ok, mok][order]
    bad = np.flatnonzero(~ok)
    cut = int(bad[0]) if bad.size else len(psi)
    return psi[:cut], q[:cut]


def start_motion(arm: SRSArm, q0: NDArray[np.float64], step: NDArray[np.float64], limits: JointLimits,
                 cost: PathCost, resolution: float, joint_resolution: float) -> StartMotion | None:
    """The candidate starts of the self-motion of a singular start q0 (module docstring),
    or None when q0 is not singular."""
    shoulder, wrist = singular_sides(arm, q0)
    if not (shoulder or wrist):
        return None
    theta = arm.dh_from_joints(q0)
    t0 = fk(arm, q0)
    band = feasible_band(arm, t0[None], limits)
    g4 = 1 if np.sin(theta[3]) > 0 else -1
    e = 0 if g4 > 0 else 1
    sides = [0 if np.cos(theta[1]) > 0 else 1] if shoulder else []
    sides += [2 if np.cos(theta[5]) > 0 else 3] if wrist else []
    exact = [float(band.sets.singular[0, e, s]) for s in sides if np.isfinite(band.sets.singular[0, e, s])]
    psi0 = exact[0] if exact else float(band.near_arm_angle[0, e, sides[0]])
    own = [int(np.sign(np.sin(theta[1]))), g4, int(np.sign(np.sin(theta[5])))]
    rates = [_pair_rate(arm, theta, 0, 1, 2) if shoulder else None,
             _pair_rate(arm, theta, 4, 5, 6) if wrist else None]
    one = band.plane.at(slice(0, 1))
    paths: list[NDArray[np.float64]] = []
    parts = [States(np.array([-1]), np.array([-1]), np.array([psi0]), q0[None])]
    costs: list[list[float]] = [[0.0]]
    branch: list[list[int]] = [[-1]]
    index: list[list[int]] = [[0]]
    for g, gc in enumerate(GCS):
        if gc[1] != g4 or (not shoulder and gc[0] != own[0]) or (not wrist and gc[2] != own[2]):
            continue
        iv = band.sets.intervals[0, g, : band.sets.count[0, g]]
        for lo, hi in iv:
            if not lo - 1e-9 <= psi0 <= hi + 1e-9:
                continue
            for d, end in ((1.0, hi), (-1.0, lo)):
                if abs(end - psi0) <= BRANCH_ENTRY:
                    continue
                psi, qb = _branch_psi(arm, one, g, psi0, d, float(end), resolution, joint_resolution, limits)
                if not len(psi):
                    continue
                motion = _redistribute(arm, q0, qb[0], rates, step, limits)
                if motion is None:
                    continue
                full = np.vstack([motion, qb])
                full = full[: _first_bad(arm, full, t0, step, limits)]
                if len(full) <= len(motion):
                    continue
                total = np.r_[0.0, np.cumsum(cost.total(full[:-1], full[1:]))]
                rows = np.arange(len(motion), len(full))
                paths.append(full)
                parts.append(States(np.full(rows.size, -1), np.full(rows.size, g), psi[rows - len(motion)],
                                    full[rows]))
                costs.append(total[rows].tolist())
                branch.append([len(paths) - 1] * rows.size)
                index.append(rows.tolist())
    return StartMotion(States.concat(parts), np.concatenate([np.asarray(c, float) for c in costs]),
                       np.concatenate([np.asarray(b, np.int64) for b in branch]),
                       np.concatenate([np.asarray(i, np.int64) for i in index]), tuple(paths))


def _redistribute(arm: SRSArm, q0: NDArray[np.float64], entry: NDArray[np.float64],
                  rates: list[NDArray[np.float64] | None], step: NDArray[np.float64],
                  limits: JointLimits) -> NDArray[np.float64] | None:
    """The straight turn of the coaxial pairs from q0 to the split of ``entry`` (rows from q0,
    the last one the turned start), or None when the limits do not allow it."""
    th0, th1 = arm.dh_from_joints(q0), arm.dh_from_joints(entry)
    move = np.zeros(7)
    for rate, a in zip(rates, (0, 4), strict=True):
        if rate is None:
            continue
        t = _turn(float(th1[a]), float(th0[a]), q0 + move, rate, limits)
        if t is None:
            return None
        move = move + t * rate
    n = int(np.ceil((np.abs(move) / step).max()))
    lam = np.linspace(0.0, 1.0, n + 1)
    return q0 + lam[:, None] * move


def _first_bad(arm: SRSArm, q: NDArray[np.float64], pose: NDArray[np.float64], step: NDArray[np.float64],
               limits: JointLimits) -> int:
    """Rows of q before the first one off the pose (1e-9), out of the limits or beyond the
    bound from the row before it."""
    off = np.abs(fk(arm, q) - pose).reshape(len(q), -1).max(axis=1) > 1e-9
    out = ~((q >= limits.lower) & (q <= limits.upper)).all(axis=1)
    far = np.r_[False, (np.abs(np.diff(q, axis=0)) > step).any(axis=1)]
    bad = np.flatnonzero(off | out | far)
    return int(bad[0]) if bad.size else len(q)
