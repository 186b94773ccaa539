"""Benchmark: the planner's hot path (one-pose calls, one arm angle per pose, ik_nearest).
``python benchmarks/bench_hot_path.py --help`` for the options. The code is
armangle.bench.hot_path (installed with the package); this script only keeps the
checkout's results directory, benchmarks/results/, as the default of ``--out``."""

import sys
from pathlib import Path

from armangle.bench.hot_path import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
