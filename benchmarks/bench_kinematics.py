"""Speed of the kinematic core: batched FK, batched IK, and the exact feasible
arm-angle sets for one pose and for a batch, on the zhou2015 and iiwa14 arms.

Each figure is the median of several timed runs after warm-up; results go to
benchmarks/results/kinematics.{json,md}. Run: ``python benchmarks/bench_kinematics.py``.
"""

from __future__ import annotations

import sys

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import timeit, write  # noqa: E402

from armangle import models  # noqa: E402
from armangle.feasible import feasible_arm_angles, feasible_batch  # noqa: E402
from armangle.kinematics import fk, ik_all  # noqa: E402

TARGETS = {
    "feasible_one_pose_us": 100.0,
    "ik_solutions_per_s": 1e6,
    "fk_poses_per_s": 1e6,
    "feasible_batch_poses_per_s": 1e5,
}


def run(quick: bool = False) -> dict:
    out = {}
    rng = np.random.default_rng(0)
    reps = 5 if quick else 15
    for arm in (models.zhou2015(), models.iiwa14()):
        q = rng.uniform(arm.lower, arm.upper, size=(100_000, 7))
        poses = fk(arm, q)
        one = poses[0]
        r: dict = {}
        t = timeit(lambda: feasible_batch(arm, one), repeats=reps, inner=200)
        r["feasible_one_pose_arrays_us"] = t["median"] * 1e6
        t = timeit(lambda: feasible_arm_angles(arm, one), repeats=reps, inner=100)
        r["feasible_one_pose_objects_us"] = t["median"] * 1e6
        n_ik = 10_000
        psi = rng.uniform(-np.pi, np.pi, size=(n_ik, 16))
        t = timeit(lambda: ik_all(arm, poses[:n_ik, None], psi), repeats=reps)
        r["ik_solutions_per_s"] = n_ik * 16 * 8 / t["median"]
        t = timeit(lambda: fk(arm, q), repeats=reps)
        r["fk_poses_per_s"] = len(q) / t["median"]
        n_f = 10_000
        t = timeit(lambda: feasible_batch(arm, poses[:n_f]), repeats=reps)
        r["feasible_batch_poses_per_s"] = n_f / t["median"]
        out[arm.name] = r
    return out


def main() -> None:
    res = run(quick="--quick" in sys.argv)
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
    write("kinematics", {"results": res, "targets": TARGETS}, md)
    print(md)


if __name__ == "__main__":
    main()
