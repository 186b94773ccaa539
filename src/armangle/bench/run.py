"""The paper's claim, measured: the exact arm-angle search against the full 7-joint
IPOPT problem, on the paper's case and seeded random reachable tasks of the zhou2015
space robot.

Per task: the arm-angle method's time (median of repeated solves) and objective;
single-start IPOPT from q0 in both Hessian modes; and multi-start IPOPT (q0, then
seeded uniform random starts) run until it first reaches the arm-angle objective
within 1e-6, capped at 50 starts, counted as a failure where it never does. All
times are wall-clock medians or sums measured in this same run. Results go to
<out>/benchmark.{json,md}, by default benchmarks/results/ in a source checkout and
./armangle-bench/ otherwise (``common.results_dir``). Run ``armangle bench [--tasks N]
[--starts N] [--quick] [--out DIR]`` or, in a checkout, ``python benchmarks/run.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from armangle import models, solve
from armangle.baseline import HESSIAN_MODES, build_nlp, ipopt_full

from .common import results_dir, timeit, write

#: Multi-start IPOPT counts as having reached the arm-angle objective within this.
TARGET_GAP = 1e-6


def _progress(i: int, n: int, t0: float, label: str) -> None:
    done = i / n
    bar = "#" * int(30 * done) + "-" * (30 - int(30 * done))
    eta = (time.perf_counter() - t0) / max(i, 1) * (n - i)
    print(f"\r[{bar}] {i}/{n} {label:<14} eta {eta:5.0f} s", end="", file=sys.stderr, flush=True)


def _task(robot, pose, q0, rng, max_starts, repeats):
    t = timeit(lambda: solve(robot, pose, q0), repeats=repeats, warmup=1)
    # The same search on CasADi's interpreter, the evaluation engine IPOPT uses here.
    os.environ["ARMANGLE_COMPILE"] = "0"
    try:
        t_vm = timeit(lambda: solve(robot, pose, q0), repeats=repeats, warmup=1)
    finally:
        del os.environ["ARMANGLE_COMPILE"]
    sol = solve(robot, pose, q0)
    row = {
        "arm_angle": {
            "time_s": t["median"],
            "time_interpreted_s": t_vm["median"],
            "objective": sol.objective,
            "psi_deg": float(np.degrees(sol.arm_angle)),
            "gc": list(sol.gc),
            "grid_points": sol.stats.grid_points,
            "brackets": sol.stats.brackets,
            "pose_error": float(np.abs(robot.arm.fk(sol.q) - pose).max()),
        }
    }
    starts = rng.uniform(robot.arm.lower, robot.arm.upper, size=(max_starts - 1, 7))
    for mode in HESSIAN_MODES:
        res = ipopt_full(robot, pose, q0, starts, hessian=mode, stop_at=sol.objective + TARGET_GAP)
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


def _median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def summarize(rows):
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
        summary[mode] = {
            "single_median_time_s": _median([x["single_time_s"] for x in s]),
            "single_speedup_median": _median([x["single_time_s"] / a for x, a in zip(s, arm_t)]),
            "single_success": sum(x["single_success"] for x in s),
            "single_worse_local_optimum": sum(
                1 for x in s if x["single_success"] and x["single_gap"] is not None and x["single_gap"] > TARGET_GAP
            ),
            "single_infeasible_or_failed": sum(not x["single_success"] for x in s),
            "multistart_reached": sum(x["reached"] for x in s),
            "multistart_failed": sum(not x["reached"] for x in s),
            "multistart_median_time_to_target_s": _median(reached),
            # A task IPOPT never solves to the target counts with the time of all its starts, as
            # a lower bound of its time to target: the median over all tasks.
            "multistart_median_time_lower_bound_s": _median(
                [x["time_to_target_s"] if x["reached"] else x["time_all_starts_s"] for x in s]
            ),
            "multistart_speedup_median": _median(
                [
                    (x["time_to_target_s"] if x["reached"] else x["time_all_starts_s"]) / a
                    for x, a in zip(s, arm_t)
                ]
            ),
            "single_speedup_interpreted_median": _median([x["single_time_s"] / a for x, a in zip(s, arm_vm)]),
            "multistart_speedup_interpreted_median": _median(
                [
                    (x["time_to_target_s"] if x["reached"] else x["time_all_starts_s"]) / a
                    for x, a in zip(s, arm_vm)
                ]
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
    return summary


def markdown(summary, rows, build):
    e, lm = summary["exact"], summary["limited-memory"]
    ms = lambda x: "n/a" if x is None else f"{1e3 * x:.1f}"  # noqa: E731
    lines = [
        f"Tasks: {summary['tasks']} (the paper's case + seeded random reachable targets), start q0 = mid-range.",
        f"NLP build (not in the timings): exact {build['exact']:.2f} s, limited-memory {build['limited-memory']:.2f} s.",
        "",
        "| quantity | arm angle | IPOPT exact | IPOPT limited-memory |",
        "|---|---|---|---|",
        f"| median time per task, single start [ms] | {ms(summary['arm_angle_median_time_s'])} | {ms(e['single_median_time_s'])} | {ms(lm['single_median_time_s'])} |",
        f"| median time per task, arm angle on CasADi's interpreter (IPOPT's engine) [ms] | {ms(summary['arm_angle_interpreted_median_time_s'])} | | |",
        f"| median speed-up over single start | - | {e['single_speedup_median']:.1f}x | {lm['single_speedup_median']:.1f}x |",
        f"| same, arm angle interpreted | - | {e['single_speedup_interpreted_median']:.1f}x | {lm['single_speedup_interpreted_median']:.1f}x |",
        f"| single start: succeeded / worse local optimum / failed | - | {e['single_success']} / {e['single_worse_local_optimum']} / {e['single_infeasible_or_failed']} | {lm['single_success']} / {lm['single_worse_local_optimum']} / {lm['single_infeasible_or_failed']} |",
        f"| multi-start (<= 50) reached the arm-angle objective (1e-6) | - | {e['multistart_reached']} / {summary['tasks']} | {lm['multistart_reached']} / {summary['tasks']} |",
        f"| median time to target where reached [ms] | - | {ms(e['multistart_median_time_to_target_s'])} | {ms(lm['multistart_median_time_to_target_s'])} |",
        f"| median time to target, all tasks (failures: time of all starts, a lower bound) [ms] | - | {ms(e['multistart_median_time_lower_bound_s'])} | {ms(lm['multistart_median_time_lower_bound_s'])} |",
        f"| median speed-up to the same objective | - | {e['multistart_speedup_median']:.0f}x | {lm['multistart_speedup_median']:.0f}x |",
        f"| same, arm angle interpreted | - | {e['multistart_speedup_interpreted_median']:.0f}x | {lm['multistart_speedup_interpreted_median']:.0f}x |",
        f"| median (min) gap of IPOPT's best over the arm angle's | - | {e['best_gap_median']:.2e} ({e['best_gap_min']:.1e}) | {lm['best_gap_median']:.2e} ({lm['best_gap_min']:.1e}) |",
        "",
        f"Headline (against the stronger mode, {summary['stronger_mode']}): the arm-angle method reaches the same "
        f"objective {summary['headline_speedup_vs_multistart']:.0f}x faster on the median task; "
        f"{summary['speedup_vs_faster_single_start']:.1f}x faster than the faster single IPOPT start. "
        f"Arm-angle objective never worse than IPOPT's: {summary['arm_angle_never_worse']}.",
        "",
        "Paper's case: arm angle {:.3f} deg, GC {}, |delta_q| = {:.6f} in {:.1f} ms; IPOPT exact single start "
        "{:.6f} ({}) in {:.1f} ms.".format(
            rows[0]["arm_angle"]["psi_deg"],
            tuple(rows[0]["arm_angle"]["gc"]),
            rows[0]["arm_angle"]["objective"],
            1e3 * rows[0]["arm_angle"]["time_s"],
            rows[0]["exact"]["single_objective"],
            rows[0]["exact"]["single_status"],
            1e3 * rows[0]["exact"]["single_time_s"],
        ),
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """``armangle bench``: parse ``argv``, run, print the table and write the results
    to ``--out`` (default ``default_out``, else :func:`common.results_dir`)."""
    parser = argparse.ArgumentParser(prog="armangle bench", description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=50, help="random tasks besides the paper's (default 50)")
    parser.add_argument("--starts", type=int, default=50, help="cap of IPOPT starts (default 50)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats of the arm-angle solve")
    parser.add_argument("--seed", type=int, default=2015)
    parser.add_argument("--quick", action="store_true", help="3 tasks, 5 starts: a smoke run (saved only with --out)")
    parser.add_argument(
        "--out",
        type=Path,
        help="directory for the results (default benchmarks/results/ in a checkout, else ./armangle-bench/)",
    )
    args = parser.parse_args(argv)
    if args.quick:
        args.tasks, args.starts, args.repeats = 3, 5, 2
    robot = models.zhou2015_space()
    q0 = models.zhou2015_q0()
    rng = np.random.default_rng(args.seed)
    poses = [models.zhou2015_target()] + list(
        robot.arm.fk(rng.uniform(robot.arm.lower, robot.arm.upper, size=(args.tasks, 7)))
    )
    build = {m: build_nlp(robot, m).build_time for m in HESSIAN_MODES}
    solve(robot, poses[0], q0)  # build and cache the arm-angle objective before timing
    rows, t0 = [], time.perf_counter()
    for i, pose in enumerate(poses):
        _progress(i, len(poses), t0, "paper" if i == 0 else f"task {i}")
        rows.append({"task": "paper" if i == 0 else f"random-{i}", **_task(robot, pose, q0, rng, args.starts, args.repeats)})
    _progress(len(poses), len(poses), t0, "done")
    print(file=sys.stderr)
    summary = summarize(rows)
    md = markdown(summary, rows, build)
    print(md)
    if not args.quick or args.out:
        config = {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}
        out = args.out or default_out or results_dir()
        write("benchmark", {"config": config, "nlp_build_s": build, "summary": summary, "tasks": rows}, md, out)
        print(f"results in {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
