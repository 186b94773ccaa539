r"""Joint motion and base attitude: the trapezoidal profile, quaternions, eqs. 4.3-4.4.

Quaternions are ``wxyz`` (scalar first), unit, and map base coordinates to inertial
coordinates: ``x_inertial = R(Q) x_base``. The base's angular velocity ``w_b`` is in
base (body) coordinates, so the attitude obeys the body form of eq. 4.3,
:math:`\dot Q = \tfrac12\, Q \otimes (0, \omega_b)` (the paper's eq. 4.3 prints the
body form on its left and the world form on its right; docs/space-robot.md).

The joints move on the straight line ``q(t) = q_start + s(t) (q_end - q_start)`` where ``s`` rises
from 0 to 1 with a synchronized trapezoidal velocity profile: every joint accelerates,
cruises and decelerates at the same times, so the path is the same line for every
timing and only its speed changes.

Integration is by the sixth-order Magnus method with three Gauss-Legendre nodes per
step (Blanes, Casas & Ros, BIT 40(3), 2000, eq. (4.8); Blanes, Casas, Oteo & Ros,
Phys. Rep. 470, 2009, section 5). For ``Y' = A(t) Y`` and ``A_i = h A(t + c_i h)`` at
the nodes ``c = 1/2 - sqrt(15)/10, 1/2, 1/2 + sqrt(15)/10``:

.. math::
    \alpha_1 = A_2,\quad \alpha_2 = \tfrac{\sqrt{15}}{3}(A_3 - A_1),\quad
    \alpha_3 = \tfrac{10}{3}(A_3 - 2A_2 + A_1),\\
    C_1 = [\alpha_1, \alpha_2],\quad C_2 = -\tfrac{1}{60}[\alpha_1, 2\alpha_3 + C_1],\\
    \Omega = \alpha_1 + \tfrac{1}{12}\alpha_3
             + \tfrac{1}{240}[-20\alpha_1 - \alpha_3 + C_1, \alpha_2 + C_2],
    \qquad Y(t + h) = e^{\Omega} Y(t).

For rotations ``A = [w]x`` and ``[[a]x, [b]x] = [a x b]x``, so everything is in
rotation vectors. The body-frame attitude obeys ``R' = R [w]x`` (multiplication on
the right); its inverse obeys the left form with ``-w``, hence the step is
``Q <- Q (x) exp(phi)`` with ``phi = -Omega(-h w_1, -h w_2, -h w_3)``. The step keeps Q
a unit quaternion exactly and is sixth order in h for smooth rates (the order is
checked in tests/test_motion.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.arm.dh import Expr
from armangle.exceptions import InvalidArgumentError

__all__ = [
    "EXP_SERIES_BELOW",
    "GAUSS_NODES",
    "NUMPY_OPS",
    "ArrayOps",
    "JointTrajectory",
    "TrapezoidalProfile",
    "error_quaternion",
    "joint_trajectory",
    "magnus_generic",
    "magnus_step_vector",
    "matrix_from_quaternion",
    "quaternion_conjugate",
    "quaternion_exp",
    "quaternion_from_rotation_vector",
    "quaternion_multiply",
    "quaternion_product",
    "rotation_vector_from_quaternion",
    "rpy_from_quaternion",
    "time_grid",
    "trapezoid_scaling",
]

#: Gauss-Legendre nodes on [0, 1] of the sixth-order Magnus step.
GAUSS_NODES = np.array([0.5 - np.sqrt(15.0) / 10.0, 0.5, 0.5 + np.sqrt(15.0) / 10.0])


@dataclass(frozen=True)
class TrapezoidalProfile:
    """Timing of a synchronized trapezoidal velocity profile.

    The path parameter's rate rises linearly to its cruise value in ``accel_time``,
    stays there, and falls linearly to zero in the last ``decel_time``. Zero
    acceleration and deceleration times give the motion linear in time.

    Attributes:
        duration: Total time T [s] (paper: 20).
        accel_time: Acceleration time t_a [s] (paper: 3).
        decel_time: Deceleration time t_d [s] (paper: 3).
    """

    duration: float = 20.0
    accel_time: float = 3.0
    decel_time: float = 3.0

    def __post_init__(self) -> None:
        for name in ("duration", "accel_time", "decel_time"):
            value = float(getattr(self, name))
            if not np.isfinite(value) or value < 0:
                raise InvalidArgumentError(name, value, "a finite non-negative number of seconds")
            object.__setattr__(self, name, value)
        if self.duration <= 0:
            raise InvalidArgumentError("duration", self.duration, "a positive number of seconds")
        if self.accel_time + self.decel_time > self.duration:
            raise InvalidArgumentError("accel_time + decel_time", self.accel_time + self.decel_time,
                                       f"at most the duration, {self.duration} s")

    @property
    def cruise_rate(self) -> float:
        """Peak rate of the path parameter ds/dt [1/s]: the area under the trapezoid is 1."""
        return 1.0 / (self.duration - 0.5 * (self.accel_time + self.decel_time))

    @property
    def phase_times(self) -> NDArray[np.float64]:
        """(0, t_a, T - t_d, T) [s]: where the acceleration jumps."""
        return np.array([0.0, self.accel_time, self.duration - self.decel_time, self.duration])

    def scaling(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(s, ds/dt, d2s/dt2) [1, 1/s, 1/s^2] at times t [s]; see :func:`trapezoid_scaling`."""
        return trapezoid_scaling(self, t)


