"""The CasADi free-floating model, checked against an independent Pinocchio model, and
the base-disturbance objective: convergence, rate independence, zero momentum."""

from __future__ import annotations

import time

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from armangle import dynamics as dyn
from armangle import models
from armangle.motion import TrapezoidalProfile, joint_trajectory, quaternion_multiply
from armangle.space_robot import SpaceRobot, zhou2015_space

from .helpers_dynamics import (
    PinModel,
    centroidal_momentum,
    mass_matrix,
    pin_base_twist,
    pin_configuration,
    pinocchio_model,
    random_rotation,
    twisted_space_robot,
)

#: Entries of H_b, H_bm (up to ~1e3 kg, kg m, kg m^2): sums of ~100 float64 products,
#: so ~1e-14 relative to the largest entry; 1e-12 of it leaves margin.
MATRIX_REL_TOL = 1e-12
#: FK agreement on pose entries [m or 1]: two float64 chains of 7 products.
FK_TOL = 1e-12
#: Total momentum under our base twist relative to the momentum of the same joint
#: motion on a fixed base (the issue's 1e-9; round-off gives ~1e-14).
MOMENTUM_REL_TOL = 1e-9
#: Integrator convergence: halving the step must change |delta_q| by less than this.
CONVERGENCE_TOL = 1e-9
#: Agreement of two converged integrations of the same attitude ODE (each within
#: ~1e-11 of the limit at the step counts used; see test_disturbance_converges).
INTEGRATOR_TOL = 1e-9
#: Central differences of |delta_q| with step 1e-6: truncation ~1e-12, round-off
#: ~1e-16 / 1e-6 amplified by the ~1e5 operations of the unrolled graph.
GRADIENT_TOL = 1e-7


@pytest.fixture(scope="module", params=["zhou2015", "twisted"])
def robot(request: pytest.FixtureRequest) -> SpaceRobot:
    if request.param == "zhou2015":
        return zhou2015_space()
    return twisted_space_robot(np.random.default_rng(11))


@pytest.fixture(scope="module")
def pinmodel(robot: SpaceRobot) -> PinModel:
    return pinocchio_model(robot)


def _random_base_pose(rng: np.random.Generator) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = random_rotation(rng)
    pose[:3, 3] = rng.normal(size=3)
    return pose


def _paper_case() -> tuple[SpaceRobot, np.ndarray, np.ndarray]:
    robot = zhou2015_space()
    q0 = models.zhou2015_q0()
    sol = robot.arm.ik(models.zhou2015_target(), np.radians(-96.452))
    assert sol.within_limits
    return robot, q0, sol.q


def test_functions_have_named_io(robot: SpaceRobot) -> None:
    model = dyn.symbolic_model(robot)
    assert model.inertia.name_in() == ["q"] and model.inertia.name_out() == ["H_b", "H_bm"]
    assert model.base_twist.name_in() == ["q", "dq"] and model.base_twist.name_out() == ["base_twist"]
    assert model.generalized_jacobian.name_out() == ["J_star", "J_m", "J_b"]
    assert model.momentum.name_in() == ["q", "dq", "base_twist"]
    assert model.kinematics.name_out() == [
        "frame_origins",
        "com",
        "omega",
        "com_velocity",
        "ee_pose",
        "ee_twist",
    ]
    f = dyn.make_disturbance_function(robot)
    assert f.name_in() == ["q0", "qf"] and f.name_out() == ["delta_q_norm", "delta_q", "quat"]
    assert model.inertia.size_out(0) == (6, 6) and model.inertia.size_out(1) == (6, 7)
    assert model.generalized_jacobian.size_out(0) == (6, 7)


def test_model_is_cached_per_robot(robot: SpaceRobot) -> None:
    assert dyn.symbolic_model(robot) == dyn.symbolic_model(robot)
    assert dyn.make_disturbance_function(robot) is dyn.make_disturbance_function(robot)
    other = robot.replace()
    assert dyn.make_base_twist_function(other) is not dyn.make_base_twist_function(robot)


