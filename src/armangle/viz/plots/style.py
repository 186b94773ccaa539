"""Shared look of the figures, the save helper (headless: the Agg backend), and where
figures go by default: figures/out/ of the source checkout when armangle is imported
from one (an editable install, :func:`armangle.bench.common.checkout_root`), else
./armangle-figures/ in the current directory."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")  # headless, whatever MPLBACKEND says

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

if TYPE_CHECKING:
    from mpl_toolkits.mplot3d.axes3d import Axes3D

from armangle.arm import configurations  # noqa: E402
from armangle.bench import common as bench_common  # noqa: E402

#: Default output directory outside a source checkout (relative to the current directory).
INSTALLED_OUT = Path("armangle-figures")
FORMATS = ("png", "svg")
DPI = 100

#: One colour per role, used the same way in every figure.
FEASIBLE = "#2ca02c"
LIMIT = "#7f7f7f"
OURS = "#1f77b4"
OTHER_GC = "#ff7f0e"
PAPER = "#d62728"
IPOPT = "#9467bd"
LIMIT_AVOID = "#8c564b"

plt.rcParams.update(
    {
        "font.size": 10,
        "axes.titlesize": 11,
        "axes.labelsize": 10,
        "legend.fontsize": 9,
        "figure.titlesize": 13,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "savefig.dpi": DPI,
        "svg.hashsalt": "armangle",
        "svg.fonttype": "none",
    }
)


def default_out() -> Path:
    """Where the figures go by default: the checkout's figures/out/ (gitignored), else
    ./armangle-figures/."""
    root = bench_common.checkout_root()
    return root / "figures" / "out" if root is not None else Path.cwd() / INSTALLED_OUT


def deg(x: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Radians to degrees."""
    return np.degrees(x)


def seam_deg(angle: float, decimals: int = 0) -> str:
    """An angle [rad] as degrees with ``decimals`` decimals, printed the same way on both sides
    of the +-180 deg seam: the value as printed is taken in (-180, 180], so -pi and pi, and
    anything that rounds to either, both print as 180 (and -0 as 0)."""
    value = round(float(np.degrees(angle)), decimals)
    value = (value + 180.0) % 360.0 - 180.0  # [-180, 180)
    if value <= -180.0 + 0.5 * 10.0 ** -decimals:
        value = 180.0
    return f"{value + 0.0:.{decimals}f}"  # + 0.0: no "-0"


def break_jumps(
    x: NDArray[np.float64], y: NDArray[np.float64], jump: float, alone: Sequence[int] = ()
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Insert a NaN between consecutive points whose y differs by more than ``jump``, so
    that a line plot does not draw the wrap at +-180 deg (or a singular flip) as a
    vertical stroke; the points at indices ``alone`` are cut off on both sides. The
    original points are all kept, in order."""
    cuts = set((np.flatnonzero(np.abs(np.diff(y)) > jump) + 1).tolist())
    for i in alone:
        cuts.update((int(i), int(i) + 1))
    cut = np.array(sorted(c for c in cuts if 0 < c < len(y)), dtype=int)
    return np.insert(x.astype(float), cut, np.nan), np.insert(y.astype(float), cut, np.nan)


def psi_axis(ax: plt.Axes, label: str = r"arm angle $\psi$ [deg]") -> None:
    """x axis over (-180, 180] deg with ticks every 60 deg."""
    ax.set_xlim(-180, 180)
    ax.set_xticks(np.arange(-180, 181, 60))
    ax.set_xlabel(label)


def cube_view(ax: Axes3D, centre: NDArray[np.float64], half: float, elev: float, azim: float) -> None:
    """A 3-D axes as the cube of half-width ``half`` [m] around ``centre``, with equal scales,
    seen orthographically from (elev, azim) [deg]."""
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elev, azim=azim)
    ax.set_proj_type("ortho")


def shade_intervals(
    ax: plt.Axes,
    intervals_deg: Sequence[tuple[float, float]],
    label: str | None = None,
    color: str = FEASIBLE,
    alpha: float = 0.15,
    gid: str = "feasible",
) -> None:
    """Vertical spans over the given psi intervals [deg], one legend entry."""
    for n, (lo, hi) in enumerate(intervals_deg):
        span = ax.axvspan(lo, hi, color=color, alpha=alpha, lw=0, label=label if n == 0 else None)
        span.set_gid(f"{gid}-{n}")


def save(fig: Figure, out: Path, name: str, formats: Sequence[str] = FORMATS) -> list[Path]:
    """Write ``out/name.<fmt>`` for each format; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in formats:
        path = out / f"{name}.{fmt}"
        fig.savefig(path, format=fmt, metadata={"Date": None} if fmt == "svg" else None)
        paths.append(path)
    plt.close(fig)
    return paths


def parse_gc(text: str) -> tuple[int, int, int]:
    """'+-+' -> (1, -1, 1), for ``--gc``."""
    try:
        return configurations.parse_gc(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def cli(
    name: str,
    doc: str | None,
    build: Callable[[argparse.Namespace], Figure | None],
    argv: Sequence[str] | None = None,
    extra: Callable[[argparse.ArgumentParser], None] | None = None,
    default: Path | None = None,
) -> int:
    """The ``main()`` of one figure module: ``--out DIR`` (default ``default``, else
    :func:`default_out`), ``--formats`` and the module's own options (``extra``);
    ``build(args)`` makes the figure."""
    parser = argparse.ArgumentParser(description=(doc or name).strip().splitlines()[0])
    out = default if default is not None else default_out()
    parser.add_argument("--out", type=Path, default=out, help=f"output directory (default {out})")
    parser.add_argument("--formats", nargs="+", default=list(FORMATS), choices=FORMATS)
    if extra is not None:
        extra(parser)
    args = parser.parse_args(argv)
    fig = build(args)
    if fig is None:
        return 0
    for path in save(fig, args.out, name, args.formats):
        print(path)
    return 0
