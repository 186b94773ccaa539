"""The Chebyshev search over one task's exact feasible sets, run by the native loop
(:mod:`armangle.search.chebyshev`): the least ``|delta_q|^2`` (:func:`disturbance_minimum`, which
``solve`` and ``solve_batch`` call), the least value of a user's objective
(:func:`sets_minimum`) and the interpolants of the attitude-bound sets
(:func:`sets_interpolants`).

The pieces are the sets' intervals split at each GC4's exact singular points and excluded
points (``SINGULAR_GAP`` off them) and where theta_2 and theta_6 come nearest 0 and pi; the
samples are at most the psi resolution apart, and the joint resolution over the joints'
largest rate. For ``|delta_q|^2`` the model (:data:`~armangle.search.grid.GRID_STEPS` Magnus steps)
is interpolated, the derivative (:data:`~armangle.search.grid.REFINE_STEPS`) refines the interior
candidates and the objective (``n_steps``) is evaluated at the candidates; each kind is the
generated C compiled into the core where that variant is compiled in (and ``ARMANGLE_COMPILE``
is on), else :class:`~armangle.space.objective.ArmAngleObjective` through CasADi, called by the
native loop on its batches. For an arm whose joints are not its DH angles
(``ArmAngleObjective.plain`` false: joint signs, offsets, limits beyond [-pi, pi]) the C path
computes each column's joint offsets as :class:`~armangle.space.objective.ArmAngleObjective` does.
A model that breaks its bound at the candidates is replaced by the objective itself (the
search repeated on its interpolants, the deviation reported).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import NDArray

from armangle._native import compiled_variant
from armangle.arm.configurations import GC, gc_index
from armangle.arm.intervals import IntervalSet
from armangle.arm.plane import ArmPlane
from armangle.search import disturbance as dsearch
from armangle.search.chebyshev import (
    MODEL_BROKEN,
    TOL,
    ChebyshevResult,
    Interpolants,
    interpolants_of,
    native_search,
    result_of,
)
from armangle.search.grid import GRID_STEPS, REFINE_STEPS, SINGULAR_GAP
from armangle.space.objective import ArmAngleObjective

__all__ = ["disturbance_minimum", "sets_interpolants", "sets_minimum"]

_NO_EXCLUDED = np.full((8, 0), np.nan)
_PLAIN, _NO_COEF = np.zeros((0, 7)), np.zeros((0, 6, 2, 3))


def _arm_offsets(ev: ArmAngleObjective) -> NDArray[np.float64]:
    """The (4, 7) joint signs, offsets, lower and upper limits from which the native search
    computes each column's joint offsets (an arm whose joints are not its DH angles)."""
    arm = ev.robot.arm
    lim = arm.joint_limits if ev.limits is None else ev.limits
    return np.array([arm.joint_sign, arm.joint_offset, lim.lower, lim.upper], dtype=float)


