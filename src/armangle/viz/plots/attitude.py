"""The satellite's attitude during the 20 s trapezoidal joint motion (3 s accelerating,
3 s decelerating) from the mid-range start q_start to the paper's target, for four
final joint vectors: the minimal-disturbance arm angle (``armangle.solve`` over all 8
GCs), the joint-limit-avoiding arm angle (``solve(..., "joint_limits")``), the full
7-joint IPOPT solution from q_start as its one initial guess
(``armangle.space.baseline.ipopt_full(..., 0, hessian="exact")``), and ours at the paper's
psi_opt in GC (+,+,+) (``armangle.ik``), the run the paper's printed final attitude belongs to.
Roll, pitch and yaw (R = Rz(yaw) Ry(pitch) Rx(roll), ``armangle.space.motion.rpy_from_quaternion``)
of ``armangle.space.disturbance.attitude_history``, in degrees; the legend gives each final
|delta_q|, and the x marks at t = 20 s are the paper's printed final attitude
(``armangle.presets.ZHOU2015_PRINTED``), whose angle convention the paper does not state.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from armangle.presets import ZHOU2015_PRINTED
from armangle.viz.plots import data
from armangle.viz.plots import style as st

NAME = "base_attitude"
COLORS = (st.OTHER_GC, st.LIMIT_AVOID, st.IPOPT, st.PAPER)
STYLES = ("-", "--", "-.", ":")


def make() -> Figure:
    """Roll, pitch, yaw of the satellite over time for the four final joint vectors."""
    d = data.attitude()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.8), sharex=True, layout="constrained")
    names = ("roll", "pitch", "yaw")
    paper_label = (
        f"paper's final attitude, at its own $\\psi_{{opt}}$ = {ZHOU2015_PRINTED.psi_opt_deg} deg "
        "(angle convention unstated)"
    )
    for k, ax in enumerate(axes):
        for n, run in enumerate(d.runs):
            label = (
                f"{run.label}: GC {data.gc_text(run.gc)}, $\\psi$ = {st.deg(run.arm_angle):.1f} deg, "
                f"|$\\delta q$| = {run.delta_q_norm:.4f}"
            )
            ax.plot(
                run.times,
                st.deg(run.rpy[:, k]),
                color=COLORS[n],
                ls=STYLES[n],
                lw=2,
                label=label if k == 0 else None,
                gid=f"run{n}-{names[k]}",
            )
        ax.plot(
            d.profile.duration,
            ZHOU2015_PRINTED.attitude_deg[k],
            "x",
            color=st.PAPER,
            ms=10,
            mew=2,
            label=paper_label if k == 0 else None,
            gid=f"paper-{names[k]}",
        )
        for t in d.profile.phase_times[1:-1]:
            ax.axvline(t, color="0.5", lw=0.8, ls=":")
        ax.axhline(0, color="0.3", lw=0.6)
        ax.set_xlim(0, d.profile.duration + 0.8)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"satellite {names[k]} [deg]")
        ax.set_title(f"{names[k]}", loc="left")
    fig.legend(loc="outside lower center", ncol=2, frameon=False)
    fig.suptitle(
        "Satellite attitude during the 20 s trapezoidal motion (dotted: end of acceleration, "
        "start of deceleration), paper's target"
    )
    return fig


def main(argv: list[str] | None = None, default_out: Path | None = None) -> int:
    """Make this figure alone and save it to ``--out`` (default ``default_out``, else
    style.default_out)."""
    return st.cli(NAME, __doc__, lambda args: make(), argv, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
