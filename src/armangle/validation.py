"""Input checks at the library's edge: shapes, finiteness, rotations, rigid
transforms, masses and inertia tensors."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import (
    InvalidArmError,
    InvalidInertiaError,
    InvalidMassError,
    InvalidRotationError,
    NonFiniteInputError,
    ShapeError,
)
from .kernels.plane import pose_defects as _pose_defects_kernel

__all__ = [
    "INERTIA_TOL",
    "ORTHONORMAL_TOL",
    "check_inertia",
    "check_joints",
    "check_mass",
    "check_pose",
    "check_rigid",
    "frozen_array",
    "pose_defects",
    "raise_for_pose",
    "rotation_from_matrix",
]

#: Accepted max ``|R^T R - I|`` of a rotation block. Anything computed in float64 is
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


def pose_defects(
    pose: NDArray[np.float64],
) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.float64]]:
    """Per-pose content checks (a compiled loop, :func:`armangle.kernels.plane.pose_defects`,
    which :func:`armangle.arm_plane.arm_plane` runs as its first step).

    Args:
        pose: Poses, shape (..., 4, 4).

    Returns:
        ``(nonfinite, bad_rotation, deviation)``, each of shape (...): whether the pose
        holds NaN/inf, whether its rotation is not proper orthonormal (max ``|R^T R - I|``
        above ORTHONORMAL_TOL, or det <= 0) or its last row is not (0, 0, 0, 1) within
        ORTHONORMAL_TOL, and max ``|R^T R - I|`` (0 for a non-finite pose). bad_rotation is
        False where nonfinite is True.
    """
    batch = np.shape(pose)[:-2]
    stack = np.ascontiguousarray(pose, dtype=float).reshape(-1, 4, 4)
    nonfinite, bad, deviation = _pose_defects_kernel(stack, ORTHONORMAL_TOL)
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


#: Relative tolerance of the inertia checks, as a fraction of trace(I). Symmetry and
#: the triangle inequality are exact identities of a physical body; a tensor typed
#: from a table or rotated in float64 deviates by ~1e-16 relative, and a body that is
#: exactly a rod or a plate sits on the triangle-inequality boundary, so the checks
#: allow 1e-9 of the trace and no more.
INERTIA_TOL = 1e-9


def frozen_array(value: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    """``value`` as a read-only finite float array of the given shape.

    Raises:
        InvalidArmError: Wrong shape or non-finite entries (``name`` says which field).
    """
    arr = np.array(value, dtype=float)
    if arr.shape != shape:
        raise InvalidArmError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidArmError(f"{name} must be finite")
    arr.setflags(write=False)
    return arr


def check_rigid(transform: NDArray[np.float64], name: str) -> None:
    """Raise unless ``transform`` (4, 4) is a rigid transform (orthonormal to
    :data:`ORTHONORMAL_TOL`, det > 0, last row exactly (0, 0, 0, 1)).

    Raises:
        InvalidArmError: Names the field and the deviation.
    """
    rot = transform[:3, :3]
    dev = np.abs(rot.T @ rot - np.eye(3)).max()
    if dev > ORTHONORMAL_TOL or np.linalg.det(rot) <= 0 or np.abs(transform[3] - (0, 0, 0, 1)).max() > 0:
        raise InvalidArmError(f"{name} is not a rigid transform (max |R^T R - I| = {dev:.3g})")


def check_mass(mass: object, body: str) -> float:
    """``mass`` [kg] as a float if it is positive and finite.

    Raises:
        InvalidMassError: Otherwise (names the body).
    """
    try:
        value = float(mass)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidMassError(body, float("nan")) from None
    if not np.isfinite(value) or value <= 0.0:
        raise InvalidMassError(body, value)
    return value


def check_inertia(inertia: ArrayLike, body: str = "body") -> NDArray[np.float64]:
    """Return ``inertia`` as a (3, 3) float array if a rigid body can have it, else raise.

    A physical inertia tensor about the centre of mass is symmetric, positive definite
    and its principal moments satisfy the triangle inequality
    ``I_a <= I_b + I_c`` (equality for a body with no extent along one axis).

    Args:
        inertia: Tensor [kg m^2], shape (3, 3).
        body: Name used in the error message.

    Raises:
        InvalidInertiaError: Wrong shape, non-finite, not symmetric, not positive
            definite or violating the triangle inequality (tolerance
            :data:`INERTIA_TOL` times the trace).
    """
    arr = np.array(inertia, dtype=float)
    if arr.shape != (3, 3):
        raise InvalidInertiaError(body, np.full((3, 3), np.nan), f"shape must be (3, 3), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInertiaError(body, arr, "entries must be finite")
    scale = abs(np.trace(arr))
    tol = INERTIA_TOL * max(scale, np.finfo(float).tiny)
    asym = np.abs(arr - arr.T).max()
    if asym > tol:
        raise InvalidInertiaError(body, arr, f"not symmetric (max |I - I^T| = {asym:.3g})")
    moments = np.linalg.eigvalsh(0.5 * (arr + arr.T))
    if moments[0] <= 0.0 or scale == 0.0:
        raise InvalidInertiaError(body, arr, f"not positive definite (principal moments {moments.tolist()})")
    excess = moments[2] - moments[0] - moments[1]
    if excess > tol:
        raise InvalidInertiaError(
            body,
            arr,
            f"principal moments {moments.tolist()} violate the triangle inequality "
            f"I_max <= I_a + I_b by {excess:.3g}",
        )
    return arr