def test_model_builds_fast() -> None:
    """The issue's budget: the symbolic model (and the default objective) in under 2 s."""
    robot = zhou2015_space()
    start = time.perf_counter()
    dyn.symbolic_model(robot)
    dyn.make_disturbance_function(robot)
    assert time.perf_counter() - start < 2.0


def test_fk_matches_pinocchio_and_armangle(robot: SpaceRobot, pinmodel: PinModel) -> None:
    rng = np.random.default_rng(1)
    kin = dyn.make_kinematics_function(robot)
    for _ in range(10):
        q = rng.uniform(robot.arm.lower, robot.arm.upper)
        base = _random_base_pose(rng)
        pin.framesForwardKinematics(pinmodel.model, pinmodel.data, pin_configuration(q, base))
        expected = base @ robot.mount @ robot.arm.fk(q)
        np.testing.assert_allclose(pinmodel.data.oMf[pinmodel.ee_frame].homogeneous, expected, atol=FK_TOL)
        ours = np.array(kin(q, np.zeros(7), np.zeros(6))[4])
        np.testing.assert_allclose(ours, robot.mount @ robot.arm.fk(q), atol=FK_TOL)
        com = np.array(kin(q, np.zeros(7), np.zeros(6))[1])
        for i, jid in enumerate(pinmodel.link_joints):
            lever = pinmodel.model.inertias[jid].lever
            pin_com = np.linalg.inv(base) @ np.append(pinmodel.data.oMi[jid].act(lever), 1.0)
            np.testing.assert_allclose(com[:, i], pin_com[:3], atol=FK_TOL)


def test_inertia_matrices_match_pinocchio_crba(robot: SpaceRobot, pinmodel: PinModel) -> None:
    """H_b and H_bm are the base rows of Pinocchio's joint-space inertia matrix in the
    LOCAL free-flyer convention, for any base pose."""
    rng = np.random.default_rng(2)
    inertia = dyn.make_inertia_function(robot)
    for _ in range(10):
        q = rng.uniform(robot.arm.lower, robot.arm.upper)
        m = mass_matrix(pinmodel, pin_configuration(q, _random_base_pose(rng)))
        hb, hbm = (np.array(x) for x in inertia(q))
        scale = np.abs(m[:6]).max()
        np.testing.assert_allclose(hb, m[:6, :6], atol=MATRIX_REL_TOL * scale)
        np.testing.assert_allclose(hbm, m[:6, 6:], atol=MATRIX_REL_TOL * scale)


def test_momentum_function_matches_pinocchio(robot: SpaceRobot, pinmodel: PinModel) -> None:
    """[P; L about the base CoM] for arbitrary (not zero-momentum) base twists."""
    rng = np.random.default_rng(3)
    mom = dyn.make_momentum_function(robot)
    for _ in range(10):
        q, dq, tw = rng.uniform(robot.arm.lower, robot.arm.upper), rng.normal(size=7), rng.normal(size=6)
        qp, vp = pin_configuration(q), np.concatenate([tw, dq])
        hg = centroidal_momentum(pinmodel, qp, vp)
        com = pin.centerOfMass(pinmodel.model, pinmodel.data, qp)
        expected = np.concatenate([hg[:3], hg[3:] + np.cross(com, hg[:3])])
        ours = np.array(mom(q, dq, tw)).ravel()
        np.testing.assert_allclose(ours, expected, atol=MATRIX_REL_TOL * np.abs(expected).max() * 10)


