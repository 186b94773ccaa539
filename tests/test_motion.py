"""Trapezoidal profile, quaternion helpers (eq. 4.4) and the Magnus integrator (eq. 4.3)."""

from __future__ import annotations

import numpy as np
import pytest

from armangle.space.motion import (
    GAUSS_NODES,
    TrapezoidalProfile,
    error_quaternion,
    joint_trajectory,
    magnus_step_vector,
    matrix_from_quaternion,
    quaternion_conjugate,
    quaternion_from_rotation_vector,
    quaternion_multiply,
    rotation_vector_from_quaternion,
    rpy_from_quaternion,
    time_grid,
    trapezoid_scaling,
)

#: Float64 round-off on unit-scale quantities.
ROUND_OFF = 1e-12
#: Central differences with step 1e-6 on a piecewise quadratic: truncation is zero
#: inside a phase, round-off ~1e-16/1e-6.
FD_TOL = 1e-7


def _random_quaternions(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


@pytest.mark.parametrize(
    "profile",
    [
        TrapezoidalProfile(),
        TrapezoidalProfile(10.0, 1.0, 4.0),
        TrapezoidalProfile(5.0, 0.0, 0.0),
        TrapezoidalProfile(6.0, 3.0, 3.0),
    ],
)
def test_scaling_endpoints_continuity_and_derivatives(profile: TrapezoidalProfile) -> None:
    T = profile.duration
    s, ds, _ = trapezoid_scaling(profile, np.array([0.0, T]))
    np.testing.assert_allclose(s, [0.0, 1.0], atol=ROUND_OFF)
    np.testing.assert_allclose(
        ds,
        [
            0.0 if profile.accel_time > 0 else profile.cruise_rate,
            0.0 if profile.decel_time > 0 else profile.cruise_rate,
        ],
        atol=ROUND_OFF,
    )
    t = np.linspace(1e-3, T - 1e-3, 997)
    eps = 1e-6
    sp, dsp, _ = trapezoid_scaling(profile, t + eps)
    sm, dsm, _ = trapezoid_scaling(profile, t - eps)
    s, ds, dds = trapezoid_scaling(profile, t)
    np.testing.assert_allclose((sp - sm) / (2 * eps), ds, atol=FD_TOL)
    away = np.min(np.abs(t[:, None] - profile.phase_times[None, :]), axis=1) > 2 * eps
    np.testing.assert_allclose(((dsp - dsm) / (2 * eps))[away], dds[away], atol=FD_TOL)
    assert (np.diff(s) >= 0).all()
    assert ds.max() == pytest.approx(profile.cruise_rate, rel=1e-9)
    for tk in profile.phase_times[1:-1]:
        left, right = trapezoid_scaling(profile, np.array([tk - 1e-12, tk + 1e-12]))[0]
        assert abs(left - right) < 1e-10


def test_paper_profile_numbers() -> None:
    p = TrapezoidalProfile()
    assert (p.duration, p.accel_time, p.decel_time) == (20.0, 3.0, 3.0)
    assert p.cruise_rate == pytest.approx(1 / 17)
    s, ds, dds = p.scaling(np.array([1.5, 10.0, 18.5, 25.0, -1.0]))
    np.testing.assert_allclose(s, [0.5 * (1 / 51) * 1.5**2, 8.5 / 17, 1 - 0.5 * (1 / 51) * 1.5**2, 1.0, 0.0])
    np.testing.assert_allclose(dds, [1 / 51, 0.0, -1 / 51, 0.0, 0.0])
    np.testing.assert_allclose(ds[3:], 0.0)


def test_joint_trajectory_is_the_straight_line() -> None:
    rng = np.random.default_rng(1)
    q0, qf = rng.normal(size=7), rng.normal(size=7)
    t = np.linspace(0, 20, 41)
    traj = joint_trajectory(q0, qf, t)
    s, ds, dds = trapezoid_scaling(TrapezoidalProfile(), t)
    np.testing.assert_allclose(traj.q, q0 + s[:, None] * (qf - q0), atol=ROUND_OFF)
    np.testing.assert_allclose(traj.dq, ds[:, None] * (qf - q0), atol=ROUND_OFF)
    np.testing.assert_allclose(traj.ddq, dds[:, None] * (qf - q0), atol=ROUND_OFF)
    np.testing.assert_allclose(traj.q[-1], qf, atol=ROUND_OFF)


@pytest.mark.parametrize(
    ("args", "match"),
    [((20.0, 12.0, 9.0), "at most the duration"), ((0.0, 0.0, 0.0), "positive"),
     ((20.0, -1.0, 3.0), "non-negative")],
)
def test_profile_rejects_impossible_timing(args: tuple, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        TrapezoidalProfile(*args)


@pytest.mark.parametrize("n", [3, 7, 20, 200, 201])
def test_time_grid_hits_phase_boundaries(n: int) -> None:
    p = TrapezoidalProfile()
    grid = time_grid(p, n)
    assert grid.shape == (n + 1,)
    assert (np.diff(grid) > 0).all()
    for tk in p.phase_times:
        assert np.min(np.abs(grid - tk)) < ROUND_OFF
    with pytest.raises(ValueError, match="at least"):
        time_grid(p, 2)


def test_error_quaternion_is_relative_rotation() -> None:
    """Eq. 4.4 equals conj(Q0) (x) Qf, and |delta q| = sin(angle / 2)."""
    rng = np.random.default_rng(2)
    a, b = _random_quaternions(rng, 100), _random_quaternions(rng, 100)
    err = error_quaternion(a, b)
    np.testing.assert_allclose(err, quaternion_multiply(quaternion_conjugate(a), b), atol=ROUND_OFF)
    rel = np.einsum("nji,njk->nik", matrix_from_quaternion(a), matrix_from_quaternion(b))
    angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    np.testing.assert_allclose(np.linalg.norm(err[:, 1:], axis=1), np.sin(angle / 2), atol=1e-9)
    np.testing.assert_allclose(error_quaternion(a, a), np.tile([1.0, 0, 0, 0], (100, 1)), atol=ROUND_OFF)


def test_quaternion_helpers_agree_with_matrices() -> None:
    rng = np.random.default_rng(3)
    a, b = _random_quaternions(rng, 50), _random_quaternions(rng, 50)
    np.testing.assert_allclose(
        matrix_from_quaternion(quaternion_multiply(a, b)),
        matrix_from_quaternion(a) @ matrix_from_quaternion(b),
        atol=ROUND_OFF,
    )
    axes = rng.normal(size=(50, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    phi = axes * np.repeat([1.0, 1e-6, 1e-9, 0.0, 3.0], 10)[:, None]
    q = quaternion_from_rotation_vector(phi)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=ROUND_OFF)
    np.testing.assert_allclose(rotation_vector_from_quaternion(q), phi, atol=1e-12)
    roll, pitch, yaw = 0.3, -0.2, 1.1
    cz, sz, cy, sy, cx, sx = (
        np.cos(yaw),
        np.sin(yaw),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(roll),
        np.sin(roll),
    )
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    from scipy.spatial.transform import Rotation

    quat = Rotation.from_matrix(rz @ ry @ rx).as_quat(scalar_first=True)
    np.testing.assert_allclose(rpy_from_quaternion(quat), [roll, pitch, yaw], atol=ROUND_OFF)


def _coning_exact(a: float, b: float, t: float) -> np.ndarray:
    """Q(t) of R(t) = Rz(a t) Rx(b t), whose body rate is (b, a sin(bt), a cos(bt))."""
    qz = np.array([np.cos(a * t / 2), 0, 0, np.sin(a * t / 2)])
    qx = np.array([np.cos(b * t / 2), np.sin(b * t / 2), 0, 0])
    return quaternion_multiply(qz, qx)


def _integrate(a: float, b: float, n: int) -> np.ndarray:
    h = 1.0 / n
    t = (np.arange(n)[:, None] + GAUSS_NODES[None, :]) * h
    w = np.stack([np.full_like(t, b), a * np.sin(b * t), a * np.cos(b * t)], axis=-1)
    steps = quaternion_from_rotation_vector(magnus_step_vector(w, h))
    q = np.array([1.0, 0, 0, 0])
    for s in steps:
        q = quaternion_multiply(q, s)
    return q


def test_magnus_is_sixth_order_on_a_noncommuting_rate() -> None:
    """Coning motion: the rates at different times do not commute, so the commutator
    terms matter; the error must fall by ~2^6 per halving of the step."""
    a, b = 1.3, 2.1
    exact = _coning_exact(a, b, 1.0)
    errors = [np.linalg.norm(error_quaternion(exact, _integrate(a, b, n))[1:]) for n in (4, 8, 16)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert (orders > 5.5).all(), orders
    assert errors[-1] < 1e-9


def test_magnus_step_solves_body_form_of_eq_4_3() -> None:
    """For a constant rate the step is exact: Q exp(h w) with dQ/dt = 1/2 Q (x) (0, w)."""
    rng = np.random.default_rng(4)
    w = rng.normal(size=3)
    h = 1e-6
    step = quaternion_from_rotation_vector(magnus_step_vector(np.tile(w, (3, 1)), h))
    q0 = _random_quaternions(rng, 1)[0]
    deriv = (quaternion_multiply(q0, step) - q0) / h
    expected = 0.5 * quaternion_multiply(q0, np.concatenate([[0.0], w]))
    np.testing.assert_allclose(deriv, expected, atol=1e-6)
