"""The manoeuvre as an animation (``armangle animate``): the arm on its satellite, one panel
per final joint vector side by side (the minimal-disturbance arm angle, the comparison
arm angles, IPOPT's solution: :func:`armangle.space.manoeuvre.manoeuvre`), and the satellite's
roll, pitch and yaw over time beneath, with a cursor at the frame's time.

Each panel is drawn in the satellite's start frame, as the viewer draws it
(:func:`armangle.space.manoeuvre.run_frames`): the satellite turns about its centre of mass (the
uniform box of its mass and inertia, :func:`armangle.viz.scene.satellite_box`), the arm's
stick figure joins the mount, shoulder, elbow, wrist and flange, and the dotted lines are
the tool's path and the path of the tip of the satellite's x axis so far. Frames are
rendered headless (Agg) and written by imageio: a GIF (Pillow) or an MP4 (imageio-ffmpeg,
which ships its own ffmpeg), by the file's suffix.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from itertools import product
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from numpy.typing import NDArray

from armangle import SpaceRobot, gc_label
from armangle.exceptions import InvalidArgumentError, MissingDependencyError
from armangle.space.manoeuvre import ManoeuvreRun, base_poses, run_frames
from armangle.viz.plots import style as st
from armangle.viz.plots.arm_3d import BOX_FACES
from armangle.viz.scene import CHAIN, satellite_box

__all__ = ["FORMATS", "check_writer", "frames", "write_animation"]

#: The formats by suffix.
FORMATS = (".gif", ".mp4")
#: The default pixels per inch, and the font sizes [pt] of the tick labels (3-D panels and
#: time plots), axis labels and titles: at DPI, 7.5 pt is 8.3 px, the least legible size.
DPI = 80
FONT = {"ticks": 7.5, "labels": 8.0, "titles": 8.5}
COLORS = (st.OURS, st.PAPER, st.IPOPT, st.LIMIT_AVOID, st.OTHER_GC)


def _samples(run: ManoeuvreRun, n_frames: int) -> NDArray[np.int64]:
    """Indices of ``n_frames`` samples of the run's time grid, evenly spaced in time."""
    t = np.linspace(run.times[0], run.times[-1], n_frames)
    return np.searchsorted(run.times, t - 1e-12).clip(0, run.times.size - 1)


def _figure(robot: SpaceRobot, runs: Sequence[ManoeuvreRun],
            size: tuple[float, float]) -> tuple[Figure, dict]:
    """The figure and every artist that changes from frame to frame."""
    fig = plt.figure(figsize=size, layout="constrained")
    grid = fig.add_gridspec(2, len(runs), height_ratios=(2.2, 1))
    edges, axes = satellite_box(robot)
    corners = (np.array(list(product((-0.5, 0.5), repeat=3))) * edges) @ axes.T
    every = np.concatenate([run_frames(robot, r)[:, list(CHAIN), :3, 3].reshape(-1, 3) for r in runs])
    every = np.vstack([every, corners])
    centre, half = 0.5 * (every.max(0) + every.min(0)), 0.5 * (every.max(0) - every.min(0)).max()
    art: dict = {"box": [], "arm": [], "tool": [], "axis": [], "needle": [], "cursor": [], "corners": corners}
    for n, run in enumerate(runs):
        ax = fig.add_subplot(grid[0, n], projection="3d")
        box = Poly3DCollection([corners[list(f)] for f in BOX_FACES], facecolor="0.7", edgecolor="0.3",
                               alpha=0.25, lw=0.6)
        ax.add_collection3d(box)
        color = COLORS[n % len(COLORS)]
        (arm,) = ax.plot([], [], [], color=color, lw=3, marker="o", ms=4, mfc="white")
        (tool,) = ax.plot([], [], [], color=color, lw=1, ls=":")
        (axis,) = ax.plot([], [], [], color="0.35", lw=1, ls=":")
        (needle,) = ax.plot([], [], [], color="0.35", lw=1.5)
        st.cube_view(ax, centre, half, elev=20, azim=-35)
        ax.set_box_aspect((1, 1, 1), zoom=0.88)  # room for the z label beside the next panel
        ax.tick_params(labelsize=FONT["ticks"], pad=-2)
        ax.locator_params(nbins=4)
        for name in "xyz":
            getattr(ax, f"set_{name}label")(f"{name} [m]", fontsize=FONT["labels"], labelpad=-6)
        ax.set_title(f"{run.label}\n$\\psi$ = {st.seam_deg(run.arm_angle, 1)} deg, GC {gc_label(run.gc)}, "
                     f"$|\\delta q|$ = {run.delta_q_norm:.4f}", fontsize=FONT["titles"], color=color)
        art["box"].append(box)
        art["arm"].append(arm)
        art["tool"].append(tool)
        art["axis"].append(axis)
        art["needle"].append(needle)
    sub = grid[1, :].subgridspec(1, 3)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        ax = fig.add_subplot(sub[0, k])
        for n, run in enumerate(runs):
            ax.plot(run.times, st.deg(run.rpy[:, k]), color=COLORS[n % len(COLORS)], lw=1.5,
                    label=run.label if k == 0 else None)
        # The cursor, drawn over the curves, with the time axis padded so that it stands
        # clear of the frame at t = 0 and at the end.
        art["cursor"].append(ax.axvline(0.0, color="black", lw=1.4, zorder=5))
        span = runs[0].times[-1] - runs[0].times[0]
        ax.set_xlim(runs[0].times[0] - 0.04 * span, runs[0].times[-1] + 0.04 * span)
        ax.set_xlabel("time [s]", fontsize=FONT["labels"])
        ax.set_ylabel(f"{name} [deg]", fontsize=FONT["labels"])
        ax.tick_params(labelsize=FONT["ticks"])
    fig.legend(loc="outside lower center", ncol=len(runs), frameon=False, fontsize=FONT["labels"])
    art["title"] = fig.suptitle("", fontsize=FONT["titles"] + 1)
    return fig, art


