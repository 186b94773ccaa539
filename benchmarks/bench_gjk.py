"""Benchmark: the native convex-hull distance (cpp/gjk.hpp, ``_core.hull_distance``) against
coal's distance on the iiwa URDF's mesh pairs (pybullet_data's kuka_iiwa/model.urdf: 8 convex
hulls of 189..576 vertices, the scene's 21 checked pairs) at the bodies' poses of random joint
configurations. Writes benchmarks/results/gjk.md.

Per query, medians over --runs runs (CPU time of this process; the machine is shared):

* ours, batch: ``hull_distance_batch`` over all configurations of one pair (one thread), scanning
  every vertex, and with hill climbing over the hulls' edges; eps 1e-9 m;
* ours, from Python: one ``hull_distance`` call per query;
* coal from Python: ``coal.distance`` per query (transforms built beforehand), its default
  request (GJK tolerance 1e-6, relative) and a tight one (1e-12);
* coal's own C++ time: ``coal.ComputeDistance`` with ``enable_timings`` reports each call's
  time inside coal (CPU microseconds, coarse), median over the queries.

Run: PYTHONPATH=src python benchmarks/bench_gjk.py [--runs N] [--configs N]
"""

import os
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parent / "results"
EPS = 1e-9


def _cases(n_configs):
    """Per scene pair: the two Convex shapes and their world poses (n, 4, 4) at random joints."""
    import pybullet_data

    from armangle.collision.model import scene_arrays, world_frames
    from armangle.collision.urdf import urdf_scene

    scene = urdf_scene(os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf"))
    arr = scene_arrays(scene)
    rng = np.random.default_rng(4)
    q = rng.uniform(scene.arm.lower, scene.arm.upper, size=(n_configs, 7))
    frames = world_frames(scene, q)
    cases = []
    for i, j in scene.pairs:
        a, b = scene.bodies[i].shape, scene.bodies[j].shape
        Ta = np.ascontiguousarray(frames[:, arr.frame[i]] @ a.pose)
        Tb = np.ascontiguousarray(frames[:, arr.frame[j]] @ b.pose)
        cases.append((a, b, Ta, Tb))
    return cases


def _median(fun, runs):
    times = []
    for _ in range(runs):
        t = time.process_time()
        fun()
        times.append(time.process_time() - t)
    return float(np.median(times))


def _ours_batch(cases, climb):
    from armangle import _core

    out = []
    for a, b, Ta, Tb in cases:
        adj = (*a.adjacency, *b.adjacency) if climb else ()
        out.append(_core.hull_distance_batch(a.vertices, Ta, 0.0, b.vertices, Tb, 0.0, EPS, 1, *adj))
    return out


def _ours_single(cases):
    from armangle import _core

    for a, b, Ta, Tb in cases:
        va, vb = a.vertices, b.vertices
        for k in range(len(Ta)):
            _core.hull_distance(va, Ta[k], 0.0, vb, Tb[k], 0.0, EPS)


def _coal_transforms(cases):
    import coal

    return [([coal.Transform3s(T[:3, :3].copy(), T[:3, 3].copy()) for T in Ta],
             [coal.Transform3s(T[:3, :3].copy(), T[:3, 3].copy()) for T in Tb]) for _, _, Ta, Tb in cases]


def _coal_python(cases, tfs, tolerance):
    import coal

    req = coal.DistanceRequest()
    req.gjk_tolerance = tolerance
    res = coal.DistanceResult()
    out = []
    for (a, b, _, _), (fa, fb) in zip(cases, tfs, strict=True):
        ga, gb = a.geometry, b.geometry
        out.append(np.array([coal.distance(ga, x, gb, y, req, res) for x, y in zip(fa, fb, strict=True)]))
    return out


def _coal_internal(cases, tfs):
    """coal's own timing of each call (microseconds of CPU time, as coal measures it)."""
    import coal

    req = coal.DistanceRequest()
    req.enable_timings = True
    res = coal.DistanceResult()
    times = []
    for (a, b, _, _), (fa, fb) in zip(cases, tfs, strict=True):
        f = coal.ComputeDistance(a.geometry, b.geometry)
        for x, y in zip(fa, fb, strict=True):
            f(x, y, req, res)
            times.append(res.timings.user)
    return float(np.median(times)) * 1e-6, float(np.mean(times)) * 1e-6


def _agreement(scan, climb, tight):
    """Our bounds around coal's tight distances on the separated queries, and the widths."""
    lo, up = np.concatenate([s[:, 0] for s in scan]), np.concatenate([s[:, 1] for s in scan])
    lo_c, up_c = np.concatenate([s[:, 0] for s in climb]), np.concatenate([s[:, 1] for s in climb])
    d = np.concatenate(tight)
    sep = d > 1e-6
    return {
        "near": int((~sep).sum()),
        "lower_over": float(max((lo - d)[sep].max(), (lo_c - d)[sep].max())),
        "upper_under": float(max((d - up)[sep].max(), (d - up_c)[sep].max())),
        "width": float(max((up - lo).max(), (up_c - lo_c).max())),
        "scan_vs_climb": float(max(np.abs(lo - lo_c).max(), np.abs(up - up_c).max())),
    }


def main(argv):
    """Time each method, check the agreement, write the table."""
    runs = int(argv[argv.index("--runs") + 1]) if "--runs" in argv else 5
    n_configs = int(argv[argv.index("--configs") + 1]) if "--configs" in argv else 200
    cases = _cases(n_configs)
    n = sum(len(c[2]) for c in cases)
    tfs = _coal_transforms(cases)
    agree = _agreement(_ours_batch(cases, climb=False), _ours_batch(cases, climb=True),
                       _coal_python(cases, tfs, 1e-12))
    rows = [
        ("ours, batch, scan (C++ loop, 1 thread)", lambda: _ours_batch(cases, False)),
        ("ours, batch, hill climbing (C++ loop, 1 thread)", lambda: _ours_batch(cases, True)),
        ("ours, one `hull_distance` call per query from Python (scan)", lambda: _ours_single(cases)),
        ("coal.distance from Python, default request (GJK tol 1e-6)", lambda: _coal_python(cases, tfs, 1e-6)),
        ("coal.distance from Python, GJK tol 1e-12", lambda: _coal_python(cases, tfs, 1e-12)),
    ]
    timed = [(label, _median(fun, runs) / n) for label, fun in rows]
    internal_median, internal_mean = _coal_internal(cases, tfs)
    lines = [
        "# Native convex-hull distance (GJK) vs coal",
        "",
        "The iiwa URDF's 21 checked mesh pairs (pybullet_data kuka_iiwa, hulls of 189..576 vertices)",
        f"at {n_configs} random joint configurations: {n} queries, {agree['near']} of them in contact",
        f"or within 1e-6 m. Time per query, median of {runs} runs of all queries (CPU time of one",
        "process on a shared 2-core machine); ours with eps = 1e-9 m (upper - lower), coal's",
        "distance is a single value.",
        "",
        "| method | per query |",
        "|---|---|",
    ]
    lines += [f"| {label} | {t * 1e6:.2f} us |" for label, t in timed]
    lines += [f"| coal's own timing inside `ComputeDistance` (enable_timings; coarse CPU clock) | "
              f"median {internal_median * 1e6:.2f} us, mean {internal_mean * 1e6:.2f} us |"]
    lines += [
        "",
        "Agreement on the separated queries (coal's distance > 1e-6 m, GJK tolerance 1e-12): "
        f"max(lower - coal) = {agree['lower_over']:.2e} m, max(coal - upper) = {agree['upper_under']:.2e} m; "
        f"max(upper - lower) = {agree['width']:.2e} m over all queries; scan and hill climbing "
        f"differ by at most {agree['scan_vs_climb']:.1e} m.",
        "",
        "Reproduce: `PYTHONPATH=src python benchmarks/bench_gjk.py --runs 5 --configs 200`.",
        "",
    ]
    OUT.mkdir(exist_ok=True)
    (OUT / "gjk.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
