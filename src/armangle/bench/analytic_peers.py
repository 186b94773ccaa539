"""armangle against the analytic IK peers from PyPI on the iiwa14: ssik (its compiled
``solve`` at 16 swivel samples, its seeded solve, its self-motion intervals), EAIK and ik-geo
(both with joint 3 locked at 16 values spanning its range), on the same seeded poses.

Pose sets: ``random`` (joints uniform within the limits) and ``hard`` (30% with one to three
joints within 1e-3 rad of a limit, 30% with theta_2 or theta_6 within 1e-6 of 0, 20% with the
elbow within 1e-4 of stretched, the rest uniform). Every returned solution is checked in
armangle's FK (the DH chain of ``presets.iiwa14``, the same as the peers' model; checked
against ssik's own FK to 1e-15 at start): pose error below 1e-9 m and 1e-9 rad and joints
within the limits, else it does not count.

Conventions, each checked by the FK test: ssik's shipped iiwa14 model turns joint 4 the other
way (q4 -> -q4); ik-geo reads and returns the rotation transposed, and has no joint locking, so
the lock is folded into its axes and offsets (joint 3's rotation R3 turns everything after it,
and the target handed over is R R3^T); EAIK locks a joint itself (``fixed_axes``). Neither
knows joint limits; their least-squares answers are dropped.

Rows: time per pose (one thread, median), solutions per pose, share passing the check, share
of poses whose own GC is among the answers, share of the pose's non-empty GC families (from
armangle's exact sets) that the answers cover. Then the exact-interval routines side by side
(armangle's feasible sets against ssik's ``self_motion(T)`` charts' ``in_limits()``), and
``ik_nearest`` against ssik's seeded solve from the same seeds (time; how often each returns
an in-limit solution; how often armangle's is nearer, to 1e-9 rad). Install the peers with
``pip install "armangle[peers]"``; they are never imported by armangle or its tests. Writes
<out>/analytic_peers.{json,md}.
"""

from __future__ import annotations

import argparse
import os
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

SEED = 7
N_POSES = 400
TOL = 1e-9
LOCKS = 16
#: ssik's shipped iiwa14 turns joint 4 the other way.
SSIK_FLIP = np.array([1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0])
INSTALL_HINT = "pip install 'armangle[peers]'"


