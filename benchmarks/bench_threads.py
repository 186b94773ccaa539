"""Benchmark: batch throughput of the native core on 1 and 2 threads.
``python benchmarks/bench_threads.py --help`` for the options. The code is
armangle.bench.threads (installed with the package); this script only keeps the
checkout's results directory, benchmarks/results/, as the default of ``--out``."""

import sys
from pathlib import Path

from armangle.bench.threads import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "results"))
