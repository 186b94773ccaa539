"""Benchmark: armangle against the IK solvers that install from PyPI, analytic and
iterative, on the iiwa14 preset's kinematics (one combined table per pose set). Needs
``pip install -e ".[peers]"``; ``python benchmarks/peers.py --help`` for the options. The code
is armangle.bench.peers (installed with the package); this script pins numpy's BLAS and numba
to one thread (before they load) and keeps the checkout's results directory,
benchmarks/results/, as the default of ``--out``."""

import os
import sys
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from armangle.bench.peers import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
