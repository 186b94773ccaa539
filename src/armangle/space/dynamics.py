r"""CasADi momentum model of a free-floating space robot: an SRS arm on a satellite.

Every function here is built once for the SRS structure and takes the robot's numbers
as an input ``params`` (:func:`model_parameters`: DH lengths, joint signs and offsets,
mount, tool, link masses, centres of mass and inertias, satellite mass and inertia), so
one compiled function serves every :class:`~armangle.robots.SpaceRobot`: a new payload
or a URDF-loaded robot needs no new graph and no new compilation. Passing a robot to a
``make_*`` factory instead binds its parameters (a thin wrapper that calls the shared
function).

Conventions (frames in :mod:`armangle.robots`):

* All vectors are in **satellite coordinates** (axes of the satellite frame S, origin at
  the satellite's centre of mass).
* The satellite twist is ``[v_s; w_s]``: the velocity of the satellite's centre of mass
  and its angular velocity, both in satellite coordinates (the body twist of S, which
  is Pinocchio's ``LOCAL`` free-flyer velocity).
* Momentum is ``[P; L]``: linear momentum and angular momentum about the satellite's
  centre of mass, in satellite coordinates. With the twist as above,
  ``[P; L] = H_s [v_s; w_s] + H_sm dq`` (Umetani & Yoshida 1989 write H_b, H_bm), H_s
  (6x6) the spatial inertia of the locked system about S's origin, H_sm (6x7) the
  coupling. The momentum about the inertial origin is zero exactly when ``[P; L]`` is,
  so the zero-momentum satellite twist is ``-H_s^{-1} H_sm dq`` (docs/space-robot.md).
* The generalized Jacobian J* (6x7) maps joint rates to the end-effector twist
  ``[v_e; w_e]`` under zero momentum, in satellite coordinates:
  ``J* = J_m - J_s H_s^{-1} H_sm``.

The zero-momentum twist is solved through the Schur complement of H_s rather than a 6x6
solve: with ``M`` the total mass, ``c`` the system's centre of mass, ``P_m``, ``L_m`` the
momentum of the joint motion with the satellite held still,

.. math:: I_c\, w_s = -(L_m - c \times P_m), \qquad v_s = c \times w_s - P_m / M,

where ``I_c`` is the locked system's inertia about ``c`` (symmetric positive definite,
solved by its adjugate).
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from armangle.arm.dh import DH_COS_ALPHA, DH_SIN_ALPHA, dh_rotation
from armangle.exceptions import InvalidArgumentError
from armangle.robots import SpaceRobot

__all__ = [
    "PARAMETER_LAYOUT",
    "N_PARAMETERS",
    "SpaceModel",
    "bind",
    "make_generalized_jacobian_function",
    "make_inertia_function",
    "make_kinematics_function",
    "make_momentum_function",
    "make_satellite_rate_function",
    "make_satellite_twist_function",
    "model_parameters",
    "symbolic_model",
]

#: Layout of :func:`model_parameters`: (name, length) in order. Rotations are stored
#: column-major (CasADi's order), inertias as (xx, yy, zz, xy, xz, yz).
PARAMETER_LAYOUT: tuple[tuple[str, int], ...] = (
    ("dh_lengths", 4),  # d_bs, d_se, d_ew, d_wt [m]
    ("joint_sign", 7),
    ("joint_offset", 7),  # [rad]
    ("dh0_rotation", 9),  # DH frame 0 in the satellite frame
    ("dh0_position", 3),  # [m]
    ("tool_rotation", 9),  # tool in DH frame 7
    ("tool_position", 3),  # [m]
    ("link_mass", 7),  # [kg]
    ("link_com", 21),  # link i's centre of mass in frame i [m], row i
    ("link_inertia", 42),  # about the centre of mass, frame i's axes [kg m^2]
    ("satellite_mass", 1),  # [kg]
    ("satellite_inertia", 6),  # about its centre of mass, satellite axes [kg m^2]
)
#: Length of the parameter vector.
N_PARAMETERS = sum(n for _, n in PARAMETER_LAYOUT)
_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
_PARAMETERS: weakref.WeakKeyDictionary[SpaceRobot, NDArray[np.float64]] = weakref.WeakKeyDictionary()


def _sym6(m: NDArray[np.float64]) -> list[float]:
    return [float(m[i, j]) for i, j in _SYM]


def model_parameters(robot: SpaceRobot) -> NDArray[np.float64]:
    """The robot's numbers as the ``params`` input of every function here, shape
    (:data:`N_PARAMETERS`,), in the order of :data:`PARAMETER_LAYOUT` (read-only, cached
    per robot).

    Raises:
        TypeError: ``robot`` is not a :class:`~armangle.robots.SpaceRobot`.
    """
    if not isinstance(robot, SpaceRobot):
        raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot")
    cached = _PARAMETERS.get(robot)
    if cached is not None:
        return cached
    arm = robot.arm
    dh0, tool = robot.dh0_in_satellite, arm.tool_transform
    parts = [
        [arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt],
        arm.joint_sign, arm.joint_offset,
        dh0[:3, :3].ravel(order="F"), dh0[:3, 3], tool[:3, :3].ravel(order="F"), tool[:3, 3],
        robot.link_mass, robot.link_com.ravel(),
        np.concatenate([_sym6(i) for i in robot.link_inertia]),
        [robot.satellite_mass], _sym6(robot.satellite_inertia),
    ]
    out = np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts])
    out.setflags(write=False)
    _PARAMETERS[robot] = out  # a SpaceRobot is frozen and hashes by identity
    return out


class _Params(NamedTuple):
    """The parameter vector unpacked into CasADi expressions."""

    d: list[ca.SX]  # DH offsets d_1..d_7 (zeros where the SRS structure has none)
    sign: ca.SX
    offset: ca.SX
    dh0_rot: ca.SX
    dh0_pos: ca.SX
    tool_rot: ca.SX
    tool_pos: ca.SX
    mass: ca.SX
    com: list[ca.SX]
    inertia: list[ca.SX]
    sat_mass: ca.SX
    sat_inertia: ca.SX


def _symmetric(v: ca.SX) -> ca.SX:
    return ca.vertcat(ca.horzcat(v[0], v[3], v[4]), ca.horzcat(v[3], v[1], v[5]),
                      ca.horzcat(v[4], v[5], v[2]))


def _unpack(p: ca.SX) -> _Params:
    at, parts = 0, {}
    for name, n in PARAMETER_LAYOUT:
        parts[name] = p[at:at + n]
        at += n
    dl = parts["dh_lengths"]
    zero = ca.SX(0)
    return _Params(
        [dl[0], zero, dl[1], zero, dl[2], zero, dl[3]],
        parts["joint_sign"], parts["joint_offset"],
        ca.reshape(parts["dh0_rotation"], 3, 3), parts["dh0_position"],
        ca.reshape(parts["tool_rotation"], 3, 3), parts["tool_position"],
        parts["link_mass"],
        [parts["link_com"][3 * i:3 * i + 3] for i in range(7)],
        [_symmetric(parts["link_inertia"][6 * i:6 * i + 6]) for i in range(7)],
        parts["satellite_mass"], _symmetric(parts["satellite_inertia"]),
    )


def joint_rotation(theta: ca.SX, i: int) -> ca.SX:
    """``Rz(theta) Rx(alpha_i)`` of joint i (0-based) as a CasADi matrix: the formula of
    :func:`armangle.arm.dh.dh_rotation` with the exact twist constants."""
    rows = dh_rotation(ca.cos(theta), ca.sin(theta), float(DH_COS_ALPHA[i]), float(DH_SIN_ALPHA[i]))
    return ca.vertcat(*(ca.horzcat(*r) for r in rows))


class _Chain(NamedTuple):
    rot: list[ca.SX]  # R_0..R_7, satellite coordinates
    org: list[ca.SX]  # origins o_0..o_7
    axis: list[ca.SX]  # k_1..k_7: joint axis (with joint_sign) through o_{i-1}
    com: list[ca.SX]  # r_1..r_7
    inertia: list[ca.SX]  # link inertia about its CoM, satellite axes
    ee: ca.SX  # 4x4 tool pose in the satellite frame


def _chain(par: _Params, q: ca.SX) -> _Chain:
    rot, org, axis = [par.dh0_rot], [par.dh0_pos], []
    for i in range(7):
        r = ca.mtimes(rot[-1], joint_rotation(par.sign[i] * q[i] + par.offset[i], i))
        z = rot[-1][:, 2]
        axis.append(par.sign[i] * z)
        org.append(org[-1] + par.d[i] * z)
        rot.append(r)
    com = [org[i + 1] + ca.mtimes(rot[i + 1], par.com[i]) for i in range(7)]
    inertia = [ca.mtimes([rot[i + 1], par.inertia[i], rot[i + 1].T]) for i in range(7)]
    ee = ca.vertcat(ca.horzcat(ca.mtimes(rot[7], par.tool_rot), org[7] + ca.mtimes(rot[7], par.tool_pos)),
                    ca.DM([[0.0, 0.0, 0.0, 1.0]]))
    return _Chain(rot, org, axis, com, inertia, ee)


class _Velocities(NamedTuple):
    omega: list[ca.SX]  # link angular velocities
    com_vel: list[ca.SX]  # link CoM velocities
    ee_twist: ca.SX  # [v_e; w_e] of the tool point


def _velocities(ch: _Chain, dq: ca.SX, v_s: ca.SX, w_s: ca.SX) -> _Velocities:
    """Forward velocity recursion from the satellite twist."""
    w = w_s
    v_org = v_s + ca.cross(w_s, ch.org[0])
    omega, com_vel = [], []
    for i in range(7):
        w = w + ch.axis[i] * dq[i]
        # The piece o_{i-1} -> o_i lies on joint i's axis: fixed in frames i-1 and i.
        v_org = v_org + ca.cross(w, ch.org[i + 1] - ch.org[i])
        omega.append(w)
        com_vel.append(v_org + ca.cross(w, ch.com[i] - ch.org[i + 1]))
    v_ee = v_org + ca.cross(w, ch.ee[:3, 3] - ch.org[7])
    return _Velocities(omega, com_vel, ca.vertcat(v_ee, w))


def _momentum(par: _Params, ch: _Chain, vel: _Velocities, v_s: ca.SX, w_s: ca.SX) -> ca.SX:
    """[P; L about the satellite's CoM] in satellite coordinates, as a direct sum over bodies."""
    p = par.sat_mass * v_s
    ang = ca.mtimes(par.sat_inertia, w_s)
    for i in range(7):
        mv = par.mass[i] * vel.com_vel[i]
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


def _spread(c: ca.SX) -> ca.SX:
    """|c|^2 E - c c^T: the parallel-axis term of a unit point mass at c."""
    return ca.dot(c, c) * ca.DM.eye(3) - ca.mtimes(c, c.T)


def _shift_composite(io: ca.SX, h: ca.SX, mass: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Inertia about the origin and first moment of a composite moved by p (a translation)."""
    io = io + mass * _spread(p) + 2 * ca.dot(p, h) * ca.DM.eye(3) - ca.mtimes(p, h.T) - ca.mtimes(h, p.T)
    return io, h + mass * p


def _zero_momentum_twist(par: _Params, q: ca.SX, dq: ca.SX) -> tuple[ca.SX, ca.SX]:
    r"""(v_s, w_s) under zero momentum, by a composite-rigid-body recursion.

    A backward pass over j = 7..1 carries, in DH frame j-1 and about its origin, the
    composite of links j..7 (mass, first moment ``h``, inertia about the origin
    ``I_o``) and the momentum ``[P_m; L_m]`` of joints j..7 with the satellite at rest.
    Joint j turns the composite rigidly about z_{j-1}, adding
    ``sigma_j dq_j [e_z x h; I_o e_z]``. Moving a frame back is the rotation
    :func:`joint_rotation` and a shift by d_j along z. About half the operations of the
    direct sum over links (:func:`_momentum`, which is kept for H_s and H_sm, so that
    the two cross-check each other in the tests). Then the Schur complement of the
    module docstring.
    """
    mass: ca.SX = ca.SX(0)
    h, io = ca.SX.zeros(3), ca.SX.zeros(3, 3)
    pm, lm = ca.SX.zeros(3), ca.SX.zeros(3)
    for j in range(6, -1, -1):
        cj, mj = par.com[j], par.mass[j]
        mass = mass + mj
        h = h + mj * cj
        io = io + par.inertia[j] + mj * _spread(cj)
        rot = joint_rotation(par.sign[j] * q[j] + par.offset[j], j)
        h, pm, lm = ca.mtimes(rot, h), ca.mtimes(rot, pm), ca.mtimes(rot, lm)
        io = ca.mtimes([rot, io, rot.T])
        if j % 2 == 0:  # d_j is zero on joints 2, 4, 6 (the SRS structure)
            p = ca.vertcat(0, 0, par.d[j])
            io, h = _shift_composite(io, h, mass, p)
            lm = lm + ca.cross(p, pm)
        rate = par.sign[j] * dq[j]
        pm = pm + rate * ca.vertcat(-h[1], h[0], 0)
        lm = lm + rate * io[:, 2]
    r0, o0 = par.dh0_rot, par.dh0_pos
    io, h = _shift_composite(ca.mtimes([r0, io, r0.T]), ca.mtimes(r0, h), mass, o0)
    pm = ca.mtimes(r0, pm)
    lm = ca.mtimes(r0, lm) + ca.cross(o0, pm)
    total = par.sat_mass + mass
    c_sys = h / total
    # Locked inertia about the satellite's CoM, shifted to the system CoM.
    i_c = par.sat_inertia + io - total * _spread(c_sys)
    w_s = -_solve_spd3(i_c, lm - ca.cross(c_sys, pm))
    v_s = ca.cross(c_sys, w_s) - pm / total
    return v_s, w_s


_FUNCTIONS: dict[str, ca.Function] = {}


def _symbols() -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    return (ca.SX.sym("q", 7), ca.SX.sym("dq", 7), ca.SX.sym("satellite_twist", 6),
            ca.SX.sym("params", N_PARAMETERS))


def _build(name: str) -> ca.Function:
    q, dq, tw, p = _symbols()
    par = _unpack(p)
    if name == "space_satellite_twist":
        v_s, w_s = _zero_momentum_twist(par, q, dq)
        return ca.Function(name, [q, dq, p], [ca.vertcat(v_s, w_s)], ["q", "dq", "params"],
                           ["satellite_twist"])
    if name == "space_satellite_rate":
        _, w_s = _zero_momentum_twist(par, q, dq)
        return ca.Function(name, [q, dq, p], [w_s], ["q", "dq", "params"], ["w_s"])
    ch = _chain(par, q)
    vel = _velocities(ch, dq, tw[:3], tw[3:])
    zero = (ca.vertcat(dq, tw), ca.SX.zeros(13))
    if name == "space_kinematics":
        outs = [ca.horzcat(*ch.org), ca.horzcat(*ch.com), ca.horzcat(*vel.omega), ca.horzcat(*vel.com_vel),
                ch.ee, vel.ee_twist]
        return ca.Function(name, [q, dq, tw, p], outs, ["q", "dq", "satellite_twist", "params"],
                           ["frame_origins", "com", "omega", "com_velocity", "ee_pose", "ee_twist"])
    mom = _momentum(par, ch, vel, tw[:3], tw[3:])
    if name == "space_momentum":
        return ca.Function(name, [q, dq, tw, p], [mom], ["q", "dq", "satellite_twist", "params"],
                           ["momentum"])
    if name == "space_inertia":
        hs = ca.substitute(ca.jacobian(mom, tw), *zero)
        hsm = ca.substitute(ca.jacobian(mom, dq), *zero)
        return ca.Function(name, [q, p], [hs, hsm], ["q", "params"], ["H_s", "H_sm"])
    if name == "space_generalized_jacobian":
        jm = ca.substitute(ca.jacobian(vel.ee_twist, dq), *zero)
        js = ca.substitute(ca.jacobian(vel.ee_twist, tw), *zero)
        # Column j of -H_s^{-1} H_sm is the zero-momentum satellite twist for dq = e_j.
        v_s, w_s = _zero_momentum_twist(par, q, dq)
        gs = ca.jacobian(ca.vertcat(v_s, w_s), dq)
        return ca.Function(name, [q, p], [jm + ca.mtimes(js, gs), jm, js], ["q", "params"],
                           ["J_star", "J_m", "J_s"])
    raise KeyError(name)


def _shared(name: str) -> ca.Function:
    fun = _FUNCTIONS.get(name)
    if fun is None:
        fun = _FUNCTIONS[name] = _build(name)
    return fun


def bind(fun: ca.Function, robot: SpaceRobot) -> ca.Function:
    """``fun`` with its last input ``params`` fixed to the robot's: same name, the other
    inputs and all outputs unchanged (a wrapper that calls the shared function)."""
    if not isinstance(robot, SpaceRobot):
        raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot")
    names = fun.name_in()[:-1]
    args = [ca.MX.sym(n, fun.sparsity_in(i)) for i, n in enumerate(names)]
    outs = fun.call([*args, ca.DM(model_parameters(robot))])
    return ca.Function(fun.name(), args, outs, names, fun.name_out())


def _factory(name: str, robot: SpaceRobot | None) -> ca.Function:
    fun = _shared(name)
    return fun if robot is None else bind(fun, robot)


def make_kinematics_function(robot: SpaceRobot | None = None) -> ca.Function:
    """Link kinematics in satellite coordinates, ``casadi.Function`` "space_kinematics".

    Inputs: ``q`` (7) [rad], ``dq`` (7) [rad/s], ``satellite_twist`` (6) = [v_s; w_s]
    [m/s; rad/s], ``params`` (:func:`model_parameters`; absent when ``robot`` is given).
    Outputs: ``frame_origins`` (3x8) origins of DH frames 0..7 [m]; ``com`` (3x7)
    link centres of mass [m]; ``omega`` (3x7) link angular velocities [rad/s];
    ``com_velocity`` (3x7) [m/s]; ``ee_pose`` (4x4) tool pose in the satellite frame
    (translation [m]); ``ee_twist`` (6) [v_e; w_e] of the tool point [m/s; rad/s].
    """
    return _factory("space_kinematics", robot)


def make_momentum_function(robot: SpaceRobot | None = None) -> ca.Function:
    """Total momentum ``[P; L]`` (6) about the satellite's CoM in satellite coordinates,
    "space_momentum". Inputs: ``q``, ``dq``, ``satellite_twist``, ``params``. Output:
    ``momentum`` (6) [kg m/s; kg m^2/s]."""
    return _factory("space_momentum", robot)


def make_inertia_function(robot: SpaceRobot | None = None) -> ca.Function:
    """The inertia matrices ``H_s`` (6x6) and ``H_sm`` (6x7), "space_inertia":
    ``[P; L] = H_s [v_s; w_s] + H_sm dq``, the exact Jacobians of the (linear) momentum
    (entries in [kg], [kg m] and [kg m^2], as the momentum [kg m/s; kg m^2/s] per twist
    [m/s; rad/s] and joint rate [rad/s] needs). Inputs: ``q`` (7) [rad], ``params``."""
    return _factory("space_inertia", robot)


def make_generalized_jacobian_function(robot: SpaceRobot | None = None) -> ca.Function:
    """Generalized Jacobian of the tool, "space_generalized_jacobian".

    Inputs: ``q`` (7) [rad], ``params``. Outputs: ``J_star`` (6x7) = J_m - J_s H_s^{-1} H_sm;
    ``J_m`` (6x7) and ``J_s`` (6x6), the tool twist's [m/s; rad/s] Jacobians with respect
    to the joint rates [rad/s] and the satellite twist [m/s; rad/s] (satellite coordinates).
    """
    return _factory("space_generalized_jacobian", robot)


def make_satellite_twist_function(robot: SpaceRobot | None = None) -> ca.Function:
    """Zero-momentum satellite twist ``[v_s; w_s] = -H_s^{-1} H_sm dq`` [m/s; rad/s],
    "space_satellite_twist". Inputs: ``q`` (7) [rad], ``dq`` (7) [rad/s], ``params``."""
    return _factory("space_satellite_twist", robot)


def make_satellite_rate_function(robot: SpaceRobot | None = None) -> ca.Function:
    """Zero-momentum satellite angular velocity only, "space_satellite_rate": ``q``,
    ``dq``, ``params`` -> ``w_s`` (3) [rad/s]; the part of the twist that the attitude needs."""
    return _factory("space_satellite_rate", robot)


class SpaceModel(NamedTuple):
    """The model functions of :func:`symbolic_model`.

    Attributes:
        kinematics: :func:`make_kinematics_function`.
        momentum: :func:`make_momentum_function`.
        inertia: :func:`make_inertia_function`.
        generalized_jacobian: :func:`make_generalized_jacobian_function`.
        satellite_twist: :func:`make_satellite_twist_function`.
        satellite_rate: :func:`make_satellite_rate_function`.
    """

    kinematics: ca.Function
    momentum: ca.Function
    inertia: ca.Function
    generalized_jacobian: ca.Function
    satellite_twist: ca.Function
    satellite_rate: ca.Function


def symbolic_model(robot: SpaceRobot | None = None) -> SpaceModel:
    """All model functions, shared (``robot`` None, with the ``params`` input) or bound to a robot."""
    return SpaceModel(
        make_kinematics_function(robot),
        make_momentum_function(robot),
        make_inertia_function(robot),
        make_generalized_jacobian_function(robot),
        make_satellite_twist_function(robot),
        make_satellite_rate_function(robot),
    )
