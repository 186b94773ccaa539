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

import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from armangle import SRSArm, _core, feasible_batch, fk, ik, ik_all, presets
from armangle.arm_plane import plane_args, pose_stack
from armangle.feasible import limit_args
from armangle.kinematics import arm_pack
from armangle.limit_avoidance import limit_avoiding_arm_angles
from armangle.map_values import block_values, orientations

from .common import quick_args, timeit, write

#: The project's goals on 2 threads.
TARGETS = {"ik_solutions_per_s_2": 5e6, "feasible_poses_per_s_2": 1e6}
N_IK = 100_000
N_FEASIBLE = 20_000
COUNTS = (1, 2)


def _rate(fn: Callable[[], object], n: int, reps: int) -> float:
    """Entries per second of fn over n entries (median of reps runs)."""
    return n / timeit(fn, repeats=reps)["median"]


def time_arm(arm: SRSArm, rng: np.random.Generator, reps: int) -> dict[str, float]:
    """The figures of one arm: rates per thread count and one thread's cost per entry [ns]."""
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
            "ik_solutions_per_s": (lambda t=t: ik(arm, poses, psi, threads=t), N_IK),
            "ik_all_solutions_per_s": (lambda t=t: ik_all(arm, poses, psi, threads=t), 8 * N_IK),
            "feasible_poses_per_s": (lambda t=t: feasible_batch(arm, sets, threads=t), N_FEASIBLE),
            "avoiding_poses_per_s": (lambda t=t: limit_avoiding_arm_angles(arm, sets, threads=t), N_FEASIBLE),
            "capability_pairs_per_s": (lambda t=t: block_values(arm, positions, rotations, threads=t), pairs),
        }
        for key, (fn, n) in calls.items():
            r[f"{key}_{t}"] = _rate(fn, n, reps)
    # One thread's cost per entry [ns]: the whole call, the native IK alone, the native IK of
    # one pose at N_IK arm angles (its plane made once: the rest is the per-entry solve), and
    # the native feasible sets alone.
    stack, pack, gc = pose_stack(poses), arm_pack(arm), np.array([0], dtype=np.int64)
    idx, one = np.arange(N_IK), np.zeros(N_IK, dtype=np.int64)
    out = (np.empty((N_IK, 1, 7)), np.empty(N_IK, dtype=np.int8), np.empty((N_IK, 1), dtype=bool))
    seed = np.zeros((1, 7))

    def native(i: np.ndarray) -> None:
        _core.ik_packed(stack, i, psi, gc, pack, seed, False, *out, 0, N_IK, 1)

    ns = 1e9 / N_IK
    r["ik_call_ns"] = 1e9 / r["ik_solutions_per_s_1"]
    r["ik_native_ns"] = timeit(lambda: native(idx), repeats=reps)["median"] * ns
    r["ik_native_one_plane_ns"] = timeit(lambda: native(one), repeats=reps)["median"] * ns
    pargs, largs = plane_args(arm), limit_args(arm)
    r["feasible_call_ns"] = 1e9 / r["feasible_poses_per_s_1"]
    r["feasible_native_ns"] = timeit(lambda: _core.feasible_sets(sets, pargs, largs, 1),
                                     repeats=reps)["median"] * 1e9 / N_FEASIBLE
    return r


def run(quick: bool = False) -> dict[str, dict[str, float]]:
    """The figures per arm, iiwa14 and zhou2015."""
    rng = np.random.default_rng(0)
    reps = 5 if quick else 11
    return {arm.name: time_arm(arm, rng, reps) for arm in (presets.iiwa14(), presets.zhou2015())}


ROWS = [
    ("batched `ik`, one GC, one psi per pose, 1e5 poses [solutions/s]", "ik_solutions_per_s",
     ">= 5e6 (2 thr.)"),
    ("batched `ik_all`, one psi per pose, 1e5 poses [solutions/s]", "ik_all_solutions_per_s", ""),
    ("`feasible_batch`, 2e4 poses x 8 GCs [poses/s]", "feasible_poses_per_s", ">= 1e6 (2 thr.)"),
    ("`limit_avoiding_arm_angles`, 2e4 poses [poses/s]", "avoiding_poses_per_s", ""),
    ("capability `block_values`, 50 x 100 pairs [pairs/s]", "capability_pairs_per_s", ""),
]
COSTS = [
    ("`ik` call, one thread, per pose [ns]", "ik_call_ns"),
    ("native `ik_packed` alone, per entry [ns]", "ik_native_ns"),
    ("native `ik_packed`, one pose's plane for all entries, per entry [ns]", "ik_native_one_plane_ns"),
    ("`feasible_batch` call, one thread, per pose [ns]", "feasible_call_ns"),
    ("native `feasible_sets` alone, per pose [ns]", "feasible_native_ns"),
]


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out`` (default ``default_out``, else
    ``common.results_dir``)."""
    args = quick_args(__doc__, argv, default_out)
    res = run(quick=args.quick)
    arms = list(res)
    md = "| quantity (median) | " + " | ".join(f"{a} {t} thr." for a in arms for t in COUNTS) + " | goal |\n"
    md += "|---" * (1 + len(arms) * len(COUNTS) + 1) + "|\n"
    for label, key, goal in ROWS:
        md += f"| {label} | " + " | ".join(f"{res[a][f'{key}_{t}']:.3g}" for a in arms for t in COUNTS)
        md += f" | {goal} |\n"
    md += "\n| one thread's cost (median) | " + " | ".join(arms) + " |\n" + "|---" * (1 + len(arms)) + "|\n"
    for label, key in COSTS:
        md += f"| {label} | " + " | ".join(f"{res[a][key]:.0f}" for a in arms) + " |\n"
    write("threads", {"results": res, "targets": TARGETS}, md, args.out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
