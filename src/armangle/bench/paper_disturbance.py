"""The paper's example: base disturbance |delta_q| over the feasible arm angles of GC (+,+,+).

Zhou et al. 2015, Section 6, as fixed by DESIGN.md sections 4-5: the robot of
:func:`armangle.space_robot.zhou2015_space`, start q0 = mid-range (0, 0, 0, 90, 0, 0, 0)
deg, target T_d in the arm's frame, straight joint-space motion. The feasible set comes
from :meth:`SRSArm.feasible_arm_angles` (exact). Each feasible interval is sampled densely (endpoints
included, 1e-9 rad inside), the minimum is refined with a bounded scalar search when it
is interior, and the result is printed beside the paper's (0.1556 at -96.452 deg) with
the reasons they differ. A sensitivity run repeats the search under a second reading of
Table 3's inertia axes. Writes <out>/paper_disturbance.{json,md} and the curve as
paper_disturbance_curve.csv (default ``common.results_dir``). Run
``python -m armangle.bench.paper_disturbance [--out DIR]`` or, in a checkout,
``python benchmarks/paper_disturbance.py``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from armangle import DisturbanceCurve, SpaceRobot, base_disturbance, models
from armangle.motion import rpy_from_quaternion

from .common import results_dir

PAPER = {
    "arm_angle_deg": -96.452,
    "delta_q_norm": 0.1556,
    "joints_deg": [70.389, 92.328, -97.949, 121.281, 89.096, 38.009, 28.5831],
    "attitude_deg": [17.029, 5.658, 1.632],
    "feasible_deg": [[-159.454, -38.216], [32.143, 116.769]],
}
#: Keep samples this far inside each interval's ends [rad]: the ends are exact roots,
#: and the IK's limit check must see the joints inside.
INSET = 1e-9
SAMPLES_PER_RAD = 600
GC = (1, 1, 1)


def feasible_intervals(robot: SpaceRobot, pose: np.ndarray) -> tuple[list[tuple[float, float]], str]:
    """Sorted (lo, hi) feasible arm angles [rad] and how they were found."""
    return [
        (float(lo), float(hi)) for lo, hi in robot.arm.feasible_arm_angles(pose, GC)
    ], "exact (armangle.feasible)"


def _value(robot: SpaceRobot, pose: np.ndarray, q0: np.ndarray, psi: float) -> float:
    sol = robot.arm.ik(pose, psi, GC)
    return float(base_disturbance(robot, q0, sol.q)) if bool(sol.within_limits) else np.inf


def minimize_over(
    robot: SpaceRobot, pose: np.ndarray, q0: np.ndarray, intervals: list[tuple[float, float]]
) -> dict:
    """Global minimum of |delta_q| over the feasible set: dense samples, then refinement."""
    best: dict = {"delta_q_norm": np.inf}
    curves = []
    for lo, hi in intervals:
        a, b = lo + INSET, hi - INSET
        n = max(int(SAMPLES_PER_RAD * (b - a)), 3)
        psi = np.linspace(a, b, n)
        curve = robot.disturbance_curve(pose, q0, psi, GC)
        curves.append(curve)
        k = int(np.nanargmin(curve.delta_q_norm))
        psi_k, val_k = psi[k], curve.delta_q_norm[k]
        if 0 < k < n - 1:
            res = minimize_scalar(
                lambda x: _value(robot, pose, q0, x),
                bounds=(psi[k - 1], psi[k + 1]),
                method="bounded",
                options={"xatol": 1e-10},
            )
            if res.fun < val_k:
                psi_k, val_k = float(res.x), float(res.fun)
        if val_k < best["delta_q_norm"]:
            best = {
                "arm_angle": float(psi_k),
                "delta_q_norm": float(val_k),
                "at_interval_end": k in (0, n - 1),
            }
    return best | {"curves": curves}


def describe(robot: SpaceRobot, pose: np.ndarray, q0: np.ndarray, psi: float) -> dict:
    """Joints, |delta_q| and final base attitude (roll, pitch, yaw) at one arm angle."""
    qf = robot.arm.ik(pose, psi, GC).q
    hist = base_disturbance(robot, q0, qf, history=True)
    return {
        "arm_angle_deg": float(np.degrees(psi)),
        "delta_q_norm": float(base_disturbance(robot, q0, qf)),
        "joints_deg": np.degrees(qf).round(4).tolist(),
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


def _interval_line(curve: DisturbanceCurve) -> str:
    k = int(np.nanargmin(curve.delta_q_norm))
    end = " (interval end)" if k in (0, curve.arm_angle.size - 1) else ""
    lo, hi = np.degrees(curve.arm_angle[[0, -1]])
    at = np.degrees(curve.arm_angle[k])
    return f"- [{lo:.3f}, {hi:.3f}] deg: {curve.delta_q_norm[k]:.4f} at {at:.3f} deg{end}"


REASONS = [
    "The paper does not give the start configuration; we take mid-range (0, 0, 0, 90, 0, 0, 0) deg "
    "(DESIGN.md section 4). |delta_q| depends on the whole joint path, so on q0.",
    "Table 3 gives no centres of mass and no frame for its inertias; we read the l_i as consecutive "
    "pieces of the chain with each CoM at its piece's midpoint, the moments as principal moments in DH "
    "frame i, and drop the garbled products of inertia. The sensitivity row shows how much the inertia "
    "axes alone move the answer.",
    "The base mass is derived (1146.347 - 109.635 kg) and I_0 is symmetrized (-4.100/-5.000 -> -4.55); "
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
    robot = models.zhou2015_space()
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    intervals, how = feasible_intervals(robot, pose)
    best = minimize_over(robot, pose, q0, intervals)
    ours = describe(robot, pose, q0, best["arm_angle"])
    at_paper = describe(robot, pose, q0, np.radians(PAPER["arm_angle_deg"]))
    alt = transverse_reading(robot)
    alt_best = minimize_over(alt, pose, q0, intervals)
    alt_at_paper = describe(alt, pose, q0, np.radians(PAPER["arm_angle_deg"]))

    results.mkdir(parents=True, exist_ok=True)
    rows = np.concatenate(
        [np.column_stack([np.degrees(c.arm_angle), c.delta_q_norm]) for c in best["curves"]], axis=0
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
        "ours_minimum": ours | {"at_interval_end": best["at_interval_end"]},
        "ours_at_paper_arm_angle": at_paper,
        "sensitivity_transverse_inertia": {
            "minimum_arm_angle_deg": float(np.degrees(alt_best["arm_angle"])),
            "minimum_delta_q_norm": alt_best["delta_q_norm"],
            "at_paper_arm_angle_delta_q_norm": alt_at_paper["delta_q_norm"],
        },
        "paper": PAPER,
        "reasons": REASONS,
    }
    (results / "paper_disturbance.json").write_text(json.dumps(out, indent=2) + "\n")

    fmt = ", ".join
    lines = [
        "# Base disturbance over the feasible arm angles, GC (+,+,+)",
        "",
        f"Feasible set ({how}): "
        + " U ".join(f"[{np.degrees(lo):.3f}, {np.degrees(hi):.3f}]" for lo, hi in intervals)
        + " deg; paper: [-159.454, -38.216] U [32.143, 116.769] deg.",
        "",
        "| | psi_opt [deg] | \\|delta_q\\| | joints at psi_opt [deg] | base roll, pitch, yaw [deg] |",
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
        f"| sensitivity: transverse inertia axes, minimum | {np.degrees(alt_best['arm_angle']):.3f} | "
        f"{alt_best['delta_q_norm']:.4f} | | |",
        "",
        f"Our minimum {'lies at an end of a feasible interval' if best['at_interval_end'] else 'is interior'}"
        f" (|delta_q| = sin(angle / 2): a {ours['rotation_angle_deg']:.3f} deg base rotation; "
        f"the paper's 0.1556 is {np.degrees(2 * np.arcsin(0.1556)):.3f} deg).",
        "",
        "Minimum per feasible interval (ours):",
        "",
        *[_interval_line(c) for c in best["curves"]],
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
