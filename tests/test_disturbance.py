"""The attitude-disturbance objective (armangle.space.disturbance): the CasADi objective and
its mapped and numeric forms, shared by every robot; Magnus convergence; agreement with
an independent RK4 on Pinocchio's rates and with the time integration; zero momentum
along the integrated motion; the objective as a function of the arm angle."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import armangle
from armangle import presets
from armangle.arm.plane import arm_plane
from armangle.robots import JointLimits, SpaceRobot
from armangle.space import disturbance as dist
from armangle.space import dynamics as dyn
from armangle.space.motion import TrapezoidalProfile, joint_trajectory, quaternion_multiply
from armangle.space.objective import ArmAngleObjective

from .helpers_dynamics import (
    ROBOT_NAMES,
    PinModel,
    centroidal_momentum,
    pin_configuration,
    pin_satellite_twist,
    pinocchio_model,
    same_entries,
    space_robot,
)

#: Integrator convergence at the documented step counts (DEFAULT_STEPS' docstring):
#: halving the step must change |delta_q| by less than this (measured: 5e-10 over the
#: 100 random moves, 2e-10 for limit-to-limit moves at twice the steps).
CONVERGENCE_TOL = 1e-9
#: The 12-step objective against a converged reference on the paper's example: the
#: objective's own truncation error, ~1e-11 there (DEFAULT_STEPS' docstring; measured
#: 1.1e-11 on |delta_q|, 2.7e-11 on the quaternion against RK4 at 200 steps, which
#: itself changes by < 1e-12 from 100 to 400 steps). Was 1e-9, two orders looser.
OBJECTIVE_TOL = 1e-10
#: Two time integrations of DEFAULT_HISTORY_STEPS (200) sixth-order Magnus steps: the
#: truncation error (1/200)^6 times the paper's rates is far below round-off, so they
#: agree to the round-off of 200 quaternion products, ~1e-15 (measured 1e-15). Was
#: 1e-9, which would not notice an integrator that lost four orders of accuracy.
HISTORY_TOL = 1e-12
#: Central differences with step 1e-6 of the objective (|delta_q| ~ 0.2, or its square
#: as a function of psi): truncation ~f''' 1e-12 / 6, round-off ~(a few ulp of f) / 1e-6
#: ~ 1e-10 (measured 2e-11 in q, 1e-10 in psi). Was 1e-7.
GRADIENT_TOL = 1e-9
#: The objective of psi (the IK written in CasADi) against |delta_q|^2 of the numeric
#: IK's joints: the two IKs differ by ~1 ulp of the joints (measured 4e-16 rad, and
#: 1e-16 on f ~ 0.2).
IK_JOINT_TOL = 1e-13
ARM_ANGLE_F_TOL = 1e-14
#: Total momentum along the integrated motion relative to that of the joint motion with
#: the satellite held still: round-off, ~1e-15 (as MOMENTUM_REL_TOL of test_dynamics.py,
#: tightened from the issue's 1e-9 for the same reason).
MOMENTUM_REL_TOL = 1e-12


@pytest.fixture(scope="module", params=ROBOT_NAMES)
def robot(request: pytest.FixtureRequest) -> SpaceRobot:
    return space_robot(request.param)


@pytest.fixture(scope="module")
def pinmodel(robot: SpaceRobot) -> PinModel:
    return pinocchio_model(robot)


def _paper_case() -> tuple[SpaceRobot, np.ndarray, np.ndarray]:
    robot = presets.zhou2015_space()
    q_start = presets.zhou2015_q_start()
    sol = armangle.ik(robot.arm, presets.zhou2015_target(), np.radians(-96.452))
    assert sol.within_limits
    return robot, q_start, sol.q


def test_disturbance_function_has_named_io(robot: SpaceRobot) -> None:
    shared, bound = dist.make_disturbance_function(), dist.make_disturbance_function(robot)
    assert shared.name() == bound.name() == "attitude_disturbance"
    assert shared.name_in() == ["q_start", "q_end", "params"]
    assert shared.size_in(2) == (dyn.N_PARAMETERS, 1)
    assert bound.name_in() == ["q_start", "q_end"]
    for f in (shared, bound):
        assert f.name_out() == ["delta_q_norm", "delta_q", "quat"]
        assert [f.size_out(i) for i in range(3)] == [(1, 1), (3, 1), (4, 1)]
    mapped = dist.make_disturbance_map(robot, 5)
    assert mapped.name_in() == ["q_start", "q_end"] and mapped.size_out(0) == (1, 5)
    assert dist.make_disturbance_map(None, 5).name_in() == ["q_start", "q_end", "params"]
    objective = dist.make_arm_angle_objective()
    assert objective.name_in() == ["psi", "coef", "cos_sign", "theta4", "q_offset", "q_start", "params"]
    assert objective.name_out() == ["f", "df"]
    assert dist.make_arm_angle_objective(derivative=False).name_out() == ["f"]


def test_disturbance_functions_are_shared_by_all_robots() -> None:
    """One object per step count (and map size) for every robot; bound to either robot,
    the function returns exactly what the shared one returns with its parameters."""
    n = dist.DEFAULT_STEPS
    assert dist.make_disturbance_function() is dist.make_disturbance_function(None, n)
    assert dist.make_disturbance_function(None, 2 * n) is dist.make_disturbance_function(None, 2 * n)
    assert dist.make_disturbance_function(None, 2 * n) is not dist.make_disturbance_function()
    assert dist.make_disturbance_map(None, 5) is dist.make_disturbance_map(None, 5, n)
    assert dist.make_arm_angle_objective() is dist.make_arm_angle_objective(n, True)
    shared = dist.make_disturbance_function()
    values = []
    for name in ROBOT_NAMES:
        r = space_robot(name)
        q_start = r.arm.mid_range
        q_end = r.arm.mid_range + np.linspace(-0.4, 0.5, 7)
        bound = [np.array(x) for x in dist.make_disturbance_function(r)(q_start, q_end)]
        direct = [np.array(x) for x in shared(q_start, q_end, dyn.model_parameters(r))]
        for b, d in zip(bound, direct, strict=True):
            np.testing.assert_array_equal(b, d)
        values.append(float(bound[0][0, 0]))
    assert abs(values[0] - values[1]) > 1e-6  # the parameters are read (measured 1e-3 apart)


def test_new_robot_reuses_the_shared_objective(robot: SpaceRobot, monkeypatch: pytest.MonkeyPatch) -> None:
    """A robot with a new payload builds no graph: neither module cache changes, and the
    builders of the model (dynamics._build) and of the objective (which starts from
    make_satellite_rate_function) are never called, yet every form of the objective
    computes with the new robot's numbers."""
    q_start = robot.arm.mid_range
    q_end = robot.arm.mid_range + np.linspace(-0.4, 0.5, 7)
    batch = q_end + np.linspace(0.0, 0.2, 5)[:, None]
    dist.make_disturbance_function()
    dist.make_disturbance_map(None, 5)  # what attitude_disturbance maps a batch of 5 with
    # The arm-angle objective at 8 columns, interpreted (see the arm-angle test below).
    monkeypatch.setenv("ARMANGLE_COMPILE", "0")
    plane = arm_plane(robot.arm, armangle.fk(robot.arm, q_end))
    psi, gci = np.linspace(-3.0, 3.0, 8), np.arange(8)
    ArmAngleObjective(robot, plane, q_start)(psi, gci, dist.DEFAULT_STEPS, True)
    before_dist, before_dyn = dict(dist._FUNCTIONS), dict(dyn._FUNCTIONS)

    def no_build(*args: object) -> None:
        raise AssertionError("a graph was rebuilt for a new robot")

    monkeypatch.setattr(dyn, "_build", no_build)
    monkeypatch.setattr(dist, "make_satellite_rate_function", no_build)
    mass = robot.link_mass.copy()
    mass[6] += 20.0
    heavier = robot.replace(link_mass=mass)
    params = dyn.model_parameters(heavier)
    single = float(dist.make_disturbance_function(heavier)(q_start, q_end)[0])
    mapped = np.array(dist.make_disturbance_map(heavier, 5)(q_start, batch.T)[0]).ravel()
    numeric = dist.attitude_disturbance(heavier, q_start, batch)
    one = dist.attitude_disturbance(heavier, q_start, q_end)
    ev = ArmAngleObjective(heavier, plane, q_start)
    f, _ = ev(psi, gci, dist.DEFAULT_STEPS, True)
    assert same_entries(dist._FUNCTIONS, before_dist) and same_entries(dyn._FUNCTIONS, before_dyn)
    assert single == float(dist.make_disturbance_function()(q_start, q_end, params)[0]) == float(one)
    np.testing.assert_array_equal(mapped, numeric)
    expected = dist.attitude_disturbance(heavier, q_start, ev.joints(psi, gci)) ** 2
    np.testing.assert_allclose(f, expected, rtol=0, atol=ARM_ANGLE_F_TOL)
    # The payload changes the result: the parameters are read, not the old robot's.
    assert abs(single - float(dist.attitude_disturbance(robot, q_start, q_end))) > 1e-6


