"""Regenerate every figure into one directory, headless: the paper's Fig. 3, Fig. 5a-c,
the satellite's attitude during the motion, the arm in 3-D, and the benchmark (when the
benchmark's results exist). Each figure is the ``make()`` of its own module of
:mod:`armangle.viz.plots` (which can also be made alone, ``python -m armangle.viz.plots.<module>``);
the data come from :mod:`armangle.viz.plots.data`, which calls armangle's public functions
only. Run ``armangle figures [--out DIR] [--formats png svg] [--gc +++] [--results JSON]``
or, in a checkout, ``python figures/regenerate.py``. The default directory is
figures/out/ (gitignored) in a source checkout and ./armangle-figures/ otherwise; the
documentation's copies live in docs/figures/ (``--out docs/figures --formats png``).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from armangle.viz.plots import (
    arm_3d,
    attitude,
    benchmark,
    data,
    disturbance,
    feasible_sets,
    joint_curves,
    profile_types,
)
from armangle.viz.plots import style as st

#: The figure modules, in the order they are made.
MODULES = (joint_curves, feasible_sets, disturbance, profile_types, attitude, arm_3d, benchmark)
#: The figures' names (file stems), in that order.
FIGURES = tuple(mod.NAME for mod in MODULES)


def regenerate(
    out: Path | str | None = None,
    formats: Sequence[str] | None = None,
    gc: tuple[int, int, int] | None = None,
    results: Path | str | None = None,
    verbose: bool = True,
) -> dict[str, list[Path]]:
    """Make and save every figure; returns {figure name: written paths} (an empty list:
    skipped). None means the default: ``out`` :func:`armangle.viz.plots.style.default_out`,
    ``formats`` png and svg, ``gc`` the paper's (+,+,+), ``results`` (the benchmark
    JSON) :func:`armangle.viz.plots.data.benchmark_json`. ``verbose`` prints a line per
    figure and where the files went."""
    out = st.default_out() if out is None else Path(out)
    formats = st.FORMATS if formats is None else tuple(formats)
    gc = data.PAPER_GC if gc is None else gc
    results = None if results is None else Path(results)
    written: dict[str, list[Path]] = {}
    for mod in MODULES:
        t0 = time.perf_counter()
        if mod in (joint_curves, feasible_sets):
            fig = mod.make(gc)
        elif mod is benchmark:
            fig = benchmark.make(path=results)
        else:
            fig = mod.make()
        paths = [] if fig is None else st.save(fig, out, mod.NAME, formats)
        written[mod.NAME] = paths
        if verbose:
            files = ", ".join(p.name for p in paths) or "skipped"
            print(f"{mod.NAME:24} {time.perf_counter() - t0:5.1f} s  {files}", flush=True)
    if verbose:
        print(f"{sum(map(len, written.values()))} files in {out}")
    return written


def build_parser(
    default_out: Path | None = None, default_results: Path | None = None
) -> argparse.ArgumentParser:
    """The options of ``armangle figures`` (and figures/regenerate.py)."""
    out = default_out if default_out is not None else st.default_out()
    results = default_results if default_results is not None else data.benchmark_json()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=out, help=f"output directory (default {out})")
    parser.add_argument("--formats", nargs="+", default=list(st.FORMATS), choices=st.FORMATS)
    parser.add_argument(
        "--gc", type=st.parse_gc, default=data.PAPER_GC, help="GC of Fig. 5a/5b (default +++)"
    )
    parser.add_argument(
        "--results",
        type=Path,
        default=results,
        help=f"benchmark JSON (default {results})",
    )
    return parser


def main(
    argv: Sequence[str] | None = None, default_out: Path | None = None, default_results: Path | None = None
) -> int:
    """Parse ``argv`` (the options of ``armangle figures``; ``--out`` defaults to
    ``default_out``, else :func:`armangle.viz.plots.style.default_out`, ``--results`` to
    ``default_results``, else :func:`armangle.viz.plots.data.benchmark_json`) and
    regenerate every figure."""
    args = build_parser(default_out, default_results).parse_args(argv)
    regenerate(args.out, args.formats, args.gc, args.results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
