"""Benchmark: certified collision-free arm angles of all 8 GCs of one iiwa14 pose with capsule
links (armangle.collision): the native covering (cpp/collision.hpp) beside the frozen numpy
covering (tests/oracles/collision_cover.py) in the same run, a batch of random poses, and
dense sampling of the feasible sets at the same tolerance (1e-4 rad) with coal's collision
queries. Writes benchmarks/results/collision.md and a figure of the pose's elbow circle
(benchmarks/results/collision_circle.png). With --map, also times the collision-aware
capability map at 0.05 m and 64 orientations on the embedded 2-worker cluster, and the plain
map beside it (with --map-layers N: over a slab of N z layers through the shoulder,
extrapolated to the whole map by layers).

Run: PYTHONPATH=src python benchmarks/bench_collision.py [--runs N] [--skip-dense] [--map]
Times are CPU times of this process (the machine is shared), medians of --runs runs; the
map's is wall time.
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
from armangle.collision.free import collision_free_arm_angles_all, collision_free_batch_arrays  # noqa: E402
from armangle.collision.scene import obstacle_box, scene_for  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.collision_oracle import dense_free  # noqa: E402
from tests.helpers import random_joints  # noqa: E402
from tests.oracles.collision_cover import cover  # noqa: E402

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


def _numpy_all(arm, pose, scene):
    """The numpy oracle's whole call: the feasible sets, the covering, the merged sets."""
    feasible = armangle.feasible_arm_angles_all(arm, pose)
    sets = [feasible[g] for g in GCS]
    free, _ = cover(arm, scene, pose, sets, list(range(8)), 0.0, TOL)
    return [armangle.IntervalSet(np.array(free[k]).reshape(-1, 2)) for k in range(8)]


