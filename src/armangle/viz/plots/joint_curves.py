"""Fig. 5a of Zhou et al. 2015: the seven joint angles theta_i as functions of the arm
angle psi for the paper's target, one panel per joint, in one global configuration
(default the paper's (+,+,+); ``--gc +-+`` for another). The joints come from
``armangle.ik`` on a 0.1 deg psi grid; the grey bands are the joint ranges outside the
limits, and the green spans are the exact feasible set of ``feasible_arm_angles`` (all
seven joints within their limits), with its endpoints listed in the last panel.
Wraps of a tan-type joint at +-180 deg are drawn as breaks, not vertical strokes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from armangle.viz.plots import data
from armangle.viz.plots import style as st

NAME = "fig5a_joint_curves"


def make(gc: tuple[int, int, int] = data.PAPER_GC) -> Figure:
    """theta_i(psi) for the seven joints, limits as bands, feasible psi shaded."""
    d = data.joint_curves(gc)
    x = st.deg(d.arm_angle)
    spans = d.feasible.degrees()
    fig, axes = plt.subplots(4, 2, figsize=(10, 11), sharex=True, layout="constrained")
    for j, ax in enumerate(axes.flat[:7]):
        lo, hi = st.deg(d.lower[j]), st.deg(d.upper[j])
        ax.axhspan(-200, lo, color=st.LIMIT, alpha=0.3, lw=0)
        ax.axhspan(hi, 200, color=st.LIMIT, alpha=0.3, lw=0)
        st.shade_intervals(ax, spans, alpha=0.18)
        xs, ys = st.break_jumps(x, st.deg(d.q[:, j]), 90.0)
        (line,) = ax.plot(xs, ys, color=st.OURS, lw=1.8)
        line.set_gid(f"theta{j + 1}")
        outside = np.where((ys < lo) | (ys > hi), ys, np.nan)
        ax.plot(xs, outside, color=st.PAPER, lw=2.2, gid=f"theta{j + 1}-outside")
        ax.set_ylim(-190, 190)
        ax.set_yticks(np.arange(-180, 181, 90))
        ax.set_ylabel(rf"$\theta_{j + 1}$ [deg]")
        ax.set_title(f"joint {j + 1}: limits [{lo:.0f}, {hi:.0f}] deg", loc="left")
        st.psi_axis(ax)
        ax.tick_params(labelbottom=j >= 5)
        ax.set_xlabel(r"arm angle $\psi$ [deg]" if j >= 5 else "")
    key = axes.flat[7]
    key.axis("off")
    handles = [
        plt.Line2D([], [], color=st.OURS, lw=1.8, label=r"$\theta_i(\psi)$ (armangle.ik)"),
        plt.Line2D([], [], color=st.PAPER, lw=2.2, label=r"$\theta_i(\psi)$ outside its limits"),
        Patch(color=st.LIMIT, alpha=0.3, label="outside the joint limits"),
        Patch(color=st.FEASIBLE, alpha=0.18, label="feasible $\\psi$ (all joints within limits)"),
    ]
    key.legend(handles=handles, loc="upper left", frameon=False, fontsize=10)
    text = "\n".join(f"[{lo:8.3f}, {hi:8.3f}]" for lo, hi in spans) or "empty"
    key.text(
        0.02,
        0.45,
        f"feasible $\\psi$, GC {data.gc_text(gc)} [deg]:\n{text}",
        transform=key.transAxes,
        va="top",
        family="monospace",
        fontsize=10,
    )
    fig.suptitle(f"Fig. 5a: joint angles vs. arm angle, paper's target, GC {data.gc_text(gc)}")
    return fig


def main(argv: list[str] | None = None, default_out: Path | None = None) -> int:
    """Make this figure alone and save it to ``--out`` (default ``default_out``, else
    style.default_out)."""
    def extra(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--gc", type=st.parse_gc, default=data.PAPER_GC, help="GC, e.g. +++ (default)")

    return st.cli(NAME, __doc__, lambda args: make(args.gc), argv, extra, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
