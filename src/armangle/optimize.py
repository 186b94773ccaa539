r"""The arm angle that disturbs the base least, found exactly over the feasible set.

:func:`solve` searches every global configuration's exact feasible set (a union of
intervals, :mod:`armangle.feasible`) for the arm angle that minimizes an objective:

* ``"base_disturbance"``: :math:`|\delta q|` of the base after the straight joint
  motion from ``q_start`` to the IK joints at psi (:mod:`armangle.dynamics`);
* ``"joint_limits"``: the closed-form limit-avoiding arm angle of DESIGN.md section 3
  (its objective value is :math:`3 - (f_s + f_w)/2 \ge 0`, the mean of the shoulder's
  and wrist's :math:`3 - \mathrm{tr}(R R^{dT})`; 0 means both at mid-range).

The base-disturbance search is global over the union of intervals:

1. every interval is sampled on a grid no coarser than ``grid_step``, endpoints
   included, all GCs in one mapped CasADi call of a cheap (``GRID_STEPS``-step)
   integrator; the grid only brackets, it decides nothing final;
2. every interior local minimum of the samples is refined as a root of
   :math:`d|\delta q|^2/d\psi`, with the derivative taken by CasADi's forward mode
   through the closed-form IK and the full integrator, by a safeguarded
   regula falsi (Illinois) run on all brackets at once, to ``xtol`` (1e-8 rad);
3. the interval endpoints are candidates too (the minimum often sits on a joint
   limit), and the best candidate over all intervals and GCs wins.

The objective is differentiated as :math:`|\delta q|^2` (smooth), reported as
:math:`|\delta q|`. A minimum narrower than the grid step can be missed; the grid step
is a parameter (default 5 deg, so at most 73 samples per GC).

An attitude bound (``attitude_bound``) restricts the search to the arm angles whose
:math:`|\delta q|` stays within it (:func:`attitude_feasible_arm_angles`).
"""

from __future__ import annotations

import time
from typing import NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._compile import compiled, compiling_enabled
from .dynamics import DEFAULT_STEPS, _cache, make_disturbance_function
from .exceptions import AttitudeBoundError, EmptyFeasibleSetError
from .feasible import FeasibleArmAngles, feasible_arm_angles, limit_avoidance_coefficients
from .intervals import IntervalSet
from .kinematics import _COS_SIGN, arm_plane, gc_index, ik, joint_coefficients
from .robots import GCS, SRSArm
from .space_robot import SpaceRobot
from .validation import check_joints, check_pose, raise_for_pose

__all__ = [
    "GRID_STEPS",
    "OBJECTIVES",
    "ArmAngleSolution",
    "AttitudeBoundError",
    "IntervalBest",
    "SolveStats",
    "attitude_feasible_arm_angles",
    "make_arm_angle_objective",
    "solve",
]

OBJECTIVES = ("base_disturbance", "joint_limits")
#: Magnus steps of the grid objective. Its |delta_q|^2 differs from the full one by
#: < 1e-6 relative (sixth order: (12/2)^6 times the full integrator's ~1e-11), far
#: below the ~1e-2 relative differences between grid neighbours 5 deg apart that it
#: compares; every final value comes from the full integrator.
GRID_STEPS = 2
#: Default grid spacing [rad].
GRID_STEP = np.radians(5.0)
#: Default tolerance on the refined arm angle [rad].
XTOL = 1e-8
_MAX_ITER = 80


class IntervalBest(NamedTuple):
    """The best point of one feasible interval.

    Attributes:
        gc: Global configuration.
        interval: (lo, hi) [rad].
        arm_angle: Best psi in the interval [rad].
        objective: Objective value there.
        at_endpoint: Whether the best point is an endpoint of the interval.
    """

    gc: tuple[int, int, int]
    interval: tuple[float, float]
    arm_angle: float
    objective: float
    at_endpoint: bool


class SolveStats(NamedTuple):
    """Work and time of one :func:`solve` call (times in seconds).

    Attributes:
        grid_points: Objective samples on the bracketing grid.
        brackets: Interior minima refined.
        refine_iterations: Rounds of the batched root refinement.
        evaluations: All objective (and derivative) evaluations.
        time_feasible: Exact feasible sets.
        time_search: Grid, refinement and final evaluations.
        time_total: The whole call.
    """

    grid_points: int
    brackets: int
    refine_iterations: int
    evaluations: int
    time_feasible: float
    time_search: float
    time_total: float


