r"""Costs of a joint path, for :func:`armangle.paths.plan.plan_path` and :func:`armangle.track`.

A path cost is additive over the steps ``q_{k-1} -> q_k`` (the first from the start joints),
each step's term the sum of a *step* part and a *node* part at ``q_k``. Every cost is an
instance of :class:`PathCost`, which evaluates whole batches of steps at once; the names are
those of the registry of objectives (:mod:`armangle.objectives`, which maps each name to its cost):

* ``"length"`` (:class:`LengthCost`): the joint path length, :math:`\sum_k \|q_k - q_{k-1}\|`
  [rad];
* ``"joint_limits"`` (:class:`LimitCost`; 0.2 called it ``"limits"``): the distance from the
  limits, :math:`\sum_k \frac17 \sum_j ((2 q_{kj} - l_j - u_j) / (u_j - l_j))^2`
  (0 at mid-range, 1 per joint on a limit);
* ``"disturbance"`` (:class:`DisturbanceCost`, a SpaceRobot): the base rotation accumulated
  step by step, :math:`\sum_k |W(\bar q_k) (q_k - q_{k-1})|` [rad], with :math:`W(q)` the
  zero-momentum satellite angular velocity per joint rate (3 x 7, linear in the rates,
  :func:`armangle.space.dynamics.make_satellite_rate_function`) averaged over the step's ends:
  the first-order rotation of a small step, which is what a path of small steps is made of;
* a Python callable ``cost(q_from, q_to) -> (M,)`` on joint batches (M, 7) (:class:`CallableCost`).
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from armangle.exceptions import InvalidArgumentError
from armangle.robots import SpaceRobot, SRSArm
from armangle.space.dynamics import make_satellite_rate_function

__all__ = ["CallableCost", "DisturbanceCost", "LengthCost", "LimitCost", "PathCost"]

Aux = NDArray[np.float64] | None


class PathCost:
    """A cost additive over the steps of a joint path; subclasses override what they use."""

    name = "custom"
    #: The step part, when it is a multiple of the joint distance: that weight (0 for
    #: none), so that the planner relaxes its steps in compiled code; None otherwise.
    length_weight: float | None = None

    def prepare(self, q: NDArray[np.float64]) -> Aux:
        """Per-state data reused by every step from or to the states ``q`` (M, 7)."""
        return None

    def node(self, q: NDArray[np.float64], aux: Aux) -> NDArray[np.float64] | None:
        """The node part at states ``q`` (M, 7), shape (M,), or None when there is none."""
        return None

    def step(self, q_from: NDArray[np.float64], aux_from: Aux, q_to: NDArray[np.float64],
             aux_to: Aux) -> NDArray[np.float64]:
        """The step part of the steps ``q_from -> q_to`` (each (P, 7)), shape (P,)."""
        return np.zeros(len(q_to))

    def total(self, q_from: NDArray[np.float64], q_to: NDArray[np.float64]) -> NDArray[np.float64]:
        """Step plus node part of each step (P, 7) -> (P,)."""
        a, b = self.prepare(q_from), self.prepare(q_to)
        node = self.node(q_to, b)
        out = self.step(q_from, a, q_to, b)
        return out if node is None else out + node


class LengthCost(PathCost):
    """Joint path length [rad]."""

    name = "length"
    length_weight = 1.0

    def step(self, q_from: NDArray[np.float64], aux_from: Aux, q_to: NDArray[np.float64],
             aux_to: Aux) -> NDArray[np.float64]:
        """Euclidean joint distance of each step [rad]."""
        return np.asarray(np.linalg.norm(q_to - q_from, axis=-1))


class LimitCost(PathCost):
    """Mean squared normalized distance from mid-range, summed over the path's states."""

    name = "joint_limits"
    length_weight = 0.0

    def __init__(self, arm: SRSArm) -> None:
        self.mid = 0.5 * (arm.lower + arm.upper)
        self.half = 0.5 * (arm.upper - arm.lower)

    def node(self, q: NDArray[np.float64], aux: Aux) -> NDArray[np.float64]:
        """0 at mid-range, 1 with every joint on a limit."""
        return np.asarray((((q - self.mid) / self.half) ** 2).mean(axis=-1))


class DisturbanceCost(PathCost):
    """First-order base rotation of each step [rad] (module docstring)."""

    name = "disturbance"

    def __init__(self, robot: SpaceRobot) -> None:
        rate = make_satellite_rate_function(robot)
        q, dq = ca.SX.sym("q", 7), ca.SX.sym("dq", 7)
        self._w = ca.Function("rate_matrix", [q], [ca.jacobian(rate(q, dq), dq)])
        self._maps: dict[int, ca.Function] = {}

    def prepare(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """W(q) per state, shape (M, 3, 7) [rad/rad]."""
        n = len(q)
        if n == 0:
            return np.zeros((0, 3, 7))
        size = int(2 ** np.ceil(np.log2(n))) if n <= 1024 else 1024 * int(np.ceil(n / 1024))
        fun = self._maps.get(size)
        if fun is None:
            fun = self._maps[size] = self._w.map(size)
        pad = np.vstack([q, np.repeat(q[:1], size - n, axis=0)])
        w = np.asarray(fun(pad.T))  # (3, 7 * size), column blocks of 7
        return w.reshape(3, size, 7).transpose(1, 0, 2)[:n]

    def step(self, q_from: NDArray[np.float64], aux_from: Aux, q_to: NDArray[np.float64],
             aux_to: Aux) -> NDArray[np.float64]:
        """``|W dq|`` with W averaged over the step's ends [rad]."""
        assert aux_from is not None and aux_to is not None
        w = 0.5 * (aux_from + aux_to)
        return np.asarray(np.linalg.norm(np.einsum("pij,pj->pi", w, q_to - q_from), axis=-1))


class CallableCost(PathCost):
    """A user's step cost ``fun(q_from, q_to) -> (M,)`` on joint batches (M, 7)."""

    def __init__(self, fun: Callable[[NDArray[np.float64], NDArray[np.float64]], object]) -> None:
        self.fun = fun
        self.name = getattr(fun, "__name__", "custom")

    def step(self, q_from: NDArray[np.float64], aux_from: Aux, q_to: NDArray[np.float64],
             aux_to: Aux) -> NDArray[np.float64]:
        """The callable's values, checked for shape and finiteness."""
        out = np.asarray(self.fun(q_from, q_to), dtype=float)
        if out.shape != (len(q_to),) or not np.isfinite(out).all():
            raise InvalidArgumentError("cost", self.name,
                                       f"a callable (q_from (M, 7), q_to (M, 7)) -> finite (M,); for M = "
                                       f"{len(q_to)} it returned shape {out.shape}"
                                       f"{'' if np.isfinite(out).all() else ' with non-finite values'}")
        return out
