"""Input checks at the library's edge: shapes, finiteness, rotations, rigid
transforms, masses and inertia tensors."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle.exceptions import (
    IKStatus,
    InvalidArgumentError,
    InvalidArmError,
    InvalidInertiaError,
    InvalidMassError,
    InvalidPoseError,
    InvalidRotationError,
    NonFiniteInputError,
    ShapeError,
)

__all__ = [
    "INERTIA_TOL",
    "ORTHONORMAL_TOL",
    "RANK_TOL",
    "START_LIMIT_TOL",
    "check_arm_angle",
    "check_inertia",
    "check_joints",
    "check_start",
    "check_mass",
    "check_positive",
    "check_pose",
    "check_rigid",
    "check_steps",
    "orthonormal_tol",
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


def orthonormal_tol(dtype: np.dtype[np.floating] | type[np.floating]) -> float:
    """The accepted max ``|R^T R - I|`` for poses given in ``dtype``: :data:`ORTHONORMAL_TOL`
    for float64 (and integers), and 64 machine epsilons of a narrower float (7.6e-6 for
    float32: a rotation rounded to float32 deviates by ~2 eps, and a product of a few
    float32 rotations by a few eps more)."""
    dt = np.dtype(dtype)
    if dt.kind == "f" and dt.itemsize < 8:
        return 64.0 * float(np.finfo(dt).eps)
    return ORTHONORMAL_TOL


def check_pose(pose: ArrayLike, name: str = "pose") -> NDArray[np.float64]:
    """Return ``pose`` as a float64 array of shape (..., 4, 4), or raise.

    Only the shape is checked here (see :func:`pose_defects` for content), except for
    poses given in a float type narrower than float64 (float32 from ROS messages,
    pybullet or torch): those whose rotation is orthonormal to that type's precision
    (:func:`orthonormal_tol`) are projected onto SO(3) in float64, so that they pass the
    strict float64 check downstream; the others are left as they are and fail it.

    Raises:
        ShapeError: Not of shape (..., 4, 4).
        InvalidArgumentError: Not real numbers.
    """
    raw = np.asarray(pose)
    if raw.dtype.kind not in "biuf":
        raise InvalidArgumentError(name, pose, "real numbers, shape (..., 4, 4)")
    arr = raw.astype(float)
    if arr.ndim < 2 or arr.shape[-2:] != (4, 4):
        raise ShapeError(name, arr.shape, "(..., 4, 4)")
    if raw.dtype.kind == "f" and raw.dtype.itemsize < 8:
        status, _ = pose_defects(arr, orthonormal_tol(raw.dtype))
        ok = status == IKStatus.OK
        if ok.ndim == 0:
            if ok:
                arr = rotation_from_matrix(arr)
        elif ok.any():
            arr[ok] = rotation_from_matrix(arr[ok])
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


#: How far past a limit [rad] a start joint may lie and still count as within it (a start
#: read back from a solution lies within a few ulps of a limit it ended on).
START_LIMIT_TOL = 1e-9


def check_start(q: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64],
                clamp: bool, name: str = "q_start") -> NDArray[np.float64]:
    """Start joints (..., 7) within the arm's limits: clamped onto them with ``clamp``, else
    returned unchanged when every joint is within :data:`START_LIMIT_TOL` of its range.

    Raises:
        InvalidArgumentError: Some joint outside its limits (and no ``clamp``); names the
            first such row's joints (1-based) and values.
    """
    if clamp:
        return np.clip(q, lower, upper)
    outside = (q < lower - START_LIMIT_TOL) | (q > upper + START_LIMIT_TOL)
    if outside.any():
        rows = outside.reshape(-1, 7)
        r = int(np.flatnonzero(rows.any(axis=1))[0])
        joints = np.flatnonzero(rows[r])
        where = f"{name}[{r}]" if q.ndim > 1 else name
        raise InvalidArgumentError(f"{where} (joints {[int(j) + 1 for j in joints]})",
                                   q.reshape(-1, 7)[r, joints].tolist(),
                                   "joints within the arm's limits [rad] (or clamp_start=True)")
    return q


def pose_defects(pose: NDArray[np.float64],
                 tol: float = ORTHONORMAL_TOL) -> tuple[NDArray[np.int8], NDArray[np.float64]]:
    """Per-pose content checks (a native loop, ``armangle._core.pose_defects``,
    which :func:`armangle.arm.plane.arm_plane` runs as its first step).

    Args:
        pose: Poses, shape (..., 4, 4).
        tol: Tolerance of ``|R^T R - I|`` and of the last row.

    Returns:
        ``(status, deviation)``, each of shape (...): the
        :class:`~armangle.exceptions.IKStatus` code (OK, NONFINITE, INVALID_ROTATION: not
        proper orthonormal to ``tol`` or det <= 0, INVALID_LAST_ROW: not (0, 0, 0, 1) to
        ``tol``), and max ``|R^T R - I|`` (0 for a non-finite pose).
    """
    batch = np.shape(pose)[:-2]
    stack = np.ascontiguousarray(pose, dtype=float).reshape(-1, 4, 4)
    status, deviation = _core.pose_defects(stack, float(tol))
    return status.reshape(batch), deviation.reshape(batch)


def raise_for_pose(pose: NDArray[np.float64], name: str = "pose", tol: float = ORTHONORMAL_TOL) -> None:
    """Raise the first content error found in a (batch of) pose(s).

    Raises:
        NonFiniteInputError: NaN or inf anywhere.
        InvalidRotationError: A rotation block that is not proper orthonormal to ``tol``.
        InvalidPoseError: A last row that is not (0, 0, 0, 1) to ``tol``.
    """
    status, deviation = pose_defects(pose, tol)
    if (status == IKStatus.NONFINITE).any():
        raise NonFiniteInputError(name, int((~np.isfinite(pose)).sum()))
    for code in (IKStatus.INVALID_ROTATION, IKStatus.INVALID_LAST_ROW):
        hit = status == code
        if hit.any():
            idx = np.unravel_index(int(np.argmax(hit)), hit.shape) if hit.ndim else ()
            one = np.asarray(pose, dtype=float)[idx]
            if code == IKStatus.INVALID_ROTATION:
                det = float(np.linalg.det(one[:3, :3]))
                raise InvalidRotationError(name, float(deviation[idx]), det, tol)
            raise InvalidPoseError(name, one[3].tolist())


#: Relative size of the second singular value below which :func:`rotation_from_matrix` calls
#: a block rank-deficient (round-off of a rank-1 matrix's SVD is ~1e-16 of the largest).
RANK_TOL = 1e-12


def rotation_from_matrix(matrix: ArrayLike) -> NDArray[np.float64]:
    """Nearest proper rotation (Frobenius norm) to a 3x3 matrix, or the same for the
    rotation block of a 4x4 pose (the translation is kept).

    Args:
        matrix: Shape (..., 3, 3) or (..., 4, 4).

    Returns:
        Array of the same shape with an exactly orthonormal rotation block.

    Raises:
        InvalidRotationError: A block of rank below 2 (a zero matrix, say), whose nearest
            rotation is not unique: its two largest singular values are not both above
            ``RANK_TOL`` times the largest (or the largest is 0).

    Examples:
        >>> import numpy as np
        >>> from armangle import rotation_from_matrix
        >>> r = rotation_from_matrix(np.array([[1.0, 1e-4, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
        >>> print(np.abs(r @ r.T - np.eye(3)).max() < 1e-15, f'{np.linalg.det(r):.12f}')
        True 1.000000000000
    """
    arr = np.array(matrix, dtype=float)
    if arr.ndim < 2 or arr.shape[-2:] not in ((3, 3), (4, 4)):
        raise ShapeError("matrix", arr.shape, "(..., 3, 3) or (..., 4, 4)")
    if not np.isfinite(arr).all():
        raise NonFiniteInputError("matrix", int((~np.isfinite(arr)).sum()))
    rot = arr[..., :3, :3]
    u, sv, vt = np.linalg.svd(rot)
    degenerate = ~(sv[..., 1] > RANK_TOL * sv[..., 0])
    if degenerate.any():
        k = np.flatnonzero(degenerate.ravel())[0]
        bad = rot.reshape(-1, 3, 3)[k]
        values = sv.reshape(-1, 3)[k].tolist()
        raise InvalidRotationError("matrix", float(np.abs(bad.T @ bad - np.eye(3)).max()),
                                   float(np.linalg.det(bad)), ORTHONORMAL_TOL,
                                   f"its rank is below 2 (singular values {values}): "
                                   "no unique nearest rotation")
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


def check_arm_angle(arm_angle: ArrayLike, name: str = "arm_angle") -> NDArray[np.float64]:
    """Arm angles [rad] as a finite float array of any shape.

    Raises:
        InvalidArgumentError: Not real numbers (strings, complex values, objects).
        NonFiniteInputError: NaN or infinite entries.
    """
    raw = np.asarray(arm_angle)
    if raw.dtype.kind not in "biuf":
        raise InvalidArgumentError(name, arm_angle, "real numbers [rad]")
    arr = raw.astype(float)
    if not np.isfinite(arr).all():
        raise NonFiniteInputError(name, int((~np.isfinite(arr)).sum()))
    return arr


def check_positive(value: object, name: str, allow_inf: bool = False) -> float:
    """``value`` as a positive float (finite unless ``allow_inf``).

    Raises:
        InvalidArgumentError: Not a real number, not positive, NaN, or infinite.
    """
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidArgumentError(name, value, "a positive number") from None
    if isinstance(value, (complex, np.complexfloating)) or not x > 0 or (np.isinf(x) and not allow_inf):
        raise InvalidArgumentError(name, value, "a positive " + ("number" if allow_inf else "finite number"))
    return x


def check_steps(n_steps: object, name: str = "n_steps") -> int:
    """``n_steps`` as an int of at least 1 (an int or numpy integer; no floats, no bools).

    Raises:
        InvalidArgumentError: Otherwise.
    """
    if isinstance(n_steps, (bool, np.bool_)) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise InvalidArgumentError(name, n_steps, "an integer of at least 1")
    return int(n_steps)