def test_base_twist_gives_zero_momentum_in_pinocchio(robot: SpaceRobot, pinmodel: PinModel) -> None:
    rng = np.random.default_rng(4)
    twist = dyn.make_base_twist_function(robot)
    for _ in range(20):
        q, dq = rng.uniform(robot.arm.lower, robot.arm.upper), rng.normal(size=7)
        qp = pin_configuration(q, _random_base_pose(rng))
        tw = np.array(twist(q, dq)).ravel()
        h = centroidal_momentum(pinmodel, qp, np.concatenate([tw, dq]))
        h_fixed = centroidal_momentum(pinmodel, qp, np.concatenate([np.zeros(6), dq]))
        assert np.linalg.norm(h) <= MOMENTUM_REL_TOL * np.linalg.norm(h_fixed)
        np.testing.assert_allclose(tw, pin_base_twist(pinmodel, qp, dq), atol=1e-12 * np.abs(tw).max())


def test_fast_base_twist_equals_minus_hb_inverse_hbm(robot: SpaceRobot) -> None:
    """The composite-body recursion against the direct sum over links (two code paths)."""
    rng = np.random.default_rng(5)
    model = dyn.symbolic_model(robot)
    for _ in range(10):
        q, dq = rng.uniform(-np.pi, np.pi, 7), rng.normal(size=7)
        hb, hbm = (np.array(x) for x in model.inertia(q))
        expected = -np.linalg.solve(hb, hbm @ dq)
        np.testing.assert_allclose(
            np.array(model.base_twist(q, dq)).ravel(), expected, atol=1e-13 * np.abs(expected).max()
        )
        np.testing.assert_allclose(
            np.array(model.base_rate(q, dq)).ravel(), expected[3:], atol=1e-13 * np.abs(expected).max()
        )


def test_generalized_jacobian_matches_pinocchio_frame_velocity(robot: SpaceRobot, pinmodel: PinModel) -> None:
    """J* dq is the tool twist (base axes) when the base moves with the zero-momentum twist."""
    rng = np.random.default_rng(6)
    gj = dyn.make_generalized_jacobian_function(robot)
    twist = dyn.make_base_twist_function(robot)
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for _ in range(10):
        q, dq = rng.uniform(robot.arm.lower, robot.arm.upper), rng.normal(size=7)
        qp = pin_configuration(q)
        vp = np.concatenate([np.array(twist(q, dq)).ravel(), dq])
        pin.forwardKinematics(pinmodel.model, pinmodel.data, qp, vp)
        pin.updateFramePlacements(pinmodel.model, pinmodel.data)
        v = pin.getFrameVelocity(pinmodel.model, pinmodel.data, pinmodel.ee_frame, world)
        expected = np.concatenate([v.linear, v.angular])
        j_star = np.array(gj(q)[0])
        np.testing.assert_allclose(j_star @ dq, expected, atol=1e-12 * np.abs(expected).max())


def test_batch_equals_loop(robot: SpaceRobot) -> None:
    rng = np.random.default_rng(7)
    q0 = robot.arm.mid_range
    qf = rng.uniform(robot.arm.lower, robot.arm.upper, (2, 3, 7))
    batch = robot.base_disturbance(q0, qf)
    assert batch.shape == (2, 3)
    loop = np.array([[robot.base_disturbance(q0, qf[i, j]) for j in range(3)] for i in range(2)])
    np.testing.assert_allclose(batch, loop, rtol=0, atol=1e-15)


def test_disturbance_matches_independent_rk4_with_pinocchio_rates() -> None:
    """A plain RK4 in the path parameter with the base rate from Pinocchio's mass
    matrix: nothing shared with the CasADi objective but the robot's parameters."""
    robot, q0, qf = _paper_case()
    pm = pinocchio_model(robot)

    def rate(s: float) -> np.ndarray:
        return pin_base_twist(pm, pin_configuration(q0 + s * (qf - q0)), qf - q0)[3:]

    def deriv(quat: np.ndarray, w: np.ndarray) -> np.ndarray:
        return 0.5 * quaternion_multiply(quat, np.concatenate([[0.0], w]))  # Eqn. 4.3, body form.

    n = 200
    h, quat, w0 = 1.0 / n, np.array([1.0, 0.0, 0.0, 0.0]), rate(0.0)
    for k in range(n):
        wm, w1 = rate((k + 0.5) * h), rate((k + 1) * h)
        k1 = deriv(quat, w0)
        k2 = deriv(quat + 0.5 * h * k1, wm)
        k3 = deriv(quat + 0.5 * h * k2, wm)
        k4 = deriv(quat + h * k3, w1)
        quat, w0 = quat + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), w1
    quat /= np.linalg.norm(quat)
    ours = dyn.make_disturbance_function(robot)(q0, qf)
    assert float(ours[0]) == pytest.approx(np.linalg.norm(quat[1:]), abs=INTEGRATOR_TOL)
    np.testing.assert_allclose(np.array(ours[2]).ravel(), quat, atol=INTEGRATOR_TOL)


