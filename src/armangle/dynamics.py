r"""CasADi model of a free-floating space robot and the base-disturbance objective.

Everything here is built from a :class:`~armangle.space_robot.SpaceRobot` as CasADi SX
expressions, wrapped in named ``casadi.Function`` objects, and cached per robot
instance (the cache holds the robot weakly). Conventions:

* All vectors are in **base coordinates** (axes of the base frame B, origin at the
  base's centre of mass; see :mod:`armangle.space_robot`).
* The base twist is ``[v_b; w_b]``: the velocity of the base's centre of mass and the
  base's angular velocity, both in base coordinates (the body twist of B, which is
  also Pinocchio's ``LOCAL`` free-flyer velocity).
* Momentum is ``[P; L]``: linear momentum and angular momentum about the base's
  centre of mass, in base coordinates. With the base twist as above,
  ``[P; L] = H_b [v_b; w_b] + H_bm dq`` (Umetani & Yoshida 1989), H_b (6x6) the
  spatial inertia of the locked system about B's origin, H_bm (6x7) the coupling.
  The momentum about the inertial origin is zero exactly when ``[P; L]`` is (it is
  ``[P; L + x_b x P]``), so the zero-momentum base twist is
  ``-H_b^{-1} H_bm dq`` (DESIGN.md section 4).
* The generalized Jacobian J* (6x7) maps joint rates to the end-effector twist
  ``[v_e; w_e]`` (velocity of the tool point relative to the inertial frame and the
  tool's angular velocity) under zero momentum, in base coordinates:
  ``J* = J_m - J_b H_b^{-1} H_bm``. Multiply by ``blockdiag(R_b, R_b)`` for inertial
  coordinates.

The zero-momentum base twist is solved through the Schur complement of H_b rather
than a 6x6 solve: with ``M`` the total mass, ``c`` the system's centre of mass,
``P_m``, ``L_m`` the momentum of the joint motion with the base held still,

.. math:: I_c\, w_b = -(L_m - c \times P_m), \qquad v_b = c \times w_b - P_m / M,

where ``I_c`` is the locked system's inertia about ``c`` (symmetric positive
definite, solved by its adjugate).

**The objective.** The joints move on the line ``q(s) = q0 + s (qf - q0)``; since the
zero-momentum relation is linear and homogeneous in the rates, the base attitude
depends on the path only, not on the timing, and it obeys
``dQ/ds = 1/2 Q (x) (0, w_b(s))`` with ``w_b(s) = -[I_c^{-1} (L_m - c x P_m)](q(s), qf - q0)``.
:func:`make_disturbance_function` integrates this from ``Q = 1`` with ``n_steps``
sixth-order Magnus steps in s (:mod:`armangle.motion`), unrolled into one SX graph,
and returns ``|delta_q|``, the vector part of the error quaternion of eq. 4.4 between
the start and end attitudes. :func:`attitude_history` integrates in time instead,
along the trapezoidal profile, for the history; the two agree to integrator
tolerance (tested).
"""

from __future__ import annotations

import weakref
from typing import Any, NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import ik
from .motion import (
    GAUSS_NODES,
    TrapezoidalProfile,
    error_quaternion,
    joint_trajectory,
    magnus_generic,
    magnus_step_vector,
    quaternion_from_rotation_vector,
    quaternion_multiply,
    time_grid,
)
from .robots import DH_ALPHA
from .space_robot import SpaceRobot
from .validation import check_joints, check_pose

__all__ = [
    "DEFAULT_HISTORY_STEPS",
    "DEFAULT_STEPS",
    "AttitudeHistory",
    "DisturbanceCurve",
    "SpaceRobotModel",
    "attitude_history",
    "base_disturbance",
    "disturbance_curve",
    "make_base_rate_function",
    "make_base_twist_function",
    "make_disturbance_function",
    "make_disturbance_map",
    "make_generalized_jacobian_function",
    "make_inertia_function",
    "make_kinematics_function",
    "make_momentum_function",
    "symbolic_model",
]