def frames(robot: SpaceRobot, runs: Sequence[ManoeuvreRun], n_frames: int = 40,
           size: tuple[float, float] = (10.0, 6.0), dpi: int = DPI) -> Iterator[NDArray[np.uint8]]:
    """The animation's frames as RGB images, shape (height, width, 3), each at an even size.

    Args:
        robot: The space robot of the runs.
        runs: The runs (e.g. :func:`armangle.space.manoeuvre.manoeuvre`), one panel each; all on
            the same time grid.
        n_frames: Frames, evenly spaced in time from start to end (at least 2).
        size: Figure size [in].
        dpi: Pixels per inch.
    """
    if n_frames < 2 or not runs:
        raise InvalidArgumentError("n_frames/runs", (n_frames, len(runs)),
                                   "at least 2 frames of at least one run")
    fig, art = _figure(robot, runs, size)
    fig.set_dpi(dpi)
    along = [run_frames(robot, r) for r in runs]
    tools = [(f[:, 7] @ robot.arm.tool_transform)[:, :3, 3] for f in along]
    try:
        for i in _samples(runs[0], n_frames):
            for n, run in enumerate(runs):
                base = base_poses(run.quaternions[: i + 1])
                chain = along[n][i][list(CHAIN), :3, 3]
                art["arm"][n].set_data_3d(*chain.T)
                art["tool"][n].set_data_3d(*tools[n][: i + 1].T)
                tip = base[:, :3, 0] * (1.2 * np.abs(art["corners"]).max())
                art["axis"][n].set_data_3d(*tip.T)
                art["needle"][n].set_data_3d(*np.stack([np.zeros(3), tip[-1]]).T)
                corners = art["corners"] @ base[-1, :3, :3].T
                art["box"][n].set_verts([corners[list(f)] for f in BOX_FACES])
            for cursor in art["cursor"]:
                cursor.set_xdata([runs[0].times[i]] * 2)
            art["title"].set_text(f"{robot.name}: trapezoidal motion from q_start, "
                                  f"t = {runs[0].times[i]:5.1f} s "
                                  "(dotted: the tool's path and the satellite's x axis)")
            fig.canvas.draw()
            image = np.asarray(fig.canvas.buffer_rgba())[..., :3]  # type: ignore[attr-defined]
            yield np.ascontiguousarray(image[: image.shape[0] // 2 * 2, : image.shape[1] // 2 * 2])
    finally:
        plt.close(fig)


def check_writer(path: str | Path) -> Path:
    """``path`` as a Path, once its suffix is one of :data:`FORMATS` and its writer is installed.

    Raises:
        InvalidArgumentError: Another suffix.
        MissingDependencyError: imageio (or imageio-ffmpeg for an MP4) is not installed.
    """
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise InvalidArgumentError("path", str(out), f"a file ending in {' or '.join(FORMATS)}")
    try:
        import imageio.v2  # noqa: F401

        if suffix == ".mp4":
            import imageio_ffmpeg  # noqa: F401
    except ImportError as err:
        raise MissingDependencyError(err.name or "imageio", "viewer") from None
    return out


def write_animation(path: str | Path, robot: SpaceRobot, runs: Sequence[ManoeuvreRun], *, n_frames: int = 40,
                    fps: float = 8.0, size: tuple[float, float] = (10.0, 6.0), dpi: int = DPI) -> Path:
    """Render :func:`frames` and write them to ``path``: a GIF (looping) or an MP4, by suffix.

    Args:
        path: Output file, ending in .gif or .mp4.
        robot: The space robot.
        runs: The runs, one panel each.
        n_frames: Frames (the GIF's size grows with them).
        fps: Frames per second of the file.
        size: Figure size [in].
        dpi: Pixels per inch.

    Raises:
        InvalidArgumentError: Another suffix.
        MissingDependencyError: imageio (or imageio-ffmpeg for an MP4) is not installed.
    """
    out = check_writer(path)
    import imageio.v2 as imageio

    suffix = out.suffix.lower()
    options: dict = ({"duration": 1000.0 / fps, "loop": 0} if suffix == ".gif"
                     else {"fps": fps, "codec": "libx264", "macro_block_size": 2})
    out.parent.mkdir(parents=True, exist_ok=True)
    with imageio.get_writer(out, mode="I", **options) as writer:
        for image in frames(robot, runs, n_frames, size, dpi):
            writer.append_data(image)
    return out
