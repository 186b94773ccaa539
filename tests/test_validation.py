"""Input checks at the library's edge (armangle._validation)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import example, given, settings
from hypothesis import strategies as st

import armangle
from armangle import presets
from armangle._validation import (
    INERTIA_TOL,
    ORTHONORMAL_TOL,
    RANK_TOL,
    check_inertia,
    check_joints,
    check_mass,
    check_pose,
    check_rigid,
    frozen_array,
    pose_defects,
    raise_for_pose,
    rotation_from_matrix,
)
from armangle.exceptions import InvalidArmError, InvalidInertiaError, InvalidMassError, InvalidRotationError

from .helpers import examples
from .helpers_dynamics import random_inertia, random_rotation


def test_shapes():
    with pytest.raises(armangle.exceptions.ShapeError, match=r"\(\.\.\., 4, 4\)"):
        check_pose(np.eye(3))
    assert check_pose(np.zeros((2, 5, 4, 4))).shape == (2, 5, 4, 4)
    with pytest.raises(armangle.exceptions.ShapeError, match=r"\(\.\.\., 7\)"):
        check_joints(np.zeros(6))
    with pytest.raises(armangle.exceptions.NonFiniteInputError, match="2 NaN"):
        check_joints([0, 0, np.nan, 0, 0, np.inf, 0])


def test_pose_defects_per_pose():
    rng = np.random.default_rng(0)
    pose = np.tile(np.eye(4), (6, 1, 1))
    pose[:, :3, :3] = [random_rotation(rng) for _ in range(6)]
    pose[1, 0, 3] = np.nan
    pose[2, :3, :3] *= 1.01  # |R^T R - I| = 0.0201
    pose[3, :3, 0] *= -1  # a reflection: det = -1
    pose[4, 3, 0] = 1e-3  # not a rigid transform's bottom row
    pose[5, 0, 0] += 0.5 * ORTHONORMAL_TOL  # within the tolerance
    status, dev = pose_defects(pose)
    S = armangle.IKStatus
    assert status.tolist() == [S.OK, S.NONFINITE, S.INVALID_ROTATION, S.INVALID_ROTATION,
                               S.INVALID_LAST_ROW, S.OK]
    assert dev[2] == pytest.approx(1.01**2 - 1, rel=1e-12)
    assert dev[1] == 0.0 and dev[0] < 1e-15


def test_orthonormal_tolerance_boundary():
    pose = np.eye(4)
    pose[0, 0] = 1.0 + 0.4 * ORTHONORMAL_TOL  # |R^T R - I| = 0.8 tol
    raise_for_pose(pose)
    pose[0, 0] = 1.0 + 0.6 * ORTHONORMAL_TOL  # 1.2 tol
    with pytest.raises(armangle.exceptions.InvalidRotationError, match="not orthonormal"):
        raise_for_pose(pose)
    pose = np.eye(4)
    pose[0, 3] = np.nan
    with pytest.raises(armangle.exceptions.NonFiniteInputError, match="pose contains 1 NaN"):
        raise_for_pose(pose)


def test_rotation_from_matrix_is_the_polar_factor():
    """The projection of the paper's rounded T_d is the orthogonal polar factor (the
    nearest rotation in the Frobenius norm), the translation is kept, and it moves the
    3-decimal matrix by less than its rounding."""
    printed = np.array(presets.ZHOU2015_PRINTED.target)
    proj = rotation_from_matrix(printed)
    polar = scipy.linalg.polar(printed[:3, :3])[0]
    np.testing.assert_allclose(proj[:3, :3], polar, atol=1e-14)
    np.testing.assert_array_equal(proj[:3, 3], printed[:3, 3])
    assert np.abs(proj[:3, :3] - printed[:3, :3]).max() < 2e-3
    np.testing.assert_allclose(proj[:3, :3].T @ proj[:3, :3], np.eye(3), atol=1e-15)


def test_rotation_from_matrix_shapes_and_reflections():
    rng = np.random.default_rng(3)
    batch = rng.normal(size=(5, 3, 3))
    out = rotation_from_matrix(batch)
    assert out.shape == (5, 3, 3)
    np.testing.assert_allclose(np.linalg.det(out), 1.0, atol=1e-14)
    reflection = np.diag([1.0, 1.0, -1.0])
    assert np.linalg.det(rotation_from_matrix(reflection)) == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(armangle.exceptions.ShapeError):
        rotation_from_matrix(np.eye(2))
    with pytest.raises(armangle.exceptions.NonFiniteInputError):
        rotation_from_matrix(np.full((3, 3), np.nan))


@settings(max_examples=examples(60))
@given(st.lists(st.floats(-1e3, 1e3), min_size=9, max_size=9))
@example([0.0] * 9)
@example([1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 0.0])  # rank 1
@example([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])  # rank 2: still a unique rotation
def test_rotation_from_matrix_property(entries):
    """Any finite 3x3 matrix of rank 2 or 3 projects to a proper rotation, singular ones
    included; one of rank below 2 (its second singular value below RANK_TOL of the largest)
    has no unique nearest rotation and raises InvalidRotationError."""
    m = np.array(entries).reshape(3, 3)
    sv = np.linalg.svd(m, compute_uv=False)
    if not sv[1] > RANK_TOL * sv[0]:
        with pytest.raises(InvalidRotationError, match="rank is below 2"):
            rotation_from_matrix(m)
        return
    r = rotation_from_matrix(m)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    ("inertia", "reason"),
    [
        (np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), "not symmetric"),
        (np.diag([1.0, 1.0, -0.5]), "positive definite"),
        (np.zeros((3, 3)), "positive definite"),
        (np.diag([1.0, 1.0, 3.0]), "triangle inequality"),
        # Link 3 of Table 3 with its printed product of inertia: not positive definite.
        (np.array([[0.012, 2.274, 0.0], [2.274, 0.010, 0.0], [0.0, 0.0, 0.005]]), "positive definite"),
        (np.full((3, 3), np.nan), "finite"),
        (np.eye(2), "shape"),
    ],
)
def test_rejects_impossible_inertia(inertia: np.ndarray, reason: str) -> None:
    with pytest.raises(InvalidInertiaError, match=reason):
        check_inertia(inertia, "link 3")


def test_triangle_inequality_at_its_tolerance() -> None:
    """Rods and plates sit on the boundary and pass; the tolerance is INERTIA_TOL of the
    trace (6 here): half of it passes, twice it does not."""
    rng = np.random.default_rng(5)
    rot = random_rotation(rng)
    check_inertia(rot @ np.diag([1.0, 2.0, 3.0]) @ rot.T)
    check_inertia(np.diag([1.0, 1.0, 2.0]))
    check_inertia(np.diag([1.0, 2.0, 3.0 + 0.5 * INERTIA_TOL * 6.0]))
    with pytest.raises(InvalidInertiaError, match="triangle"):
        check_inertia(np.diag([1.0, 2.0, 3.0 + 2.0 * INERTIA_TOL * 6.0]))


def test_accepts_random_physical_inertias() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        inertia = random_inertia(rng, 1.0)
        np.testing.assert_array_equal(check_inertia(inertia), inertia)


def test_mass_rigid_and_frozen_checks() -> None:
    assert check_mass(2, "link 1") == 2.0
    for bad in (0.0, -1.0, np.nan, np.inf, "heavy", None):
        with pytest.raises(InvalidMassError, match="link 1"):
            check_mass(bad, "link 1")
    check_rigid(np.eye(4), "mount")
    shear = np.eye(4)
    shear[0, 1] = 1e-6
    with pytest.raises(InvalidArmError, match="mount is not a rigid"):
        check_rigid(shear, "mount")
    arr = frozen_array([1, 2, 3], (3,), "x")
    with pytest.raises(ValueError, match="read-only"):
        arr[0] = 0.0
    with pytest.raises(InvalidArmError, match="x must have shape"):
        frozen_array([1, 2], (3,), "x")
    with pytest.raises(InvalidArmError, match="x must be finite"):
        frozen_array([1, np.nan, 2], (3,), "x")