#: Sixth-order Magnus steps in the path parameter of the objective (3 base-rate
#: evaluations each). Halving the step from here changes |delta_q| by ~1e-11 on the
#: paper's example and by < 1e-9 for moves from the mid-range start to random targets
#: within the limits (tests/test_dynamics.py::test_disturbance_converges). Moves
#: from one joint limit to the other (up to 340 deg per joint) need about twice as
#: many steps for the same accuracy: pass ``n_steps``.
DEFAULT_STEPS = 12
#: Magnus steps in time of :func:`attitude_history` (over the whole profile).
DEFAULT_HISTORY_STEPS = 200
#: Threads of the mapped objective (casadi ``map(..., "thread", n)``).
MAP_THREADS = 2
#: Below this squared step angle [rad^2] the quaternion exponential uses its Taylor
#: series (relative truncation error < 1e-18), avoiding 0/0 and keeping derivatives finite.
_EXP_SERIES_BELOW = 1e-6


class SpaceRobotModel(NamedTuple):
    """The cached CasADi functions of one robot (see the ``make_*`` factories)."""

    kinematics: ca.Function
    momentum: ca.Function
    inertia: ca.Function
    generalized_jacobian: ca.Function
    base_twist: ca.Function
    base_rate: ca.Function


class AttitudeHistory(NamedTuple):
    """Base attitude along a timed joint motion.

    Attributes:
        delta_q_norm: |delta_q| between start and end attitude (eq. 4.4), float.
        delta_q: Vector part of the error quaternion, shape (3,).
        times: Step boundaries [s], shape (n + 1,).
        quaternions: Base attitude (wxyz, base to inertial) at ``times``, shape (n + 1, 4).
        joints: Joint positions at ``times`` [rad], shape (n + 1, 7).
    """

    delta_q_norm: float
    delta_q: NDArray[np.float64]
    times: NDArray[np.float64]
    quaternions: NDArray[np.float64]
    joints: NDArray[np.float64]


class DisturbanceCurve(NamedTuple):
    """|delta_q| over arm angles for one pose and GC.

    Attributes:
        arm_angle: psi [rad], shape (n,).
        delta_q_norm: |delta_q|, NaN where the IK has no solution within the limits, shape (n,).
        q: IK joints [rad] (NaN where invalid), shape (n, 7).
        within_limits: IK valid and within the joint limits, shape (n,).
    """

    arm_angle: NDArray[np.float64]
    delta_q_norm: NDArray[np.float64]
    q: NDArray[np.float64]
    within_limits: NDArray[np.bool_]


_CACHE: weakref.WeakKeyDictionary[SpaceRobot, dict[Any, Any]] = weakref.WeakKeyDictionary()


def _cache(robot: SpaceRobot) -> dict[Any, Any]:
    if not isinstance(robot, SpaceRobot):
        raise TypeError(f"robot must be a SpaceRobot, got {type(robot).__name__}")
    entry = _CACHE.get(robot)
    if entry is None:
        entry = {}
        _CACHE[robot] = entry
    return entry


def _snap(x: float) -> float:
    """Round cos/sin of the DH twists to the exact 0 and +-1 they are, so that the SX
    graph simplifies multiplications by them away."""
    r = round(x)
    return float(r) if abs(x - r) < 1e-14 else float(x)


class _Chain(NamedTuple):
    rot: list[ca.SX]  # R_0..R_7, base coordinates
    org: list[ca.SX]  # origins o_0..o_7
    axis: list[ca.SX]  # k_1..k_7: joint axis (with joint_sign) through o_{i-1}
    com: list[ca.SX]  # r_1..r_7
    inertia: list[ca.SX]  # link inertia about its CoM, base axes
    ee: ca.SX  # 4x4 tool pose in base frame


