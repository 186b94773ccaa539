"""Benchmark: the numba build (0.2) against the native core, side by side in one sitting.

``python benchmarks/numba_vs_native.py --numba PATH`` where PATH is a checkout of the last
numba build (``git worktree add /tmp/numba f453654``), run with an interpreter that has
numba installed (``pip install numba`` beside this checkout's test extra). Each build runs in
its own fresh processes, alternating, so that drift of the machine hits both alike:

* **cold**: a fresh process with empty caches (the numba build's ``__pycache__`` kernels and
  its CasADi library cache emptied; the native core has none), timing ``import armangle``
  and then the first call of each function in turn, as a new user meets them;
* **warm**: the same in a fresh process once the caches are filled;
* **steady**: one-pose calls from Python on random iiwa14 poses (median over poses and
  repeats, one thread), batch throughputs, and ``solve`` on the paper's example and random
  tasks.

Writes benchmarks/results/numba_vs_native.{json,md}.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

FIRST_CALLS = r"""
import json, sys, time
t0 = time.perf_counter()
if {src!r}:
    sys.path.insert(0, {src!r})
import numpy as np
import armangle
from armangle import presets
out = {{"import": time.perf_counter() - t0, "file": armangle.__file__}}
arm = presets.iiwa14()
robot = presets.zhou2015_space()
rng = np.random.default_rng(0)
q = rng.uniform(arm.lower, arm.upper) * 0.9
T = armangle.fk(arm, q)
calls = [
    ("fk", lambda: armangle.fk(arm, q)),
    ("ik", lambda: armangle.ik(arm, T, 0.3, (1, 1, 1))),
    ("ik_all", lambda: armangle.ik_all(arm, T, 0.3)),
    ("feasible_arm_angles_all", lambda: armangle.feasible_arm_angles_all(arm, T)),
    ("ik_nearest", lambda: armangle.ik_nearest(arm, T, q + 0.1)),
    ("limit_avoiding_arm_angle", lambda: armangle.limit_avoiding_arm_angle(arm, T)),
    ("solve", lambda: armangle.solve(robot, presets.zhou2015_target(), presets.zhou2015_q_start())),
]
for name, f in calls:
    t = time.perf_counter()
    f()
    out[name] = time.perf_counter() - t
print(json.dumps(out))
"""

STEADY = r"""
import json, statistics, sys, time
if {src!r}:
    sys.path.insert(0, {src!r})
import numpy as np
import armangle
from armangle import presets
arm = presets.iiwa14()
rng = np.random.default_rng(1)
N = {n}
qs = rng.uniform(arm.lower, arm.upper, (N, 7)) * 0.95
Ts = armangle.fk(arm, qs)
far = rng.uniform(arm.lower, arm.upper, (N, 7)) * 0.95
near = np.clip(qs + rng.choice([-0.1, 0.1], (N, 7)), arm.lower, arm.upper)


def per_call(f, args, repeats=5):
    # median over repeats of the mean per call over the N inputs (each call one pose)
    for a in args[:20]:
        f(*a)
    runs = []
    for _ in range(repeats):
        t = time.perf_counter()
        for a in args:
            f(*a)
        runs.append((time.perf_counter() - t) / len(args))
    return statistics.median(runs) * 1e6


out = {{}}
out["fk_us"] = per_call(lambda x: armangle.fk(arm, x), [(x,) for x in qs])
out["ik_us"] = per_call(lambda T: armangle.ik(arm, T, 0.3, (1, 1, 1)), [(T,) for T in Ts])
out["ik_all_us"] = per_call(lambda T: armangle.ik_all(arm, T, 0.3), [(T,) for T in Ts])
out["feasible_arm_angles_all_us"] = per_call(lambda T: armangle.feasible_arm_angles_all(arm, T),
                                             [(T,) for T in Ts])
# each pose in its own GC (whose set holds the pose's own arm angle, so it is never empty)
own_gc = [tuple(int(v) for v in armangle.arm_angles_from_joints(arm, x)[1]) for x in qs]
out["limit_avoiding_arm_angle_us"] = per_call(lambda T, g: armangle.limit_avoiding_arm_angle(arm, T, g),
                                              list(zip(Ts, own_gc)))
