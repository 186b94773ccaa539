"""The numbers every figure plots, gathered from armangle's public functions only.

Each function returns a NamedTuple of plain arrays (radians and SI, as the library
returns them; the figure modules convert to degrees for display) and is cached, so
that :func:`armangle.viz.plots.regenerate.regenerate` computes each quantity once.
Nothing here re-implements the library's math: IK, feasible sets, the disturbance
objective, the attitude history, the optimizer and the IPOPT baseline are all called
as they are. The poses of Fig. 3 are found in :mod:`armangle.viz.plots.profile_search`.
"""

from __future__ import annotations

import json
from functools import cache, lru_cache
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle import (
    ArmAngleSolution,
    DisturbanceCurve,
    FeasibleArmAngles,
    SpaceRobot,
    arm_angles_from_joints,
    disturbance_curve,
    feasible_arm_angles,
    gc_label,
    ik,
    presets,
    solve,
)
from armangle.bench.common import results_dir
from armangle.presets import ZHOU2015_PRINTED
from armangle.space.baseline import ipopt_full
from armangle.space.disturbance import attitude_history
from armangle.space.dynamics import make_kinematics_function
from armangle.space.motion import TrapezoidalProfile, rpy_from_quaternion

#: The paper's global configuration (Zhou et al. 2015 use GC = (+,+,+) only).
PAPER_GC = (1, 1, 1)
#: psi grid step of the theta(psi) and |delta_q|(psi) curves [deg].
CURVE_STEP_DEG = 0.1
DISTURBANCE_STEP_DEG = 0.25
#: File name of the benchmark results (written by ``armangle bench``).
BENCHMARK_JSON = "benchmark.json"


def gc_text(gc: tuple[int, int, int]) -> str:
    """(1, -1, 1) -> '(+,-,+)'."""
    return gc_label(gc)


def psi_grid(step_deg: float) -> NDArray[np.float64]:
    """psi from -180 to 180 deg in steps of ``step_deg`` [rad], both ends included."""
    n = int(round(360.0 / step_deg))
    return np.radians(np.linspace(-180.0, 180.0, n + 1))


# -- the paper's example --------------------------------------------------------------


class Example(NamedTuple):
    """The paper's space robot, target (arm frame) and start joints."""

    robot: SpaceRobot
    pose: NDArray[np.float64]
    q_start: NDArray[np.float64]


@lru_cache(maxsize=1)
def example() -> Example:
    """The paper's example (:mod:`armangle.presets`), one instance for all figures."""
    return Example(presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start())


@cache
def feasible(gc: tuple[int, int, int] = PAPER_GC) -> FeasibleArmAngles:
    """Exact feasible arm angles of the paper's target in one GC."""
    ex = example()
    fs = feasible_arm_angles(ex.robot.arm, ex.pose, gc)
    assert isinstance(fs, FeasibleArmAngles)
    return fs


class Solutions(NamedTuple):
    """The arm-angle optima of the paper's example.

    Attributes:
        best: Global optimum of |delta_q| over all 8 GCs.
        best_paper_gc: Optimum within the paper's GC (+,+,+).
        limits: The joint-limit-avoiding arm angle (objective "joint_limits", all GCs).
    """

    best: ArmAngleSolution
    best_paper_gc: ArmAngleSolution
    limits: ArmAngleSolution


@lru_cache(maxsize=1)
def solutions() -> Solutions:
    """The optima of the paper's example (:class:`Solutions`)."""
    ex = example()
    return Solutions(
        solve(ex.robot, ex.pose, ex.q_start),
        solve(ex.robot, ex.pose, ex.q_start, gcs=[PAPER_GC]),
        solve(ex.robot, ex.pose, ex.q_start, "joint_limits"),
    )


class JointCurves(NamedTuple):
    """theta_i(psi) of one GC (Fig. 5a).

    Attributes:
        arm_angle: psi [rad], shape (n,).
        q: IK joints [rad], shape (n, 7).
        lower, upper: Joint limits [rad], shape (7,).
        feasible: The exact feasible set of the GC.
        gc: The GC.
    """

    arm_angle: NDArray[np.float64]
    q: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    feasible: FeasibleArmAngles
    gc: tuple[int, int, int]


def joint_curves(gc: tuple[int, int, int] = PAPER_GC) -> JointCurves:
    """theta_i(psi) of the paper's target in one GC, on a :data:`CURVE_STEP_DEG` grid."""
    ex = example()
    psi = psi_grid(CURVE_STEP_DEG)
    q = ik(ex.robot.arm, ex.pose, psi, gc).q
    return JointCurves(psi, q, ex.robot.arm.lower, ex.robot.arm.upper, feasible(gc), gc)