def test_batch_equals_loop(robot: SpaceRobot) -> None:
    rng = np.random.default_rng(7)
    q_start = robot.arm.mid_range
    q_end = rng.uniform(robot.arm.lower, robot.arm.upper, (2, 3, 7))
    batch = dist.attitude_disturbance(robot, q_start, q_end)
    assert batch.shape == (2, 3)
    loop = np.array(
        [[dist.attitude_disturbance(robot, q_start, q_end[i, j]) for j in range(3)] for i in range(2)]
    )
    assert dist.attitude_disturbance(robot, q_start, q_end[0, 0]).shape == ()
    np.testing.assert_allclose(batch, loop, rtol=0, atol=1e-15)


def test_disturbance_matches_independent_rk4_with_pinocchio_rates() -> None:
    """A plain RK4 in the path parameter with the satellite rate from Pinocchio's mass
    matrix: nothing shared with the CasADi objective but the robot's parameters."""
    robot, q_start, q_end = _paper_case()
    pm = pinocchio_model(robot)

    def rate(s: float) -> np.ndarray:
        q = q_start + s * (q_end - q_start)
        return pin_satellite_twist(pm, pin_configuration(q), q_end - q_start)[3:]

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
    ours = dist.make_disturbance_function(robot)(q_start, q_end)
    assert float(ours[0]) == pytest.approx(np.linalg.norm(quat[1:]), abs=OBJECTIVE_TOL)
    np.testing.assert_allclose(np.array(ours[1]).ravel(), quat[1:], atol=OBJECTIVE_TOL)
    np.testing.assert_allclose(np.array(ours[2]).ravel(), quat, atol=OBJECTIVE_TOL)
    assert float(dist.attitude_disturbance(robot, q_start, q_end)) == float(ours[0])


