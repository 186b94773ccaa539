"""The arm as a 3-D scene: what the viewer (:mod:`armangle.viz.viewer`) and the animation
(:mod:`armangle.viz.plots.animation`) draw, computed by the library's own kinematics.

* :func:`frames_in_world`: the DH frames 0..7 of joint vectors in a world frame
  (``base @ dh0_transform @ dh_frames``), whose origins give the stick figure;
* :func:`elbow_circles`: the elbow's circle over the self-motion of one target, per GC,
  with the GC's exact feasible set marked on it;
* :func:`snap`: the feasible (arm angle, GC) nearest a request, the rule by which the
  viewer's slider and GC selector stay within the feasible sets;
* :func:`arm_pose_at`: one target solved at one arm angle (:func:`armangle.ik`);
* :func:`satellite_box`: the uniform box with a satellite's mass and inertia.

Nothing here computes kinematics of its own: IK is :func:`armangle.ik`, the frames are
:func:`armangle.arm.kinematics.dh_frames`, the sets :func:`armangle.feasible_arm_angles_all`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.arm.configurations import GC, GCS
from armangle.arm.feasible import FeasibleArmAngles
from armangle.arm.kinematics import dh_frames, fk, ik
from armangle.robots import SpaceRobot, SRSArm

__all__ = [
    "CHAIN",
    "CIRCLE_SAMPLES",
    "ArmPose",
    "ElbowCircle",
    "arm_pose_at",
    "arm_size",
    "elbow_circles",
    "frames_in_world",
    "satellite_box",
    "snap",
]

#: DH frame origins that are distinct points of the chain: mount (0), shoulder (1),
#: elbow (3), wrist (5) and flange (7); frames 2, 4, 6 share the origins of 1, 3, 5.
CHAIN = (0, 1, 3, 5, 7)
#: Samples of the elbow circle over the full turn of the arm angle (1 deg apart, both
#: ends included): fine enough that an arc of the feasible set is drawn to within 1 deg.
CIRCLE_SAMPLES = 361


class ArmPose(NamedTuple):
    """A target solved at one arm angle.

    Attributes:
        arm_angle: psi [rad].
        gc: The global configuration.
        q: Joints [rad], shape (7,).
        frames: DH frames 0..7 in the world frame, shape (8, 4, 4) (translations [m]).
        tool: Tool pose in the world frame, shape (4, 4) (translation [m]).
        within_limits: Whether every joint is within its limits.
    """

    arm_angle: float
    gc: GC
    q: NDArray[np.float64]
    frames: NDArray[np.float64]
    tool: NDArray[np.float64]
    within_limits: bool


class ElbowCircle(NamedTuple):
    """The elbow's path over the self-motion of one target in one GC.

    Attributes:
        gc: The global configuration.
        arm_angles: psi over the full turn [rad], shape (n,).
        points: Elbow positions (DH frame 3's origin) in the world frame [m], shape (n, 3).
        feasible: Whether each psi lies in the GC's exact feasible set, shape (n,).
        centre: Centre of the circle (on the shoulder-wrist axis) [m], shape (3,).
    """

    gc: GC
    arm_angles: NDArray[np.float64]
    points: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    centre: NDArray[np.float64]


def frames_in_world(arm: SRSArm, q: ArrayLike, base: ArrayLike | None = None) -> NDArray[np.float64]:
    """Poses of DH frames 0..7 in the world frame, ``base @ dh0_transform @ dh_frames(arm, q)``.

    Args:
        arm: The arm.
        q: Joints [rad], shape (..., 7).
        base: Pose of the arm's world frame in the scene's world frame, shape (4, 4) or
            broadcasting against q's batch as (..., 4, 4) (default identity; a space
            robot's is the satellite's attitude times its ``mount``).

    Returns:
        Shape (..., 8, 4, 4) (translations [m]).
    """
    frames = dh_frames(arm, q)
    lead = np.eye(4) if base is None else np.asarray(base, dtype=float)
    lead = lead @ arm.dh0_transform
    return np.asarray(lead[..., None, :, :] @ frames)


def arm_size(arm: SRSArm) -> float:
    """Length of the chain, ``d_bs + d_se + d_ew + d_wt`` [m]: the scale of the drawing."""
    return float(arm.d_bs + arm.d_se + arm.d_ew + arm.d_wt)


def arm_pose_at(arm: SRSArm, pose: ArrayLike, arm_angle: float, gc: GC,
                base: ArrayLike | None = None) -> ArmPose:
    """The target ``pose`` solved at ``arm_angle`` in ``gc`` (:func:`armangle.ik`).

    Args:
        arm: The arm.
        pose: Tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        arm_angle: psi [rad].
        gc: The global configuration.
        base: Pose of the arm's world frame in the scene, see :func:`frames_in_world`.

    Raises:
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError: From :func:`armangle.ik`.
    """
    sol = ik(arm, pose, float(arm_angle), gc)
    lead = np.eye(4) if base is None else np.asarray(base, dtype=float)
    return ArmPose(float(arm_angle), gc, sol.q, frames_in_world(arm, sol.q, lead),
                   lead @ fk(arm, sol.q), bool(sol.within_limits))


def elbow_circles(arm: SRSArm, pose: ArrayLike, sets: Mapping[GC, FeasibleArmAngles],
                  base: ArrayLike | None = None, samples: int = CIRCLE_SAMPLES) -> dict[GC, ElbowCircle]:
    """The elbow's circle of every GC in ``sets``, sampled over the full turn of psi.

    Args:
        arm: The arm.
        pose: Tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        sets: The exact feasible sets, e.g. :func:`armangle.feasible_arm_angles_all`.
        base: Pose of the arm's world frame in the scene, see :func:`frames_in_world`.
        samples: Points on each circle, -pi to pi with both ends.
    """
    psi = np.linspace(-np.pi, np.pi, samples)
    out = {}
    for gc, fs in sets.items():
        q = ik(arm, pose, psi, gc).q
        frames = frames_in_world(arm, q, base)
        points = frames[:, 3, :3, 3]
        shoulder, wrist = frames[0, 1, :3, 3], frames[0, 5, :3, 3]
        axis = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
        centre = shoulder + float((points[0] - shoulder) @ axis) * axis
        out[gc] = ElbowCircle(gc, psi, points, np.asarray(fs.contains(psi)), centre)
    return out


def snap(sets: Mapping[GC, FeasibleArmAngles], arm_angle: float, gc: GC) -> tuple[float, GC] | None:
    """The feasible (arm angle, GC) nearest a requested one, or None when every set is empty.

    The GC is kept when its set is not empty; otherwise the GC (in the order of
    :data:`~armangle.arm.configurations.GCS`) whose set comes nearest to ``arm_angle`` along
    the circle is taken. The arm angle moves to the nearest member of the GC's set
    (:meth:`armangle.IntervalSet.nearest`), so it is unchanged when already feasible.

    Args:
        sets: Feasible sets by GC.
        arm_angle: The requested psi [rad].
        gc: The requested GC.
    """
    if gc in sets and not sets[gc].is_empty:
        return sets[gc].nearest(arm_angle), gc
    best: tuple[float, float, GC] | None = None
    for other in GCS:
        if other not in sets or sets[other].is_empty:
            continue
        psi = sets[other].nearest(arm_angle)
        dist = abs(float(np.angle(np.exp(1j * (psi - arm_angle)))))
        if best is None or dist < best[0]:
            best = (dist, psi, other)
    return None if best is None else (best[1], best[2])


def satellite_box(robot: SpaceRobot) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Edges [m] and axes of the uniform box with the satellite's mass and inertia.

    A uniform box of edges a, b, c has ``I_x = m (b^2 + c^2) / 12`` (and so on) about its
    principal axes, so ``a^2 = 6 (I_y + I_z - I_x) / m``.

    Returns:
        The edge lengths [m], shape (3,), and the box's axes as the columns of a proper
        rotation (the principal axes of the satellite's inertia), shape (3, 3).
    """
    moments, axes = np.linalg.eigh(robot.satellite_inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    edges = np.sqrt(6.0 / robot.satellite_mass * (moments.sum() - 2.0 * moments))
    return edges, axes
