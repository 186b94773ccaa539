"""armangle against the IK solvers that install from PyPI, analytic and iterative, on one arm:
the iiwa14 preset (``presets.iiwa14``), the same poses for all, one run.

The analytic peers use the preset's DH model (ssik's prebuilt iiwa14, EAIK and ik-geo with
joint 3 locked at 16 values: :mod:`armangle.bench.analytic_peers`). The iterative ones
(roboticstoolbox ``ik_LM``, ikpy, CasADi/IPOPT, pybullet: :mod:`armangle.bench.numeric_peers`)
load a URDF generated from the preset's DH parameters and limits
(:mod:`armangle.bench.dh_urdf`). Before anything is timed, the URDF's chain FK and each peer's
own FK are compared with ``armangle.fk`` on random joints (ssik's too); the run stops when one
differs by more than 1e-12 (pybullet computes in float32: 1e-6 for it).

Pose sets (:func:`armangle.bench.analytic_peers.pose_sets`): ``random`` (joints uniform within
the limits) and ``hard`` (30% with joints within 1e-3 rad of a limit, 30% with theta_2 or
theta_6 within 1e-6 of 0, 20% with the elbow within 1e-4 of stretched, the rest uniform).
The iterative solvers, ssik's seeded solve and ``ik_nearest`` start from one seeded random
in-limit joint vector per pose; ikpy and IPOPT, which are slow, see only the first
``--slow-poses`` poses of each set. Every answer is checked in the URDF's chain FK
(:mod:`armangle.bench.peer_rows`). One thread: ``benchmarks/peers.py`` sets the thread
variables before numpy and numba load. Writes <out>/peers.{json,md}.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

import armangle
from armangle import presets
from armangle.arm import urdf
from armangle.bench import analytic_peers as ap
from armangle.bench import numeric_peers as num
from armangle.bench.common import write
from armangle.bench.dh_urdf import BASE, TIP, check_urdf, write_urdf
from armangle.bench.peer_rows import armangle_rows, passing, row_stats, timed_row

SEED = 7
N_POSES = 1000
N_SLOW = 200
#: The seeds of the nearest-solution comparison: normal, this deviation [rad] per joint.
NEAR_SIGMA = 0.1
#: "Within the same max distance" of that comparison [rad] (Euclidean).
MAX_DISTANCE = 0.25
INSTALL_HINT = "pip install 'armangle[peers]'"
EXACT = {"armangle": "yes", "ssik": "yes (`self_motion`)"}
#: The peers' distributions, for the versions line.
PACKAGES = ("ssik", "EAIK", "ik-geo", "roboticstoolbox-python", "ikpy", "casadi", "pybullet")


def _fk_gaps(arm: armangle.SRSArm, peers: dict[str, num.Peer], ssik_arm: Any) -> dict[str, float]:
    """The largest FK gap of each peer to ``armangle.fk`` on 50 random joint vectors."""
    q = np.random.default_rng(SEED + 9).uniform(arm.lower, arm.upper, (50, 7))
    ref = armangle.fk(arm, q)
    gaps = {name: float(max(np.abs(p.fk(qi) - r).max() for qi, r in zip(q, ref, strict=True)))
            for name, p in peers.items()}
    gaps["ssik"] = float(max(np.abs(ssik_arm.fk(qi * ap.SSIK_FLIP) - r).max()
                             for qi, r in zip(q, ref, strict=True)))
    return gaps


def run_set(arm: armangle.SRSArm, chain: urdf.URDFChain, q_true: np.ndarray, guesses: np.ndarray,
            analytic: dict[str, Any], peers: dict[str, num.Peer], n_slow: int,
            repeats: int) -> dict[str, Any]:
    """Every row of one pose set, the interval routines and the nearest-solution comparison."""
    poses = armangle.fk(arm, q_true)
    nonempty = armangle.feasible_arm_angles_batch(arm, poses).count > 0
    ssik_arm = analytic["ssik"]
    raw = armangle_rows(arm, poses, q_true, guesses, repeats)
    print("  armangle done", flush=True)
    raw["ssik solve (16 swivel samples per family)"] = timed_row(lambda p: ap.ssik_solve(ssik_arm, p), poses)
    raw["ssik seeded solve from the initial guess (1 answer, wrap_l2)"] = timed_row(
        lambda p, s: ap.ssik_seeded(ssik_arm, p, s, "wrap_l2"), poses, guesses)
    bots = analytic["eaik_bots"]
    raw[f"{analytic['eaik_label']}, joint 3 locked at {ap.LOCKS} values"] = timed_row(
        analytic["eaik"], poses, batch=lambda: _per_s(lambda: ap.eaik_batch(bots, poses), repeats))
    raw[f"{analytic['ikgeo_label']}, joint 3 locked at {ap.LOCKS} values"] = timed_row(
        analytic["ikgeo"], poses)
    print("  analytic peers done", flush=True)
    subsets: dict[str, int] = {}
    for name, peer in peers.items():
        m = n_slow if name in ("ikpy", "ipopt") else len(poses)
        for i in range(3):  # warm-up: JIT and first-call set-up
            peer.solve(poses[i], guesses[i])
        label = peer.label + (f" (first {m} poses)" if m < len(poses) else "")
        raw[label] = timed_row(peer.solve, poses[:m], guesses[:m])
        subsets[label] = m
        print(f"  {peer.label} done", flush=True)
    rows: dict[str, Any] = {}
    for label, r in raw.items():
        m = subsets.get(label, len(poses))
        rows[label] = {"time_s": r["time_s"], "batch_answers_per_s": r["batch_per_s"],
                       **row_stats(chain, arm, r["answers"], poses[:m], q_true[:m], nonempty[:m])}
    t_arm, _ = ap.median_time(lambda p: armangle.feasible_arm_angles_all(arm, p), poses)
    quarter = poses[: max(len(poses) // 4, 4)]
    t_ss, _ = ap.median_time(lambda p: [c.in_limits() for c in ssik_arm.self_motion(p).charts], quarter)
    intervals = {"armangle_s": t_arm, "ssik_s": t_ss, "ssik_poses": len(quarter)}
    return {"rows": rows, "intervals": intervals, "nearest": _nearest(arm, chain, poses, q_true, ssik_arm)}


def _per_s(fn: Callable[[], int], repeats: int) -> float:
    """Answers per second of ``fn`` (which returns how many it made), median of ``repeats``."""
    times, count = [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        count = fn()
        times.append(time.perf_counter() - t0)
    return count / float(np.median(times))


def _nearest(arm: armangle.SRSArm, chain: urdf.URDFChain, poses: np.ndarray, q_true: np.ndarray,
             ssik_arm: Any, seeds: np.ndarray | None = None) -> dict[str, Any]:
    """``ik_nearest`` against ssik's seeded solve from seeds near each pose's own joints (or
    ``seeds``)."""
    if seeds is None:
        rng = np.random.default_rng(SEED + 1)
        seeds = np.clip(q_true + rng.normal(0.0, NEAR_SIGMA, q_true.shape), arm.lower, arm.upper)

    def ours(p: np.ndarray, s: np.ndarray) -> np.ndarray | None:
        try:
            return armangle.ik_nearest(arm, p, s).q
        except armangle.EmptyFeasibleSetError:
            return None

    t_a, a_q = ap.median_time(ours, poses, seeds)
    t_s, s_q = ap.median_time(lambda p, s: ap.ssik_seeded(ssik_arm, p, s, "wrap_l2"), poses, seeds)

    def distances(answers: list[np.ndarray | None]) -> np.ndarray:
        out = np.full(len(answers), np.inf)
        for i, (q, p, s) in enumerate(zip(answers, poses, seeds, strict=True)):
            if q is not None and passing(chain, arm, q, p).any():
                out[i] = np.linalg.norm(ap.wrap_joints(q) - s)
        return out

    d_a, d_s = distances(a_q), distances(s_q)
    return {"armangle_s": t_a, "ssik_s": t_s, "max_distance": MAX_DISTANCE,
            "armangle_within": float(np.mean(d_a <= MAX_DISTANCE)),
            "ssik_within": float(np.mean(d_s <= MAX_DISTANCE)),
            "armangle_found": float(np.isfinite(d_a).mean()), "ssik_found": float(np.isfinite(d_s).mean()),
            "armangle_median_distance": float(np.median(d_a)), "ssik_median_distance": float(np.median(d_s)),
            "armangle_nearer_or_equal": float(np.mean(d_a <= d_s + 1e-9)),
            "ssik_nearer": float(np.mean(d_s < d_a - 1e-9))}


def _fmt_t(s: float) -> str:
    return f"{s * 1e6:.1f} us" if s < 1e-3 else f"{s * 1e3:.3g} ms"


def _fmt_rate(r: float | None) -> str:
    return "none" if r is None else f"{r:.3g} /s"


def _exact(label: str) -> str:
    return next((v for k, v in EXACT.items() if label.startswith(k)), "no")


def markdown(name: str, res: dict[str, Any]) -> str:
    """The table of one pose set and its two comparison lines."""
    md = (f"**{name} poses**\n\n| solver | one-pose latency (median) | batched throughput [answers/s] | "
          "answers per call | success at 1e-9 m / 1e-9 rad, in limits | (at 1e-6) | answers passing | "
          "same GC | non-empty families covered | exact intervals |\n" + "|---" * 10 + "|\n")
    for label, r in res["rows"].items():
        md += (f"| {label} | {_fmt_t(r['time_s'])} | {_fmt_rate(r['batch_answers_per_s'])} | "
               f"{r['answers_per_call']:.1f} | {r['success']:.2%} | {r['success_1e-6']:.2%} | "
               f"{r['answers_passing']:.2%} | {r['same_gc']:.2%} | {r['families_covered']:.2%} | "
               f"{_exact(label)} |\n")
    iv, nr = res["intervals"], res["nearest"]
    md += ("\nExact in-limit intervals, one pose: armangle `feasible_arm_angles_all` "
           f"{_fmt_t(iv['armangle_s'])}, "
           f"ssik `self_motion(T)` charts' `in_limits()` {_fmt_t(iv['ssik_s'])} (first {iv['ssik_poses']} "
           f"poses): {iv['ssik_s'] / iv['armangle_s']:.0f}x.\n\n"
           f"Nearest in-limit solution to a seed {NEAR_SIGMA} rad (normal, per joint) from the pose's own "
           f"joints: armangle `ik_nearest` {_fmt_t(nr['armangle_s'])}, ssik seeded solve (`max_solutions=1`, "
           f"`wrap_l2`) {_fmt_t(nr['ssik_s'])}; an in-limit answer within {MAX_DISTANCE} rad (Euclidean) "
           f"of the seed: armangle {nr['armangle_within']:.2%}, ssik {nr['ssik_within']:.2%} (any distance: "
           f"{nr['armangle_found']:.2%}, {nr['ssik_found']:.2%}; median distance "
           f"{nr['armangle_median_distance']:.4f} "
           f"and {nr['ssik_median_distance']:.4f} rad); armangle's nearer or equal (1e-9) in "
           f"{nr['armangle_nearer_or_equal']:.2%}, ssik's nearer in {nr['ssik_nearer']:.2%}.\n\n")
    return md


def _nearest_only(args: argparse.Namespace) -> int:
    """The nearest-solution comparison alone, on each set of ``args.sets``."""
    arm = presets.iiwa14()
    with tempfile.TemporaryDirectory() as tmp:
        path = write_urdf(arm, Path(tmp) / "iiwa14_dh.urdf")
        try:
            check_urdf(arm, path)
            chain = urdf.chain_from_urdf(path, root_link=BASE, tip_link=TIP)
            ssik_arm, _ = ap.make_ssik()
        except ImportError as exc:
            print(f"error: a peer is missing ({exc}); install them with {INSTALL_HINT}", file=sys.stderr)
            return 2
        sets = ap.pose_sets(arm, np.random.default_rng(SEED), args.poses)
        load_start = os.getloadavg()[0]
        results: dict[str, Any] = {"poses": args.poses, "seed": SEED, "versions": [f"ssik {version('ssik')}"]}
        md = ""
        far = np.random.default_rng(SEED + 3).permutation(args.poses)
        for name in args.sets:
            for kind in ("near", "far"):
                q = sets[name]
                nr = results[f"{name}_{kind}"] = _nearest(arm, chain, armangle.fk(arm, q), q, ssik_arm,
                                                          None if kind == "near" else q[far])
                md += (f"| {name} | {kind} | {_fmt_t(nr['armangle_s'])} | {_fmt_t(nr['ssik_s'])} | "
                       f"{nr['armangle_median_distance']:.4f} / {nr['ssik_median_distance']:.4f} | "
                       f"{nr['armangle_nearer_or_equal']:.2%} | {nr['ssik_nearer']:.2%} |\n")
    load = f"{load_start:.2f} at the start, {os.getloadavg()[0]:.2f} at the end"
    results["load_average"] = load
    md = (f"iiwa14 preset, {args.poses} poses per set (seed {SEED}); armangle {armangle.__version__}, "
          f"ssik {version('ssik')}. Seeds near: {NEAR_SIGMA} rad (normal, per joint) off each pose's own "
          "joints, clipped to the limits; far: another pose's joints. One thread; per-pose medians of one "
          f"call each; 1-minute load average {load}.\n\n"
          "| poses | seeds | armangle `ik_nearest` | ssik seeded solve (`max_solutions=1`, `wrap_l2`) | "
          "median distance (armangle / ssik) [rad] | armangle nearer or equal (1e-9) | ssik nearer |\n"
          "|---|---|---:|---:|---:|---:|---:|\n" + md)
    write("peers_nearest", results, md, args.out)
    print(md)
    return 0


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the tables and write them to ``--out`` (default ``default_out``, else
    ``common.results_dir``); exit status 2 with a message when a peer is missing or an FK
    check fails."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=N_POSES, help="poses per set")
    parser.add_argument("--slow-poses", type=int, default=N_SLOW, help="poses per set for ikpy and IPOPT")
    parser.add_argument("--repeats", type=int, default=7, help="repeats of each batched call")
    parser.add_argument("--sets", nargs="*", default=["random", "hard"], choices=["random", "hard"])
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    parser.add_argument("--nearest-only", action="store_true",
                        help="only ik_nearest against ssik's seeded solve (writes peers_nearest.{json,md})")
    args = parser.parse_args(argv)
    if args.nearest_only:
        return _nearest_only(args)
    if os.environ.get("NUMBA_NUM_THREADS") != "1" or os.environ.get("OMP_NUM_THREADS") != "1":
        print("note: set NUMBA_NUM_THREADS=1 and OMP_NUM_THREADS=1 before Python starts (one thread)")
    arm = presets.iiwa14()
    with tempfile.TemporaryDirectory() as tmp:
        path = write_urdf(arm, Path(tmp) / "iiwa14_dh.urdf")
        try:
            chain_gap = check_urdf(arm, path)
            chain = urdf.chain_from_urdf(path, root_link=BASE, tip_link=TIP)
            peers = {"rtb": num.make_rtb(path), "ikpy": num.make_ikpy(path), "ipopt": num.make_ipopt(path),
                     "pybullet": num.make_pybullet(path, arm),
                     "pybullet_plain": num.make_pybullet(path, arm, limits=False)}
            ssik_arm, ssik_label = ap.make_ssik()
            eaik, eaik_label = ap.make_eaik(arm)
            ikgeo, ikgeo_label = ap.make_ikgeo(arm)
        except ImportError as exc:
            print(f"error: a peer is missing ({exc}); install them with {INSTALL_HINT}", file=sys.stderr)
            return 2
        except RuntimeError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        gaps = {"urdf chain_fk": chain_gap, **_fk_gaps(arm, peers, ssik_arm)}
        tols = {name: p.fk_tol for name, p in peers.items()}
        bad = {k: g for k, g in gaps.items() if not g <= tols.get(k, 1e-12)}
        if bad:
            print(f"error: FK models disagree with armangle.fk: {bad}", file=sys.stderr)
            return 2
        analytic = {"ssik": ssik_arm, "eaik": eaik, "eaik_label": eaik_label,
                    "eaik_bots": ap.eaik_robots(arm), "ikgeo": ikgeo, "ikgeo_label": ikgeo_label}
        rng = np.random.default_rng(SEED)
        sets = ap.pose_sets(arm, rng, args.poses)
        guesses = np.random.default_rng(SEED + 2).uniform(arm.lower, arm.upper, (args.poses, 7))
        versions = [f"{d} {version(d)}" for d in PACKAGES]
        results: dict[str, Any] = {"fk_gaps": gaps, "poses": args.poses, "slow_poses": args.slow_poses,
                                   "seed": SEED, "versions": versions,
                                   "labels": [p.label for p in peers.values()] + [ssik_label, eaik_label,
                                                                                  ikgeo_label]}
        body = ""
        load_start = os.getloadavg()[0]
        for name in args.sets:
            print(f"{name} poses ...", flush=True)
            results[name] = run_set(arm, chain, sets[name], guesses, analytic, peers, args.slow_poses,
                                    args.repeats)
            body += markdown(name, results[name])
    load = f"{load_start:.2f} at the start, {os.getloadavg()[0]:.2f} at the end"
    results["load_average"] = load
    gap_text = ", ".join(f"{k} {g:.1e}" for k, g in gaps.items())
    md = (f"iiwa14 preset, {args.poses} poses per set (seed {SEED}; ikpy and IPOPT: the first "
          f"{args.slow_poses}); armangle {armangle.__version__}, {', '.join(versions)}. "
          "The iterative solvers load a URDF "
          "generated from the preset's DH parameters and limits; FK gaps to `armangle.fk` (max abs entry, 50 "
          f"random joint vectors): {gap_text}; pybullet's wheel computes in float32, so 1e-9 is beyond "
          "it (see the 1e-6 column). Iterative solvers, ssik's seeded solve and `ik_nearest` start "
          "from one seeded random in-limit joint vector per pose. An answer passes when it reaches the pose "
          "to 1e-9 m and 1e-9 rad in the URDF's chain FK (joints wrapped into [-pi, pi)) within the limits "
          "(1e-12 rad); success: the pose has a passing answer. Same GC: the pose's own GC is among the "
          f"passing answers'. One thread; medians; 1-minute load average {load} (the run itself is 1).\n\n"
          + body)
    write("peers", results, md, args.out)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