def test_disturbance_converges() -> None:
    """Halving the step at the default step count changes |delta_q| by < 1e-9: the
    paper's example and 100 moves from the mid-range start to random in-limit targets."""
    robot, q_start, q_end_paper = _paper_case()
    rng = np.random.default_rng(8)
    q_end = np.vstack([q_end_paper, rng.uniform(robot.arm.lower, robot.arm.upper, (100, 7))])
    coarse = dist.attitude_disturbance(robot, q_start, q_end)
    fine = dist.attitude_disturbance(robot, q_start, q_end, n_steps=2 * dist.DEFAULT_STEPS)
    change = np.abs(coarse - fine)
    assert change.max() < CONVERGENCE_TOL, change.max()
    # On the paper's example itself the docstring promises ~1e-11.
    assert change[0] < OBJECTIVE_TOL, change[0]


def test_disturbance_converges_for_limit_to_limit_moves_with_more_steps() -> None:
    """The documented advice for moves across whole joint ranges: twice the steps."""
    robot = presets.zhou2015_space()
    rng = np.random.default_rng(9)
    q_start = rng.uniform(robot.arm.lower, robot.arm.upper, (50, 7))
    q_end = rng.uniform(robot.arm.lower, robot.arm.upper, (50, 7))
    n = 2 * dist.DEFAULT_STEPS
    f, g = dist.make_disturbance_map(robot, 50, n), dist.make_disturbance_map(robot, 50, 2 * n)
    change = np.abs(np.array(f(q_start.T, q_end.T)[0]) - np.array(g(q_start.T, q_end.T)[0]))
    assert change.max() < CONVERGENCE_TOL, change.max()


