"""The benchmark, pictured from the benchmark.json that ``armangle bench`` writes.

(``data.benchmark_json``: benchmarks/results/ in a checkout, else ./armangle-bench/;
this module never re-times anything.) Left: wall-clock time per task (log scale) of
the arm-angle method (``armangle.solve`` over all 8 GCs), of IPOPT from q_start as its
one initial guess in both Hessian modes (x: IPOPT did not succeed), and of IPOPT over
q_start and further random initial guesses until it first reaches the arm-angle
objective (hollow markers: it never did; the time of all its runs is shown, a lower
bound). Right: the objective gap |delta_q|_IPOPT - |delta_q|_arm-angle of IPOPT's run
from q_start and of its best run (log scale; failed runs are left out, and gaps below
1e-10 are drawn at 1e-10: IPOPT reached the same optimum). Task 0 is the paper's case.
Where the results hold the paper's comparators (the genetic algorithm and the particle swarm
of ``armangle.bench.metaheuristics``), their time to the arm-angle objective within 1e-6
(hollow: never, the whole run's time) and the gap of their best feasible point are drawn too.
Without the JSON file the figure is skipped, with a message. (The JSON keys
``single_*``, ``starts_used`` and ``time_all_starts_s`` are the run from q_start, the
number of runs and the time of all of them.)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from armangle.viz.plots import data
from armangle.viz.plots import style as st

NAME = "benchmark"
MODES = ("exact", "limited-memory")
#: Per method: its label, colour and marker (the same in every panel and in the legend).
METHODS = {
    "arm_angle": ("arm angle (all 8 GCs)", st.OURS, "o"),
    "exact": ("IPOPT, exact Hessian", st.IPOPT, "s"),
    "limited-memory": ("IPOPT, limited-memory Hessian", st.OTHER_GC, "D"),
    "ga": ("genetic algorithm", st.LIMIT_AVOID, "v"),
    "pso": ("particle swarm", st.PAPER, "P"),
}
#: The paper's comparators (armangle.bench.metaheuristics), drawn when the results hold them.
METAHEURISTICS = ("ga", "pso")
#: Gaps below this are drawn at it (IPOPT found the same optimum to its tolerance).
GAP_FLOOR = 1e-10
#: Horizontal offsets of the methods within a task's column.
OFFSETS = {"arm_angle": 0.0, "exact": -0.2, "limited-memory": 0.2, "ga": -0.1, "pso": 0.1}


def _series(tasks: list[dict[str, Any]], section: str, key: str) -> np.ndarray:
    """One field of every task as floats, NaN where it is null."""
    return np.array([np.nan if t[section][key] is None else float(t[section][key]) for t in tasks])


def _dots(ax: plt.Axes, x: np.ndarray, y: np.ndarray, method: str, gid: str, hollow: bool = False,
          failed: bool = False) -> None:
    _, color, marker = METHODS[method]
    kw: dict[str, Any] = {"mfc": "none", "mew": 1.5} if hollow else {}
    ax.plot(x + OFFSETS[method], y, "x" if failed else marker, color=color, ms=6.5, alpha=0.85, ls="",
            gid=gid, **kw)


def _legend(fig: Figure, methods: list[str]) -> None:
    """One entry per method, and what a hollow marker and an x mean (at most 8 entries)."""
    line = plt.Line2D
    handles = [line([], [], ls="", marker=METHODS[m][2], color=METHODS[m][1], ms=7, label=METHODS[m][0])
               for m in methods]
    handles += [line([], [], ls="", marker="o", color="0.35", mfc="none", mew=1.5, ms=7,
                     label="hollow: never reached our objective (the time of the whole run)"),
                line([], [], ls="", marker="x", color="0.35", mew=1.5, ms=7,
                     label="x: IPOPT from q_start failed")]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, frameon=False)


def make(results: dict[str, Any] | None = None, path: Path | None = None) -> Figure | None:
    """Four panels: time from q_start, time to our objective, and the two objective gaps;
    None (with a printed reason) without results."""
    res = results if results is not None else data.benchmark(path)
    if res is None:
        where = path if path is not None else data.benchmark_json()
        print(f"benchmark figure skipped: {where} not found (run armangle bench first)")
        return None
    tasks = res["tasks"]
    x = np.arange(len(tasks))
    fig, axes = plt.subplots(2, 2, figsize=(13, 8.6), sharex=True, layout="constrained")
    (ax_single, ax_target), (ax_gap, ax_best) = axes
    ours = _series(tasks, "arm_angle", "time_s")
    for ax, gid in ((ax_single, "time-arm-angle"), (ax_target, "time-arm-angle-2")):
        _dots(ax, x, ours, "arm_angle", gid)
    for mode in MODES:
        ok = np.array([bool(t[mode]["single_success"]) for t in tasks])
        single = _series(tasks, mode, "single_time_s")
        _dots(ax_single, x, np.where(ok, single, np.nan), mode, f"time-single-{mode}")
        _dots(ax_single, x, np.where(~ok, single, np.nan), mode, f"time-single-failed-{mode}", failed=True)
        reached = np.array([bool(t[mode]["reached"]) for t in tasks])
        _dots(ax_target, x, np.where(reached, _series(tasks, mode, "time_to_target_s"), np.nan), mode,
              f"time-target-{mode}")
        _dots(ax_target, x, np.where(~reached, _series(tasks, mode, "time_all_starts_s"), np.nan), mode,
              f"time-all-{mode}", hollow=True)
        for ax, key in ((ax_gap, "single"), (ax_best, "best")):
            _dots(ax, x, np.maximum(_series(tasks, mode, f"{key}_gap"), GAP_FLOOR), mode, f"gap-{key}-{mode}")
    present = [m for m in METAHEURISTICS if m in tasks[0]]
    missing: list[str] = []
    for name in present:
        t_gap = np.array([np.nan if t[name]["time_to_gap_s"]["1e-06"] is None
                          else float(t[name]["time_to_gap_s"]["1e-06"]) for t in tasks])
        _dots(ax_target, x, t_gap, name, f"time-target-{name}")
        _dots(ax_target, x, np.where(np.isnan(t_gap), _series(tasks, name, "time_s"), np.nan), name,
              f"time-all-{name}", hollow=True)
        best_gap = _series(tasks, name, "best_gap")
        _dots(ax_best, x, np.maximum(best_gap, GAP_FLOOR), name, f"gap-best-{name}")
        if np.isnan(best_gap).any():
            missing.append(f"{METHODS[name][0]}: no feasible point on {int(np.isnan(best_gap).sum())} of "
                           f"{len(tasks)} tasks")
    if missing:
        ax_best.text(0.98, 0.3, "\n".join(missing), transform=ax_best.transAxes, ha="right", va="center",
                     fontsize=8, color="0.25", gid="no-feasible-note")
    titles = ("(a) time: ours, and IPOPT from q_start as its one initial guess",
              "(b) time until our objective is reached (to 1e-6), over further initial guesses",
              "(c) objective gap of IPOPT from q_start to ours",
              "(d) objective gap of the best point found to ours")
    gap_label = r"|$\delta q$|$_{other}$ $-$ |$\delta q$|$_{arm\ angle}$ [-]"
    for ax, title, ylabel in zip(axes.flat, titles, ("wall-clock time [s]", "wall-clock time [s]", gap_label,
                                                     gap_label), strict=True):
        ax.set_yscale("log")
        ax.set_title(title, loc="left", fontsize=10)
        ax.set_ylabel(ylabel)
    for ax in (ax_gap, ax_best):
        ax.axhline(GAP_FLOOR, color="0.4", lw=0.8, ls=":")
        ax.annotate(f"{GAP_FLOOR:g} and below: the same optimum", (0.01, GAP_FLOOR),
                    xycoords=("axes fraction", "data"), xytext=(0, 4), textcoords="offset points", fontsize=8,
                    color="0.3")
    step = max(1, len(tasks) // 12)
    for ax in axes[1]:
        ax.set_xlabel("task (0 = the paper's case, then seeded random targets)")
        ax.set_xticks(x[::step])
        ax.set_xlim(-0.6, len(tasks) - 0.4)
    _legend(fig, ["arm_angle", *MODES, *present])
    s = res.get("summary", {})
    fig.suptitle(
        "Benchmark: arm-angle method vs. full 7-joint IPOPT"
        + (", GA, PSO" if present else "") + f", {len(tasks)} tasks"
        + (
            f";\nmedian speed-up to the same objective {s['headline_speedup_vs_multistart']:.0f}x "
            f"({s['stronger_mode']} Hessian)"
            if "headline_speedup_vs_multistart" in s
            else ""
        )
    )
    return fig


def main(
    argv: list[str] | None = None, default_out: Path | None = None, default_results: Path | None = None
) -> int:
    """Make this figure alone and save it to ``--out`` (default ``default_out``, else
    style.default_out), from ``--results`` (default ``default_results``, else
    data.benchmark_json)."""

    def extra(parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--results",
            type=Path,
            default=default_results,
            help="The benchmark JSON (default: the benchmark.json that armangle bench writes).",
        )

    return st.cli(NAME, __doc__, lambda args: make(path=args.results), argv, extra, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
