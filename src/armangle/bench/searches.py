"""The 1-D searches side by side: the grid search and the Chebyshev search (at its default
resolutions, 10 deg in psi and in the joints, and at 1 deg each) on the paper's task and
seeded random reachable targets of the zhou2015 robot, every task's optimum checked against a
1e-4 rad dense evaluation of all its feasible intervals with the full objective, and
``solve_batch`` over all tasks against ``solve`` one by one, for both searches.

Per task the searches run interleaved, ``repeats`` times each (median per task), so that
the machine's drift hits them alike; the table gives the medians over the tasks, the
evaluations, the pieces the Chebyshev search drops by its bounds, the largest deviation of
its model that any solve measured, and how each optimum compares with the dense one.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import armangle
from armangle import presets
from armangle.bench.common import stats, write
from armangle.bench.run import dense_minimum
from armangle.search.batch import solve_batch
from armangle.search.disturbance import MODEL_RTOL

__all__ = ["SEARCHES", "main", "run"]

#: (label, solve keyword arguments) of the searches compared.
SEARCHES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("grid (5 deg)", {"search": "grid"}),
    ("chebyshev (10 deg, default)", {"search": "chebyshev"}),
    ("chebyshev (1 deg)", {"search": "chebyshev", "resolution": np.radians(1.0),
                           "joint_resolution": np.radians(1.0)}),
)


def run(tasks: int = 50, repeats: int = 5, seed: int = 0, dense: bool = True) -> dict[str, Any]:
    """The measurements of the module docstring."""
    robot = presets.zhou2015_space()
    q0 = presets.zhou2015_q_start()
    rng = np.random.default_rng(seed)
    poses = [presets.zhou2015_target()] + list(
        armangle.fk(robot.arm, rng.uniform(robot.arm.lower, robot.arm.upper, size=(tasks, 7))))
    for _, kw in SEARCHES:  # compile (or load) every function once
        armangle.solve(robot, poses[0], q0, **kw)
    rows: list[dict[str, Any]] = []
    for pose in poses:
        row: dict[str, Any] = {}
        times: dict[str, list[float]] = {label: [] for label, _ in SEARCHES}
        for _ in range(repeats):
            for label, kw in SEARCHES:
                t = time.perf_counter()
                sol = armangle.solve(robot, pose, q0, **kw)
                times[label].append(time.perf_counter() - t)
                row[label] = {"objective": sol.objective, "evaluations": sol.stats.evaluations,
                              "excluded": sol.stats.excluded, "deviation": sol.stats.model_deviation}
        for label, _ in SEARCHES:
            row[label]["time_s"] = float(np.median(times[label]))
        if dense:
            row["dense"] = dense_minimum(robot, pose, q0, sol.feasible)
        rows.append(row)
    out: dict[str, Any] = {"tasks": len(poses), "repeats": repeats, "seed": seed, "rows": rows}
    stack = np.stack(poses)
    for search in ("chebyshev", "grid"):
        batch, single = [], []
        for _ in range(repeats):
            t = time.perf_counter()
            solve_batch(robot, stack, q0, search=search)
            batch.append(time.perf_counter() - t)
            t = time.perf_counter()
            for pose in poses:
                armangle.solve(robot, pose, q0, search=search)
            single.append(time.perf_counter() - t)
        out[f"batch_{search}"] = {"tasks_per_s": len(poses) / float(np.median(batch)),
                                  "one_by_one_tasks_per_s": len(poses) / float(np.median(single))}
    grid = np.array([r[SEARCHES[0][0]]["objective"] for r in rows])
    for label, _ in SEARCHES:
        obj = np.array([r[label]["objective"] for r in rows])
        out[label] = {
            "time_s": stats([r[label]["time_s"] for r in rows]),
            "evaluations_median": float(np.median([r[label]["evaluations"] for r in rows])),
            "excluded_median": float(np.median([r[label]["excluded"] for r in rows])),
            "max_deviation": float(max(r[label]["deviation"] for r in rows)),
            "repeated": int(sum(r[label]["deviation"] > MODEL_RTOL for r in rows)),
            "minus_grid_min": float((obj - grid).min()), "minus_grid_max": float((obj - grid).max()),
        }
        if dense:
            gap = np.array([r["dense"] for r in rows]) - obj
            out[label] |= {"dense_minus_min": float(gap.min()), "dense_minus_max": float(gap.max()),
                           "equal_to_dense_1e-9": int((np.abs(gap) <= 1e-9).sum()),
                           "never_above_dense": int((gap >= -1e-12).sum())}
    return out


def markdown(res: dict[str, Any]) -> str:
    """The table of :func:`run`'s result."""
    labels = [label for label, _ in SEARCHES]
    head = "| quantity | " + " | ".join(labels) + " |\n|---|" + "---|" * len(labels) + "\n"

    def row(name: str, fmt: str, key: str) -> str:
        return f"| {name} | " + " | ".join(fmt.format(res[lb][key]) for lb in labels) + " |\n"

    md = (f"Tasks: {res['tasks']} (the paper's + seeded random reachable targets, seed {res['seed']}), "
          f"q_start mid-range; median of {res['repeats']} interleaved runs per task.\n\n" + head)
    md += "| median solve [ms] | " + " | ".join(
        f"{1e3 * res[lb]['time_s']['median']:.2f}" for lb in labels) + " |\n"
    md += row("median objective evaluations (model and full)", "{:.0f}", "evaluations_median")
    md += row("median pieces dropped by their bounds", "{:.0f}", "excluded_median")
    md += row("largest measured model deviation (bound 1e-2)", "{:.1e}", "max_deviation")
    md += row("solves repeated on the full objective", "{:d}", "repeated")
    md += row("least \\|delta_q\\| minus the grid's", "{:.1e}", "minus_grid_min")
    md += row("largest \\|delta_q\\| minus the grid's", "{:.1e}", "minus_grid_max")
    if "dense_minus_min" in res[labels[0]]:
        md += row("dense (1e-4 rad) minus ours, least", "{:.1e}", "dense_minus_min")
        md += row("dense (1e-4 rad) minus ours, largest", "{:.1e}", "dense_minus_max")
        md += row("tasks equal to dense to 1e-9", "{:d}", "equal_to_dense_1e-9")
        md += row("tasks never above dense (1e-12)", "{:d}", "never_above_dense")
    for search in ("chebyshev", "grid"):
        b = res[f"batch_{search}"]
        md += (f"\n`solve_batch` ({search}) over the {res['tasks']} tasks: {b['tasks_per_s']:.0f} tasks/s "
               f"against {b['one_by_one_tasks_per_s']:.0f} tasks/s for `solve` one by one "
               f"({b['tasks_per_s'] / b['one_by_one_tasks_per_s']:.2f}x; medians of {res['repeats']}).\n")
    return md


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out`` (default ``default_out``, else the
    results directory of :mod:`armangle.bench.common`)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 tasks, 2 repeats, no dense check")
    parser.add_argument("--tasks", type=int, default=50, help="random tasks besides the paper's")
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    args = parser.parse_args(argv)
    res = run(3, 2, dense=False) if args.quick else run(args.tasks)
    md = markdown(res)
    write("searches", res, md, args.out)
    print(md)
    return 0
