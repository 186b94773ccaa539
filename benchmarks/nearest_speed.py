"""Benchmark: one-pose ``ik_nearest`` before and after a change, side by side in one run.

200 iiwa14 poses (joints uniform within the limits); seeds 0.1 rad off each pose's joints
(normal per joint, clipped to the limits) and seeds from another random pose. Each round
starts one fresh process per build (``--before`` a source tree whose ``armangle`` is the old
build, ``--after`` the new; alternating, so that both see the same moments of a shared
machine), which times every pair's ``ik_nearest(arm, T, seed)`` in a loop (the mean per call,
median of 5 loops). The table gives the median over rounds, with the 1-minute load average
read before each round. The after build's certified search is also timed with its reference
search (``lazy=False``, every GC it reaches swept) in the same process, in the core call alone.

    python benchmarks/nearest_speed.py --before OLD/src --after src [--rounds 5]

Writes benchmarks/results/nearest_speed.{json,md}.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

N = 200
RESULTS = Path(__file__).resolve().parent / "results"


def _cases():
    import numpy as np

    import armangle
    from armangle import presets

    arm = presets.iiwa14()
    rng = np.random.default_rng(1)
    q = rng.uniform(arm.lower, arm.upper, (N, 7))
    poses = armangle.fk(arm, q)
    near = np.clip(q + rng.normal(0.0, 0.1, q.shape), arm.lower, arm.upper)
    far = q[rng.permutation(N)]
    return arm, poses, {"near": near, "far": far}


def _per_call(fn, pairs, loops=5):
    for a in pairs[:20]:
        fn(*a)
    runs = []
    for _ in range(loops):
        t0 = time.perf_counter()
        for a in pairs:
            fn(*a)
        runs.append((time.perf_counter() - t0) / len(pairs) * 1e6)
    return statistics.median(runs)


def worker(core: bool) -> dict[str, float]:
    """Per-call times [us] of this process's armangle."""
    import numpy as np

    import armangle
    from armangle import _core
    from armangle.arm.nearest import _pack

    arm, poses, seeds = _cases()
    out = {}
    for kind, s in seeds.items():
        pairs = list(zip(poses, s, strict=True))
        out[f"ik_nearest_{kind}_us"] = _per_call(lambda t, x: armangle.ik_nearest(arm, t, x), pairs)
        if core:
            pack = _pack(arm)
            for lazy in (False, True):
                def one(t, x, lazy=lazy, pack=pack):
                    return _core.nearest_certified_one(t, x, pack, np.inf, 1e-9, lazy)
                out[f"core_{kind}_{'lazy' if lazy else 'reference'}_us"] = _per_call(one, pairs)
            r = [_core.nearest_certified_one(t, x, pack, np.inf, 1e-9, lazy) for t, x in pairs
                 for lazy in (False, True)]
            out[f"pieces_{kind}_reference"] = float(np.mean([v[6] for v in r[0::2]]))
            out[f"pieces_{kind}_lazy"] = float(np.mean([v[6] for v in r[1::2]]))
            out[f"points_{kind}_reference"] = float(np.mean([v[7] for v in r[0::2]]))
            out[f"points_{kind}_lazy"] = float(np.mean([v[7] for v in r[1::2]]))
    return out


def _run(src: Path, core: bool) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(src), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    args = [sys.executable, __file__, "--worker"] + (["--core"] if core else [])
    res = subprocess.run(args, env=env, check=True, capture_output=True, text=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    """Run the rounds (or, with --worker, time this process's build) and write the results."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--before", type=Path, help="source tree of the old build")
    p.add_argument("--after", type=Path, default=Path(__file__).resolve().parents[1] / "src")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--core", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--out", type=Path, default=RESULTS)
    a = p.parse_args(argv)
    if a.worker:
        print(json.dumps(worker(a.core)))
        return 0
    if a.before is None:
        p.error("--before is required")
    rounds: dict[str, list[dict[str, float]]] = {"before": [], "after": []}
    loads = []
    for k in range(a.rounds):
        loads.append(os.getloadavg()[0])
        for side in (("before", "after") if k % 2 == 0 else ("after", "before")):
            rounds[side].append(_run(a.before if side == "before" else a.after, core=side == "after"))
        print(f"round {k + 1}: load {loads[-1]:.2f}", flush=True)
    loads.append(os.getloadavg()[0])
    med = {side: {key: statistics.median(r[key] for r in rs) for key in rs[0]}
           for side, rs in rounds.items()}
    res = {"poses": N, "rounds": a.rounds, "load_average_before_rounds": loads, "medians": med,
           "runs": rounds}
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "nearest_speed.json").write_text(json.dumps(res, indent=1) + "\n")
    b, f = med["before"], med["after"]
    md = (f"# One-pose `ik_nearest`, before and after the lazy certified search\n\n"
          f"iiwa14, {N} poses (joints uniform within the limits), one call per pose; medians of {a.rounds} "
          "alternating rounds, each a fresh process per build timing 5 loops over the poses (median). "
          f"1-minute load average before each round and at the end: {', '.join(f'{x:.2f}' for x in loads)} "
          "(2 cores, shared).\n\n"
          "| seeds | before | after | goal |\n|---|---:|---:|---:|\n"
          f"| 0.1 rad off the pose's joints | {b['ik_nearest_near_us']:.1f} us | "
          f"{f['ik_nearest_near_us']:.1f} us | 5 us |\n"
          f"| from another random pose | {b['ik_nearest_far_us']:.1f} us | "
          f"{f['ik_nearest_far_us']:.1f} us | 15 us |\n\n"
          "The after build's core call alone (`_core.nearest_certified_one`), its reference search "
          "(`lazy=False`: every GC it reaches swept, the set's pieces bounded) against the lazy one, in "
          "the same processes:\n\n"
          "| seeds | reference | lazy | pieces cut (reference / lazy) | points evaluated |\n"
          "|---|---:|---:|---:|---:|\n")
    for kind in ("near", "far"):
        md += (f"| {kind} | {f[f'core_{kind}_reference_us']:.1f} us | {f[f'core_{kind}_lazy_us']:.1f} us | "
               f"{f[f'pieces_{kind}_reference']:.1f} / {f[f'pieces_{kind}_lazy']:.1f} | "
               f"{f[f'points_{kind}_reference']:.1f} / {f[f'points_{kind}_lazy']:.1f} |\n")
    (a.out / "nearest_speed.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
