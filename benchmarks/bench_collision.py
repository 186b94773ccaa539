"""Benchmark: certified collision-free arm angles of all 8 GCs of one iiwa14 pose with capsule
links (armangle.collision), beside dense sampling of the feasible sets at the same tolerance
(1e-4 rad) with coal's collision queries. Writes benchmarks/results/collision.md and a figure
of the pose's elbow circle (benchmarks/results/collision_circle.png).

Run: PYTHONPATH=src python benchmarks/bench_collision.py [--runs N] [--skip-dense]
Times are CPU times of this process (the machine is shared), medians of --runs runs.
"""

import os
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

import armangle  # noqa: E402
from armangle import presets  # noqa: E402
from armangle.arm.configurations import GCS  # noqa: E402
from armangle.arm.kinematics import dh_frames  # noqa: E402
from armangle.collision.free import collision_free_arm_angles_all  # noqa: E402
from armangle.collision.scene import obstacle_box, scene_for  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.collision_oracle import dense_free  # noqa: E402

OUT = Path(__file__).resolve().parent / "results"
TOL = 1e-4


def _case():
    arm = presets.iiwa14()
    q = np.radians([10, 50, 0, -80, 0, 40, 0])
    pose = armangle.fk(arm, q)
    elbow = dh_frames(arm, q)[3][:3, 3]
    wall = np.eye(4)
    wall[:3, 3] = elbow + np.array([0.0, 0.25, 0.0])
    plain = scene_for(arm)
    return arm, pose, plain, plain.add(obstacle_box("wall", [0.6, 0.02, 0.6], wall))


def _median_cpu(fun, runs):
    times = []
    for _ in range(runs):
        t = time.process_time()
        fun()
        times.append(time.process_time() - t)
    return float(np.median(times)), float(np.min(times))


def _dense_all(arm, pose, scene, feasible):
    grid = np.arange(-np.pi, np.pi, TOL)
    t = time.process_time()
    n = 0
    for gc in GCS:
        psi = grid[feasible[gc].contains(grid, tol=0.0)]
        n += len(psi)
        if len(psi):
            dense_free(scene, pose, gc, psi)
    return time.process_time() - t, n


def _figure(arm, pose, scene, sets, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(12, 6.4), subplot_kw={"projection": "polar"})
    for ax, gc in zip(axes.ravel(), GCS, strict=True):
        s = sets[gc]
        full = np.linspace(-np.pi, np.pi, 721)
        ax.plot(full, np.ones_like(full), color="0.85", lw=6, solid_capstyle="butt")
        for lo, hi in s.feasible:
            t = np.linspace(lo, hi, max(int((hi - lo) / 0.005), 2))
            ax.plot(t, np.ones_like(t), color="tab:red", lw=6, solid_capstyle="butt")
        for lo, hi in s:
            t = np.linspace(lo, hi, max(int((hi - lo) / 0.005), 2))
            ax.plot(t, np.ones_like(t), color="tab:green", lw=6, solid_capstyle="butt")
        ax.set_ylim(0, 1.2)
        ax.set_yticks([])
        ax.set_title(f"GC {armangle.gc_label(gc)}: {s.evaluations} evaluations", fontsize=9)
    fig.suptitle("iiwa14, one pose, a wall by the elbow: arm angles free (green), in limits but in collision "
                 "(red), outside the joint limits (grey)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv):
    """Time both, write the table and the figure."""
    runs = int(argv[argv.index("--runs") + 1]) if "--runs" in argv else 30
    arm, pose, plain, walled = _case()
    rows = []
    for label, scene in (("capsule links (self-collision)", plain), ("capsule links and a wall", walled)):
        sets = collision_free_arm_angles_all(arm, pose, scene)  # warm the caches
        med, best = _median_cpu(lambda s=scene: collision_free_arm_angles_all(arm, pose, s, tol=TOL), runs)
        rows.append((label, len(scene.pairs), sets.evaluations, sets.queries, med, best, sets))
    dense = None
    if "--skip-dense" not in argv:
        dense = _dense_all(arm, pose, walled, armangle.feasible_arm_angles_all(arm, pose))
    lines = [
        "# Collision-free arm angles: certified covering vs dense sampling",
        "",
        "All 8 GCs of one iiwa14 pose (q = (10, 50, 0, -80, 0, 40, 0) deg) with the preset's capsule",
        f"model, tolerance {TOL} rad; CPU time of one process, median (best) of {runs} runs, on a shared",
        "2-core machine. The certified covering is numpy (no native port yet).",
        "",
        "| scene | pairs | arm angles evaluated | pair queries | median | best |",
        "|---|---|---|---|---|---|",
    ]
    for label, pairs, ev, qu, med, best, _ in rows:
        lines.append(f"| {label} | {pairs} | {ev} | {qu} | {med * 1e3:.2f} ms | {best * 1e3:.2f} ms |")
    if dense is not None:
        t, n = dense
        ratio = t / rows[1][4]
        lines += ["", f"Dense sampling of the same 8 feasible sets (with the wall) every {TOL} rad",
                  "with coal's collision queries (tests/collision_oracle.py, one Python call per pair",
                  f"and sample): {n} samples, {t:.1f} s CPU, one run: {ratio:.0f} x the certified",
                  "covering's median."]
    lines += ["", "Goal of the issue: <= 200 us for all 8 GCs with capsule links; not met by the numpy",
              "covering (see the table); a native port of the covering loop is the next step.",
              "", "![elbow circle](collision_circle.png)", ""]
    OUT.mkdir(exist_ok=True)
    (OUT / "collision.md").write_text("\n".join(lines))
    _figure(arm, pose, walled, rows[1][6], OUT / "collision_circle.png")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
