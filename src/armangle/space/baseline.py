r"""The full 7-joint nonlinear program that the arm-angle method is measured against.

docs/space-robot.md: variables :math:`q_f` within the joint limits, the end-effector
pose constraint :math:`FK(q_f) = T_d`, and the same objective through the same
integrator as :func:`armangle.solve` (:func:`armangle.space.disturbance.make_disturbance_function`),
minimized as :math:`|\delta q|^2` (smooth) and reported as :math:`|\delta q|`.

The pose constraint is 6 equalities and one inequality:

* position: :math:`p(q_f) - p_d = 0` (3) [m];
* orientation: the skew part of :math:`E = R_d^T R(q_f)`,
  :math:`(E_{32} - E_{23}, E_{13} - E_{31}, E_{21} - E_{12}) / 2 = 0` (3), which
  vanishes at zero error and at every 180-degree error, so
* :math:`\mathrm{tr}(E) \ge 1` removes the 180-degree roots (the trace is 3 at zero
  error, -1 at 180 degrees, and 1 at 90 degrees).

The problem is built once per Hessian mode and integrator steps, with the target pose
and the start joints as NLP parameters (:func:`build_nlp`), so that timing a solve
(:func:`solve_nlp`) measures IPOPT, not graph construction. It is built either for every
robot (the robot's numbers, :func:`armangle.space.dynamics.model_parameters`, are parameters too)
or for one robot, whose numbers are then folded into the graph as constants: the faster
problem, which :func:`ipopt_full` uses, so that the baseline is measured at its best. The CasADi
graph is expanded to SX (``expand=True``). Two Hessian modes: ``"exact"`` (CasADi's
exact Hessian of the Lagrangian) and ``"limited-memory"`` (IPOPT's L-BFGS).
"""

from __future__ import annotations

import time
import weakref
from typing import NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_joints, check_pose, raise_for_pose
from armangle.exceptions import InvalidArgumentError, ShapeError
from armangle.robots import JointLimits, SpaceRobot
from armangle.space.disturbance import DEFAULT_STEPS, make_disturbance_function
from armangle.space.dynamics import N_PARAMETERS, make_kinematics_function, model_parameters

__all__ = [
    "HESSIAN_MODES",
    "BaselineNLP",
    "BaselineResult",
    "StartResult",
    "build_nlp",
    "constraint_violation",
    "ipopt_full",
    "solve_nlp",
]

#: IPOPT's Hessian options: the exact Hessian of the Lagrangian, or L-BFGS.
HESSIAN_MODES = ("exact", "limited-memory")
#: IPOPT's tolerances: the pose constraints are met to 1e-10 (m, and sine of the
#: angle error), the KKT conditions to 1e-10 of the objective's scale.
IPOPT_TOL = 1e-10
IPOPT_MAX_ITER = 500


class BaselineNLP(NamedTuple):
    """A built NLP: the CasADi solver and its constraint bounds.

    Attributes:
        solver: ``casadi.nlpsol`` with IPOPT; parameters p = (vec(T_d) in the satellite
            frame [16], q_start [7] [rad], and unless specialized the robot's model
            parameters).
        lbg: Lower constraint bounds (6 equalities, trace >= 1).
        ubg: Upper constraint bounds.
        hessian: The Hessian mode.
        build_time: Seconds to build [s].
        constraints: casadi.Function q_f, p -> g, for checking a solution.
        specialized: The robot's numbers are constants of the problem (built for one
            robot), not parameters.
        n_steps: Integrator steps of the objective.
    """

    solver: ca.Function
    lbg: NDArray[np.float64]
    ubg: NDArray[np.float64]
    hessian: str
    build_time: float
    constraints: ca.Function
    specialized: bool = False
    n_steps: int = DEFAULT_STEPS


class StartResult(NamedTuple):
    """One IPOPT run from one initial guess.

    Attributes:
        initial_guess: IPOPT's initial joints [rad], shape (7,).
        q: Final joints [rad], shape (7,).
        objective: |delta_q| at ``q`` (full integrator), dimensionless.
        constraint_violation: Max violation of the pose constraints and the joint
            limits at ``q`` (see :func:`constraint_violation`).
        iterations: IPOPT iterations.
        status: IPOPT's return status.
        success: IPOPT reported success and the violation is below 1e-8.
        wall_time: Seconds spent in the solve [s].
    """

    initial_guess: NDArray[np.float64]
    q: NDArray[np.float64]
    objective: float
    constraint_violation: float
    iterations: int
    status: str
    success: bool
    wall_time: float


