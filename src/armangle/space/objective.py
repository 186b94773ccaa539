r"""The arm-angle objective ``|delta_q|^2`` evaluated in batches of columns, one column a
(task, arm angle, GC): the CasADi function of :func:`armangle.space.disturbance.make_arm_angle_objective`
evaluated column by column by its C code compiled into the native core (:mod:`armangle._native`),
or mapped over the columns by CasADi's virtual machine for the variants not compiled in.

A task is one target pose with its start joints; :class:`ArmAngleObjective` holds one task
(column index = GC index) or many (column index = 8 * task + GC index), so that a search over
many tasks evaluates all of them in one call (:func:`armangle.search.solver.solve_batch`).
"""

from __future__ import annotations

import threading
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._native import RawFunction, compiled_variant, compiling_enabled, raw_function
from armangle.arm.configurations import COS_SIGN, GC4_INDEX
from armangle.arm.plane import ArmPlane, joint_angles, joint_coefficients
from armangle.exceptions import ShapeError
from armangle.robots import JointLimits, SpaceRobot
from armangle.space.disturbance import make_arm_angle_objective
from armangle.space.dynamics import model_parameters

__all__ = ["ArmAngleObjective", "raw_objective"]

_FUNCTIONS: dict[tuple[object, ...], ca.Function] = {}
_RAW: dict[tuple[object, ...], RawFunction | None] = {}
_COS_SIGN = COS_SIGN.copy()
_COS_SIGN.setflags(write=False)
_COS_SIGN_26 = np.ascontiguousarray(COS_SIGN[:, [1, 4]])
_COS_SIGN_26.setflags(write=False)


def raw_objective(n_steps: int, derivative: bool) -> RawFunction | None:
    """The compiled objective of one column as a C function (:func:`armangle._native.raw_function`);
    None where compiling is off or the variant is not compiled in."""
    if not compiling_enabled():
        return None
    raw = raw_function(n_steps, derivative)
    # The kernels pass 7 inputs and read 1 (2 with the derivative) outputs, and share one
    # array of output pointers: no scratch entries beyond the outputs (sz_res = n_out).
    n_out = 1 + int(derivative)
    fits = raw is not None and (raw.n_in, raw.n_out, raw.sizes[1]) == (7, n_out, n_out)
    return raw if fits else None


def _mapped(n_steps: int, derivative: bool, size: int, shared_start: bool) -> ca.Function:
    """The interpreted objective mapped over ``size`` columns; q_start shared by the
    columns or one per column."""
    key = ("arm_angle_map", int(n_steps), bool(derivative), int(size), shared_start)
    if key not in _FUNCTIONS:
        # Serial: on this 2-core machine CasADi's "thread" map of these small functions
        # measured slower than serial. params (input 6), and q_start (5) for one task, are
        # shared, not repeated per column.
        shared = [5, 6] if shared_start else [6]
        name = f"arm_angle_map_{size}" + ("" if shared_start else "_tasks")
        _FUNCTIONS[key] = make_arm_angle_objective(n_steps, derivative).map(name, "serial", size, shared, [])
    return _FUNCTIONS[key]


class _Buffers(threading.local):
    """Per thread: the zero-copy evaluation buffer of each mapped objective, with its
    output arrays (``casadi.Function.buffer``: no numpy-to-DM conversion, which cost ~0.1 us
    an entry, 0.8 ms for a grid's coefficient block)."""

    def __init__(self) -> None:
        # (the casadi.FunctionBuffer, its evaluation callable, the output arrays)
        self.by_key: dict[tuple[object, ...], tuple[Any, Any, list[NDArray[np.float64]]]] = {}


_BUFFERS = _Buffers()


