"""Benchmark: the grid and the Chebyshev 1-D searches side by side, with a dense check.
``python benchmarks/bench_searches.py --help`` for the options. The code is
armangle.bench.searches (installed with the package); this script only keeps the
checkout's results directory, benchmarks/results/, as the default of ``--out``."""

import sys
from pathlib import Path

from armangle.bench.searches import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
