r"""The attitude disturbance of the satellite, in every form the library uses it.

**The objective.** The joints move on the line ``q(s) = q_start + s (q_end - q_start)``;
since the zero-momentum relation is linear and homogeneous in the rates, the
satellite's attitude depends on the path only, not on the timing, and it obeys
``dQ/ds = 1/2 Q (x) (0, w_s(s))`` with ``w_s`` the zero-momentum satellite rate of
:mod:`armangle.space.dynamics` at ``q(s)`` and ``dq = q_end - q_start``.
:func:`make_disturbance_function` integrates this from ``Q = 1`` with ``n_steps``
sixth-order Magnus steps in s (:mod:`armangle.space.motion`), unrolled into one SX graph, and
returns ``|delta_q|``, the vector part of the error quaternion of eq. 4.4 between the
start and end attitudes. :func:`attitude_history` integrates in time instead, along the
trapezoidal profile; the two agree to integrator tolerance (tested).

The forms:

* :func:`make_disturbance_function` / :func:`make_disturbance_map`: CasADi functions of
  (q_start, q_end, params), shared by every robot;
* :func:`attitude_disturbance`: numbers for one robot, batched over end joints;
* :func:`make_arm_angle_objective`: ``|delta_q|^2`` as a function of the arm angle, the
  closed-form IK written in CasADi in front of the integrator;
* :class:`armangle.space.objective.ArmAngleObjective`: that function evaluated in batches at
  (task, psi, GC) columns, compiled to native code (:mod:`armangle._native`);
* :func:`disturbance_curve` and :func:`attitude_history` for figures and checks.
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_joints, check_pose, check_steps
from armangle.arm.configurations import GC
from armangle.arm.kinematics import ik
from armangle.arm.plane import joint_angles
from armangle.exceptions import ShapeError
from armangle.robots import SpaceRobot
from armangle.space.dynamics import N_PARAMETERS, bind, make_satellite_rate_function, model_parameters
from armangle.space.motion import (
    GAUSS_NODES,
    ArrayOps,
    TrapezoidalProfile,
    error_quaternion,
    joint_trajectory,
    magnus_generic,
    magnus_step_vector,
    quaternion_exp,
    quaternion_from_rotation_vector,
    quaternion_multiply,
    quaternion_product,
    time_grid,
)

__all__ = [
    "CASADI_OPS",
    "DEFAULT_HISTORY_STEPS",
    "DEFAULT_STEPS",
    "AttitudeHistory",
    "DisturbanceCurve",
    "attitude_history",
    "attitude_disturbance",
    "disturbance_curve",
    "make_arm_angle_objective",
    "make_disturbance_function",
    "make_disturbance_map",
]

#: Sixth-order Magnus steps in the path parameter of the objective (3 rate evaluations
#: each). Halving the step from here changes |delta_q| by ~1e-11 on the paper's example
#: and by < 1e-9 for moves from the mid-range start to random targets within the limits
#: (tests/test_disturbance.py::test_disturbance_converges). Moves from one joint limit to
#: the other (up to 340 deg per joint) need about twice as many steps: pass ``n_steps``.
DEFAULT_STEPS = 12
#: Magnus steps in time of :func:`attitude_history` (over the whole profile).
DEFAULT_HISTORY_STEPS = 200
#: :class:`~armangle.space.motion.ArrayOps` of CasADi (column 3-vectors).
CASADI_OPS = ArrayOps(ca.dot, ca.cross, ca.sqrt, ca.sin, ca.cos, ca.if_else)

_FUNCTIONS: dict[tuple[object, ...], ca.Function] = {}


class AttitudeHistory(NamedTuple):
    """Satellite attitude along a timed joint motion.

    Attributes:
        delta_q_norm: |delta_q| between start and end attitude (eq. 4.4), float
            (dimensionless: the sine of half the rotation angle).
        delta_q: Vector part of the error quaternion, shape (3,).
        times: Step boundaries [s], shape (n + 1,).
        quaternions: Satellite attitude (wxyz, satellite to inertial) at ``times``, shape (n + 1, 4).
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

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> curve = armangle.disturbance_curve(robot, target, q0, np.radians([-120, -96.45, 60]))
        >>> print(type(curve).__name__, curve.delta_q_norm.round(4), curve.within_limits)
        DisturbanceCurve [0.2297 0.2057 0.1019] [ True  True  True]
    """

    arm_angle: NDArray[np.float64]
    delta_q_norm: NDArray[np.float64]
    q: NDArray[np.float64]
    within_limits: NDArray[np.bool_]


def make_disturbance_function(robot: SpaceRobot | None = None, n_steps: int = DEFAULT_STEPS) -> ca.Function:
    r"""The disturbance objective as a differentiable function, "attitude_disturbance".

    Inputs: ``q_start`` (7), ``q_end`` (7) [rad], ``params`` (the robot,
    :func:`armangle.space.dynamics.model_parameters`). Outputs: ``delta_q_norm`` (1) =
    |delta_q|; ``delta_q`` (3), the vector part of the error quaternion of eq. 4.4
    (start attitude identity, so it is the final attitude's vector part); ``quat`` (4),
    the final attitude (wxyz). One SX graph of ``n_steps`` Magnus steps in the path
    parameter (module docstring); smooth in its inputs except |delta_q| at delta_q = 0
    (use ``delta_q`` squared there). Built once per ``n_steps`` for every robot; with
    ``robot`` the ``params`` input is bound to it (:func:`armangle.space.dynamics.bind`).
    """
    n_steps = check_steps(n_steps)
    key = ("disturbance", n_steps)
    if robot is not None:
        return bind(make_disturbance_function(None, n_steps), robot)
    if key not in _FUNCTIONS:
        q0, qf, p = ca.SX.sym("q_start", 7), ca.SX.sym("q_end", 7), ca.SX.sym("params", N_PARAMETERS)
        dq = qf - q0
        h = 1.0 / n_steps
        nodes = (np.arange(n_steps)[:, None] + GAUSS_NODES[None, :]).ravel() * h
        q_nodes = ca.repmat(q0, 1, nodes.size) + ca.mtimes(dq, ca.DM(nodes).T)
        rate = make_satellite_rate_function().map(nodes.size)
        w_nodes = rate(q_nodes, ca.repmat(dq, 1, nodes.size), p)
        w, v = ca.SX(1.0), ca.SX.zeros(3)
        for k in range(n_steps):
            w1, w2, w3 = (w_nodes[:, 3 * k + i] for i in range(3))
            ew, ev = quaternion_exp(magnus_generic(w1, w2, w3, h, CASADI_OPS), CASADI_OPS)
            w, v = quaternion_product(w, v, ew, ev, CASADI_OPS)
        fun = ca.Function("attitude_disturbance", [q0, qf, p], [ca.norm_2(v), v, ca.vertcat(w, v)],
                          ["q_start", "q_end", "params"], ["delta_q_norm", "delta_q", "quat"])
        _FUNCTIONS[key] = fun.expand()
    return _FUNCTIONS[key]


def make_disturbance_map(robot: SpaceRobot | None, n: int, n_steps: int = DEFAULT_STEPS) -> ca.Function:
    """:func:`make_disturbance_function` mapped over ``n`` columns of ``q_end`` (and
    ``q_start``; a single column broadcasts, as does ``params``), bound to ``robot``
    unless it is None."""
    key = ("disturbance_map", int(n), check_steps(n_steps))
    if key not in _FUNCTIONS:
        # params (input 2) is shared, not repeated: a repeated 119-vector costs ~2 us a column.
        _FUNCTIONS[key] = make_disturbance_function(None, n_steps).map(f"attitude_disturbance_map_{int(n)}",
                                                                       "serial", int(n), [2], [])
    return _FUNCTIONS[key] if robot is None else bind(_FUNCTIONS[key], robot)


def attitude_disturbance(robot: SpaceRobot, q_start: ArrayLike, q_end: ArrayLike, *,
                n_steps: int | None = None) -> NDArray[np.float64]:
    """|delta_q| of the satellite after the straight joint-space move q_start -> q_end.

    Args:
        robot: The robot.
        q_start: Start joints [rad], shape (7,).
        q_end: End joints [rad], shape (..., 7); a batch is evaluated in one mapped call.
        n_steps: Integrator steps in the path parameter (default :data:`DEFAULT_STEPS`).

    Returns:
        |delta_q| of shape q_end.shape[:-1] (a float array; 0-d for one q_end).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> sol = armangle.ik(robot.arm, target, np.radians(-96.45), (1, 1, 1))
        >>> print(f'{float(armangle.attitude_disturbance(robot, q0, sol.q)):.4f}')
        0.2057
    """
    q0 = check_joints(q_start, "q_start")
    qf = check_joints(q_end, "q_end")
    if q0.shape != (7,):
        raise ShapeError("q_start", q0.shape, "(7,)")
    steps = DEFAULT_STEPS if n_steps is None else check_steps(n_steps)
    params = model_parameters(robot)
    flat = qf.reshape(-1, 7)
    if flat.shape[0] == 0:
        return np.empty(qf.shape[:-1])
    if flat.shape[0] == 1:
        one = float(make_disturbance_function(None, steps)(q0, flat[0], params)[0])
        return np.asarray(one).reshape(qf.shape[:-1])
    out = make_disturbance_map(None, flat.shape[0], steps)(q0, flat.T, params)[0]
    return np.asarray(out).reshape(qf.shape[:-1])


def attitude_history(robot: SpaceRobot, q_start: ArrayLike, q_end: ArrayLike, *,
                     profile: TrapezoidalProfile | None = None,
                     n_steps: int = DEFAULT_HISTORY_STEPS) -> AttitudeHistory:
    r"""Integrate the satellite's attitude in time along the trapezoidal joint motion.

    ``dQ/dt = 1/2 Q (x) (0, w_s(t))`` (eq. 4.3, body form) with ``w_s(t)`` the
    zero-momentum rate at ``q(t), dq(t)`` of :func:`armangle.space.motion.joint_trajectory`,
    from ``Q(0) = 1``, by ``n_steps`` sixth-order Magnus steps on
    :func:`armangle.space.motion.time_grid` (equal within each profile phase). The rates at all
    Gauss nodes come from one mapped CasADi call.

    Args:
        robot: The robot.
        q_start: Start joints [rad], shape (7,).
        q_end: End joints [rad], shape (7,).
        profile: Timing; the paper's 20/3/3 s by default.
        n_steps: Number of time steps.
    """
    profile = TrapezoidalProfile() if profile is None else profile
    q0 = check_joints(q_start, "q_start")
    qf = check_joints(q_end, "q_end")
    if q0.shape != (7,) or qf.shape != (7,):
        raise ShapeError("q_start/q_end", q0.shape if q0.shape != (7,) else qf.shape, "(7,)")
    grid = time_grid(profile, check_steps(n_steps))
    h = np.diff(grid)
    t_nodes = (grid[:-1, None] + h[:, None] * GAUSS_NODES[None, :]).ravel()
    traj = joint_trajectory(q0, qf, t_nodes, profile)
    rate = make_satellite_rate_function().map("rate_map", "serial", t_nodes.size, [2], [])  # params shared
    w = np.asarray(rate(traj.q.T, traj.dq.T, model_parameters(robot))).T.reshape(-1, GAUSS_NODES.size, 3)
    steps = quaternion_from_rotation_vector(magnus_step_vector(w, h))
    quats = np.empty((grid.size, 4))
    quats[0] = (1.0, 0.0, 0.0, 0.0)
    for k in range(h.size):
        quats[k + 1] = quaternion_multiply(quats[k], steps[k])
    err = error_quaternion(quats[0], quats[-1])  # Eqn. 4.4.
    joints = joint_trajectory(q0, qf, grid, profile).q
    return AttitudeHistory(float(np.linalg.norm(err[1:])), err[1:], grid, quats, joints)


def disturbance_curve(robot: SpaceRobot, pose: ArrayLike, q_start: ArrayLike, arm_angles: ArrayLike,
                      gc: GC = (1, 1, 1), *, n_steps: int | None = None) -> DisturbanceCurve:
    """|delta_q| as a function of the arm angle for one target pose and GC.

    The closed-form IK (numpy, batched over psi) gives q_end(psi); the mapped objective
    evaluates all valid ones in one call. Arm angles whose IK fails or leaves the joint
    limits get NaN.

    Args:
        robot: The robot.
        pose: Target tool pose in the arm's world frame, shape (4, 4).
        q_start: Start joints [rad], shape (7,).
        arm_angles: psi [rad], shape (n,).
        gc: Global configuration (GC2, GC4, GC6).
        n_steps: Magnus steps of the objective (default :data:`DEFAULT_STEPS`).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> curve = armangle.disturbance_curve(robot, target, q0, np.radians([-120, -96.45, 60]))
        >>> print(type(curve).__name__, curve.delta_q_norm.round(4), curve.within_limits)
        DisturbanceCurve [0.2297 0.2057 0.1019] [ True  True  True]
    """
    pose = check_pose(pose)
    if pose.shape != (4, 4):
        raise ShapeError("pose", pose.shape, "(4, 4)")
    psi = np.atleast_1d(np.asarray(arm_angles, dtype=float)).reshape(-1)
    sol = ik(robot.arm, pose, psi, gc)
    ok = np.asarray(sol.within_limits, dtype=bool).reshape(-1)
    q = np.asarray(sol.q).reshape(-1, 7)
    values = np.full(psi.shape, np.nan)
    if ok.any():
        values[ok] = attitude_disturbance(robot, q_start, q[ok], n_steps=n_steps).reshape(-1)
    return DisturbanceCurve(psi, values, q, ok)


def _acos(x: ca.SX) -> ca.SX:
    return ca.acos(ca.fmin(ca.fmax(x, -1.0), 1.0))


def make_arm_angle_objective(n_steps: int = DEFAULT_STEPS, derivative: bool = True) -> ca.Function:
    r"""``|delta_q|^2`` as a function of the arm angle, "arm_angle_objective".

    The closed-form IK is written in CasADi from a pose's joint coefficients
    (:func:`armangle.arm.plane.joint_coefficients`) with the same formula as the numeric
    IK (:func:`armangle.arm.plane.joint_angles`), so that psi -> q_end -> ``|delta_q|^2`` is
    one expression graph.

    Inputs: ``psi`` (1) [rad]; ``coef`` (36), one GC's coefficients flattened from
    shape (6, 2, 3) column-major; ``cos_sign`` (2), the signs of theta_2 and theta_6;
    ``theta4`` (1) [rad]; ``q_offset`` (7) [rad], q = joint_sign * theta + q_offset (the
    joint offset and the 2 pi shift of each joint's representative); ``q_start`` (7)
    [rad]; ``params`` (the robot). Outputs: ``f`` = ``|delta_q|^2`` and, with
    ``derivative``, ``df`` = d f / d psi [1/rad] (forward mode).
    """
    key = ("arm_angle_objective", check_steps(n_steps), bool(derivative))
    if key not in _FUNCTIONS:
        dist = make_disturbance_function(None, n_steps)
        psi, coef, cs = ca.SX.sym("psi"), ca.SX.sym("coef", 36), ca.SX.sym("cos_sign", 2)
        th4, qoff, q0 = ca.SX.sym("theta4"), ca.SX.sym("q_offset", 7), ca.SX.sym("q_start", 7)
        p = ca.SX.sym("params", N_PARAMETERS)
        c = ca.reshape(coef, 6, 6)  # column j: (a_n, b_n, c_n, a_d, b_d, c_d) of joint j
        s, co = ca.sin(psi), ca.cos(psi)
        num = c[0, :] * s + c[1, :] * co + c[2, :]
        den = c[3, :] * s + c[4, :] * co + c[5, :]
        theta = ca.vertcat(*joint_angles(num, den, cs[0], cs[1], th4, ca.atan2, _acos))
        sign = p[4:11]  # joint_sign in armangle.space.dynamics.PARAMETER_LAYOUT
        f = ca.sumsqr(dist(q0, sign * theta + qoff, p)[1])
        outs, names = [f], ["f"]
        if derivative:
            outs.append(ca.jtimes(f, psi, ca.SX(1.0)))
            names.append("df")
        # cse: common subexpressions shared once (about 12% fewer instructions here).
        _FUNCTIONS[key] = ca.Function("arm_angle_objective", [psi, coef, cs, th4, qoff, q0, p], outs,
                                      ["psi", "coef", "cos_sign", "theta4", "q_offset", "q_start", "params"],
                                      names, {"cse": True})
    return _FUNCTIONS[key]
