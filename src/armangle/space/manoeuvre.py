"""A space robot's manoeuvre, ready to draw: the trapezoidal joint motion from ``q_start`` to
the final joints of a target, with the satellite's attitude along it.

The viewer (:mod:`armangle.viz.viewer`) plays these runs and the animation
(:mod:`armangle.viz.plots.animation`) renders them. Each run is
:func:`armangle.space.disturbance.attitude_history` of one final joint vector; :func:`manoeuvre` makes the
usual set of them for one target: the minimal-disturbance arm angle
(:func:`armangle.solve` over all 8 GCs), any arm angles given for comparison (the
paper's psi_opt, say), and the full 7-joint IPOPT solution from ``q_start``
(:func:`armangle.space.baseline.ipopt_full`).

The satellite's pose in the scene is its attitude alone: ``R(Q(t))`` about its centre of
mass at the origin. Its centre of mass also drifts (the system's, not the satellite's,
stays put under zero momentum); that translation is not drawn.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_joints
from armangle.arm.configurations import GC
from armangle.arm.kinematics import arm_angles_from_joints, ik
from armangle.robots import SpaceRobot
from armangle.search.solver import solve
from armangle.space.baseline import ipopt_full
from armangle.space.disturbance import DEFAULT_HISTORY_STEPS, attitude_history
from armangle.space.motion import TrapezoidalProfile, matrix_from_quaternion, rpy_from_quaternion
from armangle.viz.scene import frames_in_world

__all__ = ["IPOPT", "OPTIMUM", "ManoeuvreRun", "base_poses", "manoeuvre", "manoeuvre_run", "run_frames"]

#: Labels of the optimum's run and of IPOPT's in :func:`manoeuvre`.
OPTIMUM = "minimal disturbance"
IPOPT = "IPOPT from q_start"


class ManoeuvreRun(NamedTuple):
    """One motion from ``q_start`` to ``q_end`` and the satellite's attitude along it.

    Attributes:
        label: What the final joints are (legend text).
        q_end: Final joints [rad], shape (7,).
        arm_angle: psi of ``q_end`` [rad] and ``gc`` its GC (:func:`armangle.arm_angles_from_joints`).
        gc: The global configuration of ``q_end``.
        times: [s], shape (n + 1,).
        joints: Joints at ``times`` [rad], shape (n + 1, 7).
        quaternions: Satellite attitude (wxyz, satellite to inertial) at ``times``, shape (n + 1, 4).
        rpy: Roll, pitch, yaw of the satellite (:func:`armangle.space.motion.rpy_from_quaternion`)
            [rad], shape (n + 1, 3).
        delta_q_norm: |delta_q| of the whole motion (eq. 4.4), dimensionless.
    """

    label: str
    q_end: NDArray[np.float64]
    arm_angle: float
    gc: GC
    times: NDArray[np.float64]
    joints: NDArray[np.float64]
    quaternions: NDArray[np.float64]
    rpy: NDArray[np.float64]
    delta_q_norm: float


def manoeuvre_run(robot: SpaceRobot, q_start: ArrayLike, q_end: ArrayLike, label: str, *,
                  profile: TrapezoidalProfile | None = None,
                  n_steps: int = DEFAULT_HISTORY_STEPS) -> ManoeuvreRun:
    """The motion ``q_start -> q_end`` (:func:`armangle.space.disturbance.attitude_history`) as a
    :class:`ManoeuvreRun`.

    Args:
        robot: The space robot.
        q_start: Start joints [rad], shape (7,).
        q_end: Final joints [rad], shape (7,).
        label: Its name.
        profile: Timing; the paper's 20/3/3 s by default.
        n_steps: Integrator steps (``n``).
    """
    q_end = check_joints(q_end, "q_end")
    hist = attitude_history(robot, q_start, q_end, profile=profile, n_steps=n_steps)
    psi, gc = arm_angles_from_joints(robot.arm, q_end)
    return ManoeuvreRun(label, q_end, float(psi), (int(gc[0]), int(gc[1]), int(gc[2])), hist.times,
                        hist.joints, hist.quaternions, rpy_from_quaternion(hist.quaternions),
                        hist.delta_q_norm)


def manoeuvre(robot: SpaceRobot, pose: ArrayLike, q_start: ArrayLike, *,
              comparisons: Mapping[str, tuple[float, GC]] | None = None, ipopt: bool = True,
              profile: TrapezoidalProfile | None = None,
              n_steps: int = DEFAULT_HISTORY_STEPS) -> tuple[ManoeuvreRun, ...]:
    """The runs to one target: the optimum, the comparison arm angles, and IPOPT's solution.

    Args:
        robot: The space robot.
        pose: Target tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        q_start: Start joints [rad], shape (7,).
        comparisons: Further final joints by name, each as (arm angle [rad], GC) of the
            target (:func:`armangle.ik`), e.g. ``{"paper's psi_opt": (np.radians(-96.452),
            (1, 1, 1))}``.
        ipopt: Whether to add the full 7-joint IPOPT solution from ``q_start`` as its one
            initial guess; left out when IPOPT does not succeed (``StartResult.success``).
        profile: Timing; the paper's 20/3/3 s by default.
        n_steps: Integrator steps of every run.

    Returns:
        The optimum first (labelled :data:`OPTIMUM`), then the comparisons in their order
        (labelled by their names), then IPOPT's (:data:`IPOPT`).
    """
    best = solve(robot, pose, q_start)
    finals = [(OPTIMUM, best.q)]
    for name, (psi, gc) in (comparisons or {}).items():
        finals.append((name, ik(robot.arm, pose, float(psi), gc).q))
    if ipopt:
        run = ipopt_full(robot, pose, q_start, 0).runs[0]
        if run.success:
            finals.append((IPOPT, run.q))
    return tuple(manoeuvre_run(robot, q_start, q, label, profile=profile, n_steps=n_steps)
                 for label, q in finals)


def base_poses(quaternions: ArrayLike) -> NDArray[np.float64]:
    """The satellite's poses in the scene for attitudes (wxyz) of shape (..., 4): its rotation
    about its centre of mass at the origin (module docstring), shape (..., 4, 4)."""
    quats = np.asarray(quaternions, dtype=float)
    out = np.zeros(quats.shape[:-1] + (4, 4))
    out[..., :3, :3] = matrix_from_quaternion(quats)
    out[..., 3, 3] = 1.0
    return out


def run_frames(robot: SpaceRobot, run: ManoeuvreRun, index: ArrayLike | None = None) -> NDArray[np.float64]:
    """DH frames 0..7 of the arm along a run, in the scene (the satellite's start frame).

    Args:
        robot: The space robot of the run.
        run: The run.
        index: Which samples of ``run.times`` (default all).

    Returns:
        Shape (k, 8, 4, 4) for k samples (translations [m]).
    """
    idx = np.arange(run.times.size) if index is None else np.atleast_1d(np.asarray(index))
    base = base_poses(run.quaternions[idx]) @ robot.mount
    return frames_in_world(robot.arm, run.joints[idx], base)
