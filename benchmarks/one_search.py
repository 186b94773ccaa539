"""Benchmark: solve before and after the one native search loop, side by side in one sitting.

``python benchmarks/one_search.py --before /path/to/old/src --after /path/to/new/src`` runs the
same measurements in a fresh process per code version (PYTHONPATH set to each ``src``),
alternating the versions for ``--rounds`` rounds so that the machine's drift hits them alike,
and writes the medians to benchmarks/results/one_search.{json,md}. Rows (medians over the
tasks of each task's median over ``--repeats`` calls, in ms of the process's CPU time: on a
machine shared with other jobs the wall time of a millisecond call varies several-fold from
run to run, its CPU time much less):

* solve, default (the generated C): the paper's task and 50 seeded random ones (the
  benchmark's tasks);
* solve with 20 Magnus steps (not compiled in: the objective through CasADi);
* a user's Python callable and a user's CasADi Function (11 tasks);
* attitude_feasible_arm_angles with a bound of 1.5 times the least |delta_q| (11 tasks);
* solve on the URDF space robot (pybullet's iiwa, joint offsets; 11 poses), when pybullet is
  installed.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

_MEASURE = r"""
import json, sys, time
import numpy as np
import casadi as ca
import armangle
from armangle import presets
from armangle.search.solver import attitude_feasible_arm_angles_all

repeats = int(sys.argv[1])
robot = presets.zhou2015_space()
q0 = presets.zhou2015_q_start()
rng = np.random.default_rng(2015)
poses = [presets.zhou2015_target()] + list(armangle.fk(
    robot.arm, rng.uniform(robot.arm.lower, robot.arm.upper,
                                                                           size=(50, 7))))

def motion(q):
    return ((q - q0) ** 2).sum(axis=1)

a, b = ca.SX.sym("q_start", 7), ca.SX.sym("q", 7)
fn = ca.Function("motion", [a, b], [ca.sumsqr(b - a)])

def med(f, tasks):
    f(tasks[0])
    out = []
    for t in tasks:
        ts = []
        for _ in range(repeats):
            s = time.process_time()
            f(t)
            ts.append(time.process_time() - s)
        out.append(np.median(ts))
    return 1e3 * float(np.median(out))

res = {}
res["solve, default (51 tasks)"] = med(lambda p: armangle.solve(robot, p, q0), poses)
few = poses[:11]
res["solve, n_steps=20 (11 tasks)"] = med(lambda p: armangle.solve(robot, p, q0, n_steps=20), few)
res["solve, a Python callable (11 tasks)"] = med(
    lambda p: armangle.solve(robot, p, q0, objective=motion), few)
res["solve, a CasADi Function (11 tasks)"] = med(lambda p: armangle.solve(robot, p, q0, objective=fn), few)
least = {id(p): armangle.solve(robot, p, q0).objective for p in few}
res["attitude_feasible_arm_angles (11 tasks)"] = med(
    lambda p: attitude_feasible_arm_angles_all(robot, p, q0, 1.5 * least[id(p)]), few)
try:
    from armangle.bench.solve_costs import _urdf_robot
    got = _urdf_robot()
except Exception:
    got = None
if got is not None:
    urdf, _ = got
    r2 = np.random.default_rng(3)
    up = list(armangle.fk(urdf.arm, r2.uniform(urdf.arm.lower, urdf.arm.upper, size=(11, 7))))
    res["solve, URDF iiwa with joint offsets (11 poses)"] = med(
        lambda p: armangle.solve(urdf, p, urdf.arm.mid_range), up)
print(json.dumps(res))
"""


def _measure(src: str, repeats: int) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run(
        [sys.executable, "-c", _MEASURE, str(repeats)], env=env, check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    """Measure both versions, print and write the table."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--before", required=True)
    p.add_argument("--after", required=True)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    a = p.parse_args(argv)
    runs: dict[str, list[dict[str, float]]] = {"before": [], "after": []}
    for _ in range(a.rounds):
        for name, src in (("before", a.before), ("after", a.after)):
            runs[name].append(_measure(src, a.repeats))
    rows = []
    for key in runs["after"][0]:
        b = sorted(r[key] for r in runs["before"] if key in r)
        c = sorted(r[key] for r in runs["after"])
        mb, mc = b[len(b) // 2] if b else float("nan"), c[len(c) // 2]
        rows.append({"row": key, "before_ms": mb, "after_ms": mc, "speedup": mb / mc})
    load = os.getloadavg()
    md = ["| row | before [ms] | after [ms] | before / after |", "|---|---:|---:|---:|"]
    md += [f"| {r['row']} | {r['before_ms']:.3f} | {r['after_ms']:.3f} | {r['speedup']:.2f} |" for r in rows]
    md.append("")
    md.append(
        f"CPU time of the process [ms]: medians of {a.rounds} alternating rounds (each a fresh process; "
        f"per task the median of "
        f"{a.repeats} calls, then the median over the tasks); load average {load[0]:.2f}, "
        f"{os.cpu_count()} CPUs."
    )
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "one_search.json").write_text(json.dumps({"rows": rows, "runs": runs, "load": load}, indent=2))
    (a.out / "one_search.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