def pose_sets(arm: armangle.SRSArm, rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    """Joint vectors of the ``random`` and ``hard`` sets (module docstring)."""
    lo, hi = arm.lower, arm.upper
    rand = rng.uniform(lo, hi, (n, 7))
    hard = rng.uniform(lo, hi, (n, 7))
    kinds = rng.random(n)
    for i in range(n):
        if kinds[i] < 0.3:
            js = rng.choice([0, 1, 2, 4, 5, 6], size=rng.integers(1, 4), replace=False)
            up = rng.random(len(js)) < 0.5
            eps = rng.uniform(0.0, 1e-3, len(js))
            hard[i, js] = np.where(up, hi[js] - eps, lo[js] + eps)
        elif kinds[i] < 0.6:
            hard[i, rng.choice([1, 5])] = rng.uniform(-1e-6, 1e-6)
        elif kinds[i] < 0.8:
            hard[i, 3] = rng.uniform(-1e-4, 1e-4)
    return {"random": rand, "hard": hard}


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def make_ssik() -> tuple[Any, str]:
    """ssik's compiled iiwa14 model and its label."""
    import ssik

    return ssik.Manipulator.from_prebuilt("iiwa14"), f"ssik {version('ssik')}"


def eaik_robots(arm: armangle.SRSArm) -> list[Any]:
    """EAIK ``DhRobot`` models of the arm with joint 3 locked at each of LOCKS values
    spanning its range."""
    from eaik.IK_DH import DhRobot

    alpha = np.array([-np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0])
    d = np.array([arm.d_bs, 0.0, arm.d_se, 0.0, arm.d_ew, 0.0, arm.d_wt])
    return [DhRobot(alpha, np.zeros(7), d, fixed_axes=[(2, float(v))])
            for v in np.linspace(arm.lower[2], arm.upper[2], LOCKS)]


def eaik_batch(bots: list[Any], poses: np.ndarray) -> int:
    """EAIK's batched solve (``IK_batched``, one worker thread) of every lock over the poses
    (n, 4, 4); the number of exact (not least-squares) answers."""
    return sum(int((~s.is_LS).sum()) for b in bots for s in b.IK_batched(poses, num_worker_threads=1))


def make_eaik(arm: armangle.SRSArm) -> tuple[Callable[[np.ndarray], np.ndarray], str]:
    """EAIK's solver of the arm with joint 3 locked at LOCKS values (all answers of all
    locks, least squares dropped) and its label."""
    bots = eaik_robots(arm)

    def solve(pose: np.ndarray) -> np.ndarray:
        rows = [s.Q[~s.is_LS] for s in (b.IK(pose) for b in bots) if s.num_solutions()]
        return np.concatenate(rows) if rows else np.empty((0, 7))

    return solve, f"EAIK {version('EAIK')}"


def make_ikgeo(arm: armangle.SRSArm) -> tuple[Callable[[np.ndarray], np.ndarray], str]:
    """ik-geo's solver of the arm with joint 3 locked at LOCKS values (the lock folded into
    its axes and offsets) and its label."""
    from ik_geo import Robot

    ex, ey, ez = np.eye(3)
    h7 = np.array([ez, ey, ez, ey, ez, ey, ez])
    p8 = np.array([arm.d_bs * ez, 0 * ez, arm.d_se * ez, 0 * ez, arm.d_ew * ez, 0 * ez, 0 * ez,
                   arm.d_wt * ez])
    locks = np.linspace(arm.lower[2], arm.upper[2], LOCKS)
    bots, r3s = [], []
    for v in locks:
        r3 = _rot(h7[2], float(v))
        h = np.array([h7[0], h7[1], *(r3 @ h7[k] for k in range(3, 7))])
        p = np.array([p8[0], p8[1], p8[2] + r3 @ p8[3], *(r3 @ p8[k] for k in range(4, 8))])
        bots.append(Robot.spherical_two_intersecting(h, p))
        r3s.append(r3)
    r3 = np.array(r3s)

    def solve(pose: np.ndarray) -> np.ndarray:
        rin = r3 @ pose[:3, :3].T  # ik-geo reads (R R3^T)^T
        t = pose[:3, 3].copy()
        rows = [[q6[0], q6[1], v, *q6[2:]] for b, r, v in zip(bots, rin, locks, strict=True)
                for q6, ls in b.get_ik(r, t) if not ls]
        return np.array(rows, dtype=float).reshape(-1, 7)

    return solve, f"ik-geo {version('ik-geo')}"


def wrap_joints(q: np.ndarray) -> np.ndarray:
    """Joint angles wrapped into [-pi, pi)."""
    return np.mod(q + np.pi, 2 * np.pi) - np.pi


def _passing(arm: armangle.SRSArm, q: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Which rows of q (k, 7) reach the pose to TOL in armangle's FK within the limits."""
    if not len(q):
        return np.zeros(0, dtype=bool)
    q = wrap_joints(q)
    dp, ang = pose_errors(arm, q, pose)
    return (dp < TOL) & (ang < TOL) & arm.within_limits(q, 1e-12)


def gc_signs(q: np.ndarray) -> np.ndarray:
    """The GC signs (theta_2, theta_4, theta_6) of joints q (..., 7), a zero counting as +."""
    return np.where(q[..., [1, 3, 5]] < 0, -1, 1)


def _family_stats(arm: armangle.SRSArm, qs: np.ndarray, poses: np.ndarray, answers: list[np.ndarray],
                  nonempty: np.ndarray) -> dict[str, float]:
    passing = [_passing(arm, a, p) for a, p in zip(answers, poses, strict=True)]
    n_ans = np.array([len(a) for a in answers])
    own, cover = [], []
    for q, a, ok, ne in zip(qs, answers, passing, nonempty, strict=True):
        good = gc_signs(wrap_joints(a[ok])) if ok.any() else np.empty((0, 3), dtype=int)
        gcs = {tuple(g) for g in good.tolist()}
        own.append(tuple(gc_signs(q).tolist()) in gcs)
        fams = {armangle.GCS[k] for k in np.nonzero(ne)[0]}
        cover.append(len(gcs & fams) / max(len(fams), 1))
    total = max(int(n_ans.sum()), 1)
    return {"solutions_per_pose": float(n_ans.mean()), "passing": sum(int(p.sum()) for p in passing) / total,
            "own_gc": float(np.mean(own)), "families_covered": float(np.mean(cover))}


def median_time(fn: Callable[..., Any], *columns: np.ndarray | Sequence[Any]) -> tuple[float, list[Any]]:
    """Median time [s] of ``fn(row of each column)`` over the rows, after three warm-up
    calls, and the results."""
    rows = list(zip(*columns, strict=True))
    for r in rows[:3]:
        fn(*r)
    out, times = [], []
    for r in rows:
        t0 = time.perf_counter()
        out.append(fn(*r))
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def run_set(arm: armangle.SRSArm, qs: np.ndarray, ssik_arm: Any,
            peers: dict[str, Callable[[np.ndarray], np.ndarray]]) -> dict[str, Any]:
    """Every row of one pose set (module docstring)."""
    poses = armangle.fk(arm, qs)
    res: dict[str, Any] = {}
    sets = armangle.feasible_arm_angles_batch(arm, poses)
    nonempty = sets.count > 0

    def armangle_one_per_family(pose: np.ndarray) -> np.ndarray:
        b = armangle.feasible_arm_angles_batch(arm, pose)
        k = np.nonzero(b.count > 0)[0]
        if not len(k):
            return np.empty((0, 7))
        psi = b.intervals[k, 0].mean(axis=-1)  # the middle of each family's first interval
        return armangle.ik_all(arm, pose, psi).q[np.arange(len(k)), k]

    t, ans = median_time(armangle_one_per_family, poses)
    res["armangle exact sets + 1 solution per non-empty family"] = {
        "time_s": t, **_family_stats(arm, qs, poses, ans, nonempty)}
    t, ans = median_time(lambda p: ssik_solve(ssik_arm, p), poses)
    res["ssik solve (16 swivel samples)"] = {"time_s": t, **_family_stats(arm, qs, poses, ans, nonempty)}
    for name, fn in peers.items():
        t, ans = median_time(fn, poses)
        res[f"{name}, joint 3 locked at {LOCKS} values"] = {
            "time_s": t, **_family_stats(arm, qs, poses, ans, nonempty)}
    t, _ = median_time(lambda p: armangle.feasible_arm_angles_all(arm, p), poses)
    t_ss, _ = median_time(lambda p: [c.in_limits() for c in ssik_arm.self_motion(p).charts],
                          poses[: len(poses) // 4])
    res["intervals"] = {"armangle_s": t, "ssik_s": t_ss}
    # ik_nearest against ssik's seeded solve, the same seeds.
    rng = np.random.default_rng(SEED + 1)
    seeds = np.clip(qs + rng.normal(0.0, 0.1, qs.shape), arm.lower, arm.upper)
    t_a, near = median_time(lambda p, s: armangle.ik_nearest(arm, p[None], s[None]), poses, seeds)
    t_s, seeded = median_time(lambda p, s: ssik_seeded(ssik_arm, p, s), poses, seeds)
    a_ok = np.array([bool(n.found[0]) for n in near])
    a_d = np.array([float(n.distance[0]) for n in near])
    s_ok, s_d = [], []
    for s, pose, seed in zip(seeded, poses, seeds, strict=True):
        good = s is not None and bool(_passing(arm, s[None], pose)[0])
        s_ok.append(good)
        # The same metric as ik_nearest's: joint ranges within 2 pi, no wrap through the gap.
        s_d.append(float(np.linalg.norm(wrap_joints(s) - seed)) if good else np.inf)
    s_ok_a, s_d_a = np.array(s_ok), np.array(s_d)
    res["nearest"] = {
        "armangle_s": t_a, "ssik_s": t_s,
        "armangle_found": float(a_ok.mean()), "ssik_found": float(s_ok_a.mean()),
        "armangle_nearer_or_equal": float(np.mean(a_d <= s_d_a + 1e-9)),
        "ssik_nearer": float(np.mean(s_d_a < a_d - 1e-9)),
    }
    return res


def ssik_solve(ssik_arm: Any, pose: np.ndarray) -> np.ndarray:
    """Every in-limit answer of ssik's ``solve`` (its default 16 swivel samples), (k, 7)."""
    sols = ssik_arm.solve(pose)
    return np.array([s.q for s in sols]).reshape(-1, 7) * SSIK_FLIP


def ssik_seeded(ssik_arm: Any, pose: np.ndarray, seed: np.ndarray,
                metric: str = "wrap_linf") -> np.ndarray | None:
    """ssik's seeded solve (``max_solutions=1``, ``seed_metric=metric``): its answer nearest
    the seed, or None."""
    sols = ssik_arm.solve(pose, q_seed=seed * SSIK_FLIP, max_solutions=1, seed_metric=metric)
    return None if not sols else np.asarray(sols[0].q) * SSIK_FLIP


def _fmt_t(s: float) -> str:
    return f"{s * 1e6:.1f} us" if s < 1e-3 else f"{s * 1e3:.2f} ms"


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the tables and write them to ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=N_POSES, help="poses per set")
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    args = parser.parse_args(argv)
    if os.environ.get("OMP_NUM_THREADS") != "1":
        print("note: set OMP_NUM_THREADS=1 (one thread) before Python starts for comparable timings")
    try:
        ssik_arm, ssik_name = make_ssik()
        eaik, eaik_name = make_eaik(presets.iiwa14())
        ikgeo, ikgeo_name = make_ikgeo(presets.iiwa14())
    except ImportError as exc:
        print(f"a peer is missing ({exc}); install them with {INSTALL_HINT}")
        return 1
    arm = presets.iiwa14()
    rng = np.random.default_rng(SEED)
    check = rng.uniform(arm.lower, arm.upper, (20, 7))
    fk_gap = max(float(np.abs(ssik_arm.fk(q * SSIK_FLIP) - armangle.fk(arm, q)).max()) for q in check)
    results: dict[str, Any] = {"fk_gap_ssik": fk_gap, "peers": [ssik_name, eaik_name, ikgeo_name]}
    md = (f"iiwa14, {args.poses} poses per set (seed {SEED}); armangle {armangle.__version__}, "
          f"{ssik_name}, {eaik_name}, {ikgeo_name}; FK models agree to {fk_gap:.1e}. A solution counts "
          "when it reaches the pose to 1e-9 m and 1e-9 rad in armangle's FK within the limits.\n\n")
    for set_name, qs in pose_sets(arm, rng, args.poses).items():
        r = run_set(arm, qs, ssik_arm, {eaik_name: eaik, ikgeo_name: ikgeo})
        results[set_name] = r
        md += (f"**{set_name} poses**\n\n| solver | time per pose (median) | solutions per pose | passing "
               "| own GC among them | non-empty families covered |\n|---|---|---|---|---|---|\n")
        for name, row in r.items():
            if name in ("intervals", "nearest"):
                continue
            md += (f"| {name} | {_fmt_t(row['time_s'])} | {row['solutions_per_pose']:.1f} | "
                   f"{row['passing']:.2%} | {row['own_gc']:.2%} | {row['families_covered']:.2%} |\n")
        iv, nr = r["intervals"], r["nearest"]
        md += (f"\nExact in-limit intervals per pose: armangle `feasible_arm_angles_all` "
               f"{_fmt_t(iv['armangle_s'])}, ssik `self_motion(T)` charts' `in_limits()` "
               f"{_fmt_t(iv['ssik_s'])} "
               f"({iv['ssik_s'] / iv['armangle_s']:.0f}x).\n\n"
               f"Nearest solution to a seed 0.1 rad (normal) from the pose's joints: armangle `ik_nearest` "
               f"{_fmt_t(nr['armangle_s'])}, found {nr['armangle_found']:.2%}; ssik seeded solve "
               f"{_fmt_t(nr['ssik_s'])}, found {nr['ssik_found']:.2%}; armangle's nearer or equal (1e-9) in "
               f"{nr['armangle_nearer_or_equal']:.2%}, ssik's nearer in {nr['ssik_nearer']:.2%}.\n\n")
    write("analytic_peers", results, md, args.out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
