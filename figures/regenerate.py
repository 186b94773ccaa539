"""Regenerate every figure: ``python figures/regenerate.py [--out DIR] [--formats png svg]
[--gc +++] [--results JSON]``, the same as ``armangle figures``. The code is
armangle.viz.plots (installed with the package); this script only keeps the checkout's
paths: figures/out/ by default (gitignored), the benchmark from
benchmarks/results/benchmark.json. The README's copies: ``--out docs/figures --formats png``.
"""

import sys
from pathlib import Path

from armangle.viz.plots.regenerate import main

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], HERE / "out", HERE.parent / "benchmarks" / "results" / "benchmark.json"))
