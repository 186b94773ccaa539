"""One figure alone: ``python figures/fig_arm_3d.py [--out DIR] [--formats png svg]``. The
code is armangle.viz.plots.arm_3d (installed with the package); the default directory is
the checkout's figures/out/ (gitignored)."""

import sys
from pathlib import Path

from armangle.viz.plots.arm_3d import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "out"))
