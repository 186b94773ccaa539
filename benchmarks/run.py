"""Benchmark: the paper's claim, the arm-angle method against full 7-joint IPOPT, the
same as ``armangle bench``; ``python benchmarks/run.py --help`` for the options. The
code is armangle.bench.run (installed with the package); this script only keeps the
checkout's results directory, benchmarks/results/, as the default of ``--out``."""

import sys
from pathlib import Path

from armangle.bench.run import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
