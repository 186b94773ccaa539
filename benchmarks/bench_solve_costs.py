"""Benchmark: what a joint-limit margin and a new robot cost a solve.
``python benchmarks/bench_solve_costs.py --help`` for the options. The code is
armangle.bench.solve_costs (installed with the package); this script only keeps the
checkout's results directory, benchmarks/results/, as the default of ``--out``."""

import sys
from pathlib import Path

from armangle.bench.solve_costs import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
