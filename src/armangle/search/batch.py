"""Many arm-angle tasks at once: :func:`solve_batch` is :func:`armangle.solve` over a batch of
target poses and start joints. For an objective the compiled arm-angle objective evaluates
("disturbance", either search; :mod:`armangle.objectives`), every task's evaluations are in
the same batched calls of one compiled objective (:class:`~armangle.space.objective.ArmAngleObjective`
with one column block per task); any other registered objective is solved task by task.

Each task's columns are the ones :func:`armangle.solve` evaluates for it alone, and the
compiled objective evaluates every column on its own, so each result equals that task's
own :func:`armangle.solve` (tested bit for bit). Poses that cannot be solved do not raise:
the batch reports them in ``solved`` with a reason each.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_joints, check_pose, check_positive, check_start, check_steps
from armangle.arm.configurations import GC, GCS, GCChoice, as_gc_list, gc_index, gc_label
from armangle.arm.feasible import feasible_from_plane
from armangle.arm.intervals import IntervalSet
from armangle.arm.kinematics import ik_from_plane
from armangle.arm.plane import arm_plane, pose_stack
from armangle.exceptions import ArmAngleError, IKStatus, InvalidArgumentError, ShapeError
from armangle.objectives import get_objective
from armangle.robots import SpaceRobot, SRSArm
from armangle.search.grid import GRID_STEP, XTOL, minimize_over_sets
from armangle.search.native import disturbance_minimum
from armangle.search.solver import SEARCHES, solve
from armangle.space.disturbance import DEFAULT_STEPS
from armangle.space.objective import ArmAngleObjective

__all__ = ["BatchSolution", "solve_batch"]


class BatchSolution(NamedTuple):
    """The best arm angle of every task of a batch (:func:`solve_batch`).

    Attributes:
        arm_angle: Best psi [rad], shape (...); NaN where not solved.
        gc: Its GC as signs (GC2, GC4, GC6), shape (..., 3); 0 where not solved.
        q: The joints there [rad], shape (..., 7); NaN where not solved.
        objective: The objective there (``|delta_q|`` for "disturbance", dimensionless),
            shape (...); NaN where not solved.
        solved: Whether the task has a solution, shape (...).
        reason: "" for a solved task, else why not (the pose's defect, or the GCs' blocking
            joints), shape (...).
        evaluations: Objective columns evaluated for the whole batch.
        time_total: Wall time of the call [s].

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> far = target.copy(); far[:3, 3] = 10.0
        >>> res = armangle.solve_batch(robot, np.stack([target, far]), q0)
        >>> print(type(res).__name__, res.solved, res.reason[1])
        BatchSolution [ True False] wrist centre outside the reachable shoulder-to-wrist range
    """

    arm_angle: NDArray[np.float64]
    gc: NDArray[np.int64]
    q: NDArray[np.float64]
    objective: NDArray[np.float64]
    solved: NDArray[np.bool_]
    reason: NDArray[np.str_]
    evaluations: int
    time_total: float


def _inputs(robot: SpaceRobot | SRSArm, pose: ArrayLike, q_start: ArrayLike | None,
            clamp_start: bool) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[int, ...]]:
    """(poses (T, 4, 4), starts (T, 7), batch shape), or raise for shapes and non-numbers."""
    arm = robot.arm if isinstance(robot, SpaceRobot) else robot
    poses = check_pose(pose)
    batch = poses.shape[:-2]
    start = arm.mid_range if q_start is None else check_joints(q_start, "q_start")
    try:
        starts = np.broadcast_to(start, batch + (7,))
    except ValueError:
        raise ShapeError("q_start", np.shape(start), f"(7,) or broadcasting to {batch + (7,)}") from None
    starts = check_start(starts, arm.lower, arm.upper, clamp_start)
    return pose_stack(poses), np.ascontiguousarray(starts.reshape(-1, 7)), batch


def solve_batch(robot: SpaceRobot | SRSArm, pose: ArrayLike, q_start: ArrayLike | None = None,
                objective: str = "disturbance", *, search: str = "chebyshev", resolution: float | None = None,
                joint_resolution: float | None = None,
                gcs: GCChoice = None, margin: float = 0.0, grid_step: float = GRID_STEP,
                xtol: float = XTOL, n_steps: int = DEFAULT_STEPS,
                singularity_margin: ArrayLike | None = None, clamp_start: bool = False) -> BatchSolution:
    """The best arm angle of every task: :func:`armangle.solve` over target poses
    (..., 4, 4) and start joints; for "disturbance" all tasks' objective evaluations batched
    together.

    Args:
        robot: The space robot (an SRSArm for an objective that needs no satellite).
        pose: Target tool poses in the arm's world frame, shape (..., 4, 4) (translation [m]).
        q_start: Start joints [rad], (7,) for all tasks or broadcasting to (..., 7);
            mid-range by default.
        objective: A registered objective's name (:mod:`armangle.objectives`).
        search: "chebyshev" (default) or "grid", as :func:`armangle.solve`.
        resolution: The Chebyshev search's psi resolution [rad], as :func:`armangle.solve`.
        joint_resolution: Its joint resolution [rad], as :func:`armangle.solve`.
        gcs: The GCs to search (default all 8), as :func:`armangle.solve`.
        margin: Move every joint limit inward by this much [rad] first.
        grid_step: Bracketing grid spacing [rad].
        xtol: Tolerance of the refined arm angle [rad].
        n_steps: Integrator steps of the objective.
        singularity_margin: As :func:`armangle.solve`.
        clamp_start: As :func:`armangle.solve`: clamp starts outside the arm's limits onto
            them (else they are an error of the batch as a whole).

    Returns:
        A :class:`BatchSolution`; a task whose pose is malformed or out of reach, or has no
        feasible arm angle in the chosen GCs, is not solved and says why.

    Raises:
        ShapeError, InvalidArgumentError, NonFiniteInputError: The batch as a whole (shapes,
            a start that is not finite or outside the limits, options).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> res = armangle.solve_batch(robot, np.stack([target, target]), q0)
        >>> print(res.solved, res.objective.round(4))
        [ True  True] [0.0733 0.0733]
    """
    t0 = time.perf_counter()
    row = get_objective(objective)
    row.check_robot(robot)
    poses, starts, batch = _inputs(robot, pose, q_start, clamp_start)
    grid_step, xtol = check_positive(grid_step, "grid_step"), check_positive(xtol, "xtol")
    if search not in SEARCHES:
        raise InvalidArgumentError("search", search, f"one of {SEARCHES}")
    n_steps = check_steps(n_steps)
    if not row.compiled:
        row.resolutions(resolution, joint_resolution)  # the options' errors are the batch's
        return _task_by_task(robot, poses, starts, batch, objective, t0, search=search,
                             resolution=resolution, joint_resolution=joint_resolution, gcs=gcs,
                             margin=margin, grid_step=grid_step, xtol=xtol, n_steps=n_steps,
                             singularity_margin=singularity_margin)
    assert isinstance(robot, SpaceRobot)
    arm, chosen = robot.arm, as_gc_list(gcs)
    limits = arm.joint_limits.inward(margin) if margin else arm.joint_limits
    n = len(poses)
    plane = arm_plane(arm, poses)
    sets = feasible_from_plane(arm, plane, limits, singularity_margin)
    reason = np.array([IKStatus(int(s)).reason if s else "" for s in plane.status], dtype=object)
    tasks: list[Mapping[GC, IntervalSet]] = []
    for t in range(n):
        live = {g: fs for g in chosen if not (fs := sets.select(t, g)).is_empty} if not reason[t] else {}
        if not reason[t] and not live:
            blocking = "; ".join(f"GC {gc_label(g)}: joints {sets.select(t, g).blocking_joints()}"
                                 for g in chosen)
            reason[t] = f"no feasible arm angle ({blocking})"
        tasks.append(live)
    arm_angle, best_value = np.full(n, np.nan), np.full(n, np.nan)
    gci = np.full(n, -1, dtype=np.int64)
    ev = ArmAngleObjective(robot, plane, starts, limits)
    if any(tasks) and search == "chebyshev":
        steps = row.resolutions(resolution, joint_resolution)
        for t, task in enumerate(tasks):  # each task as solve() searches it
            found = disturbance_minimum(ev, plane, task, steps, n_steps, xtol, t) if task else None
            if found is not None:
                best_value[t], arm_angle[t] = np.sqrt(max(found.value, 0.0)), found.arm_angle
                gci[t] = found.gc_index
    elif any(tasks):
        grid_cands, _, _, _ = minimize_over_sets(ev, tasks, grid_step, xtol, n_steps)
        # Intervals come in task order; the task of each is in its columns' index.
        order = [(t, g) for t, live in enumerate(tasks) for g, s in live.items() for _ in s]
        for (t, g), best in zip(order, grid_cands, strict=True):
            if not best.objective >= best_value[t]:  # NaN (none yet) or better
                best_value[t], arm_angle[t], gci[t] = best.objective, best.arm_angle, gc_index(g)
    solved = gci >= 0
    q = np.full((n, 7), np.nan)
    if solved.any():
        sol = ik_from_plane(arm, plane, np.where(solved, arm_angle, 0.0), range(8), limits).q
        q[solved] = sol[np.flatnonzero(solved), gci[solved]]
    signs = np.where(solved[:, None], np.array(GCS)[np.maximum(gci, 0)], 0)
    return BatchSolution(arm_angle.reshape(batch), signs.reshape(batch + (3,)), q.reshape(batch + (7,)),
                         best_value.reshape(batch), solved.reshape(batch), reason.astype(str).reshape(batch),
                         ev.count, time.perf_counter() - t0)


def _task_by_task(robot: SpaceRobot | SRSArm, poses: NDArray[np.float64], starts: NDArray[np.float64],
                  batch: tuple[int, ...], objective: str, t0: float, **options: object) -> BatchSolution:
    """Each task by :func:`armangle.solve`, a task it cannot solve reported with its reason."""
    n = len(poses)
    arm_angle, value = np.full(n, np.nan), np.full(n, np.nan)
    gc, q = np.zeros((n, 3), dtype=np.int64), np.full((n, 7), np.nan)
    reason = np.full(n, "", dtype=object)
    evaluations = 0
    for t in range(n):
        try:
            sol = solve(robot, poses[t], starts[t], objective, **options)  # type: ignore[arg-type]
        except ArmAngleError as exc:
            reason[t] = str(exc)
            continue
        arm_angle[t], value[t], gc[t], q[t] = sol.arm_angle, sol.objective, sol.gc, sol.q
        evaluations += sol.stats.evaluations
    solved = reason == ""
    return BatchSolution(arm_angle.reshape(batch), gc.reshape(batch + (3,)), q.reshape(batch + (7,)),
                         value.reshape(batch), solved.reshape(batch), reason.astype(str).reshape(batch),
                         evaluations, time.perf_counter() - t0)
