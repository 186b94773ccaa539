"""Fig. 3 of Zhou et al. 2015: the shapes a joint angle theta_i(psi) can take over the
self-motion, one panel per type as the paper's caption lists them (a-h): monotonic
(tan type, covering the circle once), tan singular (a jump by 180 deg where numerator
and denominator vanish together), cyclic (tan or cos type, oscillating), and cos
singular (|theta| touching 0, a corner). Each panel is a pose of the zhou2015 arm
found by a seeded search (``profile_search.profile_panels``): FK of random joint vectors, with
theta_2 or theta_6 set to 0 for the singular types, classified from the library's own
coefficients (``armangle.arm.plane.joint_coefficients``); the curve is ``armangle.ik`` of that
pose in its own GC. The dotted line marks the arm angle of the joint vector the pose
came from (the singular point in c, d, g, h). Joint limits are not drawn: the types
are a property of the kinematics alone.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from armangle.viz.plots import data, profile_search
from armangle.viz.plots import style as st

NAME = "fig3_profile_types"


def _lone(y: np.ndarray) -> list[int]:
    """Indices of points with NaN on both sides (drawn as dots)."""
    finite = np.isfinite(y)
    prev = np.r_[False, finite[:-1]]
    nxt = np.r_[finite[1:], False]
    return list(np.flatnonzero(finite & ~prev & ~nxt))


def make() -> Figure:
    """Eight panels, one per profile type of the paper's Fig. 3."""
    panels = profile_search.profile_panels()
    fig, axes = plt.subplots(2, 4, figsize=(13, 7.6), sharex=True, layout="constrained")
    for p, ax in zip(panels, axes.flat, strict=True):
        x, y = st.deg(p.arm_angle), st.deg(p.theta)
        singular = p.kind in (profile_search.TAN_SINGULAR, profile_search.COS_SINGULAR)
        # The curve is broken at a tan-singular point (theta flips by 180 deg across it), and
        # ik's value at the point itself is drawn alone: profile_search.singular_value, ik at
        # exactly that arm angle, where only theta_1 + theta_3 (theta_5 + theta_7) is fixed and
        # ik takes the split continuous with the lower arm angles (its documented rule).
        if p.kind == profile_search.TAN_SINGULAR:
            y = np.where(np.abs(x - st.deg(p.singular_psi)) < 1e-9, np.nan, y)
        xs, ys = st.break_jumps(x, y, 90.0)
        (line,) = ax.plot(xs, ys, color=st.OURS, lw=2, marker="o", ms=4, markevery=_lone(ys))
        line.set_gid(f"profile-{p.letter}")
        if p.kind == profile_search.TAN_SINGULAR:
            ax.plot(st.deg(p.singular_psi), st.deg(profile_search.singular_value(p)), "o", ms=6,
                    color="white", mec=st.OURS, mew=2, zorder=5, gid=f"singular-{p.letter}")
        ax.axvline(st.deg(p.singular_psi), color=st.PAPER if singular else st.LIMIT, lw=1.2, ls=":")
        ax.set_ylim(-190, 190)
        ax.set_yticks(np.arange(-180, 181, 90))
        ax.set_ylabel(rf"$\theta_{p.joint + 1}$ [deg]")
        st.psi_axis(ax)
        ax.set_xticks(np.arange(-180, 181, 90))
        ax.tick_params(labelbottom=True)
        ax.set_title(
            f"({p.letter}) {p.name}\n" + rf"$\theta_{p.joint + 1}$, GC {data.gc_text(p.gc)}", loc="left"
        )
    handles = [
        plt.Line2D(
            [],
            [],
            color=st.OURS,
            lw=2,
            label=r"$\theta_i(\psi)$ (armangle.ik; breaks: wrap at $\pm$180 deg "
            "or a 180 deg flip)",
        ),
        plt.Line2D(
            [], [], color=st.PAPER, lw=1.2, ls=":", label=r"singular $\psi$ ($\theta_2$ or $\theta_6$ = 0)"
        ),
        plt.Line2D(
            [], [], color=st.LIMIT, lw=1.2, ls=":", label=r"$\psi$ of the joint vector the pose came from"
        ),
        plt.Line2D(
            [], [], color="white", mec=st.OURS, mew=2, ls="", marker="o", ms=6,
            label="ik's value at the singular point itself (the split continuous from below)",
        ),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=2, frameon=False)
    fig.suptitle(
        "Fig. 3: profile types of a joint angle over the arm angle (zhou2015 arm, constructed poses)"
    )
    return fig


def main(argv: list[str] | None = None, default_out: Path | None = None) -> int:
    """Make this figure alone and save it to ``--out`` (default ``default_out``, else
    style.default_out)."""
    return st.cli(NAME, __doc__, lambda args: make(), argv, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