class ArmAngleSolution(NamedTuple):
    """Result of :func:`solve`.

    Attributes:
        arm_angle: Best psi [rad].
        gc: Its global configuration.
        q: Joints at the optimum [rad], shape (7,).
        objective: Objective value (|delta_q| for "base_disturbance").
        objective_name: Which objective.
        feasible: The exact feasible set of each GC searched (joint limits, with the
            margin applied).
        searched: The sets actually searched (feasible, and attitude-feasible when a
            bound was given).
        candidates: The best point of every searched interval.
        stats: Work and timings.
    """

    arm_angle: float
    gc: tuple[int, int, int]
    q: NDArray[np.float64]
    objective: float
    objective_name: str
    feasible: dict[tuple[int, int, int], FeasibleArmAngles]
    searched: dict[tuple[int, int, int], IntervalSet]
    candidates: tuple[IntervalBest, ...]
    stats: SolveStats


# -- the objective as a function of psi ----------------------------------------------


def make_arm_angle_objective(robot: SpaceRobot, n_steps: int = DEFAULT_STEPS, derivative: bool = True) -> ca.Function:
    r"""|delta_q|^2 as a function of the arm angle, "arm_angle_objective".

    The closed-form IK is written in CasADi from a pose's joint coefficients
    (:func:`armangle.kinematics.joint_coefficients`), so that psi -> q_f -> |delta_q|^2
    is one expression graph.

    Inputs: ``psi`` (1) [rad]; ``coef`` (36), one GC's coefficients flattened from
    shape (6, 2, 3); ``cos_sign`` (2), the signs of theta_2 and theta_6; ``theta4``
    (1) [rad]; ``q_offset`` (7), q = joint_sign * theta + q_offset (the joint
    offset and the 2 pi shift of each joint's representative); ``q0`` (7).
    Outputs: ``f`` = |delta_q|^2 and, with ``derivative``, ``df`` = d f / d psi
    (forward mode).
    """
    cache = _cache(robot)
    key = ("arm_angle_objective", int(n_steps), bool(derivative))
    if key not in cache:
        dist = make_disturbance_function(robot, n_steps)
        psi = ca.SX.sym("psi")
        coef = ca.SX.sym("coef", 36)
        cs = ca.SX.sym("cos_sign", 2)
        th4 = ca.SX.sym("theta4")
        qoff = ca.SX.sym("q_offset", 7)
        q0 = ca.SX.sym("q0", 7)
        c = ca.reshape(coef, 6, 6)  # column j: (a_n, b_n, c_n, a_d, b_d, c_d) of joint j
        s, co = ca.sin(psi), ca.cos(psi)
        num = c[0, :] * s + c[1, :] * co + c[2, :]
        den = c[3, :] * s + c[4, :] * co + c[5, :]

        def acos(x: ca.SX) -> ca.SX:
            return ca.acos(ca.fmin(ca.fmax(x, -1.0), 1.0))

        theta = ca.vertcat(
            ca.atan2(num[0], den[0]),
            cs[0] * acos(num[1]),
            ca.atan2(num[2], den[2]),
            th4,
            ca.atan2(num[3], den[3]),
            cs[1] * acos(num[4]),
            ca.atan2(num[5], den[5]),
        )
        qf = ca.DM(robot.arm.joint_sign) * theta + qoff
        f = ca.sumsqr(dist(q0, qf)[1])
        outs, names = [f], ["f"]
        if derivative:
            outs.append(ca.jtimes(f, psi, ca.SX(1.0)))
            names.append("df")
        cache[key] = ca.Function(
            "arm_angle_objective",
            [psi, coef, cs, th4, qoff, q0],
            outs,
            ["psi", "coef", "cos_sign", "theta4", "q_offset", "q0"],
            names,
        )
    return cache[key]  # type: ignore[no-any-return]


