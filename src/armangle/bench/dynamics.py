"""Speed of the free-floating model and the satellite's attitude-disturbance objective.

Measures, on the paper's robot and example (docs/space-robot.md and docs/paper.md): the time to build
the symbolic CasADi model and the default objective (once per process: every
:class:`~armangle.SpaceRobot` shares them, its numbers are an input) and to bind them to
a fresh robot; one |delta_q| evaluation at the default (converged) step count, through
the public API (``armangle.attitude_disturbance``) and as a raw ``casadi.Function``
call; |delta_q| for 1,000 arm angles at once (closed-form IK over the batch, then one
mapped call); and the integrator's convergence (change of |delta_q| when the step is
halved). Every timing but the first build is warmed up, repeated, and reported as median
with min and max. Results go to <out>/dynamics.json and .md (default
``common.results_dir``), with the machine, CPU and library versions. The issue's
budgets: 1 ms, 100 ms, 2 s. Run ``python -m armangle.bench.dynamics [--out DIR]`` or,
in a checkout, ``python benchmarks/bench_dynamics.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from armangle import attitude_disturbance, disturbance_curve, ik, presets
from armangle.bench.common import machine, stats, timeit, write
from armangle.presets import ZHOU2015_PRINTED
from armangle.space import disturbance as dist
from armangle.space import dynamics as dyn


def _time(fn: Callable[[], object], repeat: int, inner: int) -> dict[str, float]:
    return timeit(fn, repeats=repeat, inner=inner, warmup=3)


def _build_and_bind() -> float:
    """Seconds to get the model functions and the default objective for a fresh robot
    (the first call in a process builds the shared graphs; later calls only bind)."""
    robot = presets.zhou2015_space()
    start = time.perf_counter()
    dyn.symbolic_model(robot)
    dist.make_disturbance_function(robot)
    return time.perf_counter() - start


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run the benchmarks and write the results to ``--out`` (default ``default_out``,
    else ``common.results_dir``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    args = parser.parse_args(argv)
    robot = presets.zhou2015_space()
    pose, q_start = presets.zhou2015_target(), presets.zhou2015_q_start()
    psi_paper = float(np.radians(ZHOU2015_PRINTED.psi_opt_deg))
    q_end = ik(robot.arm, pose, psi_paper).q

    first_build = _build_and_bind()
    bind = stats([_build_and_bind() for _ in range(5)])

    shared = dist.make_disturbance_function(None)
    params = ca.DM(dyn.model_parameters(robot))
    a, b = ca.DM(q_start), ca.DM(q_end)
    single_api = _time(lambda: attitude_disturbance(robot, q_start, q_end), repeat=9, inner=200)
    single_raw = _time(lambda: shared(a, b, params), repeat=9, inner=200)

    psi = np.linspace(-np.pi, np.pi, 1000)
    sol = ik(robot.arm, pose, psi)
    q_batch = np.where(sol.valid[:, None], sol.q, q_start).T.copy()
    mapped = dist.make_disturbance_map(None, 1000)
    batch_objective = _time(lambda: mapped(q_start, q_batch, params), repeat=9, inner=1)
    batch_ik = _time(lambda: ik(robot.arm, pose, psi), repeat=9, inner=5)
    batch_curve = _time(lambda: disturbance_curve(robot, pose, q_start, psi), repeat=9, inner=1)
    n_valid = int(disturbance_curve(robot, pose, q_start, psi).within_limits.sum())

    def value(n_steps: int) -> float:
        return float(attitude_disturbance(robot, q_start, q_end, n_steps=n_steps))

    default = value(dist.DEFAULT_STEPS)
    finer = value(2 * dist.DEFAULT_STEPS)
    def raw_eval_s(n_steps: int) -> float:
        fn = dist.make_disturbance_function(None, n_steps)
        return _time(lambda: fn(a, b, params), repeat=5, inner=100)["median"]

    steps = {
        n: {
            "delta_q_norm": value(n),
            "halving_change": abs(value(n) - value(2 * n)),
            "instructions": int(dist.make_disturbance_function(None, n).n_instructions()),
            "eval_s": raw_eval_s(n),
        }
        for n in (4, 6, 8, 12, 16, 24)
    }

    result: dict[str, Any] = {
        "settings": {
            "default_steps": dist.DEFAULT_STEPS,
            "rate_evaluations_per_objective": 3 * dist.DEFAULT_STEPS,
            "objective_instructions": int(shared.n_instructions()),
            "satellite_rate_instructions": int(dyn.make_satellite_rate_function().n_instructions()),
        },
        "first_build_s": first_build,
        "bind_fresh_robot_s": bind,
        "single_eval_api_s": single_api,
        "single_eval_raw_s": single_raw,
        "batch_1000_objective_only_s": batch_objective,
        "batch_1000_ik_s": batch_ik,
        "batch_1000_curve_s": batch_curve,
        "batch_1000_within_limits": n_valid,
        "paper_example": {
            "arm_angle_deg": ZHOU2015_PRINTED.psi_opt_deg,
            "delta_q_norm": default,
            "halving_change": abs(default - finer),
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
        f"Objective: {dist.DEFAULT_STEPS} sixth-order Magnus steps in the path parameter "
        f"({3 * dist.DEFAULT_STEPS} satellite-rate evaluations, {shared.n_instructions()} SX instructions), "
        "shared by every robot (its numbers are an input). Medians of warmed-up runs.",
        "",
        "| what | median (spread) | budget |",
        "|---|---|---|",
        f"| build symbolic model + objective (first in this process) | {1e3 * first_build:.3f} ms | 2 s |",
        f"| bind model + objective to a fresh robot | {ms(bind)} | |",
        f"| one \\|delta_q\\|, `armangle.attitude_disturbance` | {ms(single_api)} | 1 ms |",
        f"| one \\|delta_q\\|, raw `casadi.Function` call | {ms(single_raw)} | 1 ms |",
        f"| 1,000 psi: `disturbance_curve` (IK + mapped objective) | {ms(batch_curve)} | 100 ms |",
        f"| 1,000 psi: mapped objective only | {ms(batch_objective)} | |",
        f"| 1,000 psi: closed-form IK only | {ms(batch_ik)} | |",
        "",
        f"({n_valid} of the 1,000 arm angles are within the joint limits and evaluated by "
        "`disturbance_curve`; the objective-only row evaluates all 1,000.)",
        "",
        f"Paper example at psi = {ZHOU2015_PRINTED.psi_opt_deg} deg: |delta_q| = {default:.12f}; halving the "
        f"step changes it by {abs(default - finer):.2e}.",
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