def _evaluate(n_steps: int, derivative: bool, size: int, shared_start: bool,
              inputs: list[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    """The objective at ``size`` columns of ``inputs`` (contiguous float64 arrays in the
    inputs' column-major layout): compiled column by column where the variant is compiled in,
    else the interpreted map through a per-thread buffer; copies of the outputs."""
    if compiled_variant(n_steps, derivative):
        f = np.empty(size)
        df = np.empty(size if derivative else 0)
        psi, coef, cos26, theta4, qoff, start, params = inputs
        _core.evaluate_objective(int(n_steps), bool(derivative), psi, coef, cos26, theta4, qoff,
                                 start.reshape(-1, 7), params, f, df)
        return [f, df] if derivative else [f]
    key = (int(n_steps), bool(derivative), int(size), shared_start)
    entry = _BUFFERS.by_key.get(key)
    if entry is None:
        fun = _mapped(n_steps, derivative, size, shared_start)
        buf, trigger = fun.buffer()
        outs = [np.empty(size) for _ in range(fun.n_out())]
        for i, o in enumerate(outs):
            buf.set_res(i, o.data)
        entry = _BUFFERS.by_key[key] = (buf, trigger, outs)
    buf, trigger, outs = entry
    for i, a in enumerate(inputs):
        buf.set_arg(i, a.data)
    trigger()
    return [o.copy() for o in outs]


class ArmAngleObjective:
    """Batched evaluation of ``|delta_q|^2`` (and its derivative in psi [1/rad]) at columns
    (psi, column index) of one or many tasks, from their target poses'
    :class:`~armangle.arm.plane.ArmPlane`.

    The per-column parameters are the pose's joint coefficients of that GC and the offset
    ``q_offset = q - joint_sign * theta``, where theta is the raw atan2/acos value that
    the CasADi graph computes and q the in-limit representative that
    :meth:`~armangle.robots.SRSArm.joints_from_dh` picks (zero for a plain arm).

    Args:
        robot: The robot.
        plane: The arm plane of one pose (batch shape (): column index = GC index) or of T
            poses (batch shape (T,): column index = 8 * task + GC index).
        q_start: Start joints [rad], shape (7,) (shared by the tasks) or (T, 7).
        limits: The limits whose 2 pi representatives are used (default the arm's).

    Attributes:
        count: Number of columns evaluated so far.
        tasks: Number of tasks T (1 for a plane of batch shape ()).
        plain: Whether the joints are the DH angles under the limits (no offsets to pass).
        cos_sign_26: The signs GC2 and GC6 per column, (8 T, 2).

    Raises:
        ShapeError: A plane of more than one batch axis, or q_start of another shape.
    """

    def __init__(self, robot: SpaceRobot, plane: ArmPlane, q_start: NDArray[np.float64],
                 limits: JointLimits | None = None) -> None:
        batch = plane.status.shape
        if len(batch) > 1:
            raise ShapeError("plane", batch, "() (one task) or (T,)")
        self.tasks = batch[0] if batch else 1
        start = np.asarray(q_start, dtype=float)
        if start.shape not in ((7,), (self.tasks, 7)):
            raise ShapeError("q_start", start.shape, f"(7,) or ({self.tasks}, 7)")
        self.robot, self.q_start, self.limits = robot, q_start, limits
        self.params = model_parameters(robot)
        self.shared_start = start.ndim == 1
        self.q_start_flat = np.ascontiguousarray(start)
        coef = joint_coefficients(plane)  # (..., 8, 6, 2, 3)
        self.coef = coef.reshape(self.tasks * 8, 6, 2, 3)
        # Column-major flattening of (6, 6): column j of reshape(coef, 6, 6) is joint j.
        self.coef_flat = self.coef.reshape(-1, 6, 6).transpose(0, 2, 1).reshape(-1, 36, order="F")
        self.theta4 = np.asarray(plane.theta4)[..., GC4_INDEX].reshape(-1)
        #: Exact algorithmic singular points per task and GC4 [rad] (nan: none), (T, 2, 4).
        self.singular = np.asarray(plane.singular, dtype=float).reshape(-1, 2, 4)
        self.cos_sign = _COS_SIGN if self.tasks == 1 else np.tile(COS_SIGN, (self.tasks, 1))
        # GC2's and GC6's signs
        self.cos_sign_26 = _COS_SIGN_26 if self.tasks == 1 else np.ascontiguousarray(self.cos_sign[:, [1, 4]])
        self._zeros: dict[int, NDArray[np.float64]] = {}  # q_offset of a plain arm, per map size
        self.count = 0
        self.plain = robot.arm.joints_are_dh(limits)  # the arm and limits are fixed

    def theta(self, psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        """Raw DH angles at (psi, column index) columns [rad], shape (n, 7)."""
        c = self.coef[gci]  # (n, 6, 2, 3)
        s, co = np.sin(psi)[:, None, None], np.cos(psi)[:, None, None]
        val = c[..., 0] * s + c[..., 1] * co + c[..., 2]
        sign = self.cos_sign[gci]
        th = joint_angles(val[:, :, 0].T, val[:, :, 1].T, sign[:, 1], sign[:, 4], self.theta4[gci],
                          np.arctan2, lambda x: np.arccos(np.clip(x, -1.0, 1.0)))
        return np.stack(th, axis=-1)

    def joints(self, psi: NDArray[np.float64], gci: NDArray[np.int64]) -> NDArray[np.float64]:
        """Joint vectors at (psi, column index) columns [rad], shape (n, 7)."""
        return self.robot.arm.joints_from_dh(self.theta(psi, gci), self.limits)

    def __call__(self, psi: ArrayLike, gci: ArrayLike, n_steps: int,
                 derivative: bool) -> tuple[NDArray[np.float64], ...]:
        """(f,) or (f, df/dpsi) at the columns, each shape (n,)."""
        psi = np.asarray(psi, dtype=float).ravel()
        gci = np.asarray(gci, dtype=np.int64).ravel()
        n = len(psi)
        if n == 0:
            return (np.empty(0), np.empty(0)) if derivative else (np.empty(0),)
        self.count += n
        # The compiled functions take any number of columns. The interpreted map's sizes:
        # exact up to 8, multiples of 8 up to 64, then of 32: few distinct ones (a map and its
        # buffer are built once per size, ~1 ms each, and cached).
        if compiled_variant(n_steps, derivative) or n <= 8:
            size = n
        else:
            size = 8 * -(-n // 8) if n <= 64 else 32 * -(-n // 32)
        if size > n:
            psi_p = np.concatenate([psi, np.full(size - n, psi[0])])
            gci_p = np.concatenate([gci, np.full(size - n, gci[0])])
        else:
            psi_p, gci_p = np.ascontiguousarray(psi), gci
        arm = self.robot.arm
        if self.plain:  # joints_from_dh shifts nothing here
            qoff = self._zeros.get(size)
            if qoff is None:
                qoff = self._zeros[size] = np.zeros((size, 7))
                qoff.setflags(write=False)
        else:
            th = self.theta(psi_p, gci_p)
            qoff = arm.joints_from_dh(th, self.limits) - arm.joint_sign * th
        start = (self.q_start_flat if self.shared_start
                 else np.ascontiguousarray(self.q_start_flat[gci_p // 8]))
        # Every input as a contiguous float64 array whose memory is the input's column-major
        # layout: (size, k) in C order is (k, size) column-major.
        inputs = [psi_p, self.coef_flat.take(gci_p, axis=0), self.cos_sign_26.take(gci_p, axis=0),
                  self.theta4.take(gci_p), np.ascontiguousarray(qoff, dtype=float), start, self.params]
        out = _evaluate(n_steps, derivative, size, self.shared_start, inputs)
        return tuple(o[:n] for o in out)
