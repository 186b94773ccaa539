r"""The arm angle that disturbs the satellite least, found over the exact feasible sets.

:func:`solve` searches every global configuration's exact feasible set (a union of
intervals, :mod:`armangle.arm.feasible`) for the arm angle that minimizes an objective:

* ``"disturbance"``: :math:`|\delta q|` of the satellite after the straight joint
  motion from ``q_start`` to the IK joints at psi (:mod:`armangle.space.disturbance`), by the
  Chebyshev search of :mod:`armangle.search.chebyshev` (interpolants of a cheap model with bounds
  of every piece, the objective itself at the candidates) or the grid search of
  :mod:`armangle.search.grid`;
* ``"joint_limits"``: the closed-form limit-avoiding arm angle of docs/space-robot.md
  (its objective value is :math:`3 - (f_s + f_w)/2 \ge 0`, the mean of the shoulder's
  and wrist's :math:`3 - \mathrm{tr}(R R^{dT})`; 0 means both at mid-range);
* any other row of the registry of objectives (:mod:`armangle.objectives`), by the Chebyshev
  search of its model.

The pose's arm plane is computed once; a ``margin`` or an ``attitude_bound`` changes
only the joint limits or the searched sets, never the robot or its compiled functions.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._deprecation import deprecated_alias
from armangle._validation import (
    check_joints,
    check_pose,
    check_positive,
    check_start,
    check_steps,
    raise_for_pose,
)
from armangle.arm.configurations import GC, GCS, GCChoice, as_gc_list, gc_index
from armangle.arm.feasible import FeasibleArmAngles, feasible_arm_angles_all
from armangle.arm.intervals import IntervalSet
from armangle.arm.kinematics import ik, ik_from_plane
from armangle.arm.plane import ArmPlane, arm_plane
from armangle.collision.nearest import collision_free_searched
from armangle.collision.scene import CollisionScene
from armangle.exceptions import (
    AttitudeBoundError,
    EmptyFeasibleSetError,
    IKStatus,
    InvalidArgumentError,
    ShapeError,
    UnreachablePoseError,
)
from armangle.objectives import OBJECTIVES, Objective, builtin_objective, get_objective, objective_names
from armangle.paths.graph import joints_at
from armangle.robots import JointLimits, SpaceRobot, SRSArm
from armangle.search.attitude import chebyshev_attitude_sets
from armangle.search.disturbance import MODEL_RTOL, MODEL_TOL, RESOLUTIONS, resolutions
from armangle.search.grid import (
    GRID_STEP,
    XTOL,
    IntervalBest,
    attitude_sets,
    minimize_over_sets,
)
from armangle.search.joint_objectives import JointObjective, joint_objective
from armangle.search.native import disturbance_minimum, sets_minimum
from armangle.space.disturbance import DEFAULT_STEPS
from armangle.space.objective import ArmAngleObjective

__all__ = [
    "MODEL_RTOL",
    "MODEL_TOL",
    "OBJECTIVES",
    "RESOLUTIONS",
    "SEARCHES",
    "ArmAngleSolution",
    "builtin_objective",
    "joint_objective",
    "SolveStats",
    "attitude_feasible_arm_angles",
    "attitude_feasible_arm_angles_all",
    "solve",
]

#: The 1-D searches: bracketing on a grid with root refinement (:mod:`armangle.search.grid`), or
#: adaptive Chebyshev interpolation with its error estimate (:mod:`armangle.search.chebyshev`).
SEARCHES = ("grid", "chebyshev")


class SolveStats(NamedTuple):
    """Work and time of one :func:`solve` call (times in seconds).

    Attributes:
        grid_points: Objective samples on the bracketing grid.
        brackets: Interior minima refined.
        refine_iterations: Rounds of the batched root refinement.
        evaluations: All objective (and derivative) evaluations.
        time_feasible: Arm plane and exact feasible sets [s].
        time_search: Grid, refinement and final evaluations [s].
        time_total: The whole call [s].
        degree: ``search="chebyshev"``: the largest degree of the interpolants (0 otherwise).
        interpolation_error: Its largest error estimate (the objective's units: ``|delta_q|^2``
            for "disturbance"; 0 for the grid).
        unresolved: Its pieces that did not meet the tolerance (:mod:`armangle.search.chebyshev`).
        excluded: Its pieces dropped by their bounds without a candidate evaluated.
        model_deviation: For "disturbance": the largest relative deviation of the objective
            from its model measured at the candidates (above
            :data:`MODEL_RTOL`: the model broke its bound, and the search was repeated on
            interpolants of the objective itself).
    """

    grid_points: int
    brackets: int
    refine_iterations: int
    evaluations: int
    time_feasible: float
    time_search: float
    time_total: float
    degree: int = 0
    interpolation_error: float = 0.0
    unresolved: int = 0
    excluded: int = 0
    model_deviation: float = 0.0


class ArmAngleSolution(NamedTuple):
    """Result of :func:`solve`.

    Attributes:
        arm_angle: Best psi [rad].
        gc: Its global configuration.
        q: Joints at the optimum [rad], shape (7,).
        objective: Objective value, dimensionless (|delta_q| for "disturbance", the
            trace objective for "joint_limits").
        objective_name: Which objective.
        feasible: The exact feasible set of each GC searched (joint limits, with the
            margin applied).
        searched: The sets actually searched (feasible, and attitude-feasible when a
            bound was given).
        candidates: The best point of every searched interval.
        stats: Work and timings.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> best = armangle.solve(robot, target, q0)
        >>> print(type(best).__name__, best.objective_name, best.q.shape, len(best.feasible))
        ArmAngleSolution disturbance (7,) 8
    """

    arm_angle: float
    gc: GC
    q: NDArray[np.float64]
    objective: float
    objective_name: str
    feasible: dict[GC, FeasibleArmAngles]
    searched: dict[GC, IntervalSet]
    candidates: tuple[IntervalBest, ...]
    stats: SolveStats


class _Problem:
    """Validated inputs, the arm plane and the exact feasible sets of one solve."""

    def __init__(self, robot: SpaceRobot | SRSArm, pose: ArrayLike, q_start: ArrayLike | None,
                 gcs: GCChoice, margin: float, singularity_margin: ArrayLike | None = None,
                 clamp_start: bool = False) -> None:
        self.t0 = time.perf_counter()
        arm = robot.arm if isinstance(robot, SpaceRobot) else robot
        if not isinstance(arm, SRSArm):
            raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot or an SRSArm")
        self.robot, self.arm = robot, arm
        self.limits: JointLimits = arm.joint_limits.inward(margin) if margin else arm.joint_limits
        pose_arr = check_pose(pose)
        if pose_arr.shape != (4, 4):
            raise ShapeError("pose", pose_arr.shape, "(4, 4): one pose")
        self.plane: ArmPlane = arm_plane(arm, pose_arr)
        if int(self.plane.status) != IKStatus.OK:  # a malformed pose first, as raise_for_pose
            raise_for_pose(pose_arr)
            raise UnreachablePoseError(float(self.plane.distance), arm.reach)
        # The sets of all GCs in one compiled call (the hot path's, under the arm's own limits).
        sets = feasible_arm_angles_all(arm, pose_arr, self.limits if margin else None, singularity_margin)
        self.pose = pose_arr
        self.q_start = arm.mid_range.copy() if q_start is None else check_joints(q_start, "q_start")
        if self.q_start.shape != (7,):
            raise ShapeError("q_start", self.q_start.shape, "(7,)")
        self.q_start = check_start(self.q_start, arm.lower, arm.upper, clamp_start)
        self.gcs = as_gc_list(gcs)
        self.feasible = {g: sets[g] for g in self.gcs}
        self.time_feasible = time.perf_counter() - self.t0
        if all(s.is_empty for s in self.feasible.values()):
            raise EmptyFeasibleSetError(self.gcs, [self.feasible[g].blocking_joints() for g in self.gcs],
                                        f"limits moved inward by {margin} rad" if margin else "")
        self.objective = (ArmAngleObjective(robot, self.plane, self.q_start, self.limits)
                          if isinstance(robot, SpaceRobot) else None)


def attitude_feasible_arm_angles_all(robot: SpaceRobot, pose: ArrayLike, q_start: ArrayLike, bound: float, *,
                                     gcs: GCChoice = None, margin: float = 0.0, search: str = "chebyshev",
                                 resolution: float | None = None, joint_resolution: float | None = None,
                                 grid_step: float = GRID_STEP, xtol: float = XTOL,
                                 n_steps: int = DEFAULT_STEPS,
                                 singularity_margin: ArrayLike | None = None,
                                 clamp_start: bool = False) -> dict[GC, IntervalSet]:
    """The feasible arm angles whose |delta_q| stays within ``bound``, per GC: from
    Chebyshev interpolants of the objective (:func:`armangle.search.attitude.chebyshev_attitude_sets`)
    or, with ``search="grid"``, from a grid (:func:`armangle.search.grid.attitude_sets`).

    Args:
        robot: The robot.
        pose: Target tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        q_start: Start joints [rad], shape (7,).
        bound: Largest admitted |delta_q| (dimensionless: the sine of half the
            satellite's rotation angle).
        gcs: The GCs (default all 8).
        margin: Joint-limit margin [rad].
        search: "chebyshev" or "grid".
        resolution: For "chebyshev": the samples' largest spacing in psi [rad] (default
            :data:`RESOLUTIONS`).
        joint_resolution: For "chebyshev": the largest joint change between neighbouring
            samples [rad].
        grid_step: For "grid": the bracketing grid spacing [rad].
        xtol: Tolerance of the refined boundaries [rad].
        n_steps: Integrator steps of the objective.
        singularity_margin: As :func:`solve`.
        clamp_start: As :func:`solve`.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> sets = armangle.attitude_feasible_arm_angles_all(robot, target, q0, 0.2, gcs='+++')
        >>> print(list(sets), f'{sets[(1, 1, 1)].measure:.3f}')
        [(1, 1, 1)] 2.605
    """
    if not isinstance(robot, SpaceRobot):
        raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot for an attitude bound")
    if search not in SEARCHES:
        raise InvalidArgumentError("search", search, f"one of {SEARCHES}")
    prob = _Problem(robot, pose, q_start, gcs, margin, singularity_margin, clamp_start)
    steps = resolutions("disturbance", resolution, joint_resolution)
    return _attitude_sets(prob, float(bound), search, steps, grid_step, xtol, check_steps(n_steps))


def _attitude_sets(prob: _Problem, bound: float, search: str, resolution: tuple[float, float],
                   grid_step: float, xtol: float, n_steps: int) -> dict[GC, IntervalSet]:
    """The attitude-feasible sets of the problem's feasible sets (by ``search``)."""
    assert prob.objective is not None
    if search == "grid":
        return attitude_sets(prob.objective, prob.feasible, bound, grid_step, xtol, n_steps)[0]
    return chebyshev_attitude_sets(prob.objective, prob.plane, prob.feasible, bound, resolution, n_steps,
                                   xtol)


