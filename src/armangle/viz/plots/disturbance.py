"""Fig. 5c of Zhou et al. 2015: the satellite's attitude disturbance |delta_q| (eq. 4.4)
after the 20 s trapezoidal motion from the mid-range start q_start to the paper's
target, as a function of the final arm angle psi, over the feasible set. The solid
curve is the paper's GC (+,+,+), the dashed one the GC of our global optimum; both are
``armangle.disturbance_curve`` on a 0.25 deg grid (gaps: psi infeasible). Markers: the
optimum of ``armangle.solve`` within GC (+,+,+) and over all 8 GCs, and at the paper's
psi_opt our |delta_q| and the paper's printed one (``armangle.presets.ZHOU2015_PRINTED``;
the paper omits the centres of mass and the start pose, so the values differ; see the
docs/paper.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from armangle import FeasibleArmAngles
from armangle.viz.plots import data
from armangle.viz.plots import style as st

NAME = "fig5c_disturbance"


def _endpoint_text(fs: FeasibleArmAngles, psi: float) -> str:
    """', at the joint-k limit' when psi is an endpoint of the feasible set (else '')."""
    for (lo, hi), (jlo, jhi) in zip(fs, fs.binding.tolist(), strict=True):
        for end, joint in ((lo, jlo), (hi, jhi)):
            if abs(end - psi) < 1e-9 and joint > 0:
                return f",\nat the joint-{joint} limit"
    return ""


def _seam_note(ax: plt.Axes, psi: np.ndarray, value: np.ndarray) -> None:
    """Where a curve runs through psi = +-180 deg (the same arm angle), say so at its piece on
    the right edge, which would otherwise read as a stray stub."""
    if not (np.isfinite(value[0]) and np.isfinite(value[-1])):
        return
    start = int(np.flatnonzero(~np.isfinite(value))[-1]) + 1 if (~np.isfinite(value)).any() else 0
    x0 = float(st.deg(psi[start]))
    ax.annotate(f"continues at $-$180 deg\n(feasible from {x0:.1f} deg through $\\pm$180)",
                xy=(0.5 * (x0 + 180.0), float(value[-1])), xytext=(-14, -34), textcoords="offset points",
                ha="right", fontsize=8, arrowprops={"arrowstyle": "->", "color": "0.3", "lw": 0.8},
                gid="seam-note")


def make() -> Figure:
    """|delta_q| over the feasible psi, with the optima and the paper's psi marked."""
    d = data.disturbance()
    best, best3 = d.solutions.best, d.solutions.best_paper_gc
    where = _endpoint_text(data.feasible(data.PAPER_GC), best3.arm_angle)
    fig, ax = plt.subplots(figsize=(10, 5.2), layout="constrained")
    st.shade_intervals(
        ax, data.feasible(data.PAPER_GC).degrees(), "feasible $\\psi$, GC (+,+,+)", alpha=0.12
    )
    best_set = data.feasible(best.gc)
    for n, (lo, hi) in enumerate(best_set.degrees()):
        ax.axvspan(lo, hi, facecolor="none", edgecolor=st.OTHER_GC, hatch="//", alpha=0.35, lw=0,
                   label=f"feasible $\\psi$, GC {data.gc_text(best.gc)}" if n == 0 else None,
                   gid=f"feasible-best-{n}")
    ax.plot(
        st.deg(d.paper_gc.arm_angle),
        d.paper_gc.delta_q_norm,
        color=st.OURS,
        lw=2,
        label=f"GC {data.gc_text(data.PAPER_GC)} (the paper's)",
        gid="curve-paper-gc",
    )
    ax.plot(
        st.deg(d.best_gc.arm_angle),
        d.best_gc.delta_q_norm,
        color=st.OTHER_GC,
        lw=1.6,
        ls="--",
        label=f"GC {data.gc_text(best.gc)} (our global optimum's)",
        gid="curve-best-gc",
    )
    ax.plot(
        st.deg(best3.arm_angle),
        best3.objective,
        "o",
        ms=9,
        color=st.OURS,
        mec="black",
        gid="opt-paper-gc",
        label=f"our optimum in GC (+,+,+): $\\psi$ = {st.deg(best3.arm_angle):.2f} deg, "
        f"|$\\delta q$| = {best3.objective:.4f}{where}",
    )
    ax.plot(
        st.deg(best.arm_angle),
        best.objective,
        "*",
        ms=15,
        color=st.OTHER_GC,
        mec="black",
        gid="opt-global",
        label=f"global optimum, GC {data.gc_text(best.gc)}: $\\psi$ = {st.deg(best.arm_angle):.2f} deg, "
        f"|$\\delta q$| = {best.objective:.4f}",
    )
    x_paper = float(st.deg(d.paper_psi))
    ax.axvline(x_paper, color=st.PAPER, lw=1, ls=":")
    ax.plot(
        x_paper,
        d.at_paper_psi.delta_q_norm[0],
        "s",
        ms=8,
        color=st.PAPER,
        mec="black",
        gid="ours-at-paper-psi",
        label=f"ours at the paper's $\\psi_{{opt}}$ = {x_paper:.3f} deg: |$\\delta q$| = "
        f"{d.at_paper_psi.delta_q_norm[0]:.4f}",
    )
    ax.plot(
        x_paper,
        d.paper_delta_q,
        "X",
        ms=10,
        color="white",
        mec=st.PAPER,
        mew=2,
        gid="paper-value",
        label=f"paper's printed |$\\delta q$| there: {d.paper_delta_q}",
    )
    _seam_note(ax, d.best_gc.arm_angle, d.best_gc.delta_q_norm)
    _seam_note(ax, d.paper_gc.arm_angle, d.paper_gc.delta_q_norm)
    st.psi_axis(ax)
    ax.set_ylim(bottom=0)
    ax.set_ylabel(r"satellite attitude disturbance |$\delta q$| [-]")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    ax.set_title(
        "Fig. 5c: satellite attitude disturbance |$\\delta q$| (eq. 4.4) vs. final arm angle, "
        "paper's target, start q_start = mid-range"
    )
    return fig


def main(argv: list[str] | None = None, default_out: Path | None = None) -> int:
    """Make this figure alone and save it to ``--out`` (default ``default_out``, else
    style.default_out)."""
    return st.cli(NAME, __doc__, lambda args: make(), argv, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
