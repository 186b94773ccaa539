"""Path following on the iiwa14: armangle's online walk (:func:`armangle.track`, greedy and
with a lookahead) and its global planner (:func:`armangle.plan_path`) beside ssik's streaming
``Tracker`` and a loop of ssik's seeded solve, on the same seeded straight-line paths.

Paths: ``--paths`` Cartesian straight lines (geodesic in rotation) of ``--poses`` poses each,
from the FK of joints uniform in 80% of the ranges to the FK of those joints moved by a
normal 0.6 rad per joint (clipped to 80% of the ranges); the walk starts at the first joints;
the bound is ``--step`` degrees per joint per pose. Every method's joint path is checked in
armangle's FK (1e-9 m, 1e-9 rad), within the limits and every step within the bound, joint
by joint; a path counts as completed only if all of it passes. ssik's tracker has no step
bound of its own (its ``jump_threshold`` is set to the bound: it refuses a candidate farther
than that in its largest-joint metric); the seeded loop stops where the nearest solution it
returns breaks the bound. Time per step is the median over the paths of each path's time
divided by the poses it reached (the median of ``--repeats`` runs per path). ssik (the
``peers`` extra) is optional: without it only armangle's rows are measured.
Writes <out>/paths.{json,md}.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

import armangle
from armangle import presets
from armangle.bench.common import pose_errors, write
from armangle.paths.tracking import interpolate_poses

SEED = 11
N_PATHS = 20
N_POSES = 100
STEP_DEG = 6.0
TOL = 1e-9
SSIK_FLIP = np.array([1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0])
Walk = Callable[[np.ndarray, np.ndarray], np.ndarray]


def make_paths(arm: armangle.SRSArm, rng: np.random.Generator, n_paths: int,
               n_poses: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(start joints, poses (n_poses, 4, 4)) per path (module docstring)."""
    lo, hi = 0.8 * arm.lower, 0.8 * arm.upper
    out = []
    for _ in range(n_paths):
        qa = rng.uniform(lo, hi)
        qb = np.clip(qa + rng.normal(0.0, 0.6, 7), lo, hi)
        out.append((qa, interpolate_poses(armangle.fk(arm, qa), armangle.fk(arm, qb), n_poses)))
    return out


def passing(arm: armangle.SRSArm, q0: np.ndarray, q: np.ndarray, poses: np.ndarray, step: float) -> int:
    """How many poses from the first the joint path q reaches, within the limits and with
    every step within the bound (the count up to the first failure)."""
    if not len(q):
        return 0
    dp, ang = pose_errors(arm, q, poses[: len(q)])
    steps = np.abs(np.diff(np.vstack([q0, q]), axis=0)).max(axis=1)
    good = (dp < TOL) & (ang < TOL) & arm.within_limits(q, 1e-10) & (steps <= step)
    return int(len(good) if good.all() else np.argmin(good))


def armangle_walks(arm: armangle.SRSArm, step: float) -> dict[str, Walk]:
    """armangle's methods as (q0, poses) -> joint path."""
    return {
        "armangle track (greedy nearest)": lambda q0, p: armangle.track(arm, p, q0, max_step=step).q,
        "armangle track, lookahead 10":
            lambda q0, p: armangle.track(arm, p, q0, max_step=step, lookahead=10).q,
        "armangle plan_path (length)": lambda q0, p: armangle.plan_path(arm, p, q0, max_step=step).q,
    }


def ssik_walks(step: float) -> tuple[dict[str, Walk], str]:
    """ssik's tracker and seeded loop as (q0, poses) -> joint path (ImportError without ssik)."""
    import ssik

    model = ssik.Manipulator.from_prebuilt("iiwa14")

    def tracker(q0: np.ndarray, poses: np.ndarray) -> np.ndarray:
        tr = model.tracker(q0 * SSIK_FLIP, jump_threshold=step)
        out = []
        for pose in poses:
            res = tr.update(pose)
            if res.status.name == "HELD":
                break
            out.append(np.asarray(res.q) * SSIK_FLIP)
        return np.array(out).reshape(-1, 7)

    def seeded(q0: np.ndarray, poses: np.ndarray) -> np.ndarray:
        out, prev = [], q0
        for pose in poses:
            sols = model.solve(pose, q_seed=prev * SSIK_FLIP, max_solutions=1)
            if not sols:
                break
            q = np.asarray(sols[0].q) * SSIK_FLIP
            if np.abs(q - prev).max() > step:
                break
            out.append(q)
            prev = q
        return np.array(out).reshape(-1, 7)

    return {"ssik Tracker": tracker, "ssik seeded-solve loop": seeded}, f"ssik {version('ssik')}"


def run(arm: armangle.SRSArm, paths: list[tuple[np.ndarray, np.ndarray]], walks: dict[str, Walk], step: float,
        repeats: int) -> dict[str, dict[str, Any]]:
    """Per method: median time per step, paths completed, poses reached, path length."""
    out: dict[str, dict[str, Any]] = {}
    for name, fn in walks.items():
        per_step, completed, reached, lengths = [], 0, [], []
        fn(*paths[0])  # warm-up (compilation)
        for q0, poses in paths:
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                q = fn(q0, poses)
                times.append(time.perf_counter() - t0)
            n_ok = passing(arm, q0, q, poses, step)
            reached.append(n_ok)
            completed += n_ok == len(poses)
            per_step.append(statistics.median(times) / max(len(q), 1))
            lengths.append(float(np.linalg.norm(np.diff(np.vstack([q0, q]), axis=0), axis=1).sum())
                           if n_ok == len(poses) else np.nan)
        out[name] = {"time_per_step_s": statistics.median(per_step), "completed": completed,
                     "poses_reached_mean": float(np.mean(reached)), "length": lengths}
    return out


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--paths", type=int, default=N_PATHS)
    parser.add_argument("--poses", type=int, default=N_POSES)
    parser.add_argument("--step", type=float, default=STEP_DEG, help="step bound [deg]")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    args = parser.parse_args(argv)
    arm = presets.iiwa14()
    step = float(np.radians(args.step))
    paths = make_paths(arm, np.random.default_rng(SEED), args.paths, args.poses)
    walks = armangle_walks(arm, step)
    peers = "no peers (ssik not installed: pip install 'armangle[peers]')"
    try:
        extra, peers = ssik_walks(step)
        walks.update(extra)
    except ImportError:
        print(peers)
    results = run(arm, paths, walks, step, args.repeats)
    both = [i for i in range(args.paths) if all(np.isfinite(r["length"][i]) for r in results.values()
                                                  if r["completed"])]
    md = (f"iiwa14, {args.paths} straight-line paths of {args.poses} poses (seed {SEED}), step bound "
          f"{args.step:g} deg per joint; armangle {armangle.__version__}, {peers}. A path counts as "
          "completed when every pose is reached to 1e-9 m and 1e-9 rad in armangle's FK, within the "
          "limits, with every joint's step within the bound.\n\n"
          "| method | time per step (median over paths) | paths completed | poses reached (mean) | "
          f"joint path length, mean over the {len(both)} paths every completing method completed [rad] |\n"
          "|---|---|---|---|---|\n")
    for name, r in results.items():
        mean_len = np.mean([r["length"][i] for i in both]) if r["completed"] and both else np.nan
        t = r["time_per_step_s"]
        md += (f"| {name} | {t * 1e6:.1f} us | {r['completed']} of {args.paths} | "
               f"{r['poses_reached_mean']:.1f} | {mean_len:.4f} |\n")
    write("paths", {"paths": args.paths, "poses": args.poses, "step_deg": args.step, "peers": peers,
                    "results": results}, md, args.out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
