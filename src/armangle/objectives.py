r"""The registry of objectives: one row per objective, read by :func:`armangle.solve`,
:func:`armangle.solve_batch`, the disturbance maps (:mod:`armangle.maps.store`),
:func:`armangle.plan_path` and :func:`armangle.track`.

A row (:class:`Objective`) names the objective and says how every part of the package
evaluates it: its *model* (the objective on joints, a callable (N, 7) -> (N,) or a CasADi
Function of q or of (q_start, q), which the Chebyshev search of :func:`armangle.solve`
minimizes over the exact feasible sets), its default *resolution* for that search, and its
*path cost* (:class:`~armangle.paths.costs.PathCost`, what :func:`armangle.plan_path` adds up
along a path). Two optional fields name faster specialized paths that give the same optimum:
``closed_form`` (the minimizer of every feasible interval in closed form) and ``compiled``
(the native core's compiled arm-angle objective, :mod:`armangle.space.objective`). Adding an
objective is one :func:`register_objective` call.

The built-in rows:

* ``"disturbance"``: :math:`|\delta q|` of the satellite after the straight joint motion from
  ``q_start`` (a :class:`~armangle.robots.SpaceRobot`); path cost: the base rotation step by
  step (:class:`~armangle.paths.costs.DisturbanceCost`).
* ``"joint_limits"``: :math:`3 - (f_s + f_w) / 2`, the mean of the shoulder's and wrist's
  trace objectives (0 with both at mid-range), minimized in closed form
  (:mod:`armangle.arm.limit_avoidance`); path cost: the mean squared normalized distance from
  mid-range (:class:`~armangle.paths.costs.LimitCost`). Its 0.2 path-cost name ``"limits"``
  still works, with a DeprecationWarning.
* ``"length"``: the joint distance :math:`\|q - q_{start}\|` [rad]; path cost: the joint path
  length (:class:`~armangle.paths.costs.LengthCost`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TypeAlias

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from armangle._deprecation import warn_renamed
from armangle._validation import check_positive, check_steps
from armangle.arm.configurations import GC, gc_index
from armangle.arm.intervals import IntervalSet
from armangle.arm.kinematics import dh_rotations
from armangle.arm.limit_avoidance import limit_avoidance_from_plane, mid_rotations
from armangle.arm.plane import ArmPlane
from armangle.exceptions import InvalidArgumentError
from armangle.paths.costs import CallableCost, DisturbanceCost, LengthCost, LimitCost, PathCost
from armangle.robots import SpaceRobot, SRSArm
from armangle.search.disturbance import RESOLUTIONS
from armangle.search.grid import IntervalBest
from armangle.search.joint_objectives import JointObjective
from armangle.space.disturbance import DEFAULT_STEPS, make_disturbance_function

__all__ = ["OBJECTIVES", "Objective", "builtin_objective", "get_objective", "limit_avoiding_candidates",
           "objective_names", "path_cost", "path_cost_names", "register_objective", "unregister_objective"]

Robot: TypeAlias = "SpaceRobot | SRSArm"
#: A model: the objective on joint batches (N, 7) -> (N,), or a CasADi Function of q or of (q_start, q).
Model: TypeAlias = JointObjective
ClosedForm: TypeAlias = "Callable[[SRSArm, ArmPlane, Mapping[GC, IntervalSet]], list[IntervalBest]]"


@dataclass(frozen=True)
class Objective:
    """One row of the registry: an objective and how each part of the package evaluates it.

    Attributes:
        name: The name ``solve(..., objective=name)`` and ``plan_path(..., cost=name)`` take.
        model: ``model(robot, n_steps)``: the objective on joints, a callable (N, 7) -> (N,)
            or a CasADi Function of q (7) or of (q_start, q) with one scalar output
            (dimensionless or [rad]; lower is better). ``n_steps`` is the integrator steps of
            a dynamic objective (others ignore it).
        resolution: The Chebyshev search's default (psi, joint) resolutions [rad].
        path_cost: ``path_cost(robot)``: its :class:`~armangle.paths.costs.PathCost`, or None
            when it has no path form.
        space_robot: Whether it needs a :class:`~armangle.robots.SpaceRobot`.
        summary: One line on what it measures.
        closed_form: ``closed_form(arm, plane, sets)``: the best point of every interval of
            the sets in closed form, used in place of the search (None: searched).
        compiled: Whether the native core's compiled arm-angle objective evaluates it
            (its square, ``|delta_q|^2``), with the native search and the grid search.

    Examples:
        >>> import numpy as np
        >>> import armangle
        >>> from armangle import objectives, presets
        >>> row = objectives.Objective(
        ...     "base_yaw", lambda robot, n_steps: (lambda q: np.abs(q[:, 0])), summary="|q_1| [rad]")
        >>> objectives.register_objective(row)
        >>> arm = presets.iiwa14()
        >>> pose = armangle.fk(arm, np.radians([20, 40, -30, 80, 10, -50, 30]))
        >>> sol = armangle.solve(arm, pose, objective="base_yaw")
        >>> print(sol.objective_name, f"{sol.objective:.6f}", f"{abs(sol.q[0]):.6f}")
        base_yaw 0.000000 0.000000
        >>> objectives.unregister_objective("base_yaw")
    """

    name: str
    model: Callable[[Robot, int], Model]
    resolution: tuple[float, float] = RESOLUTIONS["custom"]
    path_cost: Callable[[Robot], PathCost] | None = None
    space_robot: bool = False
    summary: str = ""
    closed_form: ClosedForm | None = None
    compiled: bool = False

    def resolutions(self, resolution: float | None, joint_resolution: float | None) -> tuple[float, float]:
        """(psi, joint) resolutions [rad]: the given ones, checked positive, else the row's."""
        step = self.resolution[0] if resolution is None else float(check_positive(resolution, "resolution"))
        joint = (self.resolution[1] if joint_resolution is None
                 else float(check_positive(joint_resolution, "joint_resolution")))
        return step, joint

    def check_robot(self, robot: object) -> None:
        """Raise InvalidArgumentError unless ``robot`` can take this objective."""
        if self.space_robot and not isinstance(robot, SpaceRobot):
            raise InvalidArgumentError("robot", type(robot).__name__, f"a SpaceRobot for the objective "
                                       f"{self.name!r}")
        if not isinstance(robot, (SpaceRobot, SRSArm)):
            raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot or an SRSArm")


