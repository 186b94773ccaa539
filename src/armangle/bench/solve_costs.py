"""What a margin and a new robot cost a solve: limits are inputs, robots are parameters.

Measured side by side in one process, interleaved so that the machine's drift hits
every variant alike:

* ``solve`` of the paper's example without a margin and with ``margin=0.01`` (the
  margin changes only the joint limits; the arm plane, the robot and its compiled
  functions are the same) - target: with a margin within 1.2x of without;
* a new :class:`~armangle.robots.SpaceRobot` (a new payload in link 7, a different
  satellite) and a URDF-loaded space robot (pybullet's iiwa, when pybullet is installed)
  solved for the first time in a process where the structure was compiled once - target
  under 0.5 s (reading and mapping the URDF included; the URDF library's import, which
  does not depend on armangle, is timed on its own row);
* the same first solve in a fresh process, after ``import armangle`` (the native library
  of the objective is found on disk by the digest of the sources that build it, so no
  graph is built and no code generated), and the import itself, for the whole story.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import armangle
from armangle import presets
from armangle.bench.common import stats, write

__all__ = ["main", "run"]

#: The margin of the measurement [rad].
MARGIN = 0.01

_FRESH = """
import time, numpy as np
t0 = time.perf_counter()
import armangle
from armangle import presets
t1 = time.perf_counter()
base = presets.zhou2015_space()
com = base.link_com.copy(); com[6] += (0.0, 0.05, 0.1)
robot = base.replace(link_mass=base.link_mass + np.r_[np.zeros(6), 25.0], link_com=com)
t2 = time.perf_counter()
armangle.solve(robot, presets.zhou2015_target(), presets.zhou2015_q_start())
t3 = time.perf_counter()
print(t1 - t0, t3 - t2)
"""


def _payload(base: armangle.SpaceRobot, k: int) -> armangle.SpaceRobot:
    """A new robot: base with a payload of 5 k kg on link 7 off its axis, and a heavier satellite."""
    com = base.link_com.copy()
    com[6] += (0.01 * k, 0.05, 0.1)
    inertia = base.link_inertia.copy()
    inertia[6] += np.diag([0.2, 0.3, 0.1]) * k
    return base.replace(link_mass=base.link_mass + np.r_[np.zeros(6), 5.0 * k], link_com=com,
                        link_inertia=inertia, satellite_mass=base.satellite_mass + 10.0 * k)


def _urdf_robot() -> tuple[armangle.SpaceRobot, np.ndarray] | None:
    try:
        import pybullet_data
    except ImportError:
        return None
    path = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
    robot = armangle.space_robot_from_urdf(path, satellite_mass=400.0,
                                           satellite_inertia=np.diag([40.0, 50.0, 60.0]),
                                           mount=np.eye(4), tip_link="lbr_iiwa_link_7")
    q = np.array([0.3, 0.6, -0.2, -1.1, 0.4, 0.7, 0.1])
    return robot, armangle.fk(robot.arm, q)


def run(repeats: int = 30) -> dict[str, Any]:
    """The measurements of the module docstring."""
    robot = presets.zhou2015_space()
    pose, q0 = presets.zhou2015_target(), presets.zhou2015_q_start()
    armangle.solve(robot, pose, q0)  # compile (or load) the structure's functions once
    armangle.solve(robot, pose, q0, margin=MARGIN)
    plain, margin = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        armangle.solve(robot, pose, q0)
        plain.append(time.perf_counter() - t)
        t = time.perf_counter()
        armangle.solve(robot, pose, q0, margin=MARGIN)
        margin.append(time.perf_counter() - t)
    firsts, objectives = [], []
    for k in range(1, 6):
        t = time.perf_counter()
        new = _payload(robot, k)
        objectives.append(armangle.solve(new, pose, q0).objective)
        firsts.append(time.perf_counter() - t)
    out: dict[str, Any] = {
        "solve_s": stats(plain),
        "solve_margin_s": stats(margin),
        "margin_ratio": float(np.median(margin) / np.median(plain)),
        "new_payload_first_solve_s": stats(firsts),
        "new_payload_objectives": objectives,
        "paper_objective": armangle.solve(robot, pose, q0).objective,
    }
    t = time.perf_counter()
    try:  # the URDF library's import (0.5 s here) is its own row, not the solve's
        import yourdfpy  # noqa: F401
    except ImportError:
        pass
    out["urdf_library_import_s"] = time.perf_counter() - t
    t = time.perf_counter()
    urdf = _urdf_robot()  # loading and mapping the URDF is part of the first solve
    if urdf is not None:
        urdf_robot, urdf_pose = urdf
        armangle.solve(urdf_robot, urdf_pose, urdf_robot.arm.mid_range)
        out["urdf_first_solve_s"] = time.perf_counter() - t
    fresh = subprocess.run([sys.executable, "-c", _FRESH], capture_output=True, text=True, check=True)
    imp, first = (float(v) for v in fresh.stdout.split())
    out["fresh_process_import_s"], out["fresh_process_first_solve_s"] = imp, first
    return out


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out`` (default ``default_out``, else the
    results directory of :mod:`armangle.bench.common`)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    args = parser.parse_args(argv)
    res = run(repeats=8 if args.quick else 30)
    s, m = res["solve_s"]["median"], res["solve_margin_s"]["median"]
    p = res["new_payload_first_solve_s"]["median"]
    rows = [
        ("solve, paper's example [ms]", f"{1e3 * s:.2f}", ""),
        (f"solve with margin={MARGIN} rad [ms]", f"{1e3 * m:.2f}", ""),
        ("ratio margin / no margin", f"{res['margin_ratio']:.3f}", "<= 1.2"),
        ("new payload robot, first solve (structure compiled) [ms]", f"{1e3 * p:.2f}", "< 500"),
    ]
    if "urdf_first_solve_s" in res:
        urdf_ms = f"{1e3 * res['urdf_first_solve_s']:.1f}"
        rows.append(("URDF space robot (pybullet iiwa), first solve [ms]", urdf_ms, "< 500"))
        rows.append(("import of the URDF library (yourdfpy), before that [s]",
                     f"{res['urdf_library_import_s']:.2f}", ""))
    rows += [
        ("fresh process: import armangle [s]", f"{res['fresh_process_import_s']:.2f}", ""),
        ("fresh process: first solve of a new robot (library from the disk cache) [s]",
         f"{res['fresh_process_first_solve_s']:.2f}", ""),
    ]
    md = "| quantity | median | target |\n|---|---|---|\n"
    md += "".join(f"| {a} | {b} | {c} |\n" for a, b, c in rows)
    write("solve_costs", res, md, args.out)
    print(md)
    return 0