class BaselineResult(NamedTuple):
    """All runs of :func:`ipopt_full`, in the order they ran (from q_start first).

    Attributes:
        runs: One :class:`StartResult` per initial guess.
        best: Index of the best successful run (lowest objective), or -1.
        hessian: The Hessian mode.
    """

    runs: tuple[StartResult, ...]
    best: int
    hessian: str

    @property
    def best_run(self) -> StartResult | None:
        """The best successful run, or None when no run succeeded."""
        return self.runs[self.best] if self.best >= 0 else None

    @property
    def total_time(self) -> float:
        """Wall time of all runs [s]."""
        return float(sum(r.wall_time for r in self.runs))

    def time_to(self, objective: float) -> float | None:
        """Wall time [s] of the runs up to and including the first successful one whose
        objective is at or below ``objective``; None when no run reaches it."""
        elapsed = 0.0
        for run in self.runs:
            elapsed += run.wall_time
            if run.success and run.objective <= objective:
                return elapsed
        return None


def _pose_residual(q: ca.SX, target: ca.SX, params: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(6 equality residuals, trace(R_d^T R)) for the tool pose in the satellite frame."""
    ee = make_kinematics_function()(q, ca.SX.zeros(7), ca.SX.zeros(6), params)[4]
    rd, pd = target[:3, :3], target[:3, 3]
    e = ca.mtimes(rd.T, ee[:3, :3])
    skew = 0.5 * ca.vertcat(e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1])
    return ca.vertcat(ee[:3, 3] - pd, skew), ca.trace(e)


_NLPS: dict[tuple[str, int], BaselineNLP] = {}
_ROBOT_NLPS: weakref.WeakKeyDictionary[SpaceRobot, dict[tuple[str, int], BaselineNLP]] = (
    weakref.WeakKeyDictionary())


def build_nlp(hessian: str = "exact", n_steps: int = DEFAULT_STEPS,
              robot: SpaceRobot | None = None) -> BaselineNLP:
    """Build (cached) the full-joint NLP.

    Without ``robot`` the problem serves every robot: its numbers are NLP parameters. With
    ``robot`` they are substituted as constants before IPOPT's functions are made, so
    that CasADi folds them (zero centres-of-mass components, diagonal inertias, identity
    mounts drop out of the graph): the fastest baseline for that robot, which is what
    :func:`ipopt_full` and the benchmark run against.

    Args:
        hessian: "exact" or "limited-memory".
        n_steps: Integrator steps of the objective (same default as the arm-angle method).
        robot: The robot to specialize for, or None.
    """
    if hessian not in HESSIAN_MODES:
        raise InvalidArgumentError("hessian", hessian, f"one of {HESSIAN_MODES}")
    key = (hessian, int(n_steps))
    cache = _NLPS if robot is None else _ROBOT_NLPS.setdefault(robot, {})
    if key in cache:
        return cache[key]
    t0 = time.perf_counter()
    qf = ca.SX.sym("q_end", 7)
    p = ca.SX.sym("p", 23)
    target, q0 = ca.reshape(p[:16], 4, 4), p[16:23]
    if robot is None:
        params = ca.SX.sym("params", N_PARAMETERS)
        p_all = ca.vertcat(p, params)
    else:  # the numbers enter the calls as constants, and the expanded graph folds them
        params = ca.DM(model_parameters(robot))
        p_all = p
    f = ca.sumsqr(make_disturbance_function(None, n_steps)(q0, qf, params)[1])
    eq, tr = _pose_residual(qf, target, params)
    g = ca.vertcat(eq, tr)
    opts = {
        "expand": True,
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": IPOPT_TOL,
        "ipopt.constr_viol_tol": IPOPT_TOL,
        "ipopt.max_iter": IPOPT_MAX_ITER,
    }
    if hessian == "limited-memory":
        opts["ipopt.hessian_approximation"] = "limited-memory"
    solver = ca.nlpsol(f"armangle_baseline_{hessian.replace('-', '_')}", "ipopt",
                       {"x": qf, "p": p_all, "f": f, "g": g}, opts)
    nlp = BaselineNLP(
        solver,
        np.r_[np.zeros(6), 1.0],
        np.r_[np.zeros(6), np.inf],
        hessian,
        time.perf_counter() - t0,
        ca.Function("baseline_constraints", [qf, p_all], [g], ["q_end", "p"], ["g"]),
        robot is not None,
        int(n_steps),
    )
    cache[key] = nlp
    return nlp


def _params(robot: SpaceRobot, pose: NDArray[np.float64], q_start: NDArray[np.float64],
            specialized: bool = False) -> NDArray[np.float64]:
    target = robot.mount @ pose  # the pose is given in the arm's world frame
    if specialized:
        return np.r_[target.ravel(order="F"), q_start]
    return np.r_[target.ravel(order="F"), q_start, model_parameters(robot)]


def constraint_violation(robot: SpaceRobot, pose: ArrayLike, q: ArrayLike) -> float:
    """Max violation at q of the pose equalities [m, sine of angle], the trace
    inequality and the joint limits [rad]."""
    pose = check_pose(pose)
    q = check_joints(q)
    nlp = build_nlp("limited-memory")
    g = np.asarray(nlp.constraints(q, _params(robot, pose, np.zeros(7)))).ravel()
    viol = max(np.abs(g[:6]).max(), max(0.0, 1.0 - g[6]))
    lim = max(0.0, float((robot.arm.lower - q).max()), float((q - robot.arm.upper).max()))
    return float(max(viol, lim))


def solve_nlp(nlp: BaselineNLP, robot: SpaceRobot, pose: NDArray[np.float64], q_start: NDArray[np.float64],
              initial_guess: NDArray[np.float64], limits: JointLimits | None = None) -> StartResult:
    """One IPOPT solve from ``initial_guess`` within ``limits`` (default the arm's); the
    constraint violation is checked independently of IPOPT's report."""
    if nlp.specialized and _ROBOT_NLPS.get(robot, {}).get((nlp.hessian, nlp.n_steps)) is not nlp:
        raise InvalidArgumentError("nlp", "specialized for another robot", "build_nlp(..., robot=robot)")
    p = _params(robot, pose, q_start, nlp.specialized)
    lim = robot.arm.joint_limits if limits is None else limits
    t0 = time.perf_counter()
    sol = nlp.solver(x0=initial_guess, p=p, lbx=lim.lower, ubx=lim.upper, lbg=nlp.lbg, ubg=nlp.ubg)
    wall = time.perf_counter() - t0
    stats = nlp.solver.stats()
    q = np.asarray(sol["x"]).ravel()
    g = np.asarray(sol["g"]).ravel()
    viol = max(np.abs(g[:6]).max(), max(0.0, 1.0 - g[6]))
    viol = max(viol, float(np.maximum(lim.lower - q, 0).max()), float(np.maximum(q - lim.upper, 0).max()))
    objective = float(np.sqrt(float(sol["f"])))
    status = str(stats.get("return_status", "unknown"))
    success = bool(stats.get("success", False)) and bool(viol <= 1e-8)
    return StartResult(initial_guess.copy(), q, objective, float(viol), int(stats.get("iter_count", -1)),
                       status, success, wall)


def ipopt_full(
    robot: SpaceRobot,
    pose: ArrayLike,
    q_start: ArrayLike,
    initial_guesses: int | ArrayLike = 0,
    *,
    rng: np.random.Generator | None = None,
    hessian: str = "exact",
    n_steps: int = DEFAULT_STEPS,
    stop_at: float | None = None,
) -> BaselineResult:
    """The full 7-joint IPOPT baseline from q_start and from further initial guesses.

    Args:
        robot: The space robot.
        pose: Target tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        q_start: Start joints of the motion [rad], shape (7,); also the first
            initial guess.
        initial_guesses: Number of further random initial guesses, uniform within the
            limits (drawn from ``rng``), or an array (n, 7) of them.
        rng: Generator for random guesses (required when ``initial_guesses`` is a positive int).
        hessian: "exact" or "limited-memory".
        n_steps: Integrator steps of the objective.
        stop_at: Stop after the first successful run whose objective is at or below
            this value (the benchmark's time-to-target).
    """
    pose = check_pose(pose)
    if pose.shape != (4, 4):
        raise ShapeError("pose", pose.shape, "(4, 4)")
    raise_for_pose(pose)
    q0 = check_joints(q_start, "q_start")
    arm = robot.arm
    if isinstance(initial_guesses, (int, np.integer)):
        n = int(initial_guesses)
        if n > 0 and rng is None:
            raise InvalidArgumentError("rng", rng, "np.random.default_rng(seed) for random initial guesses")
        guesses = (rng.uniform(arm.lower, arm.upper, size=(n, 7)) if n > 0 and rng is not None
                   else np.empty((0, 7)))
    else:
        guesses = check_joints(initial_guesses, "initial_guesses").reshape(-1, 7)
    nlp = build_nlp(hessian, n_steps, robot)
    runs: list[StartResult] = []
    best, best_f = -1, np.inf
    for x0 in np.vstack([q0[None, :], guesses]):
        run = solve_nlp(nlp, robot, pose, q0, np.clip(x0, arm.lower, arm.upper))
        runs.append(run)
        if run.success and run.objective < best_f:
            best, best_f = len(runs) - 1, run.objective
        if stop_at is not None and run.success and run.objective <= stop_at:
            break
    return BaselineResult(tuple(runs), best, hessian)
