"""The satellite's attitude along a sampled joint path (armangle.attitude_history with q_path
of shape (n, 7)): the trapezoidal move as one case of it, agreement with an independent
adaptive integration (scipy's DOP853 on the rates of H_s and H_sm, no Magnus step, no
composite recursion), the second order in the sample spacing for a smooth path, timing
independence, and its input errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import armangle
from armangle import presets
from armangle.exceptions import InvalidArgumentError, ShapeError
from armangle.space import disturbance as dist
from armangle.space import dynamics as dyn
from armangle.space.disturbance import attitude_history
from armangle.space.motion import TrapezoidalProfile, quaternion_multiply

#: The sampled-path form on the trapezoid's own samples against the trapezoid's time
#: integration: both integrate the same straight line (the attitude depends on the path
#: only), each converged to round-off (measured 5e-16); 1e-12 leaves room for round-off.
TRAPEZOID_TOL = 1e-12
#: Against DOP853 at rtol 1e-13 on the same piecewise-linear path: the Magnus steps'
#: truncation (~1e-11 at 0.1 rad a step, armangle.space.disturbance.DEFAULT_STEPS) plus the
#: adaptive integrator's own error (measured 5e-13 over the short segments, 1.6e-11 after
#: the 1.2 rad one).
INDEPENDENT_TOL = 1e-10
#: DOP853's tolerances for the references.
RTOL, ATOL = 1e-13, 1e-14
#: A wiggle added to the paper's line, so that the smooth path is curved [rad].
WIGGLE = np.array([0.3, -0.2, 0.4, 0.1, -0.3, 0.2, 0.5])


def _paper():
    robot = presets.zhou2015_space()
    q0 = presets.zhou2015_q_start()
    qf = armangle.solve(robot, presets.zhou2015_target(), q0).q
    return robot, q0, qf


def _reference(robot, q_of_s, dq_of_s, s_end=1.0):
    """Independent attitude at s_end: DOP853 on dQ/ds = Q (x) (0, w) / 2 with
    w = -(H_s^-1 H_sm dq/ds)[3:] from the direct-sum momentum model."""
    inertia = dyn.make_inertia_function(robot)

    def rhs(s, y):
        hs, hsm = (np.array(x) for x in inertia(q_of_s(s)))
        w = -np.linalg.solve(hs, hsm @ dq_of_s(s))[3:]
        return 0.5 * quaternion_multiply(y, np.r_[0.0, w])

    return solve_ivp(rhs, (0.0, s_end), [1.0, 0.0, 0.0, 0.0], method="DOP853", rtol=RTOL, atol=ATOL).y[:, -1]


def test_trapezoidal_move_is_a_sampled_path():
    """Its samples, given as a path, give its attitudes at every sample."""
    robot, q0, qf = _paper()
    trap = dist.attitude_history(robot, q0, qf)
    path = attitude_history(robot, trap.joints, trap.times)
    np.testing.assert_array_equal(path.times, trap.times)
    np.testing.assert_array_equal(path.joints, trap.joints)
    assert np.abs(path.quaternions - trap.quaternions).max() < TRAPEZOID_TOL
    assert abs(path.delta_q_norm - trap.delta_q_norm) < TRAPEZOID_TOL
    assert trap.delta_q_norm > 0.05  # a real rotation (0.0733 here), not two identities agreeing


def test_piecewise_linear_path_matches_independent_integration():
    """A random walk of 7 samples with a repeated one (a zero segment) and one long segment,
    against DOP853 along the same piecewise-linear path."""
    robot = presets.zhou2015_space()
    rng = np.random.default_rng(28)
    q = robot.arm.mid_range + np.cumsum(rng.uniform(-0.4, 0.4, (7, 7)), axis=0)
    q[3] = q[2]
    q[5] = q[4] + 1.2
    hist = attitude_history(robot, q, np.cumsum(rng.uniform(0.5, 2.0, 7)))
    seg = lambda s: min(int(s), len(q) - 2)  # noqa: E731
    q_of_s = lambda s: q[seg(s)] + (s - seg(s)) * (q[seg(s) + 1] - q[seg(s)])  # noqa: E731
    dq_of_s = lambda s: q[seg(s) + 1] - q[seg(s)]  # noqa: E731
    for k in (2, 3, 6):  # piece by piece, so that DOP853 never steps over a corner
        ref = np.array([1.0, 0.0, 0.0, 0.0])
        for i in range(k):
            step = _reference(robot, lambda s, i=i: q_of_s(i + s), lambda s, i=i: dq_of_s(i + s))
            ref = quaternion_multiply(ref, step)
        assert np.abs(hist.quaternions[k] - ref).max() < INDEPENDENT_TOL, k
    np.testing.assert_array_equal(hist.quaternions[3], hist.quaternions[2])  # no motion, no rotation
    np.testing.assert_allclose(np.linalg.norm(hist.quaternions, axis=1), 1.0, atol=1e-14)
    assert np.abs(hist.quaternions[-1] - [1, 0, 0, 0]).max() > 1e-2


def test_smooth_path_converges_at_second_order():
    """Samples of a smooth curved path: the error against the curve's own attitude falls by
    4 per halving of the spacing (second order, the piecewise-linear joints)."""
    robot, q0, qf = _paper()

    def q_of(s):
        s = np.asarray(s, dtype=float)
        line = np.multiply.outer(np.sin(np.pi * s / 2) ** 2, qf - q0)
        return q0 + line + np.multiply.outer(np.sin(np.pi * s), WIGGLE)

    def dq_of(s):
        return np.pi / 2 * np.sin(np.pi * s) * (qf - q0) + np.pi * np.cos(np.pi * s) * WIGGLE

    ref = _reference(robot, q_of, dq_of)
    errors = []
    for n in (21, 41, 81):
        s = np.linspace(0.0, 1.0, n)
        errors.append(np.abs(attitude_history(robot, q_of(s), 20.0 * s).quaternions[-1] - ref).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    # Measured 4.00 and 4.00: second order; a first-order scheme gives 2, a fourth 16.
    assert ((ratios > 3.6) & (ratios < 4.4)).all(), (errors, ratios)
    assert errors[-1] < 1e-5  # 2.8e-6 at 81 samples


def test_timing_does_not_change_the_attitude_at_the_samples():
    robot, q0, qf = _paper()
    rng = np.random.default_rng(5)
    q = q0 + np.cumsum(rng.uniform(-0.2, 0.2, (12, 7)), axis=0)
    a = attitude_history(robot, q)
    b = attitude_history(robot, q, np.cumsum(rng.uniform(0.01, 5.0, 12)))
    np.testing.assert_array_equal(a.times, np.arange(12.0))
    np.testing.assert_allclose(a.quaternions, b.quaternions, atol=1e-15)
    fine = attitude_history(robot, q, n_steps=8)  # finer Magnus steps: converged already
    assert np.abs(fine.quaternions - a.quaternions).max() < INDEPENDENT_TOL


def test_one_sample_is_the_identity():
    robot, q0, _ = _paper()
    hist = attitude_history(robot, q0[None], [3.0])
    np.testing.assert_array_equal(hist.quaternions, [[1.0, 0.0, 0.0, 0.0]])
    assert hist.delta_q_norm == 0.0


@pytest.mark.parametrize("times, error", [
    ([0.0, 1.0, 1.0], InvalidArgumentError),     # not strictly increasing
    ([0.0, 1.0, np.nan], InvalidArgumentError),  # not finite
    ([0.0, 1.0], ShapeError),                    # one time too few
])
def test_bad_times_are_named(times, error):
    robot, q0, _ = _paper()
    with pytest.raises(error, match="t"):
        attitude_history(robot, np.tile(q0, (3, 1)), times)


def test_profile_belongs_to_the_trapezoid_only():
    robot, q0, _ = _paper()
    with pytest.raises(InvalidArgumentError, match="profile"):
        attitude_history(robot, np.tile(q0, (3, 1)), profile=TrapezoidalProfile())
    with pytest.raises(InvalidArgumentError, match="q_end"):
        attitude_history(robot, q0)
