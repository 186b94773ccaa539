"""Checks of a path's inputs (poses, start joints, the step bound) and the whole joint path
of a result (a start motion, then the path), for :func:`armangle.paths.plan.plan_path` and
:func:`armangle.paths.tracking.track`."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_joints, check_pose
from armangle.exceptions import InvalidArgumentError, ShapeError

__all__ = ["check_path", "check_step", "joint_path"]


def joint_path(start: NDArray[np.float64] | None, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """A start motion (m, 7) (None: none) followed by the path's joints q (n, 7)."""
    return q.copy() if start is None else np.vstack([start, q])


def check_step(max_step: ArrayLike, name: str = "max_step") -> NDArray[np.float64]:
    """``max_step`` as a positive finite per-joint bound, shape (7,)."""
    raw = np.asarray(max_step)
    expected = "a positive number of radians, or 7 of them (one per joint)"
    if raw.dtype.kind not in "iuf" or raw.shape not in ((), (7,)):
        raise InvalidArgumentError(name, max_step, expected)
    step = np.broadcast_to(raw.astype(float), (7,)).copy()
    if not (np.isfinite(step) & (step > 0)).all():
        raise InvalidArgumentError(name, max_step, expected)
    return step


def check_path(poses: ArrayLike, q_start: ArrayLike, max_step: ArrayLike
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """A path's poses (N, 4, 4), start joints (7,) and per-joint step bound (7,), checked."""
    p = check_pose(poses, "poses")
    if p.ndim != 3 or p.shape[0] < 1:
        raise ShapeError("poses", p.shape, "(N, 4, 4) with N >= 1")
    q0 = check_joints(q_start, "q_start")
    if q0.shape != (7,):
        raise ShapeError("q_start", q0.shape, "(7,)")
    return p, q0, check_step(max_step)