class FeasibleBars(NamedTuple):
    """Per-joint feasible sets and their intersection, ours and the paper's [deg] (Fig. 5b).

    Attributes:
        ours: Eight lists of (lo, hi) [deg]: joints 1..7, then the intersection.
        paper: The same as printed in the paper (``presets.ZHOU2015_PRINTED``).
        gc: The GC.
    """

    ours: list[list[tuple[float, float]]]
    paper: list[list[tuple[float, float]]]
    gc: tuple[int, int, int]


def feasible_bars(gc: tuple[int, int, int] = PAPER_GC) -> FeasibleBars:
    """Our per-joint feasible sets and their intersection beside the paper's [deg]."""
    fs = feasible(gc)
    ours = [s.degrees() for s in fs.per_joint] + [fs.degrees()]
    printed = ZHOU2015_PRINTED
    paper = [list(s) for s in printed.per_joint_deg] + [list(printed.feasible_deg)]
    return FeasibleBars(ours, paper, gc)


class Disturbance(NamedTuple):
    """|delta_q|(psi) over the feasible set (Fig. 5c).

    Attributes:
        paper_gc: ``disturbance_curve`` in the paper's GC (+,+,+) (NaN where infeasible).
        best_gc: The same in the GC of the global optimum.
        at_paper_psi: ``disturbance_curve`` at the paper's psi_opt in GC (+,+,+), one point.
        solutions: The optima (:func:`solutions`).
        paper_psi: The paper's psi_opt [rad]; paper_delta_q its printed |delta_q|.
    """

    paper_gc: DisturbanceCurve
    best_gc: DisturbanceCurve
    at_paper_psi: DisturbanceCurve
    solutions: Solutions
    paper_psi: float
    paper_delta_q: float


@lru_cache(maxsize=1)
def disturbance() -> Disturbance:
    """|delta_q|(psi) on a :data:`DISTURBANCE_STEP_DEG` grid, the optima and the paper's point."""
    ex = example()
    sol = solutions()
    psi = psi_grid(DISTURBANCE_STEP_DEG)
    paper_psi = float(np.radians(ZHOU2015_PRINTED.psi_opt_deg))
    return Disturbance(
        disturbance_curve(ex.robot, ex.pose, ex.q_start, psi, PAPER_GC),
        disturbance_curve(ex.robot, ex.pose, ex.q_start, psi, sol.best.gc),
        disturbance_curve(ex.robot, ex.pose, ex.q_start, [paper_psi], PAPER_GC),
        sol,
        paper_psi,
        float(ZHOU2015_PRINTED.delta_q),
    )


# -- satellite attitude along the motion ----------------------------------------------


class AttitudeRun(NamedTuple):
    """One motion q_start -> q_end and the satellite's attitude history.

    Attributes:
        label: Legend text.
        q_end: Final joints [rad], shape (7,).
        arm_angle: psi of q_end [rad] and gc its GC (``arm_angles_from_joints``).
        times: [s], shape (n,); rpy: roll, pitch, yaw of the satellite [rad], shape (n, 3).
        delta_q_norm: |delta_q| at the end of the motion.
    """

    label: str
    q_end: NDArray[np.float64]
    arm_angle: float
    gc: tuple[int, int, int]
    times: NDArray[np.float64]
    rpy: NDArray[np.float64]
    delta_q_norm: float


class Attitude(NamedTuple):
    """The three runs of the attitude figure, the motion's timing, and IPOPT's status and time [s]."""

    runs: tuple[AttitudeRun, ...]
    profile: TrapezoidalProfile
    ipopt_status: str
    ipopt_time: float


def attitude_run(label: str, q_end: NDArray[np.float64]) -> AttitudeRun:
    """The attitude history of the paper's example's motion from q_start to ``q_end``."""
    ex = example()
    hist = attitude_history(ex.robot, ex.q_start, q_end)
    psi, gc = arm_angles_from_joints(ex.robot.arm, q_end)
    return AttitudeRun(
        label,
        q_end,
        float(psi),
        (int(gc[0]), int(gc[1]), int(gc[2])),
        hist.times,
        rpy_from_quaternion(hist.quaternions),
        hist.delta_q_norm,
    )


