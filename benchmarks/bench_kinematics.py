"""Benchmark: speed of the kinematic core.
``python benchmarks/bench_kinematics.py --help`` for the options. The code is
armangle.bench.kinematics (installed with the package); this script only keeps the
checkout's results directory, benchmarks/results/, as the default of ``--out``."""

import sys
from pathlib import Path

from armangle.bench.kinematics import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
