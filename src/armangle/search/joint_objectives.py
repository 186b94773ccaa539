"""The user-objective interface of :func:`armangle.search.solver.solve`: a callable on joint batches
(N, 7) -> (N,) or a CasADi Function of q or of (q_start, q). The named objectives are the
rows of :mod:`armangle.objectives`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from armangle.exceptions import InvalidArgumentError

__all__ = ["JointObjective", "joint_objective"]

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
