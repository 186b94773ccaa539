"""Batch throughput of the native core on 1 and 2 threads (``threads=``): batched IK at one
arm angle per pose, the exact feasible sets, the limit-avoiding arm angle and a capability
map's values, on the iiwa14 and zhou2015 arms, with one thread's cost per entry split into
the Python wrapper, the arm plane and the rest.

Each figure is the median of several timed runs after warm-up; results go to
<out>/threads.{json,md} (default ``common.results_dir``). Run
``python -m armangle.bench.threads [--quick] [--out DIR]`` or, in a checkout,
``python benchmarks/bench_threads.py``.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from armangle import SRSArm, _core, feasible_arm_angles_batch, fk, ik, ik_all, presets
from armangle.arm.feasible import feasible_from_plane, limit_args
from armangle.arm.kinematics import arm_pack
from armangle.arm.limit_avoidance import limit_avoiding_arm_angle_batch
from armangle.arm.plane import arm_plane, plane_args, pose_stack
from armangle.bench.common import quick_args, write
from armangle.maps.values import block_values, orientations

#: The project's goals on 2 threads.
TARGETS = {"ik_solutions_per_s_2": 5e6, "feasible_poses_per_s_2": 1e6}
N_IK = 100_000
N_FEASIBLE = 20_000
COUNTS = (1, 2)


def _timed(fn: Callable[[], object], reps: int) -> tuple[float, float, float]:
    """(best wall time, median wall time, median CPU time of the whole process) of fn [s],
    after one warm-up call. The CPU time counts every thread's work, so it shows what a split
    costs even on a machine other processes load (where the wall time of 2 threads may not
    halve)."""
    fn()
    wall, cpu = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), statistics.median(wall), statistics.median(cpu)


def _thread_ns(fn: Callable[[], object], n: int, reps: int) -> float:
    """This thread's CPU time per entry of fn over n entries [ns] (median; fn on one thread)."""
    fn()
    samples = []
    for _ in range(reps):
        c0 = time.thread_time()
        fn()
        samples.append(time.thread_time() - c0)
    return statistics.median(samples) * 1e9 / n


def time_arm(arm: SRSArm, rng: np.random.Generator, reps: int) -> dict[str, float]:
    """The figures of one arm: per thread count the rates (entries/s: best and median wall
    time) and the CPU time per entry [ns]; one thread's cost per entry [ns], split."""
    q = rng.uniform(arm.lower, arm.upper, size=(N_IK, 7))
    poses = fk(arm, q)
    psi = rng.uniform(-np.pi, np.pi, size=N_IK)
    sets = poses[:N_FEASIBLE]
    positions = poses[:50, :3, 3].copy()  # reachable (not skipped as out of reach)
    rotations = orientations(100)
    r: dict[str, float] = {}
    pairs = len(positions) * len(rotations)
    for t in COUNTS:
        calls = {
            "ik_solutions": (lambda t=t: ik(arm, poses, psi, threads=t), N_IK),
            "ik_all_solutions": (lambda t=t: ik_all(arm, poses, psi, threads=t), 8 * N_IK),
            "feasible_poses": (lambda t=t: feasible_arm_angles_batch(arm, sets, threads=t), N_FEASIBLE),
            "avoiding_poses": (lambda t=t: limit_avoiding_arm_angle_batch(arm, sets, threads=t), N_FEASIBLE),
            "capability_pairs": (lambda t=t: block_values(arm, positions, rotations, threads=t), pairs),
        }
        for key, (fn, n) in calls.items():
            best, median, cpu = _timed(fn, reps)
            r[f"{key}_per_s_{t}"] = n / best
            r[f"{key}_per_s_median_{t}"] = n / median
            r[f"{key}_cpu_ns_{t}"] = cpu * 1e9 / n
            r[f"{key}_cores_{t}"] = cpu / median  # the cores the run had: 2 for 2 threads on an idle machine
    # One thread's cost per entry [ns]: the native IK alone, a new plane per entry or one
    # pose's plane for all; the native feasible sets alone, the arm plane alone (with its
    # split coefficients and singular points) and the sweep from stored planes.
    stack, pack, gc = pose_stack(poses), arm_pack(arm), np.array([0], dtype=np.int64)
    idx, one = np.arange(N_IK), np.zeros(N_IK, dtype=np.int64)
    out = (np.empty((N_IK, 1, 7)), np.empty(N_IK, dtype=np.int8), np.empty((N_IK, 1), dtype=bool))
    seed = np.zeros((1, 7))

    def native(i: np.ndarray) -> None:
        _core.ik_packed(stack, i, psi, gc, pack, seed, False, *out, 0, N_IK, 1)

    r["ik_call_ns"] = _thread_ns(lambda: ik(arm, poses, psi, threads=1), N_IK, reps)
    r["ik_native_ns"] = _thread_ns(lambda: native(idx), N_IK, reps)
    r["ik_native_one_plane_ns"] = _thread_ns(lambda: native(one), N_IK, reps)
    pargs, largs = plane_args(arm), limit_args(arm)
    stack_f = pose_stack(sets)
    plane = arm_plane(arm, sets)
    r["feasible_call_ns"] = _thread_ns(lambda: feasible_arm_angles_batch(arm, sets, threads=1), N_FEASIBLE,
                                      reps)
    r["feasible_native_ns"] = _thread_ns(lambda: _core.feasible_sets(stack_f, pargs, largs, 1), N_FEASIBLE,
                                         reps)
    r["plane_ns"] = _thread_ns(lambda: arm_plane(arm, sets), N_FEASIBLE, reps)
    r["sweep_ns"] = _thread_ns(lambda: feasible_from_plane(arm, plane, threads=1), N_FEASIBLE, reps)
    return r