def _chain(robot: SpaceRobot, q: ca.SX) -> _Chain:
    arm = robot.arm
    t0 = robot.dh0_in_base
    rot = [ca.SX(ca.DM(t0[:3, :3]))]
    org = [ca.SX(ca.DM(t0[:3, 3]))]
    axis: list[ca.SX] = []
    for i in range(7):
        th = arm.joint_sign[i] * q[i] + arm.joint_offset[i]
        c, s = ca.cos(th), ca.sin(th)
        ca_, sa = _snap(np.cos(DH_ALPHA[i])), _snap(np.sin(DH_ALPHA[i]))
        r = rot[-1]
        x, y, z = r[:, 0], r[:, 1], r[:, 2]
        # Columns of R Rz(theta) Rx(alpha).
        cx = c * x + s * y
        cy = -s * x + c * y
        new = ca.horzcat(cx, ca_ * cy + sa * z, -sa * cy + ca_ * z)
        axis.append(arm.joint_sign[i] * z)
        org.append(org[-1] + arm.dh_d[i] * z)
        rot.append(new)
    com, inertia = [], []
    for i in range(7):
        r = rot[i + 1]
        com.append(org[i + 1] + ca.mtimes(r, ca.DM(robot.link_com[i])))
        inertia.append(ca.mtimes([r, ca.DM(robot.link_inertia[i]), r.T]))
    tool = arm.tool_transform
    ee = ca.vertcat(
        ca.horzcat(ca.mtimes(rot[7], ca.DM(tool[:3, :3])), org[7] + ca.mtimes(rot[7], ca.DM(tool[:3, 3]))),
        ca.DM([[0.0, 0.0, 0.0, 1.0]]),
    )
    return _Chain(rot, org, axis, com, inertia, ee)


class _Velocities(NamedTuple):
    omega: list[ca.SX]  # link angular velocities
    com_vel: list[ca.SX]  # link CoM velocities
    ee_twist: ca.SX  # [v_e; w_e] of the tool point


def _velocities(
    robot: SpaceRobot, ch: _Chain, dq: ca.SX, v_b: ca.SX | None, w_b: ca.SX | None
) -> _Velocities:
    """Forward velocity recursion; ``v_b = w_b = None`` means a base at rest."""
    w = ca.SX.zeros(3) if w_b is None else w_b
    v = ca.SX.zeros(3) if v_b is None else v_b
    v_org = v + ca.cross(w, ch.org[0]) if w_b is not None else v
    omega, com_vel = [], []
    for i in range(7):
        w = w + ch.axis[i] * dq[i]
        # The piece o_{i-1} -> o_i lies on joint i's axis: fixed in frames i-1 and i.
        v_org = v_org + ca.cross(w, ch.org[i + 1] - ch.org[i])
        omega.append(w)
        com_vel.append(v_org + ca.cross(w, ch.com[i] - ch.org[i + 1]))
    p_ee = ch.ee[:3, 3]
    v_ee = v_org + ca.cross(w, p_ee - ch.org[7])
    return _Velocities(omega, com_vel, ca.vertcat(v_ee, w))


def _momentum(robot: SpaceRobot, ch: _Chain, vel: _Velocities, v_b: ca.SX | None, w_b: ca.SX | None) -> ca.SX:
    """[P; L about the base CoM] in base coordinates."""
    p = ca.SX.zeros(3)
    ang = ca.SX.zeros(3)
    if v_b is not None:
        p = p + robot.base_mass * v_b
    if w_b is not None:
        ang = ang + ca.mtimes(ca.DM(robot.base_inertia), w_b)
    for i in range(7):
        mv = robot.link_mass[i] * vel.com_vel[i]
        p = p + mv
        ang = ang + ca.mtimes(ch.inertia[i], vel.omega[i]) + ca.cross(ch.com[i], mv)
    return ca.vertcat(p, ang)


