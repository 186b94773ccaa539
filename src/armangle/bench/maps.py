"""Capability-map throughput on this machine: (position, orientation) evaluations per second
serial (in process), on an embedded LocalCluster of 1 and of 2 worker processes (scaling
efficiency), and the 0.05 m iiwa14 map with 64 orientations end to end (cluster start, every
block, zarr writes). With ``--reuleaux`` the reuleaux-sized job (0.025 m, 64 orientations) runs
once for real on 2 workers; its time on 20 cores stays an extrapolation, stated as one, from the
per-core rate measured here and linear scaling. Writes <out>/maps.{json,md}.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import armangle
from armangle import presets
from armangle.bench.common import write
from armangle.maps import store as maps


def _timed(arm: armangle.SRSArm, resolution: float, n_orient: int, scheduler: str | None,
           workers: int | None, repeats: int) -> dict[str, Any]:
    """Median over ``repeats`` fresh runs (a new store and, for a cluster, a new cluster each)."""
    times = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            run = maps.capability_map(arm, Path(d) / "m.zarr", resolution=resolution,
                                      n_orientations=n_orient, scheduler=scheduler, workers=workers)
            times.append(time.perf_counter() - t0)
    dt = statistics.median(times)
    return {"seconds": dt, "runs": times, "evaluations": run.evaluations, "rate": run.evaluations / dt}


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=float, default=0.05, help="grid of the timed maps [m]")
    parser.add_argument("--orientations", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3, help="runs per row (median)")
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    parser.add_argument("--reuleaux", action="store_true",
                        help="also run the 0.025 m map once on 2 workers (about 1.5 min, 0.3 GB of store)")
    args = parser.parse_args(argv)
    arm = presets.iiwa14()
    maps.capability_map(arm, Path(tempfile.mkdtemp()) / "warm.zarr", resolution=0.4, n_orientations=4,
                        scheduler="serial")  # compile the kernels once (cached on disk for the workers)
    rows: dict[str, Any] = {
        "serial": _timed(arm, args.resolution, args.orientations, "serial", None, args.repeats),
        "1 worker": _timed(arm, args.resolution, args.orientations, None, 1, args.repeats),
        "2 workers": _timed(arm, args.resolution, args.orientations, None, 2, args.repeats),
    }
    eff = rows["2 workers"]["rate"] / (2 * rows["1 worker"]["rate"])
    axes = maps.position_axes(0.025, maps.map_bounds(arm))
    big = int(np.prod([a.size for a in axes])) * 64
    per_core = rows["2 workers"]["rate"] / 2
    here = big / rows["2 workers"]["rate"]
    on_20 = big / (20 * per_core)
    md = (f"iiwa14 capability map, {args.resolution} m grid over the reach cube, {args.orientations} "
          "orientations per position (super-Fibonacci), exact feasible sets of all 8 GCs per pair, "
          "stored in zarr; end to end including cluster start and storage; median of "
          f"{args.repeats} runs.\n\n"
          "| run | pairs | time (median) | pairs per second |\n|---|---|---|---|\n")
    for name, r in rows.items():
        md += f"| {name} | {r['evaluations']:,} | {r['seconds']:.1f} s | {r['rate']:,.0f} |\n"
    md += (f"\nScaling 1 -> 2 workers: {eff:.0%} efficiency.")
    measured = _timed(arm, 0.025, 64, None, 2, 1) if args.reuleaux else None
    if measured is not None:
        md += (f" The reuleaux-sized job (0.025 m, 64 orientations: {measured['evaluations']:,} pairs "
               f"over the reach cube), measured once on 2 workers: {measured['seconds'] / 60:.1f} min, "
               f"{measured['rate']:,.0f} pairs/s end to end.")
    else:
        md += (f" Not measured in this run: the reuleaux-sized job (0.025 m, 64 orientations: {big:,} pairs) "
               f"would take {here / 60:.1f} min on this machine's 2 cores at the 2-worker rate.")
    md += (f" Extrapolation (not measured): {on_20 / 60:.1f} min on 20 such cores at the per-core rate "
           f"measured here ({per_core:,.0f} pairs/s) with linear scaling.\n")
    write("maps", {"rows": rows, "efficiency": eff, "reuleaux_pairs": big, "extrapolated_here_s": here,
                   "reuleaux_measured": measured, "extrapolated_20_cores_s": on_20}, md, args.out)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
