"""The user-objective interface of :func:`armangle.search.solver.solve`: a callable on joint batches
(N, 7) -> (N,) or a CasADi Function of q or of (q_start, q), and the built-in objectives as
instances of it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from armangle._validation import check_steps
from armangle.arm.kinematics import dh_rotations
from armangle.arm.limit_avoidance import mid_rotations
from armangle.exceptions import InvalidArgumentError
from armangle.robots import SpaceRobot, SRSArm
from armangle.space.disturbance import DEFAULT_STEPS, make_disturbance_function

__all__ = ["OBJECTIVES", "JointObjective", "builtin_objective", "joint_objective"]

#: The objectives :func:`solve` can minimize by name (module docstring); a callable on joint
#: batches is an objective too.
OBJECTIVES = ("disturbance", "joint_limits")
JointObjective: TypeAlias = "Callable[[NDArray[np.float64]], object] | ca.Function"


def joint_objective(fun: JointObjective,
                    q_start: NDArray[np.float64]) -> Callable[[NDArray[np.float64]], object]:
    """A user's objective as a callable on joint batches (N, 7) -> (N,): a Python callable as
    it is; a CasADi Function of q (7) or of (q_start, q) (7, 7) with one scalar output, mapped
    over the batch (one call per batch; maps of each size are cached on the wrapper).

    Raises:
        InvalidArgumentError: A Function with other inputs or outputs.
    """
    if not isinstance(fun, ca.Function):
        return fun
    shapes = [fun.size_in(i) for i in range(fun.n_in())]
    if fun.n_out() != 1 or fun.size_out(0) != (1, 1) or shapes not in ([(7, 1)], [(7, 1), (7, 1)]):
        raise InvalidArgumentError("objective", fun.name(), "a CasADi Function of q (7) or of "
                                   "(q_start, q) (7, 7) with one scalar output")
    maps: dict[int, ca.Function] = {}
    start = np.asarray(q_start, dtype=float).reshape(7, 1)

    def call(q: NDArray[np.float64]) -> NDArray[np.float64]:
        n = len(q)
        mapped = maps.get(n)
        if mapped is None:
            mapped = maps[n] = fun.map(n)
        args = [q.T] if len(shapes) == 1 else [np.repeat(start, n, axis=1), q.T]
        return np.asarray(mapped(*args)).ravel()

    call.__name__ = fun.name()
    return call


def builtin_objective(robot: SpaceRobot | SRSArm, name: str,
                      n_steps: int = DEFAULT_STEPS) -> Callable[[NDArray[np.float64]], object] | ca.Function:
    """A built-in objective (:data:`OBJECTIVES`) as an instance of the user-objective interface
    of :func:`solve`: "disturbance" as a CasADi Function of (q_start, q) giving ``|delta_q|``
    (:func:`armangle.space.disturbance.make_disturbance_function` bound to the robot), "joint_limits"
    as a callable on joint batches (N, 7) -> (N,) giving ``3 - (f_s + f_w) / 2`` (module
    docstring) from the joints' own rotations. ``solve(..., objective=builtin_objective(r,
    name))`` searches them with the Chebyshev search and finds the optimum the name does
    (tested); the names themselves take the faster specialized paths (the compiled arm-angle
    objective, the closed form).

    Raises:
        InvalidArgumentError: Another name, or "disturbance" for an arm without a satellite.
    """
    if name == "disturbance":
        if not isinstance(robot, SpaceRobot):
            raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot for 'disturbance'")
        dist = make_disturbance_function(robot, check_steps(n_steps))
        q0, q = ca.SX.sym("q_start", 7), ca.SX.sym("q", 7)
        return ca.Function("disturbance", [q0, q], [dist(q0, q)[0]], ["q_start", "q"], ["delta_q_norm"])
    if name == "joint_limits":
        arm = robot.arm if isinstance(robot, SpaceRobot) else robot
        rs_d, rw_d = mid_rotations(arm)

        def joint_limits(q: NDArray[np.float64]) -> NDArray[np.float64]:
            r = dh_rotations(arm.dh_from_joints(np.asarray(q, dtype=float)), range(7))
            rs = r[..., 0, :, :] @ r[..., 1, :, :] @ r[..., 2, :, :]
            rw = r[..., 4, :, :] @ r[..., 5, :, :] @ r[..., 6, :, :]
            return 3.0 - 0.5 * ((rs * rs_d).sum(axis=(-1, -2)) + (rw * rw_d).sum(axis=(-1, -2)))

        return joint_limits
    raise InvalidArgumentError("name", name, f"one of {OBJECTIVES}")


