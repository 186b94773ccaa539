"""One figure alone: ``python figures/fig_plan_attitude.py [--out DIR]``: the paper's case
planned from its singular q_start to T_d, and the satellite's attitude along the plan. The code
is armangle.viz.plots.plan_attitude; the default directory is the checkout's figures/out/."""

import sys
from pathlib import Path

from armangle.viz.plots.plan_attitude import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], default_out=Path(__file__).resolve().parent / "out"))
