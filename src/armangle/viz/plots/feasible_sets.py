"""Fig. 5b of Zhou et al. 2015: for the paper's target, the arm angles psi at which each
joint alone is within its limits, and their intersection (the feasible set), as bars
over (-180, 180] deg, in one global configuration (default the paper's (+,+,+)). Ours
(``feasible_arm_angles(...).per_joint`` and the set itself, exact) are the solid
bars; the paper's printed intervals (``armangle.presets.ZHOU2015_PRINTED``) are the hatched bars
under them. Endpoints that are not +-180 are written on the bars; where ours and the
paper's differ, the difference is visible at a glance (joint 5 keeps
[131.1, 180] deg, which the paper drops, so the feasible set has a third piece).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from armangle.viz.plots import data
from armangle.viz.plots import style as st

NAME = "fig5b_feasible_sets"
BAR = 0.34


Pairs = Sequence[tuple[float, float]]


def _bars(ax: plt.Axes, row: float, pairs: Pairs, color: str, gid: str, hatch: str | None = None,
          alpha: float = 0.85) -> None:
    for n, (lo, hi) in enumerate(pairs):
        (rect,) = ax.barh(
            row,
            hi - lo,
            left=lo,
            height=BAR,
            color=color if hatch is None else "white",
            edgecolor=color,
            hatch=hatch,
            alpha=alpha,
            lw=1.2,
        )
        rect.set_gid(f"{gid}-{n}")


def _endpoints(ax: plt.Axes, row: float, pairs: Pairs, color: str, solid: bool) -> None:
    """Write the endpoints that are not +-180 at the ends inside a wide bar; for a
    narrow bar, both as one label beside it, towards the other bar of the row
    (below ours, above the paper's), on a white ground."""
    box = {"facecolor": "white", "edgecolor": "none", "pad": 0.5, "alpha": 0.9}
    weight = "bold" if solid else None
    for lo, hi in pairs:
        if hi - lo < 30.0:
            ax.text(
                0.5 * (lo + hi),
                row + (-1 if solid else 1) * (BAR / 2 + 0.02),
                f"{lo:.2f} to {hi:.2f}",
                ha="center",
                va="center",
                fontsize=8,
                bbox=box,
                color=color,
                fontweight=weight,
            )
            continue
        for value, side in ((lo, -1), (hi, 1)):
            if abs(abs(value) - 180.0) < 1e-6:
                continue
            ax.text(
                value - side * 1.0,
                row,
                f"{value:.2f}",
                ha="right" if side > 0 else "left",
                va="center",
                fontsize=8,
                bbox=None if solid else box,
                color="white" if solid else color,
                fontweight=weight,
            )


def make(gc: tuple[int, int, int] = data.PAPER_GC) -> Figure:
    """Per-joint feasible psi sets and their intersection, ours against the paper's."""
    d = data.feasible_bars(gc)
    labels = [f"joint {j + 1}" for j in range(7)] + ["feasible set\n(intersection)"]
    fig, ax = plt.subplots(figsize=(13, 6.2), layout="constrained")
    for k in range(8):
        row = 7 - k
        color = st.FEASIBLE if k == 7 else st.OURS
        _bars(ax, row + BAR / 2 + 0.02, d.ours[k], color, f"ours-{k + 1}")
        _endpoints(ax, row + BAR / 2 + 0.02, d.ours[k], color, solid=True)
        _bars(ax, row - BAR / 2 - 0.02, d.paper[k], st.PAPER, f"paper-{k + 1}", hatch="//", alpha=0.6)
        _endpoints(ax, row - BAR / 2 - 0.02, d.paper[k], st.PAPER, solid=False)
    ax.axhline(0.5, color="black", lw=0.8)
    ax.set_yticks(range(8), labels[::-1])
    ax.set_ylim(-0.6, 7.6)
    ax.grid(axis="y", visible=False)
    st.psi_axis(ax)
    ax.set_xticks(range(-180, 181, 30))
    handles = [
        Patch(color=st.OURS, alpha=0.85, label="ours, one joint within its limits (exact)"),
        Patch(color=st.FEASIBLE, alpha=0.85, label="ours, all joints within limits"),
        Patch(
            facecolor="white",
            edgecolor=st.PAPER,
            hatch="//",
            alpha=0.6,
            label="paper's printed intervals (Sect. 6)",
        ),
    ]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, frameon=False)
    ax.set_title(
        f"Fig. 5b: feasible arm angles of each joint and their intersection, "
        f"paper's target, GC {data.gc_text(gc)}"
    )
    return fig


def main(argv: list[str] | None = None, default_out: Path | None = None) -> int:
    """Make this figure alone and save it to ``--out`` (default ``default_out``, else
    style.default_out)."""
    def extra(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--gc", type=st.parse_gc, default=data.PAPER_GC, help="GC, e.g. +++ (default)")

    return st.cli(NAME, __doc__, lambda args: make(args.gc), argv, extra, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