class JointTrajectory(NamedTuple):
    """Joint position, velocity and acceleration, each shape (..., 7) [rad, rad/s, rad/s^2]."""

    q: NDArray[np.float64]
    dq: NDArray[np.float64]
    ddq: NDArray[np.float64]


def trapezoid_scaling(
    profile: TrapezoidalProfile, t: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Path parameter s(t) in [0, 1] and its first two time derivatives.

    Args:
        profile: The timing.
        t: Times [s], any shape; clipped to [0, T] (the joints rest outside).

    Returns:
        ``(s, ds/dt, d2s/dt2)`` [1, 1/s, 1/s^2], each of t's shape. At the two switching times the
        acceleration takes its value on the later phase. With a zero acceleration
        (deceleration) time the rate jumps at t = 0 (t = T); it is the cruise rate
        there, the rate of the motion on [0, T].
    """
    t = np.asarray(t, dtype=float)
    T, ta, td = profile.duration, profile.accel_time, profile.decel_time
    v = profile.cruise_rate
    tc = np.clip(t, 0.0, T)
    t_dec = T - td
    acc = v / ta if ta > 0 else 0.0
    dec = v / td if td > 0 else 0.0
    in_acc = tc < ta
    in_dec = tc >= t_dec
    rest = tc - t_dec
    s = np.where(
        in_acc,
        0.5 * acc * tc**2,
        np.where(in_dec, 1.0 - 0.5 * v * td + v * rest - 0.5 * dec * rest**2, v * (tc - 0.5 * ta)),
    )
    ds = np.where(in_acc, acc * tc, np.where(in_dec, v - dec * rest, v))
    dds = np.where(in_acc, acc, np.where(in_dec, -dec, 0.0))
    outside = (t < 0.0) | (t > T)
    s = np.where(t >= T, 1.0, np.where(t <= 0.0, 0.0, s))
    return s, np.where(outside, 0.0, ds), np.where(outside | (t == T), 0.0, dds)


def joint_trajectory(
    q_start: ArrayLike, q_end: ArrayLike, t: ArrayLike, profile: TrapezoidalProfile | None = None
) -> JointTrajectory:
    """Joints on the straight line q_start -> q_end under the synchronized profile.

    Args:
        q_start: Start joints [rad], shape (7,).
        q_end: End joints [rad], shape (7,).
        t: Times [s], shape (n,) or scalar.
        profile: Timing; the paper's 20/3/3 s by default.

    Returns:
        :class:`JointTrajectory` with arrays of shape t.shape + (7,).
    """
    profile = TrapezoidalProfile() if profile is None else profile
    q_start = np.asarray(q_start, dtype=float)
    dq = np.asarray(q_end, dtype=float) - q_start
    s, ds, dds = trapezoid_scaling(profile, t)
    return JointTrajectory(q_start + s[..., None] * dq, ds[..., None] * dq, dds[..., None] * dq)


def time_grid(profile: TrapezoidalProfile, n_steps: int) -> NDArray[np.float64]:
    """Step boundaries of a fixed-step integration over [0, T], shape (n_steps + 1,).

    The steps are equal within each phase of the profile, and the phase boundaries
    t_a and T - t_d are grid points, so that no step straddles a jump of the
    acceleration (which would cost the integrator its order). The ``n_steps`` steps
    are shared among the phases in proportion to their durations, each non-empty
    phase getting at least one.
    """
    if n_steps < 1:
        raise InvalidArgumentError("n_steps", n_steps, "an integer of at least 1")
    edges = profile.phase_times
    lengths = np.diff(edges)
    active = lengths > 0
    if n_steps < active.sum():
        raise InvalidArgumentError("n_steps", n_steps, f"at least {int(active.sum())} for this profile")
    counts = np.where(active, np.maximum(1, np.floor(n_steps * lengths / profile.duration)), 0).astype(int)
    while counts.sum() < n_steps:
        share = np.where(active, lengths / np.maximum(counts, 1), -1.0)
        counts[int(np.argmax(share))] += 1
    while counts.sum() > n_steps:
        share = np.where(counts > 1, lengths / counts, np.inf)
        counts[int(np.argmin(share))] -= 1
    pieces = [
        np.linspace(a, b, k + 1)[:-1] for a, b, k in zip(edges[:-1], edges[1:], counts, strict=True) if k > 0
    ]
    return np.concatenate(pieces + [edges[-1:]])


class ArrayOps(NamedTuple):
    """The operations that the array-generic formulas of this module use, for one array
    library: numpy (:data:`NUMPY_OPS`) or CasADi (``armangle.space.disturbance.CASADI_OPS``).

    Vectors are the last axis for numpy (shape (..., 3)) and column 3-vectors for CasADi.

    Attributes:
        dot: Dot product of two vectors, keeping a trailing axis of length 1 for numpy.
        cross: Cross product.
        sqrt: Elementwise square root.
        sin: Elementwise sine.
        cos: Elementwise cosine.
        where: ``where(condition, a, b)`` elementwise (``np.where``, ``casadi.if_else``).
    """

    dot: Callable[[Expr, Expr], Expr]
    cross: Callable[[Expr, Expr], Expr]
    sqrt: Callable[[Expr], Expr]
    sin: Callable[[Expr], Expr]
    cos: Callable[[Expr], Expr]
    where: Callable[[NDArray[np.bool_] | bool, Expr, Expr], Expr]


#: :class:`ArrayOps` of numpy, on vectors along the last axis.
NUMPY_OPS = ArrayOps(lambda a, b: np.sum(a * b, axis=-1, keepdims=True), np.cross, np.sqrt, np.sin, np.cos,
                     np.where)

#: Below this squared rotation angle [rad^2] the quaternion exponential uses its Taylor
#: series (relative truncation error < 1e-18), avoiding 0/0 and keeping derivatives finite.
EXP_SERIES_BELOW = 1e-6


def quaternion_product(wa: Expr, va: Expr, wb: Expr, vb: Expr, ops: ArrayOps) -> tuple[Expr, Expr]:
    """Hamilton product of quaternions given as (scalar, vector) parts, for any
    :class:`ArrayOps`: returns the parts ``(w, v)`` of ``(wa, va) (x) (wb, vb)``."""
    return wa * wb - ops.dot(va, vb), wa * vb + wb * va + ops.cross(va, vb)


def quaternion_exp(phi: Expr, ops: ArrayOps) -> tuple[Expr, Expr]:
    """exp of a rotation vector phi [rad] as quaternion parts ``(w, v)``, for any
    :class:`ArrayOps`; the Taylor series of cos(x/2) and sin(x/2)/x below
    :data:`EXP_SERIES_BELOW` (in x^2) keeps it finite and smooth at phi = 0."""
    th2 = ops.dot(phi, phi)
    small = th2 < EXP_SERIES_BELOW
    th = ops.sqrt(ops.where(small, EXP_SERIES_BELOW, th2))
    cos_half = ops.where(small, 1 - th2 / 8 + th2**2 / 384, ops.cos(th / 2))
    sinc_half = ops.where(small, 0.5 - th2 / 48 + th2**2 / 3840, ops.sin(th / 2) / th)
    return cos_half, sinc_half * phi


def quaternion_multiply(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Hamilton product a (x) b of wxyz quaternions, shape (..., 4)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    w, v = quaternion_product(a[..., :1], a[..., 1:], b[..., :1], b[..., 1:], NUMPY_OPS)
    return np.concatenate([w, v], axis=-1)


def quaternion_conjugate(q: ArrayLike) -> NDArray[np.float64]:
    """Conjugate (inverse of a unit quaternion), shape (..., 4)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def error_quaternion(q_start: ArrayLike, q_end: ArrayLike) -> NDArray[np.float64]:
    r"""Error quaternion of eq. 4.4 between two attitudes, shape (..., 4).

    :math:`\delta\eta = \eta_0\eta_f + q_0^T q_f`,
    :math:`\delta q = \eta_0 q_f - \eta_f q_0 - \tilde q_0 q_f`, which is
    ``conj(q_start) (x) q_end``: the rotation from the start to the end attitude in
    start-attitude coordinates. ``|delta q| = sin(angle / 2)``.
    """
    q0 = np.asarray(q_start, dtype=float)
    qf = np.asarray(q_end, dtype=float)
    eta0, v0 = q0[..., :1], q0[..., 1:]
    etaf, vf = qf[..., :1], qf[..., 1:]
    d_eta = eta0 * etaf + (v0 * vf).sum(-1, keepdims=True)  # Eqn. 4.4.
    d_q = eta0 * vf - etaf * v0 - np.cross(v0, vf)  # Eqn. 4.4.
    return np.concatenate([d_eta, d_q], axis=-1)


def quaternion_from_rotation_vector(phi: ArrayLike) -> NDArray[np.float64]:
    """exp of a rotation vector phi [rad] as a wxyz quaternion, shape (..., 4)."""
    w, v = quaternion_exp(np.asarray(phi, dtype=float), NUMPY_OPS)
    return np.concatenate([w, v], axis=-1)


def rotation_vector_from_quaternion(q: ArrayLike) -> NDArray[np.float64]:
    """log of a unit wxyz quaternion: rotation vector [rad] with angle in [0, pi], shape (..., 3)."""
    q = np.asarray(q, dtype=float)
    q = np.where(q[..., :1] < 0, -q, q)
    vn = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(vn, q[..., :1])
    small = vn < 1e-12
    k = np.where(small, 2.0, angle / np.where(small, 1.0, vn))
    return k * q[..., 1:]


def matrix_from_quaternion(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix of a unit wxyz quaternion, shape (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def rpy_from_quaternion(q: ArrayLike) -> NDArray[np.float64]:
    """Roll, pitch, yaw [rad] of R = Rz(yaw) Ry(pitch) Rx(roll), shape (..., 3)."""
    r = matrix_from_quaternion(q)
    roll = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    pitch = np.arcsin(np.clip(-r[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def _magnus_left(a1: Expr, a2: Expr, a3: Expr, cross: Callable[[Expr, Expr], Expr]) -> Expr:
    """Omega of the left form from the scaled rates A_i = h w_i (module docstring)."""
    al1 = a2
    al2 = (np.sqrt(15.0) / 3.0) * (a3 - a1)
    al3 = (10.0 / 3.0) * (a3 - 2.0 * a2 + a1)
    c1 = cross(al1, al2)
    c2 = (-1.0 / 60.0) * cross(al1, 2.0 * al3 + c1)
    return al1 + al3 / 12.0 + (1.0 / 240.0) * cross(-20.0 * al1 - al3 + c1, al2 + c2)


def magnus_generic(w1: Expr, w2: Expr, w3: Expr, h: Expr, ops: ArrayOps) -> Expr:
    """Rotation vector of one body-frame Magnus step for any :class:`ArrayOps` (numpy
    arrays of shape (..., 3), CasADi 3-vectors), from the body rates at the three nodes."""
    return -_magnus_left(-h * w1, -h * w2, -h * w3, ops.cross)


def magnus_step_vector(w: ArrayLike, h: ArrayLike) -> NDArray[np.float64]:
    r"""Rotation vector phi of one sixth-order Magnus step (module docstring), shape (..., 3).

    ``Q(t + h) = Q(t) (x) exp(phi)``.

    Args:
        w: Body rates at the three nodes :data:`GAUSS_NODES` of the step,
            shape (..., 3 nodes, 3) [rad per unit of the step variable].
        h: Step length in the step variable's unit (e.g. [s]), shape broadcasting
            against (...).
    """
    w = np.asarray(w, dtype=float)
    h = np.asarray(h, dtype=float)[..., None]
    return np.asarray(magnus_generic(w[..., 0, :], w[..., 1, :], w[..., 2, :], h, NUMPY_OPS))
