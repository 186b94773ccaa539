"""Speed of the kinematic core: batched FK, batched IK, and the exact feasible
arm-angle sets for one pose and for a batch, on the zhou2015 and iiwa14 arms.

Each figure is the median of several timed runs after warm-up; results go to
<out>/kinematics.{json,md} (default ``common.results_dir``). Run
``python -m armangle.bench.kinematics [--quick] [--out DIR]`` or, in a checkout,
``python benchmarks/bench_kinematics.py``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from armangle import SRSArm, feasible_arm_angles_all, feasible_arm_angles_batch, fk, ik_all, presets
from armangle.bench.common import quick_args, timeit, write

TARGETS = {
    "feasible_one_pose_us": 100.0,
    "ik_solutions_per_s": 1e6,
    "fk_poses_per_s": 1e6,
    "feasible_batch_poses_per_s": 1e5,
}


def time_arm(arm: SRSArm, rng: np.random.Generator, reps: int) -> dict[str, float]:
    """The timings of one arm (names as in :data:`TARGETS`)."""
    q = rng.uniform(arm.lower, arm.upper, size=(100_000, 7))
    poses = fk(arm, q)
    one = poses[0]
    r: dict[str, float] = {}
    t = timeit(lambda: feasible_arm_angles_batch(arm, one), repeats=reps, inner=200)
    r["feasible_one_pose_arrays_us"] = t["median"] * 1e6
    t = timeit(lambda: feasible_arm_angles_all(arm, one), repeats=reps, inner=100)
    r["feasible_one_pose_objects_us"] = t["median"] * 1e6
    n_ik = 10_000
    psi = rng.uniform(-np.pi, np.pi, size=(n_ik, 16))
    t = timeit(lambda: ik_all(arm, poses[:n_ik, None], psi), repeats=reps)
    r["ik_solutions_per_s"] = n_ik * 16 * 8 / t["median"]
    t = timeit(lambda: fk(arm, q), repeats=reps)
    r["fk_poses_per_s"] = len(q) / t["median"]
    n_f = 10_000
    t = timeit(lambda: feasible_arm_angles_batch(arm, poses[:n_f]), repeats=reps)
    r["feasible_batch_poses_per_s"] = n_f / t["median"]
    return r


def run(quick: bool = False) -> dict[str, dict[str, float]]:
    """The timings per arm, zhou2015 and iiwa14."""
    rng = np.random.default_rng(0)
    reps = 5 if quick else 15
    return {arm.name: time_arm(arm, rng, reps) for arm in (presets.zhou2015(), presets.iiwa14())}


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out`` (default ``default_out``, else
    ``common.results_dir``)."""
    args = quick_args(__doc__, argv, default_out)
    res = run(quick=args.quick)
    rows = [
        ("feasible set, one pose, 8 GCs (arrays) [us]", "feasible_one_pose_arrays_us", "< 100"),
        (
            "feasible set, one pose, 8 GCs (FeasibleArmAngles objects) [us]",
            "feasible_one_pose_objects_us",
            "< 100",
        ),
        ("batched IK [solutions/s]", "ik_solutions_per_s", ">= 1e6"),
        ("batched FK [poses/s]", "fk_poses_per_s", ">= 1e6"),
        ("feasible sets, 1e4 poses x 8 GCs [poses/s]", "feasible_batch_poses_per_s", ">= 1e5"),
    ]
    md = "| quantity (median) | zhou2015 | iiwa14 | target |\n|---|---|---|---|\n"
    for label, key, target in rows:
        md += f"| {label} | {res['zhou2015'][key]:.4g} | {res['iiwa14'][key]:.4g} | {target} |\n"
    write("kinematics", {"results": res, "targets": TARGETS}, md, args.out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
