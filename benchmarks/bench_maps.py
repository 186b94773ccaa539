"""Benchmark: capability-map throughput serial, on 1 and 2 dask workers, and the 0.05 m iiwa14
map end to end. The code is armangle.bench.maps; this script sets one thread per process
before numpy loads and keeps benchmarks/results/ as the default of ``--out``."""

import os
import sys
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

from armangle.bench.maps import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