def _intervals(
    live: Mapping[GC, IntervalSet],
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """(intervals (K, 2), their GC indices (K,), the excluded points per GC (8, E), NaN-padded)
    of one task's sets."""
    ivs, cols, excluded = [], [], []
    for g, s in live.items():
        k = gc_index(g)
        iv = s.intervals
        ivs.append(iv)
        cols += [k] * iv.shape[0]
        if s.excluded.size:
            excluded.append((k, s.excluded))
    iv = np.concatenate(ivs) if len(ivs) > 1 else ivs[0] if ivs else np.zeros((0, 2))
    excl = _NO_EXCLUDED
    if excluded:
        excl = np.full((8, max(e.size for _, e in excluded)), np.nan)
        for k, e in excluded:
            excl[k, : e.size] = e
    return iv, np.array(cols, dtype=np.int64), excl


def _plane(plane: ArmPlane, task: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(singular (2, 4), coefficients (2, 6, 2, 3)) of task ``task``'s pose."""
    coef, sing = plane.coefficients, plane.singular
    if coef.ndim != 4 or task:  # (planes of several poses)
        coef, sing = coef.reshape(-1, 2, 6, 2, 3)[task], sing.reshape(-1, 2, 4)[task]
    return np.asarray(sing, dtype=float), np.asarray(coef, dtype=float)


def _kind(
    ev: ArmAngleObjective, task: int, n_steps: int, derivative: bool
) -> Callable[[NDArray[np.float64], NDArray[np.int64]], NDArray[np.float64]] | None:
    """None where the generated C answers this kind, else ``ev`` on the task's columns."""
    if compiled_variant(n_steps, derivative):
        return None
    shift = 8 * task

    def values(psi: NDArray[np.float64], col: NDArray[np.int64]) -> NDArray[np.float64]:
        return ev(psi, col + shift, n_steps, derivative)[-1]

    return values


def disturbance_minimum(
    ev: ArmAngleObjective,
    plane: ArmPlane,
    live: Mapping[GC, IntervalSet],
    resolution: tuple[float, float],
    n_steps: int,
    xtol: float,
    task: int = 0,
) -> ChebyshevResult | None:
    """The least ``|delta_q|^2`` (``n_steps`` Magnus steps) over the sets ``live`` of task
    ``task`` of ``ev`` and ``plane`` (module docstring); ``gc_index`` the GC index, None for
    a task without intervals.

    Raises:
        InvalidArgumentError: A non-finite value of the model or the objective.
    """
    if not 0 <= task < ev.tasks:
        raise IndexError(f"task {task} of {ev.tasks}")
    iv, col, excl = _intervals(live)
    if not iv.shape[0]:
        return None
    kinds = (
        _kind(ev, task, GRID_STEPS, False),
        _kind(ev, task, REFINE_STEPS, True),
        _kind(ev, task, n_steps, False),
    )
    cols = slice(8 * task, 8 * task + 8)
    offsets, joint_coef = (_PLAIN, _NO_COEF) if ev.plain else (_arm_offsets(ev), ev.coef[cols])
    start = ev.q_start_flat if ev.shared_start else ev.q_start_flat[task]
    generated = (
        np.ascontiguousarray(ev.coef_flat[cols]),
        np.ascontiguousarray(ev.cos_sign_26[cols]),
        np.ascontiguousarray(ev.theta4[cols]),
        start,
        ev.params,
        offsets,
        joint_coef,
        (GRID_STEPS, REFINE_STEPS, int(n_steps)),
    )
    common = dict(
        excluded=excl,
        plane=_plane(plane, task),
        sets=True,
        generated=generated,
        resolution=resolution[0],
        joint_resolution=resolution[1],
        xtol=xtol,
        gap=SINGULAR_GAP,
        refine=True,
    )
    out = native_search(kinds, iv, col, tol=dsearch.MODEL_TOL, rtol=dsearch.MODEL_RTOL, model=True, **common)  # type: ignore[arg-type]
    _count(ev, kinds, out)
    first = result_of(out)
    if first is None or out[0] != MODEL_BROKEN:
        return first
    # The model broke its bound at the candidates: interpolants of the objective itself.
    again = native_search(kinds, iv, col, tol=TOL, **common)  # type: ignore[arg-type]
    _count(ev, kinds, again)
    redo = result_of(again)
    assert redo is not None
    return redo._replace(model_deviation=first.model_deviation)


def _count(ev: ArmAngleObjective, kinds: tuple[object, ...], out: tuple[object, ...]) -> None:
    """The columns the generated C answered added to ``ev.count`` (``ev`` counts its own)."""
    counts = out[1]
    assert isinstance(counts, tuple)
    ev.count += sum(int(c) for c, k in zip(counts, kinds, strict=True) if k is None)


def sets_minimum(
    fun: Callable[[NDArray[np.float64], NDArray[np.int64]], NDArray[np.float64]],
    plane: ArmPlane,
    live: Mapping[GC, IntervalSet],
    resolution: tuple[float, float],
    tol: float = TOL,
) -> ChebyshevResult:
    """The least value of ``fun(psi, GC index) -> values`` over the sets ``live`` of one pose's
    ``plane`` (module docstring; interior candidates polished by a golden-section search within
    one Chebyshev spacing).

    Raises:
        InvalidArgumentError: A non-finite value, or a resolution that is not positive.
    """
    iv, col, excl = _intervals(live)
    out = native_search(
        (fun, fun, fun),
        iv,
        col,
        excluded=excl,
        plane=_plane(plane, 0),
        sets=True,
        resolution=resolution[0],
        joint_resolution=resolution[1],
        tol=tol,
        gap=SINGULAR_GAP,
    )
    res = result_of(out)
    assert res is not None
    return res


def sets_interpolants(
    fun: Callable[[NDArray[np.float64], NDArray[np.int64]], NDArray[np.float64]] | None,
    plane: ArmPlane,
    live: Mapping[GC, IntervalSet],
    resolution: tuple[float, float],
    tol: float,
    ev: ArmAngleObjective | None = None,
    n_steps: int = 0,
) -> Interpolants:
    """The pieces of the sets ``live`` of one pose's ``plane`` and the interpolants of
    ``fun`` on them (steps 1-3 of :mod:`armangle.search.chebyshev`); with ``fun`` None, ``|delta_q|^2``
    of ``ev`` with ``n_steps`` steps (its generated C where compiled in)."""
    iv, col, excl = _intervals(live)
    generated = None
    if fun is None:
        assert ev is not None and ev.tasks == 1
        fun = _kind(ev, 0, n_steps, False)
        offsets, joint_coef = (_PLAIN, _NO_COEF) if ev.plain else (_arm_offsets(ev), ev.coef[:8])
        generated = (
            np.ascontiguousarray(ev.coef_flat[:8]),
            np.ascontiguousarray(ev.cos_sign_26[:8]),
            np.ascontiguousarray(ev.theta4[:8]),
            ev.q_start_flat,
            ev.params,
            offsets,
            joint_coef,
            (GRID_STEPS, REFINE_STEPS, int(n_steps)),
        )
    out = native_search(
        (fun, fun, fun),
        iv,
        col,
        excluded=excl,
        plane=_plane(plane, 0),
        sets=True,
        generated=generated,
        resolution=resolution[0],
        joint_resolution=resolution[1],
        tol=tol,
        gap=SINGULAR_GAP,
        interpolate=True,
    )
    if generated is not None and fun is None:  # the generated C answered: ev counts the columns
        assert ev is not None
        _count(ev, (fun, fun, fun), out)
    return interpolants_of(out)