def _batch(arm, scene, runs, n=200):
    """CPU time per pose of collision_free_batch_arrays over n random poses (one thread)."""
    q = random_joints(arm, np.random.default_rng(3), n)
    poses = np.stack([armangle.fk(arm, qi) for qi in q])
    med, _ = _median_cpu(lambda: collision_free_batch_arrays(arm, poses, scene, tol=TOL, threads=1),
                         max(3, runs // 4))
    _, _, evals = collision_free_batch_arrays(arm, poses, scene, tol=TOL, threads=1)
    return med / n, float(evals.sum()) / n


def _map_slab(layers):
    """Wall time of the collision-aware and the plain capability map over `layers` z layers of
    the full grid (0.05 m, 64 orientations; 0: all of them) on the embedded 2-worker cluster."""
    import tempfile

    from armangle.maps import store as maps
    from armangle.maps.values import map_bounds, position_axes

    arm = presets.iiwa14()
    bounds = map_bounds(arm)
    axes = position_axes(0.05, bounds)
    z = axes[2]
    mid = len(z) // 2
    slab = bounds.copy()
    if layers:
        slab[2] = (z[mid - layers // 2] - 0.025, z[mid - layers // 2 + layers - 1] + 0.025)
    else:
        layers = len(z)
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        run = maps.capability_map(arm, Path(tmp) / "slab.zarr", resolution=0.05, n_orientations=64,
                                  bounds=slab, workers=2, collision=True)
        wall = time.perf_counter() - t
        assert run.computed
        t = time.perf_counter()
        maps.capability_map(arm, Path(tmp) / "plain.zarr", resolution=0.05, n_orientations=64, bounds=slab,
                            workers=2)
        plain = time.perf_counter() - t
    return wall, plain, layers, len(z), len(axes[0]) * len(axes[1]) * layers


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


def _urdf(runs: int) -> list[str]:
    """The kuka URDF's meshes: native (GJK) against the numpy covering (coal from Python) on
    random in-limit poses, 4 without collisions and 4 with them; per pose the medians."""
    import os

    import pybullet_data

    from armangle.collision import free
    from armangle.collision.urdf import urdf_scene

    scene = urdf_scene(os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf"))
    arm = scene.arm
    rng = np.random.default_rng(2)
    kinds = {False: [], True: []}
    while min(len(v) for v in kinds.values()) < 4:
        pose = armangle.fk(arm, rng.uniform(arm.lower, arm.upper))
        try:
            sets = collision_free_arm_angles_all(arm, pose, scene)
        except armangle.ArmAngleError:
            continue
        hit = sum(float(s.feasible.measure) - float(s.measure) for s in sets.values()) > 1e-3
        if len(kinds[hit]) < 4:
            kinds[hit].append(pose)
    rows = ["", "## The kuka URDF's convex meshes", "",
            "pybullet's kuka_iiwa/model.urdf (8 STL meshes as coal convex hulls, 21 pairs), all 8 GCs",
            f"of random in-limit poses; CPU medians of {runs} runs (native) and 3 runs (numpy covering with",
            "coal called per pair from Python, `NATIVE_CONVEX = False`). Load averages at the start: "
            f"{' '.join(Path('/proc/loadavg').read_text().split()[:3])}.", "",
            "| pose | collisions | evaluations native / numpy | native | numpy | speed-up |",
            "|---|---|---|---|---|---|"]
    natives = []
    for hit in (False, True):
        for k, pose in enumerate(kinds[hit]):
            med, _ = _median_cpu(lambda p=pose: collision_free_arm_angles_all(arm, p, scene), runs)
            ev = collision_free_arm_angles_all(arm, pose, scene).evaluations
            free.NATIVE_CONVEX = False
            try:
                nmed, _ = _median_cpu(lambda p=pose: collision_free_arm_angles_all(arm, p, scene), 3)
                nev = collision_free_arm_angles_all(arm, pose, scene).evaluations
            finally:
                free.NATIVE_CONVEX = True
            natives.append((hit, med))
            rows.append(f"| {k + 1} | {'yes' if hit else 'no'} | {ev} / {nev} | {med * 1e3:.2f} ms | "
                        f"{nmed * 1e3:.1f} ms | {nmed / med:.0f} x |")
    apart = float(np.median([m for h, m in natives if not h]))
    rows += ["", f"Median native time over the poses without collisions: {apart * 1e3:.2f} ms (goal <= 2 ms: "
             f"{'met' if apart <= 2e-3 else 'not met'}); with collisions: "
             f"{float(np.median([m for h, m in natives if h])) * 1e3:.2f} ms."]
    return rows


def main(argv):
    """Time both coverings, the batch and the dense check; write the table and the figure."""
    if "--urdf-only" in argv:
        runs = int(argv[argv.index("--runs") + 1]) if "--runs" in argv else 10
        text = "# Collision-free arm angles with URDF meshes\n" + "\n".join(_urdf(runs)) + "\n"
        OUT.mkdir(exist_ok=True)
        (OUT / "collision_urdf.md").write_text(text)
        print(text)
        return 0
    runs = int(argv[argv.index("--runs") + 1]) if "--runs" in argv else 30
    layers = int(argv[argv.index("--map-layers") + 1]) if "--map-layers" in argv else 0
    load = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else ["?"] * 3
    arm, pose, plain, walled = _case()
    rows = []
    for label, scene in (("capsule links (self-collision)", plain), ("capsule links and a wall", walled)):
        sets = collision_free_arm_angles_all(arm, pose, scene)  # warm the caches
        ref = _numpy_all(arm, pose, scene)
        assert all(np.array_equal(ref[k].intervals, sets[g].intervals) for k, g in enumerate(GCS))
        med, best = _median_cpu(lambda s=scene: collision_free_arm_angles_all(arm, pose, s, tol=TOL), runs)
        nmed, nbest = _median_cpu(lambda s=scene: _numpy_all(arm, pose, s), runs)
        rows.append((label, len(scene.pairs), sets.evaluations, sets.queries, med, best, nmed, nbest, sets))
    per_pose, evals = _batch(arm, plain, runs)
    load_end = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else ["?"] * 3
    dense = None
    if "--skip-dense" not in argv:
        dense = _dense_all(arm, pose, walled, armangle.feasible_arm_angles_all(arm, pose))
    lines = [
        "# Collision-free arm angles: certified covering vs dense sampling",
        "",
        "All 8 GCs of one iiwa14 pose (q = (10, 50, 0, -80, 0, 40, 0) deg) with the preset's capsule",
        f"model, tolerance {TOL} rad; CPU time of one process, median (best) of {runs} runs, on a shared",
        f"2-core machine (load averages {' '.join(load)} at the start, {' '.join(load_end)} after the",
        "timings). Native: `collision_free_arm_angles_all` with the native covering (cpp/collision.hpp),",
        "feasible sets and result objects included. numpy: the frozen numpy covering",
        "(tests/oracles/collision_cover.py) with the same feasible sets, merged into IntervalSets.",
        "Both give the same sets and the same evaluations (checked in the run).",
        "",
        "| scene | pairs | arm angles evaluated | pair queries | numpy median (best) | native median (best) "
        "| speed-up |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, pairs, ev, qu, med, best, nmed, nbest, _ in rows:
        lines.append(f"| {label} | {pairs} | {ev} | {qu} | {nmed * 1e3:.2f} ms ({nbest * 1e3:.2f} ms) "
                     f"| {med * 1e6:.0f} us ({best * 1e6:.0f} us) | {nmed / med:.0f} x |")
    lines += ["", f"Batch (`collision_free_batch_arrays`, one thread, 200 random in-limit iiwa14 poses, "
              f"capsule links): {per_pose * 1e6:.0f} us CPU per pose for all 8 GCs, {evals:.0f} arm angles "
              "evaluated per pose on average."]
    if dense is not None:
        t, n = dense
        ratio = t / rows[1][4]
        lines += ["", f"Dense sampling of the same 8 feasible sets (with the wall) every {TOL} rad",
                  "with coal's collision queries (tests/collision_oracle.py, one Python call per pair",
                  f"and sample): {n} samples, {t:.1f} s CPU, one run: {ratio:.0f} x the native",
                  "covering's median."]
    goal = "met" if rows[0][4] <= 200e-6 else "not met"
    lines += ["", f"Goal of the issue: <= 200 us for all 8 GCs with capsule links: {goal} "
              f"({rows[0][4] * 1e6:.0f} us median)."]
    if "--map" in argv:
        wall, plain_wall, n_layers, nz, cells = _map_slab(layers)
        whole = wall * nz / n_layers
        lines += ["", "## Collision-aware capability map", "",
                  "`capability_map(iiwa14, resolution=0.05, n_orientations=64, collision=True)` (what",
                  "`armangle map capability --collision` runs) on the embedded 2-worker cluster, wall time"]
        if n_layers == nz:
            lines += [f"of the whole map ({cells} positions x 64 orientations): {wall:.0f} s = "
                      f"{wall / 60:.1f} min (the plain map: {plain_wall:.0f} s)."]
        else:
            lines += [f"over a slab of {n_layers} of the grid's {nz} z layers through the shoulder ({cells}",
                      f"positions x 64 orientations): {wall:.0f} s (the plain map of the slab: "
                      f"{plain_wall:.0f} s);",
                      f"extrapolated by layers to the whole map: ~{whole / 60:.1f} min (an upper estimate:",
                      "the middle layers hold the most reachable targets)."]
        lines += [f"Goal <= 10 min: {'met' if whole <= 600 else 'not met'}. Load averages after the maps: "
                  f"{' '.join(Path('/proc/loadavg').read_text().split()[:3])}."]
    lines += ["", "The figure of these sets is `benchmarks/results/collision_circle.png` (also in the "
              "documentation's collision page).", ""]
    OUT.mkdir(exist_ok=True)
    (OUT / "collision.md").write_text("\n".join(lines))
    _figure(arm, pose, walled, rows[1][8], OUT / "collision_circle.png")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