@lru_cache(maxsize=1)
def attitude() -> Attitude:
    """Attitude histories for the optimal, the limit-avoiding and the IPOPT final joints, and
    for ours at the paper's psi_opt in its GC (+,+,+), whose end the paper's printed attitude is.

    IPOPT is the full 7-joint problem from q_start as its one initial guess
    (``ipopt_full(..., 0, hessian="exact")``).
    """
    ex = example()
    sol = solutions()
    res = ipopt_full(ex.robot, ex.pose, ex.q_start, 0, hessian="exact")
    run = res.runs[0]
    runs = (
        attitude_run("minimal disturbance (arm angle, all GCs)", sol.best.q),
        attitude_run("joint-limit avoiding (arm angle)", sol.limits.q),
        attitude_run(f"IPOPT, 7 joints, from q_start ({run.status})", run.q),
        attitude_run("ours at the paper's $\\psi_{opt}$",
                     ik(ex.robot.arm, ex.pose, float(np.radians(ZHOU2015_PRINTED.psi_opt_deg)), PAPER_GC).q),
    )
    return Attitude(runs, TrapezoidalProfile(), run.status, run.wall_time)


# -- the arm in 3-D -------------------------------------------------------------------


class ArmDrawing(NamedTuple):
    """Joint positions in the satellite frame for two arm angles, and the elbow circle.

    Attributes:
        arm_angles: The two psi [rad] (the optimum, 0); gc the GC of both.
        within_limits: IK within the joint limits at each.
        q: IK joints [rad], shape (2, 7).
        origins: Origins of DH frames 0..7 [m], shape (2, 8, 3): mount, shoulder
            (1, 2), elbow (3, 4), wrist (5, 6), tip (7).
        circle_psi: psi around the self-motion [rad], shape (m,).
        circle: Elbow positions over circle_psi [m], shape (m, 3).
        circle_feasible: Whether circle_psi is in the GC's feasible set, shape (m,).
        box_size: Edge lengths of the uniform box with the satellite's mass and inertia [m].
        box_axes: Its axes (columns) in the satellite frame, the principal axes of the
            satellite's inertia.
        target: Target pose in the satellite frame, shape (4, 4).
    """

    arm_angles: NDArray[np.float64]
    gc: tuple[int, int, int]
    within_limits: NDArray[np.bool_]
    q: NDArray[np.float64]
    origins: NDArray[np.float64]
    circle_psi: NDArray[np.float64]
    circle: NDArray[np.float64]
    circle_feasible: NDArray[np.bool_]
    box_size: NDArray[np.float64]
    box_axes: NDArray[np.float64]
    target: NDArray[np.float64]


def frame_origins(robot: SpaceRobot, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Origins of DH frames 0..7 in the satellite frame for joints (n, 7): shape (n, 8, 3)
    (``make_kinematics_function(robot)`` at zero rates, mapped over the joints)."""
    fun = make_kinematics_function(robot).map(q.shape[0])
    out = fun(q.T, np.zeros((7, q.shape[0])), np.zeros((6, q.shape[0])))[0]
    return np.asarray(out).reshape(3, q.shape[0], 8).transpose(1, 2, 0)


@lru_cache(maxsize=1)
def arm_drawing() -> ArmDrawing:
    """The arm at the global optimum and at psi = 0 of its GC, the elbow circle and the satellite box."""
    ex = example()
    arm = ex.robot.arm
    best = solutions().best
    psi = np.array([best.arm_angle, 0.0])
    sol = ik(arm, ex.pose, psi, best.gc)
    circle_psi = psi_grid(0.5)
    circle_q = ik(arm, ex.pose, circle_psi, best.gc).q
    # A uniform box of edges a, b, c has I_x = m (b^2 + c^2) / 12 and so on.
    moments, axes = np.linalg.eigh(ex.robot.satellite_inertia)
    edges = np.sqrt(6.0 / ex.robot.satellite_mass * (moments.sum() - 2.0 * moments))
    return ArmDrawing(
        psi,
        best.gc,
        np.asarray(sol.within_limits),
        sol.q,
        frame_origins(ex.robot, sol.q),
        circle_psi,
        frame_origins(ex.robot, circle_q)[:, 3],
        feasible(best.gc).contains(circle_psi),
        edges,
        axes,
        ex.robot.mount @ ex.pose,
    )


# -- benchmark ------------------------------------------------------------------------


def benchmark_json() -> Path:
    """Where the benchmark figure reads the results by default: benchmark.json where
    ``armangle bench`` writes it (:func:`armangle.bench.common.results_dir`):
    benchmarks/results/ of a checkout, else ./armangle-bench/."""
    return results_dir() / BENCHMARK_JSON


def benchmark(path: Path | None = None) -> dict[str, Any] | None:
    """The benchmark results at ``path`` (default :func:`benchmark_json`), or None when
    the file is not there."""
    path = benchmark_json() if path is None else Path(path)
    if not path.exists():
        return None
    results: dict[str, Any] = json.loads(path.read_text())
    return results
