"""Benchmark: path following (armangle.track, armangle.plan_path) beside ssik's Tracker and its
seeded-solve loop on the iiwa14. ``python benchmarks/bench_paths.py --help`` for the options;
ssik installs with ``pip install -e ".[peers]"``. The code is armangle.bench.paths; this script
sets one thread before numpy loads and keeps benchmarks/results/ as the default of ``--out``."""

import os
import sys
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

from armangle.bench.paths import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