def _solve_spd3(a: ca.SX, b: ca.SX) -> ca.SX:
    """a^{-1} b for a symmetric 3x3 a, by the adjugate (a is an inertia: well conditioned)."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[1, 2]
    c01 = a[0, 2] * a[1, 2] - a[0, 1] * a[2, 2]
    c02 = a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]
    c11 = a[0, 0] * a[2, 2] - a[0, 2] * a[0, 2]
    c12 = a[0, 1] * a[0, 2] - a[0, 0] * a[1, 2]
    c22 = a[0, 0] * a[1, 1] - a[0, 1] * a[0, 1]
    det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    x0 = c00 * b[0] + c01 * b[1] + c02 * b[2]
    x1 = c01 * b[0] + c11 * b[1] + c12 * b[2]
    x2 = c02 * b[0] + c12 * b[1] + c22 * b[2]
    return ca.vertcat(x0, x1, x2) / det


def _spread(c: Any) -> Any:
    """|c|^2 E - c c^T: the parallel-axis term of a unit point mass at c."""
    return ca.dot(c, c) * ca.DM.eye(3) - ca.mtimes(c, c.T)


def _shift_composite(io: Any, h: Any, mass: float, p: Any) -> tuple[Any, Any]:
    """Inertia about the origin and first moment of a composite moved by p (a translation)."""
    io = io + mass * _spread(p) + 2 * ca.dot(p, h) * ca.DM.eye(3) - ca.mtimes(p, h.T) - ca.mtimes(h, p.T)
    return io, h + mass * p


def _zero_momentum_twist(robot: SpaceRobot, q: ca.SX, dq: ca.SX) -> tuple[ca.SX, ca.SX]:
    r"""(v_b, w_b) under zero momentum, by a composite-rigid-body recursion.

    A backward pass over j = 7..1 carries, in DH frame j-1 and about its origin, the
    composite of links j..7 (mass, first moment ``h``, inertia about the origin
    ``I_o``) and the momentum ``[P_m; L_m]`` of joints j..7 with the base at rest.
    Joint j turns the composite rigidly about z_{j-1}, adding
    ``sigma_j dq_j [e_z x h; I_o e_z]``. Moving a frame back is the rotation
    ``Rz(theta_j) Rx(alpha_j)`` (with constant 0/+-1 entries that the SX graph
    simplifies) and a shift by d_j along z. About half the operations of the
    direct sum over links (:func:`_momentum`, which is kept for H_b and H_bm, so the
    two cross-check each other in the tests). Then the Schur complement of the
    module docstring.
    """
    arm = robot.arm
    mass = 0.0
    h = ca.SX.zeros(3)
    io = ca.SX.zeros(3, 3)
    pm = ca.SX.zeros(3)
    lm = ca.SX.zeros(3)
    for j in range(6, -1, -1):
        cj = robot.link_com[j]
        mass += robot.link_mass[j]
        h = h + robot.link_mass[j] * ca.DM(cj)
        io = io + ca.DM(robot.link_inertia[j] + robot.link_mass[j] * (cj @ cj * np.eye(3) - np.outer(cj, cj)))
        th = arm.joint_sign[j] * q[j] + arm.joint_offset[j]
        c, s = ca.cos(th), ca.sin(th)
        cal, sal = _snap(np.cos(DH_ALPHA[j])), _snap(np.sin(DH_ALPHA[j]))
        rot = ca.vertcat(
            ca.horzcat(c, -s * cal, s * sal), ca.horzcat(s, c * cal, -c * sal), ca.horzcat(0, sal, cal)
        )
        h = ca.mtimes(rot, h)
        io = ca.mtimes([rot, io, rot.T])
        pm = ca.mtimes(rot, pm)
        lm = ca.mtimes(rot, lm)
        d = arm.dh_d[j]
        if d != 0.0:
            p = ca.DM([0.0, 0.0, d])
            io, h = _shift_composite(io, h, mass, p)
            lm = lm + ca.cross(p, pm)
        rate = arm.joint_sign[j] * dq[j]
        pm = pm + rate * ca.vertcat(-h[1], h[0], 0)
        lm = lm + rate * io[:, 2]
    t0 = robot.dh0_in_base
    r0, o0 = ca.DM(t0[:3, :3]), ca.DM(t0[:3, 3])
    io, h = _shift_composite(ca.mtimes([r0, io, r0.T]), ca.mtimes(r0, h), mass, o0)
    pm = ca.mtimes(r0, pm)
    lm = ca.mtimes(r0, lm) + ca.cross(o0, pm)
    total = robot.total_mass
    c_sys = h / total
    # Locked inertia about the base CoM, shifted to the system CoM.
    i_c = ca.DM(robot.base_inertia) + io - total * _spread(c_sys)
    w_b = -_solve_spd3(i_c, lm - ca.cross(c_sys, pm))
    v_b = ca.cross(c_sys, w_b) - pm / total
    return v_b, w_b


def make_kinematics_function(robot: SpaceRobot) -> ca.Function:
    """Link kinematics in base coordinates, as ``casadi.Function`` "space_kinematics".

    Inputs: ``q`` (7), ``dq`` (7) [rad/s], ``base_twist`` (6) = [v_b; w_b].
    Outputs: ``frame_origins`` (3x8) origins of DH frames 0..7 [m]; ``com`` (3x7)
    link centres of mass [m]; ``omega`` (3x7) link angular velocities [rad/s];
    ``com_velocity`` (3x7) [m/s]; ``ee_pose`` (4x4) tool pose in the base frame;
    ``ee_twist`` (6) [v_e; w_e] of the tool point.
    """
    cache = _cache(robot)
    if "kinematics" not in cache:
        q, dq, tw = ca.SX.sym("q", 7), ca.SX.sym("dq", 7), ca.SX.sym("base_twist", 6)
        ch = _chain(robot, q)
        vel = _velocities(robot, ch, dq, tw[:3], tw[3:])
        cache["kinematics"] = ca.Function(
            "space_kinematics",
            [q, dq, tw],
            [
                ca.horzcat(*ch.org),
                ca.horzcat(*ch.com),
                ca.horzcat(*vel.omega),
                ca.horzcat(*vel.com_vel),
                ch.ee,
                vel.ee_twist,
            ],
            ["q", "dq", "base_twist"],
            ["frame_origins", "com", "omega", "com_velocity", "ee_pose", "ee_twist"],
        )
    return cache["kinematics"]  # type: ignore[no-any-return]


def make_momentum_function(robot: SpaceRobot) -> ca.Function:
    """Total momentum ``[P; L]`` (6) about the base CoM in base coordinates, "space_momentum".

    Inputs: ``q`` (7), ``dq`` (7), ``base_twist`` (6). Output: ``momentum`` (6)
    [kg m/s; kg m^2/s].
    """
    cache = _cache(robot)
    if "momentum" not in cache:
        q, dq, tw = ca.SX.sym("q", 7), ca.SX.sym("dq", 7), ca.SX.sym("base_twist", 6)
        ch = _chain(robot, q)
        vel = _velocities(robot, ch, dq, tw[:3], tw[3:])
        cache["momentum"] = ca.Function(
            "space_momentum",
            [q, dq, tw],
            [_momentum(robot, ch, vel, tw[:3], tw[3:])],
            ["q", "dq", "base_twist"],
            ["momentum"],
        )
    return cache["momentum"]  # type: ignore[no-any-return]


def make_inertia_function(robot: SpaceRobot) -> ca.Function:
    """The inertia matrices ``H_b`` (6x6) and ``H_bm`` (6x7), "space_inertia".

    ``[P; L] = H_b [v_b; w_b] + H_bm dq``; they are the exact Jacobians of the
    (linear) momentum with respect to the base twist and the joint rates.
    Input: ``q`` (7). Outputs: ``H_b``, ``H_bm``.
    """
    cache = _cache(robot)
    if "inertia" not in cache:
        q, dq, tw = ca.SX.sym("q", 7), ca.SX.sym("dq", 7), ca.SX.sym("base_twist", 6)
        ch = _chain(robot, q)
        vel = _velocities(robot, ch, dq, tw[:3], tw[3:])
        h = _momentum(robot, ch, vel, tw[:3], tw[3:])
        hb = ca.substitute(ca.jacobian(h, tw), ca.vertcat(dq, tw), ca.SX.zeros(13))
        hbm = ca.substitute(ca.jacobian(h, dq), ca.vertcat(dq, tw), ca.SX.zeros(13))
        cache["inertia"] = ca.Function("space_inertia", [q], [hb, hbm], ["q"], ["H_b", "H_bm"])
    return cache["inertia"]  # type: ignore[no-any-return]


def make_generalized_jacobian_function(robot: SpaceRobot) -> ca.Function:
    """Generalized Jacobian of the tool, "space_generalized_jacobian".

    Input: ``q`` (7). Outputs: ``J_star`` (6x7) = J_m - J_b H_b^{-1} H_bm; ``J_m``
    (6x7) and ``J_b`` (6x6), the tool twist's Jacobians with respect to the joint
    rates and the base twist. All in base coordinates (module docstring).
    """
    cache = _cache(robot)
    if "generalized_jacobian" not in cache:
        q, dq, tw = ca.SX.sym("q", 7), ca.SX.sym("dq", 7), ca.SX.sym("base_twist", 6)
        ch = _chain(robot, q)
        vel = _velocities(robot, ch, dq, tw[:3], tw[3:])
        zero = (ca.vertcat(dq, tw), ca.SX.zeros(13))
        jm = ca.substitute(ca.jacobian(vel.ee_twist, dq), *zero)
        jb = ca.substitute(ca.jacobian(vel.ee_twist, tw), *zero)
        # Column j of -H_b^{-1} H_bm is the zero-momentum base twist for dq = e_j.
        v_b, w_b = _zero_momentum_twist(robot, q, dq)
        gb = ca.jacobian(ca.vertcat(v_b, w_b), dq)
        cache["generalized_jacobian"] = ca.Function(
            "space_generalized_jacobian",
            [q],
            [jm + ca.mtimes(jb, gb), jm, jb],
            ["q"],
            ["J_star", "J_m", "J_b"],
        )
    return cache["generalized_jacobian"]  # type: ignore[no-any-return]


def make_base_twist_function(robot: SpaceRobot) -> ca.Function:
    """Zero-momentum base twist ``[v_b; w_b] = -H_b^{-1} H_bm dq``, "space_base_twist".

    Inputs: ``q`` (7), ``dq`` (7). Output: ``base_twist`` (6), base coordinates.
    """
    cache = _cache(robot)
    if "base_twist" not in cache:
        q, dq = ca.SX.sym("q", 7), ca.SX.sym("dq", 7)
        v_b, w_b = _zero_momentum_twist(robot, q, dq)
        cache["base_twist"] = ca.Function(
            "space_base_twist", [q, dq], [ca.vertcat(v_b, w_b)], ["q", "dq"], ["base_twist"]
        )
    return cache["base_twist"]  # type: ignore[no-any-return]


def make_base_rate_function(robot: SpaceRobot) -> ca.Function:
    """Zero-momentum base angular velocity only, "space_base_rate": ``q``, ``dq`` -> ``w_b`` (3).

    The part of :func:`make_base_twist_function` that the attitude needs (fewer
    operations: the base velocity is not formed).
    """
    cache = _cache(robot)
    if "base_rate" not in cache:
        q, dq = ca.SX.sym("q", 7), ca.SX.sym("dq", 7)
        _, w_b = _zero_momentum_twist(robot, q, dq)
        cache["base_rate"] = ca.Function("space_base_rate", [q, dq], [w_b], ["q", "dq"], ["w_b"])
    return cache["base_rate"]  # type: ignore[no-any-return]


def symbolic_model(robot: SpaceRobot) -> SpaceRobotModel:
    """All model functions of ``robot``, built on first use and cached."""
    return SpaceRobotModel(
        make_kinematics_function(robot),
        make_momentum_function(robot),
        make_inertia_function(robot),
        make_generalized_jacobian_function(robot),
        make_base_twist_function(robot),
        make_base_rate_function(robot),
    )


def _quat_mul_sx(a: ca.SX, b: ca.SX) -> ca.SX:
    wa, va, wb, vb = a[0], a[1:], b[0], b[1:]
    return ca.vertcat(wa * wb - ca.dot(va, vb), wa * vb + wb * va + ca.cross(va, vb))


def _quat_exp_sx(phi: ca.SX) -> ca.SX:
    th2 = ca.dot(phi, phi)
    small = th2 < _EXP_SERIES_BELOW
    th = ca.sqrt(ca.if_else(small, _EXP_SERIES_BELOW, th2))
    # cos(th/2) and sin(th/2)/th, with series below the threshold.
    cos_half = ca.if_else(small, 1 - th2 / 8 + th2**2 / 384, ca.cos(th / 2))
    sinc_half = ca.if_else(small, 0.5 - th2 / 48 + th2**2 / 3840, ca.sin(th / 2) / th)
    return ca.vertcat(cos_half, sinc_half * phi)


def make_disturbance_function(robot: SpaceRobot, n_steps: int = DEFAULT_STEPS) -> ca.Function:
    r"""The base-disturbance objective as a differentiable function, "base_disturbance".

    Inputs: ``q0`` (7) start joints, ``qf`` (7) end joints [rad]. Outputs:
    ``delta_q_norm`` (1) = |delta_q|; ``delta_q`` (3), the vector part of the error
    quaternion of eq. 4.4 (start attitude identity, so it is the final attitude's
    vector part); ``quat`` (4), the final base attitude (wxyz). One SX graph of
    ``n_steps`` Magnus steps in the path parameter (module docstring); smooth in both
    inputs except |delta_q| at delta_q = 0 (use ``delta_q`` squared there).

    Args:
        robot: The robot.
        n_steps: Magnus steps over s in [0, 1].
    """
    n_steps = int(n_steps)
    if n_steps < 1:
        raise ValueError(f"n_steps must be at least 1, got {n_steps}")
    cache = _cache(robot)
    key = ("disturbance", n_steps)
    if key not in cache:
        rate = make_base_rate_function(robot)
        q0, qf = ca.SX.sym("q0", 7), ca.SX.sym("qf", 7)
        dq = qf - q0
        h = 1.0 / n_steps
        nodes = (np.arange(n_steps)[:, None] + GAUSS_NODES[None, :]).ravel() * h
        q_nodes = ca.repmat(q0, 1, nodes.size) + ca.mtimes(dq, ca.DM(nodes).T)
        w_nodes = rate.map(nodes.size)(q_nodes, ca.repmat(dq, 1, nodes.size))
        quat = ca.SX(ca.DM([1.0, 0.0, 0.0, 0.0]))
        for k in range(n_steps):
            w1, w2, w3 = (w_nodes[:, 3 * k + i] for i in range(3))
            quat = _quat_mul_sx(quat, _quat_exp_sx(magnus_generic(w1, w2, w3, h, ca.cross)))
        dvec = quat[1:]  # Eqn. 4.4 with Q0 = identity: delta_q = q_f.
        fun = ca.Function(
            "base_disturbance",
            [q0, qf],
            [ca.norm_2(dvec), dvec, quat],
            ["q0", "qf"],
            ["delta_q_norm", "delta_q", "quat"],
        )
        cache[key] = fun.expand()
    return cache[key]  # type: ignore[no-any-return]


def make_disturbance_map(
    robot: SpaceRobot, n: int, n_steps: int = DEFAULT_STEPS, threads: int = MAP_THREADS
) -> ca.Function:
    """:func:`make_disturbance_function` mapped over ``n`` columns of ``qf`` (and ``q0``).

    Inputs ``q0`` (7xn or 7x1, broadcast), ``qf`` (7xn); outputs as the single
    function with n columns. Evaluated on ``threads`` threads.
    """
    cache = _cache(robot)
    key = ("disturbance_map", int(n), int(n_steps), int(threads))
    if key not in cache:
        base = make_disturbance_function(robot, n_steps)
        cache[key] = base.map(int(n), "thread", int(threads)) if threads > 1 else base.map(int(n))
    return cache[key]  # type: ignore[no-any-return]


def base_disturbance(
    robot: SpaceRobot,
    q0: ArrayLike,
    qf: ArrayLike,
    *,
    n_steps: int | None = None,
    history: bool = False,
    profile: TrapezoidalProfile | None = None,
) -> Any:
    """|delta_q| of the base after the straight joint-space move q0 -> qf.

    Args:
        robot: The robot.
        q0: Start joints [rad], shape (7,).
        qf: End joints [rad], shape (..., 7); a batch is evaluated in one mapped call.
        n_steps: Integrator steps: in the path parameter (default
            :data:`DEFAULT_STEPS`), or with ``history`` in time (default
            :data:`DEFAULT_HISTORY_STEPS`).
        history: Also integrate in time along ``profile`` and return the history.
        profile: Timing for ``history`` (the paper's 20/3/3 s by default); the final
            attitude does not depend on it.

    Returns:
        |delta_q| of shape qf.shape[:-1] (a float array; 0-d for one qf), or with
        ``history`` an :class:`AttitudeHistory` (single qf only).
    """
    q0 = check_joints(q0, "q0")
    qf = check_joints(qf, "qf")
    if q0.shape != (7,):
        raise ValueError(f"q0 must have shape (7,), got {q0.shape}")
    if history:
        if qf.shape != (7,):
            raise ValueError(f"history=True takes a single qf of shape (7,), got {qf.shape}")
        return attitude_history(
            robot, q0, qf, profile=profile, n_steps=DEFAULT_HISTORY_STEPS if n_steps is None else n_steps
        )
    steps = DEFAULT_STEPS if n_steps is None else int(n_steps)
    batch = qf.shape[:-1]
    flat = qf.reshape(-1, 7)
    if flat.shape[0] == 1:
        out = make_disturbance_function(robot, steps)(q0, flat[0])[0]
        return np.asarray(float(out)).reshape(batch)
    fun = make_disturbance_map(robot, flat.shape[0], steps)
    return np.asarray(fun(q0, flat.T)[0]).reshape(batch)


def attitude_history(
    robot: SpaceRobot,
    q0: ArrayLike,
    qf: ArrayLike,
    *,
    profile: TrapezoidalProfile | None = None,
    n_steps: int = DEFAULT_HISTORY_STEPS,
) -> AttitudeHistory:
    r"""Integrate the base attitude in time along the trapezoidal joint motion.

    ``dQ/dt = 1/2 Q (x) (0, w_b(t))`` (eq. 4.3, body form) with
    ``w_b(t)`` the zero-momentum base rate at ``q(t), dq(t)`` of
    :func:`armangle.motion.joint_trajectory`, from ``Q(0) = 1``, by ``n_steps``
    sixth-order Magnus steps on :func:`armangle.motion.time_grid` (equal within each
    profile phase). The base rates at all Gauss nodes come from one mapped CasADi call.

    Args:
        robot: The robot.
        q0: Start joints [rad], shape (7,).
        qf: End joints [rad], shape (7,).
        profile: Timing; the paper's 20/3/3 s by default.
        n_steps: Number of time steps.
    """
    profile = TrapezoidalProfile() if profile is None else profile
    q0 = check_joints(q0, "q0")
    qf = check_joints(qf, "qf")
    grid = time_grid(profile, int(n_steps))
    h = np.diff(grid)
    t_nodes = (grid[:-1, None] + h[:, None] * GAUSS_NODES[None, :]).ravel()
    traj = joint_trajectory(q0, qf, t_nodes, profile)
    rate = make_base_rate_function(robot)
    w = np.asarray(rate.map(t_nodes.size)(traj.q.T, traj.dq.T)).T.reshape(-1, GAUSS_NODES.size, 3)
    steps = quaternion_from_rotation_vector(magnus_step_vector(w, h))
    quats = np.empty((grid.size, 4))
    quats[0] = (1.0, 0.0, 0.0, 0.0)
    for k in range(h.size):
        quats[k + 1] = quaternion_multiply(quats[k], steps[k])
    err = error_quaternion(quats[0], quats[-1])  # Eqn. 4.4.
    joints = joint_trajectory(q0, qf, grid, profile).q
    return AttitudeHistory(float(np.linalg.norm(err[1:])), err[1:], grid, quats, joints)


def disturbance_curve(
    robot: SpaceRobot,
    pose: ArrayLike,
    q0: ArrayLike,
    arm_angles: ArrayLike,
    gc: tuple[int, int, int] = (1, 1, 1),
    *,
    n_steps: int | None = None,
) -> DisturbanceCurve:
    """|delta_q| as a function of the arm angle for one target pose and GC.

    The closed-form IK (numpy, batched over psi) gives q_f(psi); the mapped
    objective evaluates all valid ones in one call. Arm angles whose IK fails or
    leaves the joint limits get NaN.

    Args:
        robot: The robot.
        pose: Target tool pose in the arm's world frame (``arm.fk``'s frame), shape (4, 4).
        q0: Start joints [rad], shape (7,).
        arm_angles: psi [rad], shape (n,).
        gc: Global configuration (GC2, GC4, GC6).
        n_steps: Magnus steps of the objective (default :data:`DEFAULT_STEPS`).
    """
    pose = check_pose(pose)
    if pose.shape != (4, 4):
        raise ValueError(f"pose must have shape (4, 4), got {pose.shape}")
    psi = np.atleast_1d(np.asarray(arm_angles, dtype=float)).reshape(-1)
    sol = ik(robot.arm, pose, psi, gc)
    ok = np.asarray(sol.within_limits, dtype=bool).reshape(-1)
    q = np.asarray(sol.q).reshape(-1, 7)
    values = np.full(psi.shape, np.nan)
    if ok.any():
        values[ok] = base_disturbance(robot, q0, q[ok], n_steps=n_steps).reshape(-1)
    return DisturbanceCurve(psi, values, q, ok)