class _Evaluator:
    """Batched evaluation of the psi-objective at columns (psi, GC) of one pose.

    The per-column parameters are the pose's joint coefficients of that GC and the
    offset ``q_offset = q - joint_sign * theta``, where theta is the raw atan2/acos
    value that the CasADi graph computes and q the in-limit representative that
    :meth:`SRSArm.joints_from_dh` picks (zero for an arm whose DH and joint
    coordinates agree).
    """

    def __init__(self, robot: SpaceRobot, pose: NDArray[np.float64], q0: NDArray[np.float64]) -> None:
        self.robot, self.q0 = robot, q0
        plane = arm_plane(robot.arm, pose)
        self.coef = joint_coefficients(plane)  # (8, 6, 2, 3)
        # Column-major (3, 2, 6) flattening = reshape(coef, 6, 6) columns per joint in CasADi.
        self.coef_flat = np.transpose(self.coef, (0, 1, 2, 3)).reshape(8, 6, 6).transpose(0, 2, 1)
        self.coef_flat = self.coef_flat.reshape(8, 36, order="F")
        self.theta4 = plane.theta4[[0 if g4 > 0 else 1 for _, g4, _ in GCS]]
        self.count = 0

    def theta(self, psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        """Raw DH angles at (psi, GC) columns, shape (n, 7)."""
        c = self.coef[gci]  # (n, 6, 2, 3)
        s, co = np.sin(psi)[:, None, None], np.cos(psi)[:, None, None]
        val = c[..., 0] * s + c[..., 1] * co + c[..., 2]
        th = np.empty((len(psi), 7))
        th[:, [0, 2, 4, 6]] = np.arctan2(val[:, [0, 2, 3, 5], 0], val[:, [0, 2, 3, 5], 1])
        th[:, [1, 5]] = _COS_SIGN[gci][:, [1, 4]] * np.arccos(np.clip(val[:, [1, 4], 0], -1.0, 1.0))
        th[:, 3] = self.theta4[gci]
        return th

    def joints(self, psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        """Joint vectors at (psi, GC) columns, shape (n, 7)."""
        return self.robot.arm.joints_from_dh(self.theta(psi, gci), wrapped=True)

    def __call__(self, psi: ArrayLike, gci: ArrayLike, n_steps: int, derivative: bool) -> tuple[NDArray[np.float64], ...]:
        psi = np.asarray(psi, dtype=float).ravel()
        gci = np.asarray(gci, dtype=np.int64).ravel()
        n = len(psi)
        if n == 0:
            return (np.empty(0), np.empty(0)) if derivative else (np.empty(0),)
        self.count += n
        # Map sizes: powers of two up to 32, then multiples of 32 (few distinct, each cached).
        size = int(2 ** np.ceil(np.log2(n))) if n <= 32 else 32 * int(np.ceil(n / 32))
        pad = size - n
        psi_p = np.concatenate([psi, np.full(pad, psi[0])])
        gci_p = np.concatenate([gci, np.full(pad, gci[0])])
        arm = self.robot.arm
        if arm._plain:  # type: ignore[attr-defined]  # DH and joint coordinates agree
            qoff = np.zeros((size, 7))
        else:
            th = self.theta(psi_p, gci_p)
            qoff = arm.joints_from_dh(th, wrapped=True) - arm.joint_sign * th
        fun = _mapped(self.robot, n_steps, derivative, size)
        out = fun(psi_p[None, :], self.coef_flat[gci_p].T, _COS_SIGN[gci_p][:, [1, 4]].T,
                  self.theta4[gci_p][None, :], qoff.T, self.q0)
        if derivative:
            return np.asarray(out[0]).ravel()[:n], np.asarray(out[1]).ravel()[:n]
        return (np.asarray(out).ravel()[:n],)


def _mapped(robot: SpaceRobot, n_steps: int, derivative: bool, size: int) -> ca.Function:
    """The objective mapped over ``size`` columns, from the compiled function when
    compiling is enabled (:mod:`armangle._compile`; same results, 3-5x faster)."""
    cache = _cache(robot)
    on = compiling_enabled()
    key = ("arm_angle_map", int(n_steps), bool(derivative), int(size), on)
    if key not in cache:
        ckey = ("arm_angle_objective_native", int(n_steps), bool(derivative), on)
        if ckey not in cache:
            base = make_arm_angle_objective(robot, n_steps, derivative)
            cache[ckey] = compiled(base) if on else base
        base = cache[ckey]
        # Serial: on this 2-core machine CasADi's "thread" map of these small functions
        # measured slower than serial (1.6 vs 1.0 ms for 256 compiled columns).
        cache[key] = base.map(size)
    return cache[key]  # type: ignore[no-any-return]


#: Magnus steps of the derivative used in the refinement. The argmin of the
#: 6-step and the full objective differ by (change in f') / f'' ~ 1e-12 rad; every
#: reported value comes from the full integrator.
REFINE_STEPS = 6
#: See the candidate selection in :func:`_minimize_disturbance`.
CANDIDATE_RTOL = 1e-4


def _refine_roots(fun: _Subset, a: NDArray[np.float64], b: NDArray[np.float64], da: NDArray[np.float64],
                  db: NDArray[np.float64], x: NDArray[np.float64], dx: NDArray[np.float64],
                  xtol: float) -> tuple[NDArray[np.float64], int]:
    """Roots of a function with da < 0 < db on [a, b], all brackets at once.

    Brent-style: inverse quadratic interpolation through the last three iterates
    (secant where two values coincide), replaced by bisection when the step leaves the
    bracket or the bracket fails to halve in two rounds. ``x, dx`` is a first iterate
    inside the bracket; the bracket ends are the two before it. ``fun(points, which)``
    is one batched call. Returns the roots and the number of rounds.
    """
    a, b, da, db = a.copy(), b.copy(), da.copy(), db.copy()
    x_prev = np.where(dx < 0, b, a)
    d_prev = np.where(dx < 0, db, da)
    x_prev2 = np.where(dx < 0, a, b)
    d_prev2 = np.where(dx < 0, da, db)
    active = np.abs(b - a) > xtol
    width_ref = b - a
    rounds = 0
    for it in range(_MAX_ITER):
        # Shrink the bracket with the current iterate.
        neg = dx < 0
        a = np.where(neg, x, a)
        da = np.where(neg, dx, da)
        b = np.where(neg, b, x)
        db = np.where(neg, db, dx)
        done = (np.abs(b - a) <= xtol) | (dx == 0)
        active &= ~done
        if not active.any():
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            sec = x - dx * (x - x_prev) / (dx - d_prev)
            iqi = (x * d_prev * d_prev2 / ((dx - d_prev) * (dx - d_prev2))
                   + x_prev * dx * d_prev2 / ((d_prev - dx) * (d_prev - d_prev2))
                   + x_prev2 * dx * d_prev / ((d_prev2 - dx) * (d_prev2 - d_prev)))
        distinct = (dx != d_prev) & (dx != d_prev2) & (d_prev != d_prev2)
        sec = np.where(distinct & np.isfinite(iqi), iqi, sec)
        mid = 0.5 * (a + b)
        slow = (it % 2 == 1) & (b - a > 0.5 * width_ref)
        ok = np.isfinite(sec) & (sec > a) & (sec < b) & ~slow
        new = np.where(ok, sec, mid)
        if it % 2 == 1:
            width_ref = b - a
        # A secant step below xtol has converged: take it and stop.
        tiny = ok & (np.abs(new - x) < xtol)
        idx = np.flatnonzero(active)
        d_new = dx.copy()
        d_new[idx] = fun(new[idx], idx)
        rounds += 1
        x_prev2, d_prev2 = x_prev, d_prev
        x_prev, d_prev, x, dx = x, dx, np.where(active, new, x), np.where(active, d_new, dx)
        active &= ~tiny
        if not active.any():
            break
    return x, rounds


class _Grid(NamedTuple):
    """Samples of the grid objective over every interval of every GC's set."""

    psi: NDArray[np.float64]  # sample points [rad]
    gci: NDArray[np.int64]  # GC index of each sample
    ivi: NDArray[np.int64]  # interval index of each sample
    f: NDArray[np.float64]  # |delta_q|^2 with GRID_STEPS steps
    intervals: list[tuple[tuple[int, int, int], float, float]]  # (gc, lo, hi) per interval

    @property
    def first(self) -> NDArray[np.bool_]:
        """Whether each sample is the first of its interval."""
        return np.r_[True, self.ivi[1:] != self.ivi[:-1]]

    @property
    def last(self) -> NDArray[np.bool_]:
        """Whether each sample is the last of its interval."""
        return np.r_[self.ivi[:-1] != self.ivi[1:], True]


def _sample(ev: _Evaluator, sets: dict[tuple[int, int, int], IntervalSet], grid_step: float) -> _Grid:
    """Every interval sampled no coarser than ``grid_step``, endpoints included, in one
    batched call of the grid objective."""
    pts, gcs_col, iv_col = [], [], []
    intervals: list[tuple[tuple[int, int, int], float, float]] = []
    for gc, s in sets.items():
        k = gc_index(gc)
        for lo, hi in s:
            n = max(int(np.ceil((hi - lo) / grid_step)), 2)
            g = np.linspace(lo, hi, n + 1)
            if s.excluded.size:  # step just off a singular point
                near = np.abs(g[:, None] - s.excluded).min(axis=1) < 1e-9
                g[near] += np.where(g[near] < hi, 1e-7, -1e-7)
            pts.append(g)
            gcs_col.append(np.full(g.size, k))
            iv_col.append(np.full(g.size, len(intervals)))
            intervals.append((gc, lo, hi))
    psi, gci = np.concatenate(pts), np.concatenate(gcs_col)
    (f,) = ev(psi, gci, GRID_STEPS, False)
    return _Grid(psi, gci, np.concatenate(iv_col), f, intervals)


def _local_extrema(ev: _Evaluator, grid: _Grid, xtol: float,
                   sign: float = 1.0) -> tuple[NDArray[np.intp], NDArray[np.float64], int]:
    """Interior local minima (``sign`` = 1) or maxima (-1) of the samples, refined as
    roots of the derivative to ``xtol``.

    Returns:
        The indices of the samples that bracket them, the refined arm angles, and the
        rounds of the refinement.
    """
    f = sign * grid.f
    inner = ~grid.first & ~grid.last
    left = np.r_[np.inf, f[:-1]]
    right = np.r_[f[1:], np.inf]
    i = np.flatnonzero(inner & (f < left) & (f <= right))
    if not i.size:
        return i, np.empty(0), 0
    psi = grid.psi
    a, b, m = psi[i - 1], psi[i + 1], psi[i]
    # Vertex of the parabola through the three samples: the first iterate.
    fa, fm, fb = f[i - 1], f[i], f[i + 1]
    den = fa - 2 * fm + fb
    h = m - a
    shift = np.where(den > 0, 0.5 * h * (fa - fb) / np.where(den > 0, den, 1.0), 0.0)
    x0 = np.clip(m + shift, a + 0.25 * h, b - 0.25 * h)
    k = grid.gci[i]
    first = sign * ev(np.concatenate([a, b, x0]), np.concatenate([k, k, k]), REFINE_STEPS, True)[1]
    da, db, dx = np.split(first, 3)
    bracketed = (da < 0) & (db > 0)
    # Without a sign change the extremum sits at a grid sample: keep the sample.
    roots = np.where(bracketed, x0, m)
    rounds = 0
    if bracketed.any():
        sel = np.flatnonzero(bracketed)
        fun = _Subset(ev, k[sel], REFINE_STEPS, scale=sign)
        roots[sel], rounds = _refine_roots(fun, a[sel], b[sel], da[sel], db[sel], x0[sel], dx[sel], xtol)
    return i, roots, rounds


def _best_points(ev: _Evaluator, grid: _Grid, minima: tuple[NDArray[np.intp], NDArray[np.float64]],
                 n_steps: int) -> list[IntervalBest]:
    """Best point of every sampled interval (module docstring), from the refined
    interior minima of :func:`_local_extrema`."""
    i, roots = minima
    # Candidates: refined minima and every interval's endpoints. Each interval's
    # candidates within CANDIDATE_RTOL of its best grid estimate (the estimates err by
    # < 1e-6 relative) are evaluated with the full integrator.
    first_i = np.flatnonzero(grid.first)
    last_i = np.flatnonzero(grid.last)
    cand_psi = np.concatenate([roots, grid.psi[first_i], grid.psi[last_i]])
    cand_k = np.concatenate([grid.gci[i], grid.gci[first_i], grid.gci[last_i]])
    cand_iv = np.concatenate([grid.ivi[i], grid.ivi[first_i], grid.ivi[last_i]])
    cand_est = np.concatenate([grid.f[i], grid.f[first_i], grid.f[last_i]])
    cand_end = np.r_[np.zeros(roots.size, bool), np.ones(2 * first_i.size, bool)]
    iv_best = np.full(len(grid.intervals), np.inf)
    np.minimum.at(iv_best, cand_iv, cand_est)
    keep = cand_est <= iv_best[cand_iv] * (1 + CANDIDATE_RTOL) + 1e-300
    cand_psi, cand_k, cand_iv, cand_end = cand_psi[keep], cand_k[keep], cand_iv[keep], cand_end[keep]
    (cand_f,) = ev(cand_psi, cand_k, n_steps, False)
    best: list[IntervalBest] = []
    for j, (gc, lo, hi) in enumerate(grid.intervals):
        sel = np.flatnonzero(cand_iv == j)
        w = sel[np.argmin(cand_f[sel])]
        best.append(IntervalBest(gc, (lo, hi), float(cand_psi[w]), float(np.sqrt(cand_f[w])), bool(cand_end[w])))
    return best


def _minimize_disturbance(ev: _Evaluator, sets: dict[tuple[int, int, int], IntervalSet], grid_step: float,
                          xtol: float, n_steps: int) -> tuple[list[IntervalBest], int, int, int]:
    """Best point of every interval of every GC's set, with the grid size, the number
    of refined brackets and the refinement rounds."""
    grid = _sample(ev, sets, grid_step)
    i, roots, rounds = _local_extrema(ev, grid, xtol)
    return _best_points(ev, grid, (i, roots), n_steps), grid.psi.size, int(i.size), rounds


class _Subset:
    """One scalar function per bracket, for :func:`_refine_roots`: ``scale * (v - shift)``
    with v the objective (``derivative=False``) or its derivative in psi, evaluated
    at ``(points, which)``, ``which`` being the brackets the points belong to."""

    def __init__(self, ev: _Evaluator, gci: NDArray[np.int64], n_steps: int, derivative: bool = True,
                 scale: float | NDArray[np.float64] = 1.0, shift: float = 0.0) -> None:
        self.ev, self.gci, self.n_steps, self.derivative = ev, gci, n_steps, derivative
        self.scale = np.broadcast_to(np.asarray(scale, dtype=float), gci.shape)
        self.shift = shift

    def __call__(self, points: NDArray[np.float64], which: NDArray[np.intp]) -> NDArray[np.float64]:
        out = self.ev(points, self.gci[which], self.n_steps, self.derivative)
        return self.scale[which] * (out[-1] - self.shift)


def attitude_feasible_arm_angles(
    robot: SpaceRobot,
    pose: ArrayLike,
    q_start: ArrayLike,
    bound: float,
    *,
    gcs: list[tuple[int, int, int]] | None = None,
    margin: float = 0.0,
    grid_step: float = GRID_STEP,
    xtol: float = XTOL,
    n_steps: int = DEFAULT_STEPS,
) -> dict[tuple[int, int, int], IntervalSet]:
    """The feasible arm angles whose |delta_q| stays within ``bound``, per GC.

    On every feasible interval, the samples of the grid and the refined local minima
    and maxima (:func:`_extrema`) split it into pieces on which |delta_q| is
    monotonic; a piece whose ends lie on opposite sides of the bound holds one root of
    ``|delta_q|^2 - bound^2``, refined to ``xtol`` by the same safeguarded secant
    iteration. Roots, the kept pieces and the interval ends give a union of closed
    intervals (an :class:`IntervalSet`) per GC.
    """
    ctx = _Context(robot, pose, q_start, gcs, margin)
    return _attitude_sets(ctx, bound, grid_step, xtol, n_steps)[0]


class _Context:
    """Validated inputs and the exact feasible sets shared by the solve steps."""

    def __init__(self, robot: SpaceRobot | SRSArm, pose: ArrayLike, q_start: ArrayLike | None,
                 gcs: list[tuple[int, int, int]] | None, margin: float) -> None:
        t0 = time.perf_counter()
        self.robot = robot
        arm = robot.arm if isinstance(robot, SpaceRobot) else robot
        if not isinstance(arm, SRSArm):
            raise TypeError(f"robot must be a SpaceRobot or an SRSArm, got {type(robot).__name__}")
        self.base_arm = arm
        self.arm = arm.with_margin(margin) if margin else arm
        if margin and isinstance(robot, SpaceRobot):
            self.robot = robot.replace(arm=self.arm)
        pose_arr = check_pose(pose)
        if pose_arr.shape != (4, 4):
            raise ValueError(f"pose must be one (4, 4) pose, got {pose_arr.shape}")
        raise_for_pose(pose_arr)
        self.pose = pose_arr
        self.q0 = arm.mid_range.copy() if q_start is None else check_joints(q_start, "q_start")
        if self.q0.shape != (7,):
            raise ValueError(f"q_start must have shape (7,), got {self.q0.shape}")
        self.gcs = list(GCS) if gcs is None else [GCS[gc_index(g)] for g in gcs]
        sets = feasible_arm_angles(self.arm, pose_arr)
        assert isinstance(sets, dict)
        self.feasible = {g: sets[g] for g in self.gcs}
        self.time_feasible = time.perf_counter() - t0
        self.t0 = t0
        if all(s.is_empty for s in self.feasible.values()):
            raise EmptyFeasibleSetError(self.gcs, [self.feasible[g].blocking_joints() for g in self.gcs],
                                        f"limits moved inward by {margin} rad" if margin else "")
        self.evaluator = _Evaluator(self.robot, pose_arr, self.q0) if isinstance(self.robot, SpaceRobot) else None


def _attitude_sets(ctx: _Context, bound: float, grid_step: float, xtol: float,
                   n_steps: int) -> tuple[dict[tuple[int, int, int], IntervalSet], list[IntervalBest]]:
    if ctx.evaluator is None:
        raise TypeError("an attitude bound needs a SpaceRobot")
    if not np.isfinite(bound) or bound < 0:
        raise ValueError(f"attitude bound must be a non-negative number, got {bound}")
    ev = ctx.evaluator
    sets = {g: s for g, s in ctx.feasible.items() if not s.is_empty}
    grid = _sample(ev, sets, grid_step)
    i_min, minima, _ = _local_extrema(ev, grid, xtol)
    i_max, maxima, _ = _local_extrema(ev, grid, xtol, sign=-1.0)
    best = _best_points(ev, grid, (i_min, minima), n_steps)
    # Between consecutive samples, refined extrema and interval ends |delta_q| is monotonic.
    points = np.concatenate([grid.psi, minima, maxima])
    owner = np.concatenate([grid.ivi, grid.ivi[i_min], grid.ivi[i_max]])
    out: dict[tuple[int, int, int], IntervalSet] = {g: IntervalSet() for g in ctx.feasible}
    b2 = bound**2
    pieces: dict[tuple[int, int, int], list[tuple[float, float]]] = {g: [] for g in sets}
    for j, (gc, _, _) in enumerate(grid.intervals):
        k = gc_index(gc)
        pts = np.unique(points[owner == j])
        (f,) = ev(pts, np.full(pts.size, k), n_steps, False)
        g = f - b2
        cross = np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)
        roots = _value_roots(ev, k, pts[cross], pts[cross + 1], g[cross], g[cross + 1], b2, xtol, n_steps)
        # Walk the pieces: inside where g <= 0.
        edges = np.sort(np.concatenate([pts, roots]))
        (fe,) = ev(0.5 * (edges[1:] + edges[:-1]), np.full(edges.size - 1, k), n_steps, False)
        # Isolated touching points (a minimum exactly at the bound) are dropped.
        pieces[gc] += [(edges[m], edges[m + 1]) for m in np.flatnonzero(fe <= b2)]
    for gc, s in sets.items():
        out[gc] = IntervalSet(pieces[gc], excluded=s.excluded) if pieces[gc] else IntervalSet()
    return out, best


def _value_roots(ev: _Evaluator, k: int, a: NDArray[np.float64], b: NDArray[np.float64], ga: NDArray[np.float64],
                 gb: NDArray[np.float64], b2: float, xtol: float, n_steps: int) -> NDArray[np.float64]:
    """Roots of |delta_q|^2 - bound^2 on monotonic pieces [a, b] with a sign change."""
    if a.size == 0:
        return np.empty(0)
    flip = ga > 0  # orient every bracket so that the value rises from a to b
    lo, hi = np.where(flip, b, a), np.where(flip, a, b)
    glo, ghi = np.where(flip, gb, ga), np.where(flip, ga, gb)

    x0 = lo - glo * (hi - lo) / (ghi - glo)
    g0 = _Subset(ev, np.full(a.size, k), n_steps, derivative=False, shift=b2)(x0, np.arange(a.size))
    # _refine_roots expects a < b with g(a) < 0 < g(b): sort each bracket's ends and
    # flip the sign where the value falls from left to right.
    left, right = np.minimum(lo, hi), np.maximum(lo, hi)
    gl, gr = np.where(lo < hi, glo, ghi), np.where(lo < hi, ghi, glo)
    sign = np.where(gl < 0, 1.0, -1.0)
    fun = _Subset(ev, np.full(a.size, k), n_steps, derivative=False, scale=sign, shift=b2)
    roots, _ = _refine_roots(fun, left, right, sign * gl, sign * gr, x0, sign * g0, xtol)
    return roots


def solve(
    robot: SpaceRobot | SRSArm,
    pose: ArrayLike,
    q_start: ArrayLike | None = None,
    objective: str = "base_disturbance",
    *,
    gcs: list[tuple[int, int, int]] | None = None,
    margin: float = 0.0,
    attitude_bound: float | None = None,
    grid_step: float = GRID_STEP,
    xtol: float = XTOL,
    n_steps: int = DEFAULT_STEPS,
) -> ArmAngleSolution:
    """The best arm angle over the exact feasible sets of the chosen GCs.

    Args:
        robot: A :class:`SpaceRobot` (any objective) or an :class:`SRSArm`
            ("joint_limits" only).
        pose: Target tool pose in the arm's world frame (``arm.fk``'s), shape (4, 4).
        q_start: Joints at the start of the motion [rad], shape (7,); mid-range by default.
        objective: "base_disturbance" or "joint_limits" (module docstring).
        gcs: The GCs to search (default all 8).
        margin: Move every joint limit inward by this much [rad] before computing
            the feasible sets (the optimum often sits exactly on a limit).
        attitude_bound: Only arm angles with |delta_q| <= this bound are admitted
            (needs a SpaceRobot); with "joint_limits" the limit-avoiding psi is taken
            among them.
        grid_step: Bracketing grid spacing [rad].
        xtol: Tolerance of the refined arm angle [rad].
        n_steps: Integrator steps of the objective.

    Raises:
        EmptyFeasibleSetError: No GC has a feasible arm angle (names the blocking joints).
        AttitudeBoundError: No feasible arm angle meets the bound (reports the smallest
            reachable |delta_q|).
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError, ShapeError.
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if objective == "base_disturbance" and not isinstance(robot, SpaceRobot):
        raise TypeError("objective 'base_disturbance' needs a SpaceRobot")
    ctx = _Context(robot, pose, q_start, gcs, margin)
    t1 = time.perf_counter()
    searched: dict[tuple[int, int, int], IntervalSet] = dict(ctx.feasible)
    best_all: list[IntervalBest] | None = None
    n_grid = n_br = n_it = 0
    if attitude_bound is not None:
        searched, best_all = _attitude_sets(ctx, float(attitude_bound), grid_step, xtol, n_steps)
        if all(s.is_empty for s in searched.values()):
            w = min(best_all, key=lambda b: b.objective)
            raise AttitudeBoundError(float(attitude_bound), w.objective, w.arm_angle, w.gc)
    live = {g: s for g, s in searched.items() if not s.is_empty}
    if objective == "base_disturbance":
        assert ctx.evaluator is not None
        cands, n_grid, n_br, n_it = _minimize_disturbance(ctx.evaluator, live, grid_step, xtol, n_steps)
        win = min(cands, key=lambda b: b.objective)
    else:
        coef = limit_avoidance_coefficients(ctx.arm, ctx.pose)
        star = np.arctan2(coef[:, 0], coef[:, 1])
        cands = []
        for gc, s in live.items():
            k = gc_index(gc)
            a, b, c = coef[k]
            for lo, hi in s:
                sub = IntervalSet([(lo, hi)], excluded=s.excluded)
                psi = sub.nearest(float(star[k]))
                value = 3.0 - (a * np.sin(psi) + b * np.cos(psi) + c)
                cands.append(IntervalBest(gc, (lo, hi), psi, float(value), psi in (lo, hi)))
        win = min(cands, key=lambda b: b.objective)
    q = ik(ctx.base_arm, ctx.pose, win.arm_angle, win.gc).q
    t2 = time.perf_counter()
    evals = ctx.evaluator.count if ctx.evaluator is not None else 0
    stats = SolveStats(n_grid, n_br, n_it, evals, ctx.time_feasible, t2 - t1, t2 - ctx.t0)
    return ArmAngleSolution(win.arm_angle, win.gc, q, win.objective, objective, ctx.feasible, searched,
                            tuple(cands), stats)
