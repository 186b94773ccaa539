"""Shared benchmark plumbing: repeated timing with medians, machine description,
writing results as JSON and Markdown, and where results go by default:
benchmarks/results/ of the source checkout when armangle is imported from one (an
editable install), else ./armangle-bench/ in the current directory."""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import casadi
import numpy
import scipy

import armangle

#: Default results directory outside a source checkout (relative to the current directory).
INSTALLED_RESULTS = Path("armangle-bench")


def checkout_root() -> Path | None:
    """The source checkout this package is imported from (src/armangle of an editable
    install), or None for an installed wheel."""
    root = Path(__file__).resolve().parents[3]
    marks = (root / "pyproject.toml", root / "src" / "armangle", root / "benchmarks")
    return root if all(p.exists() for p in marks) else None


def results_dir() -> Path:
    """Where benchmark results go (and the benchmark figure reads them) by default:
    the checkout's benchmarks/results/, else ./armangle-bench/."""
    root = checkout_root()
    return root / "benchmarks" / "results" if root is not None else Path.cwd() / INSTALLED_RESULTS


def machine() -> dict[str, Any]:
    """Where and with what the numbers were measured."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "casadi": casadi.__version__,
        "armangle": armangle.__version__,
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }


def stats(samples: list[float]) -> dict[str, float]:
    """Median, quartiles, min and max of timing samples [s]."""
    q = statistics.quantiles(samples, n=4) if len(samples) >= 2 else [samples[0]] * 3
    return {
        "median": statistics.median(samples),
        "q1": q[0],
        "q3": q[2],
        "min": min(samples),
        "max": max(samples),
        "runs": len(samples),
    }


def timeit(fn: Callable[[], Any], repeats: int, warmup: int = 2, inner: int = 1) -> dict[str, float]:
    """:func:`stats` of ``repeats`` timings of ``inner`` calls each [s per call], after warm-up."""
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        samples.append((time.perf_counter() - t0) / inner)
    return stats(samples)


def write(name: str, payload: dict[str, Any], markdown: str, out: Path | None = None,
          header: bool = True) -> None:
    """Save ``payload`` (with the machine) as <out>/<name>.json and the table as .md
    (``out`` defaults to :func:`results_dir`; ``header`` puts the machine line first)."""
    out = results_dir() if out is None else Path(out)
    out.mkdir(parents=True, exist_ok=True)
    payload = {"machine": machine(), **payload}
    (out / f"{name}.json").write_text(json.dumps(payload, indent=2) + "\n")
    m = payload["machine"]
    head = (f"Measured {m['date']} on {m['cpu']} ({m['cores']} cores), Python {m['python']}, "
            f"numpy {m['numpy']}, casadi {m['casadi']}.\n\n")
    (out / f"{name}.md").write_text((head if header else "") + markdown + "\n")


def quick_args(doc: str, argv: Sequence[str] | None, default_out: Path | None) -> argparse.Namespace:
    """The ``--quick`` / ``--out`` arguments of a benchmark whose docstring is ``doc``."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    return parser.parse_args(argv)


def pose_errors(arm: armangle.SRSArm, q: numpy.ndarray,
                poses: numpy.ndarray) -> tuple[numpy.ndarray, numpy.ndarray]:
    """Position [m] and rotation [rad] error of armangle's FK of joints q (k, 7) against poses
    (k, 4, 4) or one pose (4, 4); the angle by atan2 of the axis and cosine parts (acos of the
    trace alone loses half the digits near 0)."""
    f = armangle.fk(arm, q)
    target = numpy.broadcast_to(poses, f.shape)
    dp = numpy.linalg.norm(f[:, :3, 3] - target[:, :3, 3], axis=-1)
    rel = numpy.swapaxes(f[:, :3, :3], -1, -2) @ target[:, :3, :3]
    vee = numpy.stack([rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0],
                       rel[:, 1, 0] - rel[:, 0, 1]], -1)
    cos_part = 0.5 * (numpy.trace(rel, axis1=-2, axis2=-1) - 1)
    ang = numpy.arctan2(0.5 * numpy.linalg.norm(vee, axis=-1), cos_part)
    return dp, ang
