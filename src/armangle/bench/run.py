"""The paper's claim, measured: the exact arm-angle search against the full 7-joint
IPOPT problem, on the paper's case and seeded random reachable tasks of the zhou2015
space robot.

Per task: the arm-angle method's time (median of repeated solves) and objective;
IPOPT from q_start as its one initial guess, in both Hessian modes; and IPOPT from
q_start and then seeded uniform random initial guesses, run until it first reaches the
arm-angle objective within 1e-6, capped at 50 initial guesses (q_start included),
counted as a failure where it never does. All times are wall-clock medians or sums
measured in this same run. Results go to <out>/benchmark.{json,md}, by default
benchmarks/results/ in a source checkout and ./armangle-bench/ otherwise
(``common.results_dir``). Run ``armangle bench [--tasks N] [--guesses N] [--quick]
[--out DIR]`` or, in a checkout, ``python benchmarks/run.py``.

In the JSON, per task and Hessian mode, the ``single_*`` fields are the run from
q_start, ``starts_used`` the number of runs and ``time_all_starts_s`` their total time;
the summary's ``single_*`` and ``multistart_*`` fields are the same two views. (These
names are kept so that results written before the initial-guess wording still read.)
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armangle import SpaceRobot, fk, presets, solve, solve_batch
from armangle.arm.configurations import gc_index
from armangle.arm.plane import arm_plane
from armangle.bench import metaheuristics
from armangle.bench.common import results_dir, timeit, write
from armangle.cli.support import HelpFormatter, example
from armangle.space.baseline import HESSIAN_MODES, build_nlp, ipopt_full
from armangle.space.disturbance import DEFAULT_STEPS
from armangle.space.objective import ArmAngleObjective

#: Multi-start IPOPT counts as having reached the arm-angle objective within this.
TARGET_GAP = 1e-6
#: Spacing [rad] of the dense check of every feasible interval with the full objective.
DENSE_STEP = 1e-4
#: The metaheuristics benchmarked when pymoo imports (:mod:`armangle.bench.metaheuristics`).
METAHEURISTICS = ("ga", "pso")


def dense_minimum(robot: SpaceRobot, pose: NDArray[np.float64], q_start: NDArray[np.float64],
                  sets: dict[Any, Any]) -> float:
    """The least |delta_q| over every feasible interval sampled every DENSE_STEP (ends
    included), with the full integrator: an independent check of the search's optimum."""
    return dense_minima(robot, pose, q_start, sets)[0]


