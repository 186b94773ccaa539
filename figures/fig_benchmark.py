"""One figure alone: ``python figures/fig_benchmark.py [--out DIR] [--formats png svg]
[--results JSON]``. The code is armangle.viz.plots.benchmark (installed with the package);
the default directory is the checkout's figures/out/ (gitignored), the results
benchmarks/results/benchmark.json."""

import sys
from pathlib import Path

from armangle.viz.plots.benchmark import main

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], HERE / "out", HERE.parent / "benchmarks" / "results" / "benchmark.json"))
