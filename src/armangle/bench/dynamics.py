"""Speed of the free-floating model and the base-disturbance objective.

Measures, on the paper's robot and example (DESIGN.md sections 4-5): the time to build
the symbolic CasADi model and the default objective for a fresh robot; one |delta_q|
evaluation at the default (converged) step count, through the public API and as a raw
``casadi.Function`` call; |delta_q| for 1,000 arm angles at once (closed-form IK over
the batch, then one mapped call); and the integrator's convergence (change of
|delta_q| when the step is halved). Every timing is warmed up, repeated, and reported
as median with min and max. Results go to <out>/dynamics.json and .md (default
``common.results_dir``), with the machine, CPU and library versions. The issue's
budgets: 1 ms, 100 ms, 2 s. Run ``python -m armangle.bench.dynamics [--out DIR]`` or,
in a checkout, ``python benchmarks/bench_dynamics.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from armangle import dynamics as dyn
from armangle import models

from .common import machine, stats, timeit, write


def _time(fn, repeat: int, inner: int) -> dict[str, float]:  # type: ignore[no-untyped-def]
    return timeit(fn, repeats=repeat, inner=inner, warmup=3)


def _build_once() -> float:
    robot = models.zhou2015_space()
    start = time.perf_counter()
    dyn.symbolic_model(robot)
    dyn.make_disturbance_function(robot)
    return time.perf_counter() - start


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run the benchmarks and write the results to ``--out`` (default ``default_out``,
    else ``common.results_dir``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    args = parser.parse_args(argv)
    robot = models.zhou2015_space()
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    psi_paper = np.radians(-96.452)
    qf = robot.arm.ik(pose, psi_paper).q

    _build_once()
    build = stats([_build_once() for _ in range(5)])

    f = dyn.make_disturbance_function(robot)
    a, b = ca.DM(q0), ca.DM(qf)
    single_api = _time(lambda: robot.base_disturbance(q0, qf), repeat=9, inner=200)
    single_raw = _time(lambda: f(a, b), repeat=9, inner=200)

    psi = np.linspace(-np.pi, np.pi, 1000)
    ik = robot.arm.ik(pose, psi)
    q_batch = np.where(ik.valid[:, None], ik.q, q0).T.copy()
    mapped = dyn.make_disturbance_map(robot, 1000)
    batch_objective = _time(lambda: mapped(q0, q_batch), repeat=9, inner=1)
    batch_ik = _time(lambda: robot.arm.ik(pose, psi), repeat=9, inner=5)
    batch_curve = _time(lambda: robot.disturbance_curve(pose, q0, psi), repeat=9, inner=1)
    n_valid = int(robot.disturbance_curve(pose, q0, psi).within_limits.sum())

    value = float(f(q0, qf)[0])
    finer = float(dyn.make_disturbance_function(robot, 2 * dyn.DEFAULT_STEPS)(q0, qf)[0])
    steps = {}
    for n in (4, 6, 8, 12, 16, 24):
        fn = dyn.make_disturbance_function(robot, n)
        fine = float(dyn.make_disturbance_function(robot, 2 * n)(q0, qf)[0])
        steps[n] = {
            "delta_q_norm": float(fn(q0, qf)[0]),
            "halving_change": abs(float(fn(q0, qf)[0]) - fine),
            "instructions": int(fn.n_instructions()),
            "eval_s": _time(lambda fn=fn: fn(a, b), repeat=5, inner=100)["median"],
        }

    result = {
        "settings": {
            "default_steps": dyn.DEFAULT_STEPS,
            "rate_evaluations_per_objective": 3 * dyn.DEFAULT_STEPS,
            "map_threads": dyn.MAP_THREADS,
            "objective_instructions": int(f.n_instructions()),
            "base_rate_instructions": int(dyn.make_base_rate_function(robot).n_instructions()),
        },
        "build_model_and_objective_s": build,
        "single_eval_api_s": single_api,
        "single_eval_raw_s": single_raw,
        "batch_1000_objective_only_s": batch_objective,
        "batch_1000_ik_s": batch_ik,
        "batch_1000_curve_s": batch_curve,
        "batch_1000_within_limits": n_valid,
        "paper_example": {
            "arm_angle_deg": -96.452,
            "delta_q_norm": value,
            "halving_change": abs(value - finer),
        },
        "step_study": steps,
        "budgets_s": {"single_eval": 1e-3, "batch_1000": 0.1, "build": 2.0},
    }
    mach = machine()

    def ms(d: dict[str, float]) -> str:
        spread = f"min {1e3 * d['min']:.3f}, max {1e3 * d['max']:.3f}, {d['runs']} runs"
        return f"{1e3 * d['median']:.3f} ms ({spread})"

    lines = [
        "# Free-floating dynamics benchmark",
        "",
        f"Machine: {mach['platform']}, {mach['cpu']}, {mach['cores']} CPUs, Python {mach['python']}; "
        f"numpy {np.__version__}, casadi {ca.__version__}; measured {mach['date']}.",
        "",
        f"Objective: {dyn.DEFAULT_STEPS} sixth-order Magnus steps in the path parameter "
        f"({3 * dyn.DEFAULT_STEPS} base-rate evaluations, {f.n_instructions()} SX instructions); "
        f"batches mapped on {dyn.MAP_THREADS} threads. Medians of warmed-up runs.",
        "",
        "| what | median (spread) | budget |",
        "|---|---|---|",
        f"| build symbolic model + objective (fresh robot) | {ms(build)} | 2 s |",
        f"| one \\|delta_q\\|, `robot.base_disturbance` | {ms(single_api)} | 1 ms |",
        f"| one \\|delta_q\\|, raw `casadi.Function` call | {ms(single_raw)} | 1 ms |",
        f"| 1,000 psi: `disturbance_curve` (IK + mapped objective) | {ms(batch_curve)} | 100 ms |",
        f"| 1,000 psi: mapped objective only | {ms(batch_objective)} | |",
        f"| 1,000 psi: closed-form IK only | {ms(batch_ik)} | |",
        "",
        f"({n_valid} of the 1,000 arm angles are within the joint limits and evaluated by "
        "`disturbance_curve`; the objective-only row evaluates all 1,000.)",
        "",
        f"Paper example at psi = -96.452 deg: |delta_q| = {value:.12f}; halving the step "
        f"changes it by {abs(value - finer):.2e}.",
        "",
        "| steps | \\|delta_q\\| | change on halving | SX instructions | raw eval |",
        "|---|---|---|---|---|",
    ]
    for n, row in steps.items():
        lines.append(
            f"| {n} | {row['delta_q_norm']:.12f} | {row['halving_change']:.2e} | {row['instructions']} | "
            f"{1e6 * row['eval_s']:.1f} us |"
        )
    write("dynamics", result, "\n".join(lines), args.out, header=False)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