def test_final_attitude_does_not_depend_on_timing() -> None:
    """Integrated in time, trapezoid (20/3/3 s) and linear-in-time (10 s) motions end
    at the same attitude, which is also the path-parameter result."""
    robot, q_start, q_end = _paper_case()
    trap = dist.attitude_history(robot, q_start, q_end)
    lin = dist.attitude_history(robot, q_start, q_end, profile=TrapezoidalProfile(10.0, 0.0, 0.0))
    other = dist.attitude_history(robot, q_start, q_end, profile=TrapezoidalProfile(7.0, 3.0, 1.0))
    np.testing.assert_allclose(trap.quaternions[-1], lin.quaternions[-1], atol=HISTORY_TOL)
    np.testing.assert_allclose(trap.quaternions[-1], other.quaternions[-1], atol=HISTORY_TOL)
    assert trap.delta_q_norm == pytest.approx(float(dist.attitude_disturbance(robot, q_start, q_end)),
                                              abs=OBJECTIVE_TOL)
    # The start attitude is the identity, so delta_q (eq. 4.4) is the end attitude's vector part.
    np.testing.assert_array_equal(trap.delta_q, trap.quaternions[-1][1:])
    assert trap.delta_q_norm == np.linalg.norm(trap.delta_q)
    # The histories differ in time: the rate-independence is not trivially built in.
    mid = np.searchsorted(trap.times, 5.0)
    mid_lin = np.searchsorted(lin.times, 5.0)
    assert np.abs(trap.quaternions[mid] - lin.quaternions[mid_lin]).max() > 1e-3


def test_history_integrator_converges() -> None:
    robot, q_start, q_end = _paper_case()
    a = dist.attitude_history(robot, q_start, q_end)
    b = dist.attitude_history(robot, q_start, q_end, n_steps=2 * dist.DEFAULT_HISTORY_STEPS)
    # Sixth order at 200 steps: converged to round-off (measured 6e-17), see HISTORY_TOL.
    assert abs(a.delta_q_norm - b.delta_q_norm) < HISTORY_TOL
    assert a.times.shape == (dist.DEFAULT_HISTORY_STEPS + 1,)
    assert a.times[0] == 0.0 and a.times[-1] == 20.0
    np.testing.assert_allclose(a.joints[0], q_start, atol=1e-15)
    np.testing.assert_allclose(a.joints[-1], q_end, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(a.quaternions, axis=1), 1.0, atol=1e-12)


def test_momentum_stays_zero_along_the_path(robot: SpaceRobot, pinmodel: PinModel) -> None:
    """At every step of the trapezoidal motion, with the integrated satellite attitude and
    our satellite twist, Pinocchio's total momentum vanishes."""
    rng = np.random.default_rng(10)
    q_start = robot.arm.mid_range
    q_end = rng.uniform(robot.arm.lower, robot.arm.upper)
    hist = dist.attitude_history(robot, q_start, q_end, n_steps=100)
    traj = joint_trajectory(q_start, q_end, hist.times)
    np.testing.assert_allclose(hist.joints, traj.q, atol=1e-15)
    twist = dyn.make_satellite_twist_function(robot)
    for k in range(1, hist.times.size - 1):
        satellite = np.eye(4)
        satellite[:3, :3] = pin.Quaternion(*hist.quaternions[k]).matrix()
        qp = pin_configuration(traj.q[k], satellite)
        tw = np.array(twist(traj.q[k], traj.dq[k])).ravel()
        h = centroidal_momentum(pinmodel, qp, np.concatenate([tw, traj.dq[k]]))
        h_fixed = centroidal_momentum(pinmodel, qp, np.concatenate([np.zeros(6), traj.dq[k]]))
        assert np.linalg.norm(h) <= MOMENTUM_REL_TOL * np.linalg.norm(h_fixed)


def test_objective_gradient_matches_finite_differences() -> None:
    robot, q_start, q_end = _paper_case()
    f = dist.make_disturbance_function(robot)
    q_end_sym = ca.MX.sym("q_end", 7)
    grad = ca.Function("g", [q_end_sym], [ca.jacobian(f(q_start, q_end_sym)[0], q_end_sym)])
    g = np.array(grad(q_end)).ravel()
    eps = 1e-6
    fd = np.array(
        [(float(f(q_start, q_end + eps * e)[0]) - float(f(q_start, q_end - eps * e)[0])) / (2 * eps)
         for e in np.eye(7)]
    )
    assert np.abs(g).max() > 1e-2  # a real slope, not two zeros agreeing
    np.testing.assert_allclose(g, fd, atol=GRADIENT_TOL)


