"""The paper's comparators: a genetic algorithm and a particle swarm over the 7 final joints
(pymoo, the ``peers`` extra), minimizing the same ``|delta_q|`` under the pose constraint.

**Problem.** Variables: the final joints within their limits (pymoo's box bounds). Objective:
``|delta_q|`` of the straight joint move from ``q_start`` (the same 12-step integrator as the
arm-angle method and IPOPT, its C compiled into the native core like the arm-angle method's
objectives, so that the evaluation engine is not what is compared). Constraint: the pose error at most
:data:`POSE_TOL`, one inequality ``max(|p - p*| [m], max |R - R*|) - POSE_TOL <= 0``
(an equality cannot be met by sampling). **Constraint handling:** pymoo's default for both,
feasibility first: a feasible point beats an infeasible one, two infeasible ones compare by
violation, two feasible ones by objective (Deb's rules; PSO applies them to the personal and
global bests).

**Measured per run:** the time until the best feasible objective is within 1e-3 and within
1e-6 of the arm-angle method's (None where never), the best feasible objective and its pose
error, evaluations and wall time. A run stops when it reaches 1e-6 or after ``max_evals``
evaluations (default 50,000: 500 generations of 100).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armangle import SpaceRobot, _core, fk
from armangle.space.dynamics import model_parameters

__all__ = ["GAPS", "POSE_TOL", "available", "run"]

#: Largest pose error [m, and entries of the rotation matrix] a feasible point may have.
POSE_TOL = 1e-4
#: The objective gaps to the arm-angle method's optimum whose first reaching is timed.
GAPS = (1e-3, 1e-6)


def available() -> str | None:
    """None when pymoo imports, else why not (the benchmark then skips these rows)."""
    try:
        import pymoo  # noqa: F401
    except ImportError as e:  # pragma: no cover - depends on the environment
        return f"pymoo is not installed ({e}); pip install 'armangle[peers]'"
    return None


def _objective(q_start: NDArray[np.float64], q_end: NDArray[np.float64],
               params: NDArray[np.float64]) -> NDArray[np.float64]:
    """The compiled 12-step ``|delta_q|`` of the moves from q_start (7,) to the rows of q_end (N, 7)."""
    q_end = np.ascontiguousarray(q_end, dtype=float)
    n = q_end.shape[0]
    norm, dq, quat = np.empty(n), np.empty((n, 3)), np.empty((n, 4))
    _core.evaluate_disturbance(np.ascontiguousarray(q_start, dtype=float).reshape(1, 7), q_end, params,
                               norm, dq, quat)
    return norm


def pose_error(robot: SpaceRobot, q: NDArray[np.float64], pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """max(position error [m], largest rotation-matrix entry error) per row of q (N, 7)."""
    t = fk(robot.arm, q)
    pos = np.linalg.norm(t[:, :3, 3] - pose[:3, 3], axis=1)
    rot = np.abs(t[:, :3, :3] - pose[:3, :3]).max(axis=(1, 2))
    return np.maximum(pos, rot)


def run(robot: SpaceRobot, pose: NDArray[np.float64], q_start: NDArray[np.float64], method: str,
        optimum: float, seed: int, pop_size: int = 100, max_evals: int = 50_000) -> dict[str, Any]:
    """One GA (``method="ga"``) or PSO (``"pso"``) run on one task (module docstring)."""
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.algorithms.soo.nonconvex.pso import PSO
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize
    from pymoo.termination.default import DefaultSingleObjectiveTermination

    params = np.asarray(model_parameters(robot), dtype=float).ravel()
    arm = robot.arm
    t0 = time.perf_counter()
    reached: dict[float, float | None] = dict.fromkeys(GAPS)
    best = {"f": np.inf, "err": np.nan, "evals": 0}

    class _Task(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=7, n_obj=1, n_ieq_constr=1, xl=arm.lower, xu=arm.upper)

        def _evaluate(self, x: NDArray[np.float64], out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            f = _objective(q_start, x, params)
            err = pose_error(robot, x, pose)
            out["F"], out["G"] = f[:, None], (err - POSE_TOL)[:, None]
            best["evals"] += len(x)
            ok = err <= POSE_TOL
            if ok.any() and f[ok].min() < best["f"]:
                k = np.flatnonzero(ok)[np.argmin(f[ok])]
                best["f"], best["err"] = float(f[k]), float(err[k])
                now = time.perf_counter() - t0
                for gap in GAPS:
                    if reached[gap] is None and best["f"] <= optimum + gap:
                        reached[gap] = now

    class _Stop(Callback):
        def notify(self, algorithm: Any) -> None:
            if reached[GAPS[-1]] is not None:
                algorithm.termination.force_termination = True

    algorithm = GA(pop_size=pop_size, eliminate_duplicates=True) if method == "ga" else PSO(pop_size=pop_size)
    termination = DefaultSingleObjectiveTermination(n_max_evals=max_evals, ftol=0.0, period=10**9)
    minimize(_Task(), algorithm, termination, seed=seed, callback=_Stop(), verbose=False)
    return {"time_to_gap_s": {str(g): reached[g] for g in GAPS}, "best_objective": best["f"],
            "best_gap": best["f"] - optimum if np.isfinite(best["f"]) else None,
            "pose_error": best["err"], "evaluations": int(best["evals"]), "time_s": time.perf_counter() - t0}