out["ik_nearest_near_us"] = per_call(lambda T, s: armangle.ik_nearest(arm, T, s), list(zip(Ts, near)))
out["ik_nearest_far_us"] = per_call(lambda T, s: armangle.ik_nearest(arm, T, s), list(zip(Ts, far)))
big = np.concatenate([Ts] * (100_000 // N + 1))[:100_000]
psi = rng.uniform(-np.pi, np.pi, len(big))
armangle.ik(arm, big[:100], psi[:100], (1, 1, 1))
runs = []
for _ in range(5):
    t = time.perf_counter()
    armangle.ik(arm, big, psi, (1, 1, 1))
    runs.append(time.perf_counter() - t)
out["ik_batch_per_s"] = len(big) / statistics.median(runs)
sets = big[:20_000]
from armangle.arm.feasible import feasible_arm_angles_batch
feasible_arm_angles_batch(arm, sets[:100])
runs = []
for _ in range(3):
    t = time.perf_counter()
    feasible_arm_angles_batch(arm, sets)
    runs.append(time.perf_counter() - t)
out["feasible_batch_per_s"] = len(sets) / statistics.median(runs)
robot = presets.zhou2015_space()
sarm = robot.arm
tasks = [(presets.zhou2015_target(), presets.zhou2015_q_start())]
r2 = np.random.default_rng(7)
while len(tasks) < 11:
    qe = r2.uniform(sarm.lower, sarm.upper) * 0.9
    tasks.append((armangle.fk(sarm, qe), r2.uniform(sarm.lower, sarm.upper) * 0.9))
for T, q0 in tasks:
    armangle.solve(robot, T, q0)
times = []
for _ in range(5):
    for T, q0 in tasks:
        t = time.perf_counter()
        armangle.solve(robot, T, q0)
        times.append(time.perf_counter() - t)
out["solve_ms"] = statistics.median(times) * 1e3
print(json.dumps(out))
"""


def _clear_numba_caches(src: Path) -> None:
    for cache in src.rglob("__pycache__"):
        for f in [*cache.glob("*.nbi"), *cache.glob("*.nbc"), *cache.glob("kernels.sources")]:
            f.unlink()


def _run(code: str, env: dict[str, str]) -> dict[str, Any]:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False)
    if done.returncode != 0:
        raise SystemExit(f"child failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    """Run both builds and write the table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--numba", type=Path, required=True, help="a checkout of the numba build")
    parser.add_argument("--poses", type=int, default=300, help="poses of the one-pose timings")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds of the steady timings")
    parser.add_argument("--out", type=Path, default=HERE / "results")
    parser.add_argument("--steady-only", action="store_true",
                        help="keep the first-call rows of the results file; re-measure the steady rows")
    args = parser.parse_args()
    numba_src = str((args.numba / "src").resolve())
    base_env = dict(os.environ, OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="2")
    cache = Path(tempfile.mkdtemp(prefix="armangle-numba-cache-"))
    builds = {"numba": numba_src, "native": ""}
    envs = {"numba": dict(base_env, ARMANGLE_CACHE=str(cache)), "native": dict(base_env)}
    res: dict[str, dict[str, Any]] = {b: {} for b in builds}
    try:
        if args.steady_only:
            old = json.loads((args.out / "numba_vs_native.json").read_text())
            for b in builds:
                res[b]["cold"], res[b]["warm"] = old[b]["cold"], old[b]["warm"]
        else:
            _clear_numba_caches(Path(numba_src))
            for b, src in builds.items():
                print(f"{b}: cold first calls", flush=True)
                res[b]["cold"] = _run(FIRST_CALLS.format(src=src), envs[b])
            for b, src in builds.items():
                print(f"{b}: warm first calls", flush=True)
                res[b]["warm"] = _run(FIRST_CALLS.format(src=src), envs[b])
        steady: dict[str, list[dict[str, Any]]] = {b: [] for b in builds}
        for r in range(args.rounds):
            for b, src in builds.items():
                print(f"{b}: steady round {r + 1}", flush=True)
                steady[b].append(_run(STEADY.format(src=src, n=args.poses), envs[b]))
        for b in builds:
            res[b]["steady"] = {k: statistics.median(run[k] for run in steady[b]) for k in steady[b][0]}
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "numba_vs_native.json").write_text(json.dumps(res, indent=2))
    import datetime
    import platform

    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = ["# numba build (0.2) against the native core, one sitting", "",
             f"Measured {now} UTC on {platform.machine()} ({os.cpu_count()} cores), Python "
             f"{platform.python_version()}; 1-minute load average {load:.1f} at the end (other work "
             "shared the machine: compare the two columns of one row, not rows across files).", "",
             f"numba build from {args.numba} ({res['numba']['cold']['file']}); native from "
             f"{res['native']['cold']['file']}. First calls in fresh processes [s]; steady: medians.", "",
             "| | numba cold | native cold | numba warm | native warm |", "|---|---|---|---|---|"]
    for k in res["native"]["cold"]:
        if k == "file":
            continue
        row = [res[b][s][k] for s in ("cold", "warm") for b in ("numba", "native")]
        lines.append(f"| {k} | {row[0]:.3g} | {row[1]:.3g} | {row[2]:.3g} | {row[3]:.3g} |")
    lines += ["", "| steady | numba | native | numba / native |", "|---|---|---|---|"]
    for k, v in res["native"]["steady"].items():
        n = res["numba"]["steady"][k]
        ratio = v / n if k.endswith("_per_s") else n / v
        lines.append(f"| {k} | {n:.4g} | {v:.4g} | {ratio:.2f}x |")
    (args.out / "numba_vs_native.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