def test_disturbance_converges() -> None:
    """Halving the step at the default step count changes |delta_q| by < 1e-9: the
    paper's example and 100 moves from the mid-range start to random in-limit targets."""
    robot, q0, qf_paper = _paper_case()
    rng = np.random.default_rng(8)
    qf = np.vstack([qf_paper, rng.uniform(robot.arm.lower, robot.arm.upper, (100, 7))])
    coarse = robot.base_disturbance(q0, qf)
    fine = robot.base_disturbance(q0, qf, n_steps=2 * dyn.DEFAULT_STEPS)
    change = np.abs(coarse - fine)
    assert change.max() < CONVERGENCE_TOL, change.max()


def test_disturbance_converges_for_limit_to_limit_moves_with_more_steps() -> None:
    """The documented advice for moves across whole joint ranges: twice the steps."""
    robot = zhou2015_space()
    rng = np.random.default_rng(9)
    q0 = rng.uniform(robot.arm.lower, robot.arm.upper, (50, 7))
    qf = rng.uniform(robot.arm.lower, robot.arm.upper, (50, 7))
    n = 2 * dyn.DEFAULT_STEPS
    f, g = dyn.make_disturbance_map(robot, 50, n), dyn.make_disturbance_map(robot, 50, 2 * n)
    change = np.abs(np.array(f(q0.T, qf.T)[0]) - np.array(g(q0.T, qf.T)[0]))
    assert change.max() < CONVERGENCE_TOL, change.max()


def test_final_attitude_does_not_depend_on_timing() -> None:
    """Integrated in time, trapezoid (20/3/3 s) and linear-in-time (10 s) motions end
    at the same attitude, which is also the path-parameter result."""
    robot, q0, qf = _paper_case()
    trap = robot.base_disturbance(q0, qf, history=True)
    lin = robot.base_disturbance(q0, qf, history=True, profile=TrapezoidalProfile(10.0, 0.0, 0.0))
    other = robot.base_disturbance(q0, qf, history=True, profile=TrapezoidalProfile(7.0, 3.0, 1.0))
    np.testing.assert_allclose(trap.quaternions[-1], lin.quaternions[-1], atol=INTEGRATOR_TOL)
    np.testing.assert_allclose(trap.quaternions[-1], other.quaternions[-1], atol=INTEGRATOR_TOL)
    assert trap.delta_q_norm == pytest.approx(float(robot.base_disturbance(q0, qf)), abs=INTEGRATOR_TOL)
    # The histories differ in time: the rate-independence is not trivially built in.
    mid = np.searchsorted(trap.times, 5.0)
    mid_lin = np.searchsorted(lin.times, 5.0)
    assert np.abs(trap.quaternions[mid] - lin.quaternions[mid_lin]).max() > 1e-3


def test_history_integrator_converges() -> None:
    robot, q0, qf = _paper_case()
    a = robot.base_disturbance(q0, qf, history=True)
    b = robot.base_disturbance(q0, qf, history=True, n_steps=2 * dyn.DEFAULT_HISTORY_STEPS)
    assert abs(a.delta_q_norm - b.delta_q_norm) < CONVERGENCE_TOL
    assert a.times[0] == 0.0 and a.times[-1] == 20.0
    np.testing.assert_allclose(a.joints[-1], qf, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(a.quaternions, axis=1), 1.0, atol=1e-12)


