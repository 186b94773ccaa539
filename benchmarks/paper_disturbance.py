"""Benchmark: the paper's example, |delta_q| over the feasible arm angles of GC (+,+,+).
``python benchmarks/paper_disturbance.py --help`` for the options. The code is
armangle.bench.paper_disturbance (installed with the package); this script only keeps the
checkout's results directory, benchmarks/results/, as the default of ``--out``."""

import sys
from pathlib import Path

from armangle.bench.paper_disturbance import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
