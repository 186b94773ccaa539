"""Regenerate every figure into one directory, headless: the paper's Fig. 3, Fig. 5a-c,
the base attitude during the motion, the arm in 3-D, and the benchmark (when
benchmarks/results/benchmark.json exists). Each figure is the ``make()`` of its own
``fig_<name>.py`` script (which can also be run alone); the data come from
``_data.py``, which calls armangle's public functions only. Run
``python figures/regenerate.py [--out DIR] [--formats png svg] [--gc +++]`` or
``armangle figures --out DIR``; the default directory figures/out/ is gitignored, and
the README's copies live in docs/figures/ (``--out docs/figures --formats png``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _data  # noqa: E402
import _style as st  # noqa: E402

#: The figure modules, in the order they are made.
MODULES = (
    "fig_joint_curves",
    "fig_feasible_sets",
    "fig_disturbance",
    "fig_profile_types",
    "fig_attitude",
    "fig_arm_3d",
    "fig_benchmark",
)


def regenerate(
    out: Path,
    formats: Sequence[str] = st.FORMATS,
    gc: tuple[int, int, int] = _data.PAPER_GC,
    results: Path | None = None,
    verbose: bool = True,
) -> dict[str, list[Path]]:
    """Make and save every figure; returns {figure name: written paths} (empty list: skipped)."""
    written: dict[str, list[Path]] = {}
    for name in MODULES:
        mod = importlib.import_module(name)
        t0 = time.perf_counter()
        if name in ("fig_joint_curves", "fig_feasible_sets"):
            fig = mod.make(gc)
        elif name == "fig_benchmark":
            fig = mod.make(path=results)
        else:
            fig = mod.make()
        paths = [] if fig is None else st.save(fig, out, mod.NAME, formats)
        written[mod.NAME] = paths
        if verbose:
            files = ", ".join(p.name for p in paths) or "skipped"
            print(f"{mod.NAME:24} {time.perf_counter() - t0:5.1f} s  {files}")
    return written


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=st.DEFAULT_OUT, help=f"output directory (default {st.DEFAULT_OUT})"
    )
    parser.add_argument("--formats", nargs="+", default=list(st.FORMATS), choices=st.FORMATS)
    parser.add_argument(
        "--gc", type=st.parse_gc, default=_data.PAPER_GC, help="GC of Fig. 5a/5b (default +++)"
    )
    parser.add_argument(
        "--results",
        type=Path,
        default=None,
        help="benchmark JSON (default benchmarks/results/benchmark.json)",
    )
    args = parser.parse_args(argv)
    written = regenerate(args.out, args.formats, args.gc, args.results)
    print(f"{sum(map(len, written.values()))} files in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