def dense_minima(robot: SpaceRobot, pose: NDArray[np.float64], q_start: NDArray[np.float64],
                 sets: dict[Any, Any]) -> tuple[float, float]:
    """:func:`dense_minimum`, and the same polished: every sampled local minimum
    within 1e-6 of the least sample (relative) by a golden-section search of the full
    objective over its two neighbouring steps (60 steps: the bracket shrinks to 3e-17 of
    itself), so that the sampling's own error (up to f'' DENSE_STEP^2 / 8 at a steep
    minimum) leaves the comparison. The golden section is written here, not the search's
    (``armangle.search.chebyshev``), so that the check shares no code with what it checks."""
    ev = ArmAngleObjective(robot, arm_plane(robot.arm, pose), q_start, robot.arm.joint_limits)
    best = np.inf
    near: list[tuple[float, float, float, int]] = []  # (value, lo, hi, column) of sampled minima
    for gc, fs in sets.items():
        k = gc_index(gc)
        for lo, hi in fs:
            psi = np.linspace(lo, hi, max(int(np.ceil((hi - lo) / DENSE_STEP)), 1) + 1)
            f = np.concatenate([ev(c, np.full(c.size, k), DEFAULT_STEPS, False)[0]
                                for c in np.array_split(psi, max(psi.size // 4096, 1))])
            best = min(best, float(f.min()))
            pad = np.r_[np.inf, f, np.inf]
            for j in np.flatnonzero((f <= pad[:-2]) & (f <= pad[2:])).tolist():
                near.append((float(f[j]), float(psi[max(j - 1, 0)]), float(psi[min(j + 1, psi.size - 1)]), k))
    raw = best
    if near:
        keep = [m for m in near if m[0] <= best * (1 + 1e-6)]
        a, b = np.array([m[1] for m in keep]), np.array([m[2] for m in keep])
        col = np.array([m[3] for m in keep])
        inv = (np.sqrt(5.0) - 1.0) / 2.0
        c, d = b - inv * (b - a), a + inv * (b - a)
        fc, fd = ev(c, col, DEFAULT_STEPS, False)[0], ev(d, col, DEFAULT_STEPS, False)[0]
        for _ in range(60):
            left = fc <= fd
            a, b = np.where(left, a, c), np.where(left, d, b)
            c_new = np.where(left, b - inv * (b - a), d)
            d_new = np.where(left, c, a + inv * (b - a))
            known = np.where(left, fc, fd)  # the kept probe's value
            fp = ev(np.where(left, c_new, d_new), col, DEFAULT_STEPS, False)[0]
            fc, fd = np.where(left, fp, known), np.where(left, known, fp)
            c, d = c_new, d_new
        best = min(best, float(np.minimum(fc, fd).min()))
    return float(np.sqrt(raw)), float(np.sqrt(best))


def _progress(i: int, n: int, t0: float, label: str) -> None:
    done = i / n
    bar = "#" * int(30 * done) + "-" * (30 - int(30 * done))
    eta = (time.perf_counter() - t0) / max(i, 1) * (n - i)
    print(f"\r[{bar}] {i}/{n} {label:<14} eta {eta:5.0f} s", end="", file=sys.stderr, flush=True)


def _task(robot: SpaceRobot, pose: NDArray[np.float64], q_start: NDArray[np.float64],
          rng: np.random.Generator, max_guesses: int, repeats: int, meta: bool, seed: int) -> dict[str, Any]:
    t = timeit(lambda: solve(robot, pose, q_start), repeats=repeats, warmup=1)
    # The same search on CasADi's interpreter, the evaluation engine IPOPT uses here.
    os.environ["ARMANGLE_COMPILE"] = "0"
    try:
        t_vm = timeit(lambda: solve(robot, pose, q_start), repeats=repeats, warmup=1)
    finally:
        del os.environ["ARMANGLE_COMPILE"]
    sol = solve(robot, pose, q_start)
    dense = dense_minima(robot, pose, q_start, sol.feasible)
    row = {
        "arm_angle": {
            "time_s": t["median"],
            "time_interpreted_s": t_vm["median"],
            "objective": sol.objective,
            "psi_deg": float(np.degrees(sol.arm_angle)),
            "gc": list(sol.gc),
            "grid_points": sol.stats.grid_points,
            "brackets": sol.stats.brackets,
            "pose_error": float(np.abs(fk(robot.arm, sol.q) - pose).max()),
            "dense_objective": dense[0],
            "dense_polished": dense[1],
        }
    }
    for name in METAHEURISTICS if meta else ():
        row[name] = metaheuristics.run(robot, pose, q_start, name, sol.objective, seed)
    guesses = rng.uniform(robot.arm.lower, robot.arm.upper, size=(max_guesses - 1, 7))
    for mode in HESSIAN_MODES:
        res = ipopt_full(robot, pose, q_start, guesses, hessian=mode, stop_at=sol.objective + TARGET_GAP)
        single = res.runs[0]
        reach = res.time_to(sol.objective + TARGET_GAP)
        best = res.best_run
        row[mode] = {
            "single_time_s": single.wall_time,
            "single_objective": single.objective,
            "single_status": single.status,
            "single_success": bool(single.success),
            "single_violation": single.constraint_violation,
            "single_iterations": single.iterations,
            "single_gap": single.objective - sol.objective if single.success else None,
            "reached": reach is not None,
            "starts_used": len(res.runs),
            "time_to_target_s": reach,
            "time_all_starts_s": res.total_time,
            "best_objective": best.objective if best else None,
            "best_gap": best.objective - sol.objective if best else None,
            "successes": int(sum(bool(r.success) for r in res.runs)),
            "infeasible": int(sum("Infeasible" in r.status for r in res.runs)),
        }
    return row


def _median(values: list[float | None]) -> float | None:
    present = [v for v in values if v is not None]
    return statistics.median(present) if present else None


def summarize(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians, counts and speed-ups over the tasks."""
    arm_t = [r["arm_angle"]["time_s"] for r in rows]
    arm_vm = [r["arm_angle"]["time_interpreted_s"] for r in rows]
    summary = {
        "tasks": len(rows),
        "arm_angle_median_time_s": statistics.median(arm_t),
        "arm_angle_interpreted_median_time_s": statistics.median(arm_vm),
    }
    for mode in HESSIAN_MODES:
        s = [r[mode] for r in rows]
        reached = [x["time_to_target_s"] for x in s]
        # A task IPOPT never solves to the target counts with the time of all its runs, as
        # a lower bound of its time to target.
        bound = [x["time_to_target_s"] if x["reached"] else x["time_all_starts_s"] for x in s]
        summary[mode] = {
            "single_median_time_s": _median([x["single_time_s"] for x in s]),
            "single_speedup_median": _median([x["single_time_s"] / a for x, a in zip(s, arm_t, strict=True)]),
            "single_success": sum(x["single_success"] for x in s),
            "single_worse_local_optimum": sum(
                1 for x in s
                if x["single_success"] and x["single_gap"] is not None and x["single_gap"] > TARGET_GAP
            ),
            "single_infeasible_or_failed": sum(not x["single_success"] for x in s),
            "multistart_reached": sum(x["reached"] for x in s),
            "multistart_failed": sum(not x["reached"] for x in s),
            "multistart_median_time_to_target_s": _median(reached),
            "multistart_median_time_lower_bound_s": _median(bound),
            "multistart_speedup_median": _median([b / a for b, a in zip(bound, arm_t, strict=True)]),
            "single_speedup_interpreted_median": _median(
                [x["single_time_s"] / a for x, a in zip(s, arm_vm, strict=True)]
            ),
            "multistart_speedup_interpreted_median": _median(
                [b / a for b, a in zip(bound, arm_vm, strict=True)]
            ),
            "best_gap_median": _median([x["best_gap"] for x in s]),
            "best_gap_min": min((x["best_gap"] for x in s if x["best_gap"] is not None), default=None),
        }
    stronger = min(HESSIAN_MODES, key=lambda m: summary[m]["multistart_median_time_lower_bound_s"])
    summary["stronger_mode"] = stronger
    summary["headline_speedup_vs_multistart"] = summary[stronger]["multistart_speedup_median"]
    single_best = min(HESSIAN_MODES, key=lambda m: summary[m]["single_median_time_s"])
    summary["speedup_vs_faster_single_start"] = summary[single_best]["single_speedup_median"]
    summary["arm_angle_never_worse"] = all(
        r[m]["best_gap"] is None or r[m]["best_gap"] >= -1e-9 for r in rows for m in HESSIAN_MODES
    )
    dense = [r["arm_angle"]["dense_objective"] - r["arm_angle"]["objective"] for r in rows]
    summary["dense_gap_min"], summary["dense_gap_max"] = min(dense), max(dense)
    summary["dense_equal_1e9"] = sum(abs(d) <= 1e-9 for d in dense)
    summary["dense_not_better"] = sum(d >= -1e-12 for d in dense)
    polished = [r["arm_angle"]["dense_polished"] - r["arm_angle"]["objective"] for r in rows]
    summary["polished_gap_min"], summary["polished_gap_max"] = min(polished), max(polished)
    summary["polished_equal_1e9"] = sum(abs(d) <= 1e-9 for d in polished)
    for name in (m for m in METAHEURISTICS if m in rows[0]):
        s = [r[name] for r in rows]
        out: dict[str, Any] = {}
        for g in metaheuristics.GAPS:
            t_g = [x["time_to_gap_s"][str(g)] for x in s]
            bound = [t if t is not None else x["time_s"] for t, x in zip(t_g, s, strict=True)]
            out[str(g)] = {"reached": sum(t is not None for t in t_g), "median_time_reached_s": _median(t_g),
                           "median_time_lower_bound_s": _median(bound),
                           "speedup_median": _median([b / a for b, a in zip(bound, arm_t, strict=True)])}
        out["feasible_found"] = sum(x["best_gap"] is not None for x in s)
        out["best_gap_median"] = _median([x["best_gap"] for x in s])
        out["best_gap_min"] = min((x["best_gap"] for x in s if x["best_gap"] is not None), default=None)
        out["pose_error_median"] = _median([x["pose_error"] for x in s if x["best_gap"] is not None])
        summary[name] = out
    return summary


def _ms(x: float | None) -> str:
    return "n/a" if x is None else f"{1e3 * x:.1f}"


def _num(x: float | None, fmt: str) -> str:
    return "n/a" if x is None else format(x, fmt)


def markdown(summary: dict[str, Any], rows: list[dict[str, Any]], build: dict[str, float]) -> str:
    """The results table."""
    modes = [summary[m] for m in HESSIAN_MODES]
    n = summary["tasks"]

    def row(label: str, ours: str, cell: Callable[[dict[str, Any]], str]) -> str:
        return f"| {label} | {ours} | " + " | ".join(cell(m) for m in modes) + " |"

    def speedup(key: str, fmt: str) -> Callable[[dict[str, Any]], str]:
        return lambda m: f"{_num(m[key], fmt)}x"

    def gap(m: dict[str, Any]) -> str:
        return f"{_num(m['best_gap_median'], '.2e')} ({_num(m['best_gap_min'], '.1e')})"

    ours, exact = rows[0]["arm_angle"], rows[0]["exact"]
    lines = [
        f"Tasks: {n} (the paper's case + seeded random reachable targets), start q_start = mid-range.",
        f"NLP build (not in the timings): exact {build['exact']:.2f} s, "
        f"limited-memory {build['limited-memory']:.2f} s.",
        "",
        "| quantity | arm angle | " + " | ".join(f"IPOPT {m}" for m in HESSIAN_MODES) + " |",
        "|---|---|" + "---|" * len(HESSIAN_MODES),
        row("median time per task (IPOPT: from q_start) [ms]", _ms(summary["arm_angle_median_time_s"]),
            lambda m: _ms(m["single_median_time_s"])),
        row("median time per task, arm angle on CasADi's interpreter (IPOPT's engine) [ms]",
            _ms(summary["arm_angle_interpreted_median_time_s"]), lambda m: ""),
        row("median speed-up over IPOPT from q_start", "-", speedup("single_speedup_median", ".1f")),
        row("same, arm angle interpreted", "-", speedup("single_speedup_interpreted_median", ".1f")),
        row("from q_start: succeeded / worse local optimum / failed", "-",
            lambda m: f"{m['single_success']} / {m['single_worse_local_optimum']} / "
                      f"{m['single_infeasible_or_failed']}"),
        row(f"initial guesses (<= {summary['max_guesses']}) reached the arm-angle objective (1e-6)", "-",
            lambda m: f"{m['multistart_reached']} / {n}"),
        row("median time to target where reached [ms]", "-",
            lambda m: _ms(m["multistart_median_time_to_target_s"])),
        row("median time to target, all tasks (failures: time of all runs, a lower bound) [ms]", "-",
            lambda m: _ms(m["multistart_median_time_lower_bound_s"])),
        row("median speed-up to the same objective", "-", speedup("multistart_speedup_median", ".0f")),
        row("same, arm angle interpreted", "-", speedup("multistart_speedup_interpreted_median", ".0f")),
        row("median (min) gap of IPOPT's best over the arm angle's", "-", gap),
        "",
        f"Headline (against the stronger mode, {summary['stronger_mode']}): the arm-angle method reaches "
        f"the same objective {_num(summary['headline_speedup_vs_multistart'], '.0f')}x faster on the median "
        "task; "
        f"{_num(summary['speedup_vs_faster_single_start'], '.1f')}x faster than the faster IPOPT run from "
        f"q_start. Arm-angle objective never worse than IPOPT's: {summary['arm_angle_never_worse']}.",
        "",
        f"Paper's case: arm angle {ours['psi_deg']:.3f} deg, GC {tuple(ours['gc'])}, "
        f"|delta_q| = {ours['objective']:.6f} in {1e3 * ours['time_s']:.1f} ms; "
        f"IPOPT exact from q_start {exact['single_objective']:.6f} ({exact['single_status']}) "
        f"in {1e3 * exact['single_time_s']:.1f} ms.",
    ]
    lines += [
        "",
        f"Independent check: every feasible interval evaluated every {DENSE_STEP:g} rad with the full "
        f"objective; dense minus arm-angle objective in [{summary['dense_gap_min']:.2e}, "
        f"{summary['dense_gap_max']:.2e}], equal to 1e-9 on {summary['dense_equal_1e9']} / {n} tasks, "
        f"never below the arm angle's on {summary['dense_not_better']} / {n}. With the dense minima "
        f"polished (golden section of the full objective over their neighbouring steps): polished "
        f"minus arm-angle objective in [{summary['polished_gap_min']:.2e}, "
        f"{summary['polished_gap_max']:.2e}], "
        f"equal to 1e-9 on {summary['polished_equal_1e9']} / {n} tasks.",
    ]
    if "batch" in summary:
        b = summary["batch"]
        lines += ["", f"Many tasks at once: `solve_batch` over the {n} tasks {b['tasks_per_s']:.0f} tasks/s "
                      f"against {b['loop_tasks_per_s']:.0f} tasks/s for `solve` one by one (median of "
                      f"{b['repeats']}, same run): {b['tasks_per_s'] / b['loop_tasks_per_s']:.2f}x."]
    return "\n".join(lines + _meta_lines(summary, n))


def _meta_lines(summary: dict[str, Any], n: int) -> list[str]:
    """The table of the genetic algorithm and the particle swarm, when they ran."""
    metas = [m for m in METAHEURISTICS if m in summary]
    if not metas:
        return []

    def row(label: str, cell: Callable[[dict[str, Any]], str]) -> str:
        return f"| {label} | " + " | ".join(cell(summary[m]) for m in metas) + " |"

    lines = ["", f"The paper's comparators ({metaheuristics.__name__}, pymoo): feasibility-first constraint "
                 f"handling, pose error <= {metaheuristics.POSE_TOL:g}, the compiled objective.", "",
             "| quantity | " + " | ".join(m.upper() for m in metas) + " |", "|---|" + "---|" * len(metas)]
    for g in metaheuristics.GAPS:
        k = str(g)
        lines += [
            row(f"reached the arm-angle objective within {g:g}",
                lambda x, k=k: f"{x[k]['reached']} / {n}"),  # type: ignore[misc]
            row(f"median time to {g:g}, all tasks (never reached: the run's time, a lower bound) [ms]",
                lambda x, k=k: _ms(x[k]["median_time_lower_bound_s"])),  # type: ignore[misc]
            row(f"median speed-up of the arm angle to {g:g}",
                lambda x, k=k: f"{_num(x[k]['speedup_median'], '.0f')}x"),  # type: ignore[misc]
        ]
    lines += [
        row("tasks with a feasible point found", lambda x: f"{x['feasible_found']} / {n}"),
        row("median (min) gap of the best feasible point over the arm angle's",
            lambda x: f"{_num(x['best_gap_median'], '.2e')} ({_num(x['best_gap_min'], '.1e')})"),
        row("median pose error at the end", lambda x: _num(x["pose_error_median"], ".1e")),
    ]
    return lines


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """``armangle bench``: parse ``argv``, run, print the table and write the results
    to ``--out`` (default ``default_out``, else :func:`common.results_dir`)."""
    out = default_out or results_dir()
    where = str(out.relative_to(Path.cwd())) if out.is_relative_to(Path.cwd()) else str(out)
    parser = argparse.ArgumentParser(
        prog="armangle bench", formatter_class=HelpFormatter, epilog=example("bench"),
        description="Measure the paper's claim: the exact arm-angle search against the full 7-joint IPOPT "
                    "problem, on the paper's case and on seeded random reachable tasks of the zhou2015 space "
                    "robot. The results go to benchmark.json and benchmark.md in the output directory.")
    parser.add_argument("--tasks", type=int, default=50,
                        help="The number of random tasks besides the paper's (default 50).")
    parser.add_argument("--guesses", type=int, default=50,
                        help="The most IPOPT initial guesses per task, q_start included (default 50).")
    parser.add_argument("--repeats", type=int, default=5,
                        help="The number of timed repeats of the arm-angle solve (default 5).")
    parser.add_argument("--seed", type=int, default=2015, help="The seed of the random tasks (default 2015).")
    parser.add_argument("--no-metaheuristics", action="store_true",
                        help="Leave out the genetic algorithm and the particle swarm (they need pymoo).")
    parser.add_argument("--quick", action="store_true",
                        help="Run 3 tasks with 5 initial guesses, a smoke run that is saved only with --out.")
    parser.add_argument("--out", type=Path, help=f"The directory for the results (default {where}/).")
    args = parser.parse_args(argv)
    if args.guesses < 1:
        parser.error("--guesses must be at least 1 (q_start)")
    if args.quick:
        args.tasks, args.guesses, args.repeats = 3, 5, 2
    robot = presets.zhou2015_space()
    q_start = presets.zhou2015_q_start()
    rng = np.random.default_rng(args.seed)
    poses = [presets.zhou2015_target()] + list(
        fk(robot.arm, rng.uniform(robot.arm.lower, robot.arm.upper, size=(args.tasks, 7)))
    )
    build = {m: build_nlp(m, robot=robot).build_time for m in HESSIAN_MODES}
    solve(robot, poses[0], q_start)  # build and cache the arm-angle objective before timing
    why = "left out (--no-metaheuristics)" if args.no_metaheuristics else metaheuristics.available()
    if why:
        print(f"genetic algorithm and particle swarm: {why}", file=sys.stderr)
    rows, t0 = [], time.perf_counter()
    for i, pose in enumerate(poses):
        _progress(i, len(poses), t0, "paper" if i == 0 else f"task {i}")
        task = _task(robot, pose, q_start, rng, args.guesses, args.repeats, why is None, args.seed + i)
        rows.append({"task": "paper" if i == 0 else f"random-{i}", **task})
    _progress(len(poses), len(poses), t0, "done")
    print(file=sys.stderr)
    summary = summarize(rows) | {"max_guesses": args.guesses}
    stack = np.stack(poses)
    t_batch = timeit(lambda: solve_batch(robot, stack, q_start), repeats=args.repeats, warmup=1)["median"]
    t_loop = timeit(lambda: [solve(robot, p, q_start) for p in poses], repeats=args.repeats,
                    warmup=1)["median"]
    summary["batch"] = {"tasks_per_s": len(poses) / t_batch, "loop_tasks_per_s": len(poses) / t_loop,
                        "repeats": args.repeats}
    md = markdown(summary, rows, build)
    print(md)
    if not args.quick or args.out:
        config = {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}
        out = args.out or out
        payload = {"config": config, "nlp_build_s": build, "summary": summary, "tasks": rows}
        write("benchmark", payload, md, out)
        print(f"results in {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