def test_objective_is_zero_without_motion() -> None:
    robot = presets.zhou2015_space()
    q = robot.arm.mid_range
    assert float(dist.attitude_disturbance(robot, q, q)) == 0.0
    quat = np.array(dist.make_disturbance_function(robot)(q, q)[2]).ravel()
    np.testing.assert_array_equal(quat, [1.0, 0.0, 0.0, 0.0])
    hist = dist.attitude_history(robot, q, q)
    assert hist.delta_q_norm == 0.0
    np.testing.assert_array_equal(hist.quaternions, np.tile([1.0, 0.0, 0.0, 0.0], (hist.times.size, 1)))


def test_disturbance_curve_masks_infeasible_arm_angles() -> None:
    robot = presets.zhou2015_space()
    pose, q_start = presets.zhou2015_target(), presets.zhou2015_q_start()
    psi = np.linspace(-np.pi, np.pi, 181)
    curve = dist.disturbance_curve(robot, pose, q_start, psi)
    assert curve.within_limits.any() and not curve.within_limits.all()
    assert np.isnan(curve.delta_q_norm[~curve.within_limits]).all()
    assert np.isfinite(curve.delta_q_norm[curve.within_limits]).all()
    np.testing.assert_array_equal(curve.arm_angle, psi)
    k = int(np.flatnonzero(curve.within_limits)[3])
    sol = armangle.ik(robot.arm, pose, psi[k])
    np.testing.assert_allclose(curve.q[k], sol.q, rtol=0, atol=1e-15)  # batched vs one psi: 1 ulp
    direct = dist.attitude_disturbance(robot, q_start, sol.q)
    assert curve.delta_q_norm[k] == pytest.approx(float(direct), abs=1e-15)


