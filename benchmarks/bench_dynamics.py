"""Benchmark: speed of the free-floating model and the disturbance objective.
``python benchmarks/bench_dynamics.py --help`` for the options. The code is
armangle.bench.dynamics (installed with the package); this script only keeps the
checkout's results directory, benchmarks/results/, as the default of ``--out``."""

import sys
from pathlib import Path

from armangle.bench.dynamics import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