_REGISTRY: dict[str, Objective] = {}
#: The 0.2 names of rows: (old name, the row's name).
_ALIASES = {"limits": "joint_limits"}


def register_objective(row: Objective, *, replace: bool = False) -> None:
    """Add a row to the registry (``replace``: over a row of the same name).

    Raises:
        InvalidArgumentError: A row of that name exists (and not ``replace``), or a
            name that is no identifier.
    """
    if not isinstance(row, Objective):
        raise InvalidArgumentError("row", type(row).__name__, "an armangle.objectives.Objective")
    if not row.name.isidentifier() or row.name in _ALIASES:
        raise InvalidArgumentError("name", row.name, "an identifier that names no other objective")
    if row.name in _REGISTRY and not replace:
        raise InvalidArgumentError("name", row.name, f"a new name (registered: {objective_names()}); "
                                   "replace=True replaces the row")
    _REGISTRY[row.name] = row


def unregister_objective(name: str) -> None:
    """Remove the row ``name`` (the built-in rows excepted)."""
    if name in _BUILTIN_NAMES:
        raise InvalidArgumentError("name", name, "a registered objective that is not built in")
    _REGISTRY.pop(name, None)


def objective_names() -> tuple[str, ...]:
    """The registered objectives' names, in the order registered."""
    return tuple(_REGISTRY)


def get_objective(name: str) -> Objective:
    """The row named ``name`` (a 0.2 name warns and gives its row).

    Raises:
        InvalidArgumentError: No such objective.
    """
    if name in _ALIASES:
        warn_renamed(f"the name {name!r}", repr(_ALIASES[name]))
        name = _ALIASES[name]
    row = _REGISTRY.get(name) if isinstance(name, str) else None
    if row is None:
        raise InvalidArgumentError("objective", name, f"one of {objective_names()}")
    return row


def builtin_objective(robot: Robot, name: str, n_steps: int = DEFAULT_STEPS) -> Model:
    """The model of the row ``name`` for ``robot``, as an instance of the user-objective
    interface of :func:`armangle.solve`: "disturbance" is a CasADi Function of (q_start, q)
    giving ``|delta_q|``, "joint_limits" a callable on joint batches (N, 7) -> (N,).
    ``solve(..., objective=builtin_objective(r, name))`` searches them with the Chebyshev
    search and finds the optimum the name does (tested); the names take the rows' faster
    paths (the compiled arm-angle objective, the closed form).

    Raises:
        InvalidArgumentError: An unknown name, or a space-robot objective for an arm.
    """
    row = get_objective(name)
    row.check_robot(robot)
    return row.model(robot, check_steps(n_steps))