def test_momentum_stays_zero_along_the_path(robot: SpaceRobot, pinmodel: PinModel) -> None:
    """At every step of the trapezoidal motion, with the integrated base attitude and our
    base twist, Pinocchio's total momentum vanishes."""
    rng = np.random.default_rng(10)
    q0 = robot.arm.mid_range
    qf = rng.uniform(robot.arm.lower, robot.arm.upper)
    hist = robot.base_disturbance(q0, qf, history=True, n_steps=100)
    traj = joint_trajectory(q0, qf, hist.times)
    twist = dyn.make_base_twist_function(robot)
    for k in range(1, hist.times.size - 1):
        base = np.eye(4)
        base[:3, :3] = pin.Quaternion(*hist.quaternions[k]).matrix()
        qp = pin_configuration(traj.q[k], base)
        tw = np.array(twist(traj.q[k], traj.dq[k])).ravel()
        h = centroidal_momentum(pinmodel, qp, np.concatenate([tw, traj.dq[k]]))
        h_fixed = centroidal_momentum(pinmodel, qp, np.concatenate([np.zeros(6), traj.dq[k]]))
        assert np.linalg.norm(h) <= MOMENTUM_REL_TOL * np.linalg.norm(h_fixed)


def test_objective_gradient_matches_finite_differences() -> None:
    robot, q0, qf = _paper_case()
    f = dyn.make_disturbance_function(robot)
    qf_sym = ca.MX.sym("qf", 7)
    grad = ca.Function("g", [qf_sym], [ca.jacobian(f(q0, qf_sym)[0], qf_sym)])
    g = np.array(grad(qf)).ravel()
    eps = 1e-6
    fd = np.array(
        [(float(f(q0, qf + eps * e)[0]) - float(f(q0, qf - eps * e)[0])) / (2 * eps) for e in np.eye(7)]
    )
    np.testing.assert_allclose(g, fd, atol=GRADIENT_TOL)


def test_objective_is_zero_without_motion() -> None:
    robot = zhou2015_space()
    q = robot.arm.mid_range
    assert float(robot.base_disturbance(q, q)) == 0.0
    quat = np.array(dyn.make_disturbance_function(robot)(q, q)[2]).ravel()
    np.testing.assert_array_equal(quat, [1.0, 0.0, 0.0, 0.0])


def test_disturbance_curve_masks_infeasible_arm_angles() -> None:
    robot = zhou2015_space()
    pose, q0 = models.zhou2015_target(), models.zhou2015_q0()
    psi = np.linspace(-np.pi, np.pi, 181)
    curve = robot.disturbance_curve(pose, q0, psi)
    assert curve.within_limits.any() and not curve.within_limits.all()
    assert np.isnan(curve.delta_q_norm[~curve.within_limits]).all()
    assert np.isfinite(curve.delta_q_norm[curve.within_limits]).all()
    k = int(np.flatnonzero(curve.within_limits)[3])
    direct = robot.base_disturbance(q0, robot.arm.ik(pose, psi[k]).q)
    assert curve.delta_q_norm[k] == pytest.approx(float(direct), abs=1e-15)


def test_rejects_bad_input() -> None:
    robot = zhou2015_space()
    q = robot.arm.mid_range
    with pytest.raises(ValueError, match="q0"):
        robot.base_disturbance(np.zeros(6), q)
    with pytest.raises(ValueError, match="n_steps"):
        dyn.make_disturbance_function(robot, 0)
    with pytest.raises(ValueError, match="single qf"):
        robot.base_disturbance(q, np.tile(q, (2, 1)), history=True)
    with pytest.raises(TypeError, match="SpaceRobot"):
        dyn.make_inertia_function(robot.arm)  # type: ignore[arg-type]
