"""The planner's hot path: one-pose calls and batches with one arm angle per pose, on the
iiwa14, one thread for the one-pose calls (the medians of thousands of calls).

Results go to <out>/hot_path.{json,md} (default ``common.results_dir``). Run
``python -m armangle.bench.hot_path [--quick] [--out DIR]`` or, in a checkout,
``python benchmarks/bench_hot_path.py``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import armangle
from armangle import presets
from armangle.bench.common import quick_args, timeit, write

#: The goals of issue 9 [us per call, or solutions per second].
GOALS = {
    "fk_us": 3.0, "ik_us": 5.0, "ik_all_us": 8.0, "feasible_all_us": 10.0, "limit_avoiding_us": 10.0,
    "ik_nearest_us": 20.0, "ik_one_psi_per_pose_per_s": 1e6,
}
#: What the issue measured when it was filed (armangle 0.1.0, same machine) [us, or per s].
AT_FILING = {
    "fk_us": 39.0, "ik_us": 95.0, "ik_all_us": 96.0, "feasible_all_us": 51.0, "feasible_all_arrays_us": 37.0,
    "limit_avoiding_us": 111.0, "ik_one_psi_per_pose_per_s": 3.2e5,
}


def run(quick: bool = False) -> dict[str, Any]:
    """The timings (names as in :data:`GOALS`)."""
    arm = presets.iiwa14()
    rng = np.random.default_rng(0)
    q = rng.uniform(arm.lower, arm.upper, size=(20_000, 7))
    poses = armangle.fk(arm, q)
    seeds = q + rng.normal(0.0, 0.2, q.shape)
    one, q0, seed0 = poses[0], q[0], seeds[0]
    psi = rng.uniform(-np.pi, np.pi, size=len(q))
    reps, inner = (5, 200) if quick else (15, 1000)
    calls: dict[str, Callable[[], object]] = {
        "fk_us": lambda: armangle.fk(arm, q0),
        "ik_us": lambda: armangle.ik(arm, one, 0.4, (1, 1, 1)),
        "ik_all_us": lambda: armangle.ik_all(arm, one, 0.4),
        "feasible_all_arrays_us": lambda: armangle.feasible_arm_angles_batch(arm, one),
        "feasible_one_gc_us": lambda: armangle.feasible_arm_angles(arm, one, (1, 1, 1)),
        "feasible_all_us": lambda: armangle.feasible_arm_angles_all(arm, one),
        "feasible_all_read_us": lambda: [
            s.intervals for s in armangle.feasible_arm_angles_all(arm, one).values()],
        "limit_avoiding_us": lambda: armangle.limit_avoiding_arm_angle(arm, one, (1, 1, -1)),
        "ik_nearest_us": lambda: armangle.ik_nearest(arm, one, seed0),
    }
    res: dict[str, Any] = {}
    for name, fn in calls.items():
        res[name] = timeit(fn, repeats=reps, inner=inner // (5 if "nearest" in name else 1))["median"] * 1e6
    n = len(q) if not quick else 5000
    t = timeit(lambda: armangle.ik(arm, poses[:n], psi[:n]), repeats=reps)
    res["ik_one_psi_per_pose_per_s"] = n / t["median"]
    t = timeit(lambda: armangle.ik_nearest(arm, poses[:2000], seeds[:2000]), repeats=max(reps // 3, 3))
    res["ik_nearest_batch_per_s"] = 2000 / t["median"]
    t = timeit(lambda: armangle.limit_avoiding_arm_angle_batch(arm, poses[:n]), repeats=reps)
    res["limit_avoiding_batch_per_s"] = n / t["median"]
    return res


def _fmt(value: float, unit: str) -> str:
    return f"{value:.3g} /s" if unit == "/s" else f"{value:.1f} us"


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out`` (default ``default_out``, else
    ``common.results_dir``)."""
    args = quick_args(__doc__, argv, default_out)
    res = run(quick=args.quick)
    rows = [
        ("`fk(arm, q)`", "fk_us", "us"),
        ("`ik(arm, T, psi, gc)`", "ik_us", "us"),
        ("`ik_all(arm, T, psi)` (8 solutions)", "ik_all_us", "us"),
        ("`feasible_arm_angles_batch(arm, T)` (8 GCs, arrays)", "feasible_all_arrays_us", "us"),
        ("`feasible_arm_angles(arm, T, gc)` (one GC)", "feasible_one_gc_us", "us"),
        ("`feasible_arm_angles_all(arm, T)` (8 GCs, built when looked up)", "feasible_all_us", "us"),
        ("the same, then every GC's set looked up", "feasible_all_read_us", "us"),
        ("`limit_avoiding_arm_angle(arm, T, gc)`", "limit_avoiding_us", "us"),
        ("`ik_nearest(arm, T, q_seed)`", "ik_nearest_us", "us"),
        ("batched `ik`, one arm angle per pose [solutions/s]", "ik_one_psi_per_pose_per_s", "/s"),
        ("batched `ik_nearest` (2,000 poses, 2 threads) [poses/s]", "ik_nearest_batch_per_s", "/s"),
        ("batched `limit_avoiding_arm_angle_batch` (8 GCs, one thread) [poses/s]",
         "limit_avoiding_batch_per_s", "/s"),
    ]
    md = "| call (iiwa14, median) | at filing (0.1.0) | now | goal |\n|---|---|---|---|\n"
    for label, key, unit in rows:
        before = AT_FILING.get(key)
        goal = GOALS.get(key)
        md += (f"| {label} | {_fmt(before, unit) if before else '-'} | {_fmt(res[key], unit)} | "
               f"{(('>= ' if unit == '/s' else '< ') + _fmt(goal, unit)) if goal else '-'} |\n")
    write("hot_path", {"results": res, "goals": GOALS, "at_filing": AT_FILING}, md, args.out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
