"""The paper's arm on its satellite, reaching the paper's target, at the optimal arm
angle and at psi = 0 of the same global configuration, side by side, in the
satellite's frame (origin at its centre of mass). The stick figure joins the arm's
mount, shoulder, elbow, wrist and tip: the origins of DH frames 0-7 from
``armangle.space.dynamics.make_kinematics_function`` at the joints ``armangle.ik`` returns.
The circle is the elbow's path over the self-motion (psi over the full turn; green
where psi is feasible, red where a joint leaves its limits); the dashed line is the
shoulder-wrist axis it turns about. The paper gives no satellite geometry: the box is
the uniform box with the satellite's mass and inertia (edges 2.3 x 1.6 x 1.0 m, along
the inertia's principal axes).
"""

from __future__ import annotations

import sys
from itertools import product
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from armangle import SRSArm
from armangle.viz.plots import data
from armangle.viz.plots import style as st

NAME = "arm_3d"
#: The joints' points along the chain: indices into the DH frame origins 0..7.
CHAIN = (0, 1, 3, 5, 7)
CHAIN_NAMES = ("mount", "shoulder", "elbow", "wrist", "tip")


#: The six faces of a box as corner indices (corner c has coordinates given by its bits).
BOX_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


def _box(ax: Axes3D, size: np.ndarray, axes: np.ndarray) -> None:
    corners = (np.array(list(product((-0.5, 0.5), repeat=3))) * size) @ axes.T
    quads = [corners[list(f)] for f in BOX_FACES]
    ax.add_collection3d(Poly3DCollection(quads, facecolor="0.7", edgecolor="0.3", alpha=0.22, lw=0.8))


def _limits_text(arm: SRSArm, q: np.ndarray) -> str:
    bad = [j + 1 for j in range(7) if not (arm.lower[j] - 1e-9 <= q[j] <= arm.upper[j] + 1e-9)]
    if not bad:
        return "within the joint limits"
    # st.seam_deg: a joint at +-180 deg prints as 180 whichever side round-off puts it on.
    return "outside the limits: " + ", ".join(f"joint {j} at {st.seam_deg(q[j - 1])} deg" for j in bad)


def make() -> Figure:
    """Stick drawings at the optimum and at psi = 0, with the elbow circle and the satellite box."""
    d = data.arm_drawing()
    arm = data.example().robot.arm
    fig = plt.figure(figsize=(13, 6.4), layout="constrained")
    pts_all = np.vstack([d.origins.reshape(-1, 3), d.circle, d.box_size * 0.5, -d.box_size * 0.5])
    centre = 0.5 * (pts_all.max(0) + pts_all.min(0))
    half = 0.5 * (pts_all.max(0) - pts_all.min(0)).max()
    feas = d.circle_feasible
    for n in range(2):
        ax = fig.add_subplot(1, 2, n + 1, projection="3d")
        _box(ax, d.box_size, d.box_axes)
        circle_in = np.where(feas[:, None], d.circle, np.nan)
        circle_out = np.where(~feas[:, None], d.circle, np.nan)
        ax.plot(
            *circle_in.T,
            color=st.FEASIBLE,
            lw=2.2,
            label="elbow circle, feasible $\\psi$",
            gid=f"circle-in-{n}",
        )
        ax.plot(
            *circle_out.T,
            color=st.PAPER,
            lw=2.2,
            label="elbow circle, a joint outside its limits",
            gid=f"circle-out-{n}",
        )
        o = d.origins[n]
        axis = np.stack([o[1], o[5]])
        ax.plot(*axis.T, color="0.3", lw=1, ls="--", label="shoulder-wrist axis")
        chain = o[list(CHAIN)]
        ax.plot(
            *chain.T,
            color=st.OURS,
            lw=4,
            marker="o",
            ms=6,
            mfc="white",
            mec=st.OURS,
            mew=2,
            label="arm: mount, shoulder, elbow, wrist, tip",
            gid=f"arm-{n}",
        )
        ax.scatter(
            *d.target[:3, 3],
            marker="*",
            s=160,
            color=st.OTHER_GC,
            edgecolor="black",
            zorder=5,
            label="target position",
        )
        for name, p in zip(CHAIN_NAMES[1:4], chain[1:4], strict=True):
            ax.text(*(p + np.array([0.0, 0.0, 0.12])), name, fontsize=9)
        st.cube_view(ax, centre, half, elev=18, azim=-28)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        which = "optimal arm angle" if n == 0 else "arm angle 0"
        ax.set_title(
            f"{which}: $\\psi$ = {st.seam_deg(d.arm_angles[n], 2)} deg, GC {data.gc_text(d.gc)}\n"
            f"{_limits_text(arm, d.q[n])}"
        )
        if n == 0:
            handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, frameon=False)
    fig.suptitle(
        "The arm on its satellite (box: the satellite's mass and inertia as a uniform box), reaching "
        "the paper's target; satellite frame"
    )
    return fig


def main(argv: list[str] | None = None, default_out: Path | None = None) -> int:
    """Make this figure alone and save it to ``--out`` (default ``default_out``, else
    style.default_out)."""
    return st.cli(NAME, __doc__, lambda args: make(), argv, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
