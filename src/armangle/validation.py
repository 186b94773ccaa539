"""Input checks at the library's edge: shapes, finiteness, rotations."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernels
from .exceptions import InvalidRotationError, NonFiniteInputError, ShapeError

__all__ = [
    "ORTHONORMAL_TOL",
    "check_joints",
    "check_pose",
    "pose_defects",
    "rotation_from_matrix",
]

#: Accepted max |R^T R - I| of a rotation block. Anything computed in float64 is
#: orthonormal to ~1e-15; a matrix typed from a printout with 3-6 digits is not, and
#: solving IK for it would answer a different pose: such input must be projected
#: explicitly with :func:`rotation_from_matrix`.
ORTHONORMAL_TOL = 1e-9


def check_pose(pose: ArrayLike, name: str = "pose") -> NDArray[np.float64]:
    """Return ``pose`` as a float array of shape (..., 4, 4), or raise.

    Only the shape is checked here; see :func:`pose_defects` for content.
    """
    arr = np.asarray(pose, dtype=float)
    if arr.ndim < 2 or arr.shape[-2:] != (4, 4):
        raise ShapeError(name, arr.shape, "(..., 4, 4)")
    return arr


def check_joints(q: ArrayLike, name: str = "q") -> NDArray[np.float64]:
    """Return ``q`` as a finite float array of shape (..., 7), or raise."""
    arr = np.asarray(q, dtype=float)
    if arr.ndim < 1 or arr.shape[-1] != 7:
        raise ShapeError(name, arr.shape, "(..., 7)")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise NonFiniteInputError(name, int(bad.sum()))
    return arr


def pose_defects(pose: NDArray[np.float64]) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.float64]]:
    """Per-pose content checks (a compiled loop, :func:`armangle._kernels.pose_defects`,
    which :func:`armangle.kinematics.arm_plane` runs as its first step).

    Args:
        pose: Poses, shape (..., 4, 4).

    Returns:
        ``(nonfinite, bad_rotation, deviation)``, each of shape (...): whether the pose
        holds NaN/inf, whether its rotation is not proper orthonormal (max |R^T R - I|
        above ORTHONORMAL_TOL, or det <= 0) or its last row is not (0, 0, 0, 1) within
        ORTHONORMAL_TOL, and max |R^T R - I| (0 for a non-finite pose). bad_rotation is
        False where nonfinite is True.
    """
    batch = np.shape(pose)[:-2]
    stack = np.ascontiguousarray(pose, dtype=float).reshape(-1, 4, 4)
    nonfinite, bad, deviation = _kernels.pose_defects(stack, ORTHONORMAL_TOL)
    return nonfinite.reshape(batch), bad.reshape(batch), deviation.reshape(batch)


def raise_for_pose(pose: NDArray[np.float64], name: str = "pose") -> None:
    """Raise the first content error found in a (batch of) pose(s)."""
    nonfinite, bad, deviation = pose_defects(pose)
    if nonfinite.any():
        raise NonFiniteInputError(name, int((~np.isfinite(pose)).sum()))
    if bad.any():
        idx = np.unravel_index(int(np.argmax(bad)), bad.shape) if bad.ndim else ()
        rot = pose[idx][:3, :3]
        raise InvalidRotationError(name, float(deviation[idx]), float(np.linalg.det(rot)), ORTHONORMAL_TOL)


def rotation_from_matrix(matrix: ArrayLike) -> NDArray[np.float64]:
    """Nearest proper rotation (Frobenius norm) to a 3x3 matrix, or the same for the
    rotation block of a 4x4 pose (the translation is kept).

    Args:
        matrix: Shape (..., 3, 3) or (..., 4, 4).

    Returns:
        Array of the same shape with an exactly orthonormal rotation block.
    """
    arr = np.array(matrix, dtype=float)
    if arr.ndim < 2 or arr.shape[-2:] not in ((3, 3), (4, 4)):
        raise ShapeError("matrix", arr.shape, "(..., 3, 3) or (..., 4, 4)")
    if not np.isfinite(arr).all():
        raise NonFiniteInputError("matrix", int((~np.isfinite(arr)).sum()))
    rot = arr[..., :3, :3]
    u, _, vt = np.linalg.svd(rot)
    d = np.sign(np.linalg.det(u @ vt))
    u[..., :, 2] *= d[..., None]
    proj = u @ vt
    if arr.shape[-1] == 4:
        arr[..., :3, :3] = proj
        arr[..., 3, :] = (0.0, 0.0, 0.0, 1.0)
        return arr
    return proj