def path_cost(cost: str | PathCost | Callable[[NDArray[np.float64], NDArray[np.float64]], object],
              robot: Robot) -> PathCost:
    """The :class:`~armangle.paths.costs.PathCost` of ``cost`` for ``robot``: a registered
    objective's path cost by name, a PathCost as it is, or a callable ``(q_from, q_to) -> (M,)``.

    Raises:
        InvalidArgumentError: An unknown name, a row without a path cost, or a space-robot
            cost for an arm.
    """
    if isinstance(cost, PathCost):
        return cost
    if callable(cost):
        return CallableCost(cost)
    try:
        row = get_objective(cost)
    except InvalidArgumentError:
        raise InvalidArgumentError("cost", cost, f"one of {path_cost_names()}, a PathCost or a callable "
                                   "(q_from, q_to) -> (M,)") from None
    if row.path_cost is None:
        raise InvalidArgumentError("cost", cost, f"an objective with a path cost: one of {path_cost_names()}")
    row.check_robot(robot)
    return row.path_cost(robot)


def path_cost_names() -> tuple[str, ...]:
    """The registered objectives that have a path cost."""
    return tuple(n for n, r in _REGISTRY.items() if r.path_cost is not None)


def _arm(robot: Robot) -> SRSArm:
    return robot.arm if isinstance(robot, SpaceRobot) else robot


def _disturbance_cost(robot: Robot) -> PathCost:
    assert isinstance(robot, SpaceRobot)
    return DisturbanceCost(robot)


def _disturbance_model(robot: Robot, n_steps: int) -> Model:
    """``|delta_q|`` as a CasADi Function of (q_start, q)."""
    assert isinstance(robot, SpaceRobot)
    dist = make_disturbance_function(robot, n_steps)
    q0, q = ca.SX.sym("q_start", 7), ca.SX.sym("q", 7)
    return ca.Function("disturbance", [q0, q], [dist(q0, q)[0]], ["q_start", "q"], ["delta_q_norm"])


def _joint_limits_model(robot: Robot, n_steps: int) -> Model:
    """``3 - (f_s + f_w) / 2`` from the joints' own rotations, on joint batches."""
    arm = _arm(robot)
    rs_d, rw_d = mid_rotations(arm)

    def joint_limits(q: NDArray[np.float64]) -> NDArray[np.float64]:
        r = dh_rotations(arm.dh_from_joints(np.asarray(q, dtype=float)), range(7))
        rs = r[..., 0, :, :] @ r[..., 1, :, :] @ r[..., 2, :, :]
        rw = r[..., 4, :, :] @ r[..., 5, :, :] @ r[..., 6, :, :]
        return 3.0 - 0.5 * ((rs * rs_d).sum(axis=(-1, -2)) + (rw * rw_d).sum(axis=(-1, -2)))

    return joint_limits


def _length_model(robot: Robot, n_steps: int) -> Model:
    """``||q - q_start||`` [rad] as a CasADi Function of (q_start, q)."""
    q0, q = ca.SX.sym("q_start", 7), ca.SX.sym("q", 7)
    return ca.Function("length", [q0, q], [ca.norm_2(q - q0)], ["q_start", "q"], ["distance"])


def limit_avoiding_candidates(arm: SRSArm, plane: ArmPlane,
                              sets: Mapping[GC, IntervalSet]) -> list[IntervalBest]:
    """The limit-avoiding arm angle of every interval (its member nearest psi*), with the
    value ``3 - (a sin psi + b cos psi + c)`` there (:mod:`armangle.arm.limit_avoidance`)."""
    coef = limit_avoidance_from_plane(arm, plane)
    star = np.arctan2(coef[:, 0], coef[:, 1])
    cands = []
    for gc, s in sets.items():
        k = gc_index(gc)
        a, b, c = coef[k]
        for lo, hi in s:
            psi = IntervalSet([(lo, hi)], excluded=s.excluded).nearest(float(star[k]))
            value = 3.0 - (a * np.sin(psi) + b * np.cos(psi) + c)
            cands.append(IntervalBest(gc, (lo, hi), psi, float(value), psi in (lo, hi)))
    return cands


_BUILTIN = (
    Objective("disturbance", _disturbance_model, RESOLUTIONS["disturbance"], _disturbance_cost,
              space_robot=True,
              summary="|delta_q| of the satellite after the straight joint motion from q_start",
              compiled=True),
    Objective("joint_limits", _joint_limits_model, RESOLUTIONS["custom"], lambda r: LimitCost(_arm(r)),
              summary="3 - (f_s + f_w) / 2: 0 with the shoulder and wrist at mid-range",
              closed_form=limit_avoiding_candidates),
    Objective("length", _length_model, RESOLUTIONS["custom"], lambda r: LengthCost(),
              summary="the joint distance from q_start [rad]"),
)
for _row in _BUILTIN:
    register_objective(_row)
_BUILTIN_NAMES = frozenset(r.name for r in _BUILTIN)

#: The built-in objectives' names (:func:`objective_names` lists the registered ones).
OBJECTIVES = tuple(r.name for r in _BUILTIN)