def test_arm_angle_objective_matches_ik_and_disturbance(
    robot: SpaceRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """ArmAngleObjective (the closed-form IK written in CasADi in front of the
    integrator) at (psi, GC) columns of one pose: its joints are the numeric IK's, its f
    is |delta_q|^2 of attitude_disturbance at those joints, and df is d f / d psi. The
    twisted robot has mixed joint signs and non-zero offsets (not a plain arm), so it
    exercises q_offset, the 2 pi representatives and the joint signs read from ``params``.

    Interpreted (ARMANGLE_COMPILE=0): the twelve-step objective with its derivative is not
    compiled in, and the compiled variants equal the interpreted ones (the test below)."""
    monkeypatch.setenv("ARMANGLE_COMPILE", "0")
    # make_arm_angle_objective slices the joint signs out of params as p[4:11].
    layout = [name for name, _ in dyn.PARAMETER_LAYOUT]
    assert layout[:2] == ["dh_lengths", "joint_sign"] and dict(dyn.PARAMETER_LAYOUT)["dh_lengths"] == 4
    arm = robot.arm
    rng = np.random.default_rng(12)
    q_start = arm.mid_range
    pose = armangle.fk(arm, rng.uniform(arm.lower, arm.upper))
    ev = ArmAngleObjective(robot, arm_plane(arm, pose), q_start)
    psi = np.linspace(-np.pi, np.pi, 40, endpoint=False) + 0.01
    gci = np.tile(np.arange(8), 5)
    cols = np.arange(psi.size)
    f, df = ev(psi, gci, dist.DEFAULT_STEPS, True)
    assert f.shape == df.shape == psi.shape and ev.count == psi.size
    (f_only,) = ev(psi, gci, dist.DEFAULT_STEPS, False)
    np.testing.assert_array_equal(f_only, f)

    sol = armangle.ik_all(arm, pose, psi)
    assert sol.valid[cols, gci].all() and sol.within_limits[cols, gci].any()
    q = ev.joints(psi, gci)
    np.testing.assert_allclose(q, sol.q[cols, gci], rtol=0, atol=IK_JOINT_TOL)
    expected = dist.attitude_disturbance(robot, q_start, q) ** 2
    np.testing.assert_allclose(f, expected, rtol=0, atol=ARM_ANGLE_F_TOL)

    eps = 1e-6
    (f_plus,) = ev(psi + eps, gci, dist.DEFAULT_STEPS, False)
    (f_minus,) = ev(psi - eps, gci, dist.DEFAULT_STEPS, False)
    assert np.abs(df).max() > 1e-3
    np.testing.assert_allclose(df, (f_plus - f_minus) / (2 * eps), rtol=0, atol=GRADIENT_TOL)
    # A batch of another size (the interpreted map pads it) gives its own columns.
    (f_odd,) = ev(psi[:5], gci[:5], dist.DEFAULT_STEPS, False)
    np.testing.assert_array_equal(f_odd, f[:5])
    assert ev(psi[:0], gci[:0], dist.DEFAULT_STEPS, True)[0].shape == (0,)


def test_the_compiled_objective_is_the_interpreted_one(monkeypatch: pytest.MonkeyPatch) -> None:
    """armangle._native: the objectives compiled into the native core give the interpreted
    graph's values and derivatives bit for bit: the generated C performs the graph's
    operations in the graph's order, in IEEE double precision, and the core is compiled
    without contraction into fused multiply-adds (CMakeLists.txt), so every rounding is the
    virtual machine's. Columns at random arm angles of all 8 GCs of random poses, and the
    start joints per column as a batch of tasks passes them."""
    robot = presets.zhou2015_space()
    arm = robot.arm
    rng = np.random.default_rng(3)
    poses = armangle.fk(arm, rng.uniform(arm.lower, arm.upper, (12, 7)))
    starts = rng.uniform(arm.lower, arm.upper, (12, 7))
    psi = rng.uniform(-np.pi, np.pi, 200)
    gci = rng.integers(0, 8 * 12, 200)
    out = {}
    for on in ("1", "0"):
        monkeypatch.setenv("ARMANGLE_COMPILE", on)
        ev = ArmAngleObjective(robot, arm_plane(arm, poses), starts)
        out[on] = [ev(psi, gci, 2, False)[0], *ev(psi, gci, 6, True),
                   ev(psi, gci, dist.DEFAULT_STEPS, False)[0]]
    assert all(np.isfinite(v).sum() > 100 for v in out["0"])
    for compiled, interpreted in zip(out["1"], out["0"], strict=True):
        np.testing.assert_array_equal(compiled, interpreted)


def test_arm_angle_objective_uses_the_joints_of_wide_limits(monkeypatch: pytest.MonkeyPatch) -> None:
    """With limits reaching beyond +-pi (here the plain zhou2015 arm's widened by 1 rad),
    f is |delta_q|^2 at the joints that ev.joints and the IK
    return for those limits, 2 pi representatives included."""
    monkeypatch.setenv("ARMANGLE_COMPILE", "0")
    robot = presets.zhou2015_space()
    arm = robot.arm
    assert arm.is_plain
    wide = JointLimits(arm.lower - 1.0, arm.upper + 1.0)
    q_start = presets.zhou2015_q_start()
    ev = ArmAngleObjective(robot, arm_plane(arm, presets.zhou2015_target()), q_start, wide)
    psi = np.linspace(-np.pi, np.pi, 16, endpoint=False)
    gci = np.tile(np.arange(8), 2)
    q = ev.joints(psi, gci)
    assert (np.abs(q - ev.theta(psi, gci)) > 1.0).any()  # some joints are shifted by 2 pi
    (f,) = ev(psi, gci, dist.DEFAULT_STEPS, False)
    expected = dist.attitude_disturbance(robot, q_start, q) ** 2
    np.testing.assert_allclose(f, expected, rtol=0, atol=ARM_ANGLE_F_TOL)


def test_rejects_bad_input() -> None:
    robot = presets.zhou2015_space()
    q = robot.arm.mid_range
    with pytest.raises(ValueError, match="q_start"):
        dist.attitude_disturbance(robot, np.zeros(6), q)
    with pytest.raises(ValueError, match="q_start"):
        dist.attitude_disturbance(robot, np.tile(q, (2, 1)), q)
    with pytest.raises(ValueError, match="n_steps"):
        dist.make_disturbance_function(robot, 0)
    with pytest.raises(ValueError, match="n_steps"):
        dist.attitude_disturbance(robot, q, q, n_steps=0)
    with pytest.raises(ValueError, match="q_end"):
        dist.attitude_history(robot, q, np.tile(q, (2, 1)))
    with pytest.raises(ValueError, match="q_end"):
        dist.attitude_disturbance(robot, q, np.full(7, np.nan))
    with pytest.raises(TypeError, match="SpaceRobot"):
        dist.make_disturbance_function(robot.arm)  # type: ignore[arg-type]
