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
MODE_COLORS = {"exact": st.IPOPT, "limited-memory": st.OTHER_GC}
#: The paper's comparators (armangle.bench.metaheuristics), drawn when the results hold them.
METAHEURISTICS = {"ga": ("genetic algorithm", st.LIMIT_AVOID), "pso": ("particle swarm", st.PAPER)}
#: Gaps below this are drawn at it (IPOPT found the same optimum to its tolerance).
GAP_FLOOR = 1e-10


def _series(tasks: list[dict[str, Any]], section: str, key: str) -> np.ndarray:
    """One field of every task as floats, NaN where it is null."""
    return np.array([np.nan if t[section][key] is None else float(t[section][key]) for t in tasks])


def make(results: dict[str, Any] | None = None, path: Path | None = None) -> Figure | None:
    """Times per task and objective gaps; None (with a printed reason) without results."""
    res = results if results is not None else data.benchmark(path)
    if res is None:
        where = path if path is not None else data.benchmark_json()
        print(f"benchmark figure skipped: {where} not found (run `armangle bench` first)")
        return None
    tasks = res["tasks"]
    x = np.arange(len(tasks))
    fig, (ax_t, ax_g) = plt.subplots(1, 2, figsize=(13, 6.4), layout="constrained")
    ax_t.plot(
        x,
        _series(tasks, "arm_angle", "time_s"),
        "o",
        color=st.OURS,
        ms=7,
        label="arm angle (all 8 GCs)",
        gid="time-arm-angle",
    )
    for k, mode in enumerate(MODES):
        c = MODE_COLORS[mode]
        dx = (k - 0.5) * 0.18
        ok = np.array([bool(t[mode]["single_success"]) for t in tasks])
        single = _series(tasks, mode, "single_time_s")
        ax_t.plot(
            x + dx,
            np.where(ok, single, np.nan),
            "s",
            color=c,
            ms=6,
            alpha=0.8,
            label=f"IPOPT {mode}, from q_start",
            gid=f"time-single-{mode}",
        )
        ax_t.plot(
            x + dx,
            np.where(~ok, single, np.nan),
            "x",
            color=c,
            ms=7,
            mew=1.5,
            label=f"IPOPT {mode}, from q_start, failed",
            gid=f"time-single-failed-{mode}",
        )
        reached = np.array([bool(t[mode]["reached"]) for t in tasks])
        to_target = np.where(reached, _series(tasks, mode, "time_to_target_s"), np.nan)
        all_runs = np.where(~reached, _series(tasks, mode, "time_all_starts_s"), np.nan)
        ax_t.plot(
            x + dx,
            to_target,
            "^",
            color=c,
            ms=8,
            label=f"IPOPT {mode}, initial guesses until our objective",
            gid=f"time-target-{mode}",
        )
        ax_t.plot(
            x + dx,
            all_runs,
            "^",
            color=c,
            mfc="none",
            mew=1.5,
            ms=8,
            label=f"IPOPT {mode}, initial guesses never reached it (all runs)",
            gid=f"time-all-{mode}",
        )
        gap_single = _series(tasks, mode, "single_gap")
        gap_best = _series(tasks, mode, "best_gap")
        ax_g.plot(
            x + dx,
            np.maximum(gap_single, GAP_FLOOR),
            "s",
            color=c,
            ms=6,
            alpha=0.8,
            label=f"IPOPT {mode}, from q_start",
            gid=f"gap-single-{mode}",
        )
        ax_g.plot(
            x + dx,
            np.maximum(gap_best, GAP_FLOOR),
            "D",
            color=c,
            mfc="none",
            mew=1.5,
            ms=7,
            label=f"IPOPT {mode}, best of its initial guesses",
            gid=f"gap-best-{mode}",
        )
    for k, (name, (label, c)) in enumerate((m, v) for m, v in METAHEURISTICS.items() if m in tasks[0]):
        dx = 0.27 + 0.09 * k
        t_gap = np.array([np.nan if t[name]["time_to_gap_s"]["1e-06"] is None
                          else float(t[name]["time_to_gap_s"]["1e-06"]) for t in tasks])
        total = _series(tasks, name, "time_s")
        ax_t.plot(x + dx, t_gap, "v", color=c, ms=7, label=f"{label}, until our objective (1e-6)",
                  gid=f"time-target-{name}")
        ax_t.plot(x + dx, np.where(np.isnan(t_gap), total, np.nan), "v", color=c, mfc="none", mew=1.5, ms=7,
                  label=f"{label}, never reached it (whole run)", gid=f"time-all-{name}")
        ax_g.plot(x + dx, np.maximum(_series(tasks, name, "best_gap"), GAP_FLOOR), "v", color=c, ms=7,
                  mfc="none", mew=1.5, label=f"{label}, best feasible point", gid=f"gap-best-{name}")
    ax_t.set_yscale("log")
    ax_t.set_ylabel("wall-clock time per task [s]")
    ax_t.set_title("time per task (log scale)", loc="left")
    ax_g.set_yscale("log")
    ax_g.axhline(GAP_FLOOR, color="0.4", lw=0.8, ls=":")
    ax_g.set_ylabel(r"objective gap |$\delta q$|$_{other}$ - |$\delta q$|$_{arm\ angle}$ [-]")
    ax_g.set_title(f"objective gap of the others to ours (log scale; {GAP_FLOOR:g}: the same optimum)",
                   loc="left")
    step = max(1, len(tasks) // 12)
    for ax in (ax_t, ax_g):
        ax.set_xlabel("task (0 = the paper's case, then seeded random targets)")
        ax.set_xticks(x[::step])
        ax.set_xlim(-0.6, len(tasks) - 0.4)
    handles, labels = ax_t.get_legend_handles_labels()
    more = [(h, lab) for h, lab in zip(*ax_g.get_legend_handles_labels(), strict=True) if lab not in labels]
    fig.legend(
        handles + [h for h, _ in more],
        labels + [lab for _, lab in more],
        loc="outside lower center",
        ncol=3,
        fontsize=9,
        frameon=False,
    )
    s = res.get("summary", {})
    fig.suptitle(
        "Benchmark: arm-angle method vs. full 7-joint IPOPT"
        + (", GA, PSO" if "ga" in tasks[0] else "") + f", {len(tasks)} tasks"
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
            help="benchmark JSON (default: benchmark.json where `armangle bench` writes it)",
        )

    return st.cli(NAME, __doc__, lambda args: make(path=args.results), argv, extra, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
