"""Benchmark: solve costs of this checkout against another checkout of armangle, side by side.

``python benchmarks/compare_versions.py --other PATH`` (PATH: a checkout of another version,
e.g. ``git worktree add /tmp/v01 <commit>``). Each round runs one fresh process per version,
alternating, so that the machine's drift hits both alike; each process warms up (compiles
or loads its native code), then times ``solve`` on the paper's example without and with
``margin=0.01`` and the first solve of a new robot (a payload of a random 25-26 kg on
link 7, so that no on-disk cache of a version that compiles per robot can hold it).
Medians over rounds and repeats are written to benchmarks/results/compare_versions.md
(and .json).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent

CHILD = r"""
import sys, time, json
sys.path.insert(0, {src!r})
import numpy as np
import armangle
try:
    from armangle import presets as P
    q_start = P.zhou2015_q_start()
except ImportError:  # version 0.1
    from armangle import models as P
    q_start = P.zhou2015_q0()
robot, pose = P.zhou2015_space(), P.zhou2015_target()
armangle.solve(robot, pose, q_start); armangle.solve(robot, pose, q_start, margin=0.01)
plain, margin = [], []
for _ in range({n}):
    t = time.perf_counter()
    armangle.solve(robot, pose, q_start)
    plain.append(time.perf_counter() - t)
    t = time.perf_counter()
    armangle.solve(robot, pose, q_start, margin=0.01)
    margin.append(time.perf_counter() - t)
com = robot.link_com.copy(); com[6] += (0.0, 0.05, 0.1)
# A payload never seen before (its mass drawn at random), so no cache can know it.
payload = 25.0 + np.random.default_rng().uniform(0.0, 1.0)
t = time.perf_counter()
new = robot.replace(link_mass=robot.link_mass + np.r_[np.zeros(6), payload], link_com=com)
objective = armangle.solve(new, pose, q_start).objective
first = time.perf_counter() - t
print(json.dumps({{"plain": plain, "margin": margin, "first_new_robot": first,
                  "objective": armangle.solve(robot, pose, q_start).objective, "new_objective": objective,
                  "version": armangle.__version__}}))
"""


def _run(src: Path, n: int) -> dict[str, Any]:
    out = subprocess.run([sys.executable, "-c", CHILD.format(src=str(src), n=n)], capture_output=True,
                         text=True, check=True, timeout=1800)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    """Run the rounds, print the table and write the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--other", type=Path, required=True, help="another checkout of armangle")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args()
    sources = {"this": HERE.parent / "src", "other": args.other.resolve() / "src"}
    runs: dict[str, list[dict[str, Any]]] = {"this": [], "other": []}
    for _ in range(args.rounds):
        for key in ("other", "this"):
            runs[key].append(_run(sources[key], args.repeats))
    summary: dict[str, dict[str, Any]] = {}
    for key, rs in runs.items():
        plain = [t for r in rs for t in r["plain"]]
        margin = [t for r in rs for t in r["margin"]]
        summary[key] = {
            "version": rs[0]["version"],
            "solve_ms": 1e3 * statistics.median(plain),
            "solve_margin_ms": 1e3 * statistics.median(margin),
            "first_solve_new_robot_s": statistics.median(float(r["first_new_robot"]) for r in rs),
            "objective": rs[0]["objective"],
            "new_robot_objective": rs[0]["new_objective"],
        }
    o, t = summary["other"], summary["this"]
    md = (f"Side by side, {args.rounds} alternating rounds x {args.repeats} repeats, medians "
          f"(benchmarks/compare_versions.py --other {args.other}).\n\n"
          f"| quantity | {o['version']} (other) | {t['version']} (this) | this / other |\n"
          "|---|---|---|---|\n")
    for label, k in (("solve, paper's example [ms]", "solve_ms"),
                     ("solve, margin=0.01 [ms]", "solve_margin_ms"),
                     ("first solve of a new robot (payload) [s]", "first_solve_new_robot_s")):
        md += f"| {label} | {o[k]:.4g} | {t[k]:.4g} | {t[k] / o[k]:.3g} |\n"
    ratio_o, ratio_t = o["solve_margin_ms"] / o["solve_ms"], t["solve_margin_ms"] / t["solve_ms"]
    md += f"| margin / no margin | {ratio_o:.3g} | {ratio_t:.3g} | |\n"
    md += f"| objective (paper's example) | {o['objective']:.12g} | {t['objective']:.12g} | |\n"
    md += "| objective (new robot, different random payloads) | "
    md += f"{o['new_robot_objective']:.6g} | {t['new_robot_objective']:.6g} | |\n"
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "compare_versions.json").write_text(json.dumps({"summary": summary, "runs": runs}, indent=1))
    (args.out / "compare_versions.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
