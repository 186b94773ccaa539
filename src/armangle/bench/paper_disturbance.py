"""The paper's example: the satellite's attitude disturbance |delta_q| over the feasible
arm angles of GC (+,+,+).

Zhou et al. 2015, Section 6, as docs/space-robot.md and docs/paper.md read it: the robot of
:func:`armangle.presets.zhou2015_space`, start q_start = mid-range (0, 0, 0, 90, 0, 0, 0)
deg, target T_d in the arm's frame, straight joint-space motion. The feasible set comes
from :func:`armangle.feasible_arm_angles` (exact). On each feasible interval |delta_q|
(:func:`armangle.disturbance_curve`) is minimized by :func:`armangle.search.grid.grid_minimize`
(a grid of at most 1/600 rad, endpoints included, refined by a bounded scalar search),
and the result is printed beside the paper's (:data:`armangle.presets.ZHOU2015_PRINTED`)
with the reasons they differ. A sensitivity run repeats the search under a second
reading of Table 3's inertia axes. Writes <out>/paper_disturbance.{json,md} and the
curve on the same grid as paper_disturbance_curve.csv (default ``common.results_dir``).
Run ``python -m armangle.bench.paper_disturbance [--out DIR]`` or, in a checkout,
``python benchmarks/paper_disturbance.py``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle import (
    DisturbanceCurve,
    IntervalSet,
    SpaceRobot,
    disturbance_curve,
    feasible_arm_angles,
    ik,
    presets,
)
from armangle.bench.common import results_dir
from armangle.presets import ZHOU2015_PRINTED
from armangle.search.grid import grid_minimize
from armangle.space.disturbance import attitude_history
from armangle.space.motion import rpy_from_quaternion

#: The paper's printed example, as this benchmark reports it.
PAPER: dict[str, Any] = {
    "arm_angle_deg": ZHOU2015_PRINTED.psi_opt_deg,
    "delta_q_norm": ZHOU2015_PRINTED.delta_q,
    "joints_deg": list(ZHOU2015_PRINTED.q_opt_deg),
    "attitude_deg": list(ZHOU2015_PRINTED.attitude_deg),
    "feasible_deg": [list(p) for p in ZHOU2015_PRINTED.feasible_deg],
}
#: Grid spacing of the search and of the written curve [rad].
STEP = 1.0 / 600.0
GC = (1, 1, 1)


def feasible_intervals(robot: SpaceRobot, pose: NDArray[np.float64]) -> tuple[list[tuple[float, float]], str]:
    """Sorted (lo, hi) feasible arm angles [rad] and how they were found."""
    intervals = [(float(lo), float(hi)) for lo, hi in feasible_arm_angles(robot.arm, pose, GC)]
    return intervals, "exact (armangle.arm.feasible)"


class IntervalMinimum(NamedTuple):
    """The minimum of |delta_q| over one feasible interval, and the curve on its grid."""

    arm_angle: float
    delta_q_norm: float
    at_interval_end: bool
    curve: DisturbanceCurve


def minimize_over(robot: SpaceRobot, pose: NDArray[np.float64], q_start: NDArray[np.float64],
                  intervals: list[tuple[float, float]]) -> list[IntervalMinimum]:
    """The minimum of |delta_q| over each feasible interval (``grid_minimize``)."""

    def cost(psi: NDArray[np.float64]) -> NDArray[np.float64]:
        values = disturbance_curve(robot, pose, q_start, psi, GC).delta_q_norm
        return np.where(np.isfinite(values), values, np.inf)  # NaN: outside the limits

    out = []
    for lo, hi in intervals:
        interval = IntervalSet([(lo, hi)])
        psi, value = grid_minimize(cost, interval, STEP)
        curve = disturbance_curve(robot, pose, q_start, interval.grid(STEP), GC)
        out.append(IntervalMinimum(psi, value, psi in (lo, hi), curve))
    return out


def best_of(minima: list[IntervalMinimum]) -> IntervalMinimum:
    """The lowest of the interval minima."""
    return min(minima, key=lambda m: m.delta_q_norm)


def describe(robot: SpaceRobot, pose: NDArray[np.float64], q_start: NDArray[np.float64],
             psi: float) -> dict[str, Any]:
    """Joints, |delta_q| and final satellite attitude (roll, pitch, yaw) at one arm angle."""
    q_end = ik(robot.arm, pose, psi, GC).q
    hist = attitude_history(robot, q_start, q_end)
    return {
        "arm_angle_deg": float(np.degrees(psi)),
        "delta_q_norm": float(disturbance_curve(robot, pose, q_start, [psi], GC).delta_q_norm[0]),
        "joints_deg": np.degrees(q_end).round(4).tolist(),
        "attitude_rpy_deg": np.degrees(rpy_from_quaternion(hist.quaternions[-1])).round(4).tolist(),
        "rotation_angle_deg": float(np.degrees(2 * np.arcsin(min(1.0, hist.delta_q_norm)))),
    }


def transverse_reading(robot: SpaceRobot) -> SpaceRobot:
    """Sensitivity: Table 3's moments re-assigned so that every link's smallest moment is
    about its own long axis (the chain direction in frame i), as a slender link has."""
    inertia = robot.link_inertia.copy()
    for i in range(7):
        com = robot.link_com[i]
        axis = int(np.argmax(np.abs(com))) if np.abs(com).max() > 0 else 2
        moments = np.sort(np.diag(inertia[i]))
        order = [m for m in range(3) if m != axis]
        diag = np.empty(3)
        diag[axis] = moments[0]
        diag[order] = moments[1:]
        inertia[i] = np.diag(diag)
    return robot.replace(link_inertia=inertia, name="zhou2015, transverse inertia reading")


def _interval_line(m: IntervalMinimum) -> str:
    end = " (interval end)" if m.at_interval_end else ""
    lo, hi = np.degrees(m.curve.arm_angle[[0, -1]])
    return f"- [{lo:.3f}, {hi:.3f}] deg: {m.delta_q_norm:.4f} at {np.degrees(m.arm_angle):.3f} deg{end}"


REASONS = [
    "The paper does not give the start configuration; we take mid-range (0, 0, 0, 90, 0, 0, 0) deg "
    "(docs/space-robot.md). |delta_q| depends on the whole joint path, so on q_start.",
    "Table 3 gives no centres of mass and no frame for its inertias; we read the l_i as consecutive "
    "pieces of the chain with each CoM at its piece's midpoint, the moments as principal moments in DH "
    "frame i, and drop the garbled products of inertia. The sensitivity row shows how much the inertia "
    "axes alone move the answer.",
    "The satellite's mass is derived (1146.347 - 109.635 kg) and I_0 is symmetrized "
    "(-4.100/-5.000 -> -4.55); "
    "the mount (0, 0.850, 0.476) m is taken as parallel axes.",
    "The paper's eq. 4.3 mixes the body and world forms of the quaternion rate; we integrate the body "
    "form exactly (converged to ~1e-11). Its integrator, step and attitude-angle convention are not stated.",
    "T_d is printed to 3 decimals; we project it onto SO(3). The joints at the paper's psi_opt then "
    "differ from the paper's by up to ~0.1 deg, and the exact feasible set differs from the printed one "
    "(it has a third interval, and slightly different ends).",
    "The paper's Fig. 5c curve cannot be reproduced without the details above. With our reading the "
    "minimum over each interval is listed above; where it sits at an interval's end, a joint limit, not "
    "the dynamics, decides the optimum.",
]


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Compute, print and write the comparison to ``--out`` (default ``default_out``,
    else ``common.results_dir``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    args = parser.parse_args(argv)
    results = args.out or results_dir()
    robot = presets.zhou2015_space()
    pose, q_start = presets.zhou2015_target(), presets.zhou2015_q_start()
    intervals, how = feasible_intervals(robot, pose)
    minima = minimize_over(robot, pose, q_start, intervals)
    best = best_of(minima)
    paper_psi = float(np.radians(ZHOU2015_PRINTED.psi_opt_deg))
    ours = describe(robot, pose, q_start, best.arm_angle)
    at_paper = describe(robot, pose, q_start, paper_psi)
    alt = transverse_reading(robot)
    alt_best = best_of(minimize_over(alt, pose, q_start, intervals))
    alt_at_paper = describe(alt, pose, q_start, paper_psi)

    results.mkdir(parents=True, exist_ok=True)
    rows = np.concatenate(
        [np.column_stack([np.degrees(m.curve.arm_angle), m.curve.delta_q_norm]) for m in minima], axis=0
    )
    np.savetxt(
        results / "paper_disturbance_curve.csv",
        rows,
        delimiter=",",
        header="arm_angle_deg,delta_q_norm",
        comments="",
        fmt="%.10g",
    )
    out = {
        "feasible_set_deg": np.degrees(intervals).round(4).tolist(),
        "feasible_set_method": how,
        "ours_minimum": ours | {"at_interval_end": best.at_interval_end},
        "ours_at_paper_arm_angle": at_paper,
        "sensitivity_transverse_inertia": {
            "minimum_arm_angle_deg": float(np.degrees(alt_best.arm_angle)),
            "minimum_delta_q_norm": alt_best.delta_q_norm,
            "at_paper_arm_angle_delta_q_norm": alt_at_paper["delta_q_norm"],
        },
        "paper": PAPER,
        "reasons": REASONS,
    }
    (results / "paper_disturbance.json").write_text(json.dumps(out, indent=2) + "\n")

    fmt = ", ".join
    lines = [
        "# Satellite attitude disturbance over the feasible arm angles, GC (+,+,+)",
        "",
        f"Feasible set ({how}): "
        + " U ".join(f"[{np.degrees(lo):.3f}, {np.degrees(hi):.3f}]" for lo, hi in intervals)
        + " deg; paper: " + " U ".join(f"[{lo:.3f}, {hi:.3f}]" for lo, hi in PAPER["feasible_deg"]) + " deg.",
        "",
        "| | psi_opt [deg] | \\|delta_q\\| | joints at psi_opt [deg] | satellite roll, pitch, yaw [deg] |",
        "|---|---|---|---|---|",
        f"| paper | {PAPER['arm_angle_deg']:.3f} | {PAPER['delta_q_norm']:.4f} | "
        f"{fmt(map(str, PAPER['joints_deg']))} | "
        f"{fmt(map(str, PAPER['attitude_deg']))} (convention not stated) |",
        f"| ours, minimum | {ours['arm_angle_deg']:.3f} | {ours['delta_q_norm']:.4f} | "
        f"{fmt(f'{v:.3f}' for v in ours['joints_deg'])} | "
        f"{fmt(f'{v:.3f}' for v in ours['attitude_rpy_deg'])} |",
        f"| ours at the paper's psi | {at_paper['arm_angle_deg']:.3f} | {at_paper['delta_q_norm']:.4f} | "
        f"{fmt(f'{v:.3f}' for v in at_paper['joints_deg'])} | "
        f"{fmt(f'{v:.3f}' for v in at_paper['attitude_rpy_deg'])} |",
        f"| sensitivity: transverse inertia axes, minimum | {np.degrees(alt_best.arm_angle):.3f} | "
        f"{alt_best.delta_q_norm:.4f} | | |",
        "",
        f"Our minimum {'lies at an end of a feasible interval' if best.at_interval_end else 'is interior'}"
        f" (|delta_q| = sin(angle / 2): a {ours['rotation_angle_deg']:.3f} deg satellite rotation; "
        f"the paper's {PAPER['delta_q_norm']} is "
        f"{np.degrees(2 * np.arcsin(PAPER['delta_q_norm'])):.3f} deg).",
        "",
        "Minimum per feasible interval (ours):",
        "",
        *[_interval_line(m) for m in minima],
        "",
        "Why the numbers differ:",
        "",
        *[f"{i + 1}. {r}" for i, r in enumerate(REASONS)],
    ]
    (results / "paper_disturbance.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