def _chebyshev_search(prob: _Problem, live: dict[GC, IntervalSet], objective: JointObjective | None,
                      resolution: tuple[float, float], n_steps: int,
                      xtol: float) -> tuple[list[IntervalBest], SolveStats]:
    """The Chebyshev search over the live sets, split at each GC4's singular points and where
    theta_2 and theta_6 come nearest 0 and pi; ``resolution`` is (psi, joint) [rad]. Of the
    objective's model, or (None) of the compiled arm-angle objective, ``|delta_q|^2``."""
    if objective is not None:
        user = joint_objective(objective, prob.q_start)

        def fun(psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
            q, _ = joints_at(prob.arm, prob.plane, np.zeros(psi.size, np.int64), psi, gci, prob.limits)
            out = np.asarray(user(q), dtype=float)
            if out.shape != (psi.size,):
                raise InvalidArgumentError("objective", getattr(user, "__name__", "callable"),
                                           f"a callable (N, 7) -> (N,); for N = {psi.size} it returned "
                                           f"{out.shape}")
            return out

        res = sets_minimum(fun, prob.plane, live, resolution)
    else:
        assert prob.objective is not None
        found = disturbance_minimum(prob.objective, prob.plane, live, resolution, n_steps, xtol)
        assert found is not None
        res = found
    value = res.value if objective is not None else float(np.sqrt(max(res.value, 0.0)))
    end = res.arm_angle in res.piece
    best = [IntervalBest(GCS[res.gc_index], res.piece, res.arm_angle, value, bool(end))]
    stats = SolveStats(0, 0, 0, res.evaluations, prob.time_feasible, 0.0, 0.0, res.degree, res.error,
                       res.unresolved, res.excluded, res.model_deviation)
    return best, stats


def solve(
    robot: SpaceRobot | SRSArm,
    pose: ArrayLike,
    q_start: ArrayLike | None = None,
    objective: str | JointObjective = "disturbance",
    *,
    search: str = "chebyshev",
    resolution: float | None = None,
    joint_resolution: float | None = None,
    gcs: GCChoice = None,
    margin: float = 0.0,
    attitude_bound: float | None = None,
    grid_step: float = GRID_STEP,
    xtol: float = XTOL,
    n_steps: int = DEFAULT_STEPS,
    singularity_margin: ArrayLike | None = None,
    clamp_start: bool = False,
    collision: CollisionScene | None = None,
    clearance: float = 0.0,
) -> ArmAngleSolution:
    """The best arm angle over the exact feasible sets of the chosen GCs.

    Args:
        robot: A :class:`~armangle.robots.SpaceRobot` (any objective) or an
            :class:`~armangle.robots.SRSArm` ("joint_limits" only).
        pose: Target tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        q_start: Joints at the start of the motion [rad], shape (7,); mid-range by default.
        objective: The name of a registered objective (:mod:`armangle.objectives`:
            "disturbance", "joint_limits", "length" and any added), or a user's objective
            to minimize over the exact feasible sets (searched with ``search="chebyshev"``): a
            callable on joint batches (N, 7) [rad] -> (N,), or a CasADi Function of q or of
            (q_start, q) with one scalar output (:func:`joint_objective`).
        search: "chebyshev" (the default; :mod:`armangle.search.chebyshev`: interpolants to a stated
            tolerance with bounds of every piece, every critical point; ``stats`` reports the
            degree, the error estimate, the pieces dropped and the model's deviation) or
            "grid" (bracketing at ``grid_step`` and root refinement: a minimum narrower than
            the grid step can be missed).
        resolution: For "chebyshev": the largest spacing of the samples in psi [rad] (default
            :data:`RESOLUTIONS`); a feature of the objective narrower than this can be missed.
        joint_resolution: For "chebyshev": the largest joint change between neighbouring
            samples [rad]: where the joints turn fast in psi the samples are closer (default
            :data:`RESOLUTIONS`).
        gcs: The GCs to search: None (all 8), one GC (three signs or a text such as
            "+-+"), or a sequence of them.
        margin: Move every joint limit inward by this much [rad] before computing
            the feasible sets (the optimum often sits exactly on a limit).
        attitude_bound: Only arm angles with |delta_q| <= this bound are admitted
            (needs a SpaceRobot; inf or None: no bound); with "joint_limits" the
            limit-avoiding psi is taken among them.
        grid_step: Bracketing grid spacing [rad].
        xtol: Tolerance of the refined arm angle [rad].
        n_steps: Integrator steps of the objective.
        singularity_margin: Keep theta_2 and theta_6 this far from 0 and +-pi and
            theta_4 from 0 and pi [rad] (one number, or 7;
            :func:`armangle.arm.feasible.limit_args`): the paper's section 5 keeps the
            arm away from its singular configurations this way.
        clamp_start: Clamp a ``q_start`` outside the arm's joint limits onto them; without
            it such a start is an error.
        collision: A collision scene (:mod:`armangle.collision`): only certified collision-free
            arm angles are searched (docs/collision.md; boundaries within 1e-4 rad).
        clearance: The least distance of every checked pair with ``collision`` [m].

    Raises:
        EmptyFeasibleSetError: No GC has a feasible arm angle (names the blocking joints).
        AttitudeBoundError: No feasible arm angle meets the bound (reports the smallest
            reachable |delta_q|).
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError, ShapeError.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> best = armangle.solve(robot, target, q0)
        >>> print(f'{np.degrees(best.arm_angle):.3f}', armangle.gc_label(best.gc), f'{best.objective:.4f}')
        20.608 (-,+,-) 0.0733
        >>> limits = armangle.solve(robot.arm, target, objective='joint_limits')
        >>> print(limits.objective_name, f'{limits.objective:.4f}')
        joint_limits 1.2219
    """
    row: Objective | None = None
    if isinstance(objective, str):
        try:
            row = get_objective(objective)
        except InvalidArgumentError:
            raise InvalidArgumentError("objective", objective,
                                       f"one of {objective_names()} or a callable (N, 7) -> (N,)") from None
    elif not (callable(objective) or isinstance(objective, ca.Function)):
        raise InvalidArgumentError("objective", objective, f"one of {objective_names()}, a callable "
                                   "(N, 7) -> (N,) or a CasADi Function")
    if search not in SEARCHES:
        raise InvalidArgumentError("search", search, f"one of {SEARCHES}")
    if row is None or not (row.compiled or row.closed_form):
        search = "chebyshev"  # the grid search evaluates the compiled objective only
    grid_step, xtol = check_positive(grid_step, "grid_step"), check_positive(xtol, "xtol")
    n_steps = check_steps(n_steps)
    if attitude_bound is not None:
        bound = float(attitude_bound)
        if not bound >= 0.0:
            raise InvalidArgumentError("attitude_bound", attitude_bound,
                                       "a non-negative number (inf: no bound)")
        attitude_bound = None if np.isinf(bound) else bound
    if row is not None:
        row.check_robot(robot)
    if attitude_bound is not None and not isinstance(robot, SpaceRobot):
        raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot for an attitude bound")
    prob = _Problem(robot, pose, q_start, gcs, margin, singularity_margin, clamp_start)
    t1 = time.perf_counter()
    searched: dict[GC, IntervalSet] = dict(prob.feasible)
    n_grid = n_br = n_it = 0
    if attitude_bound is not None:
        assert prob.objective is not None
        dist_res = resolutions("disturbance", resolution, joint_resolution)
        searched = _attitude_sets(prob, float(attitude_bound), search, dist_res, grid_step, xtol, n_steps)
        if all(s.is_empty for s in searched.values()):  # report the least |delta_q| there is
            live_f = {g: s for g, s in prob.feasible.items() if not s.is_empty}
            if search == "grid":
                w = min(minimize_over_sets(prob.objective, live_f, grid_step, xtol, n_steps)[0],
                        key=lambda b: b.objective)
                raise AttitudeBoundError(float(attitude_bound), w.objective, w.arm_angle, w.gc)
            least = disturbance_minimum(prob.objective, prob.plane, live_f, dist_res, n_steps, xtol)
            assert least is not None
            raise AttitudeBoundError(float(attitude_bound), float(np.sqrt(max(least.value, 0.0))),
                                     least.arm_angle, GCS[least.gc_index])
    if collision is not None:
        searched = collision_free_searched(robot, prob.pose, searched, collision, clearance,
                                           limits=prob.limits if margin else None)
    live = {g: s for g, s in searched.items() if not s.is_empty}
    cheb: SolveStats | None = None
    if row is not None and row.closed_form is not None:
        cands = row.closed_form(prob.arm, prob.plane, live)
    elif search == "chebyshev":
        steps = (row.resolutions(resolution, joint_resolution) if row is not None
                 else resolutions("custom", resolution, joint_resolution))
        model = None if row is not None and row.compiled else (
            objective if row is None else row.model(robot, n_steps))
        cands, cheb = _chebyshev_search(prob, live, model, steps, n_steps, xtol)
    else:  # the grid search of the compiled objective
        assert prob.objective is not None
        cands, n_grid, n_br, n_it = minimize_over_sets(prob.objective, live, grid_step, xtol, n_steps)
    win = min(cands, key=lambda b: b.objective)
    q = (ik(prob.arm, prob.pose, win.arm_angle, win.gc).q if not margin  # the same kernel's one-pose path
         else ik_from_plane(prob.arm, prob.plane, win.arm_angle, [gc_index(win.gc)], prob.limits).q[0])
    t2 = time.perf_counter()
    evals = prob.objective.count if prob.objective is not None else 0
    stats = SolveStats(n_grid, n_br, n_it, evals, prob.time_feasible, t2 - t1, t2 - prob.t0)
    if cheb is not None:
        stats = stats._replace(evaluations=cheb.evaluations, degree=cheb.degree,
                               interpolation_error=cheb.interpolation_error, unresolved=cheb.unresolved,
                               excluded=cheb.excluded, model_deviation=cheb.model_deviation)
    name = (objective if isinstance(objective, str) else objective.name()
            if isinstance(objective, ca.Function) else getattr(objective, "__name__", "custom"))
    return ArmAngleSolution(win.arm_angle, win.gc, q, win.objective, name, prob.feasible, searched,
                            tuple(cands), stats)


#: The 0.2 name of :func:`attitude_feasible_arm_angles_all`.
attitude_feasible_arm_angles = deprecated_alias(
    attitude_feasible_arm_angles_all, "attitude_feasible_arm_angles", "attitude_feasible_arm_angles_all")