def run(quick: bool = False) -> dict[str, dict[str, float]]:
    """The figures per arm, iiwa14 and zhou2015."""
    rng = np.random.default_rng(0)
    reps = 5 if quick else 11
    return {arm.name: time_arm(arm, rng, reps) for arm in (presets.iiwa14(), presets.zhou2015())}


ROWS = [
    ("batched `ik`, one GC, one psi per pose, 1e5 poses [solutions/s]", "ik_solutions", ">= 5e6 (2 thr.)"),
    ("batched `ik_all`, one psi per pose, 1e5 poses [solutions/s]", "ik_all_solutions", ""),
    ("`feasible_arm_angles_batch`, 2e4 poses x 8 GCs [poses/s]", "feasible_poses", ">= 1e6 (2 thr.)"),
    ("`limit_avoiding_arm_angle_batch`, 2e4 poses [poses/s]", "avoiding_poses", ""),
    ("capability `block_values`, 50 x 100 pairs [pairs/s]", "capability_pairs", ""),
]
COSTS = [
    ("`ik` call, per pose", "ik_call_ns"),
    ("native `ik_packed` alone, per entry (a plane each)", "ik_native_ns"),
    ("native `ik_packed`, one pose's plane for all entries, per entry", "ik_native_one_plane_ns"),
    ("`feasible_arm_angles_batch` call, per pose", "feasible_call_ns"),
    ("native `feasible_sets` alone, per pose", "feasible_native_ns"),
    ("`arm_plane` alone (with split coefficients, singular points), per pose", "plane_ns"),
    ("`feasible_from_plane` (the sweep and intervals alone), per pose", "sweep_ns"),
]


def _table(res: dict[str, dict[str, float]]) -> str:
    arms = list(res)
    cols = [f"{a} {t} thr." for a in arms for t in COUNTS]
    md = "| rate, best of the runs (median) | " + " | ".join(cols) + " | goal |\n"
    md += "|---" * (len(cols) + 2) + "|\n"
    for label, key, goal in ROWS:
        cells = [f"{res[a][f'{key}_per_s_{t}']:.3g} ({res[a][f'{key}_per_s_median_{t}']:.3g})"
                 for a in arms for t in COUNTS]
        md += f"| {label} | " + " | ".join(cells) + f" | {goal} |\n"
    md += "\n| CPU time of all threads per entry [ns] | " + " | ".join(cols) + " |\n"
    md += "|---" * (len(cols) + 1) + "|\n"
    for label, key, _ in ROWS:
        md += f"| {label.split(',')[0]} | " + " | ".join(f"{res[a][f'{key}_cpu_ns_{t}']:.0f}"
                                                         for a in arms for t in COUNTS) + " |\n"
    md += "\n| cores used: CPU time / wall time (medians) | " + " | ".join(cols) + " |\n"
    md += "|---" * (len(cols) + 1) + "|\n"
    for label, key, _ in ROWS:
        md += f"| {label.split(',')[0]} | " + " | ".join(f"{res[a][f'{key}_cores_{t}']:.2f}"
                                                         for a in arms for t in COUNTS) + " |\n"
    md += "\n| one thread's CPU time [ns] | " + " | ".join(arms) + " |\n" + "|---" * (1 + len(arms)) + "|\n"
    for label, key in COSTS:
        md += f"| {label} | " + " | ".join(f"{res[a][key]:.0f}" for a in arms) + " |\n"
    return md


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out`` (default ``default_out``, else
    ``common.results_dir``)."""
    args = quick_args(__doc__, argv, default_out)
    load = os.getloadavg()[0]
    res = run(quick=args.quick)
    load = max(load, os.getloadavg()[0])
    md = (f"1-minute load average up to {load:.1f} during the run (on {os.cpu_count()} cores): with "
          "other work on the machine the wall time of 2 threads does not halve; the CPU time per "
          "entry shows what the split itself costs.\n\n") + _table(res)
    write("threads", {"results": res, "targets": TARGETS, "load_average": load}, md, args.out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
