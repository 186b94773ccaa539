"""The CasADi momentum model (armangle.space.dynamics), checked against an independent
Pinocchio model: kinematics, momentum, H_s and H_sm, the generalized Jacobian and the
zero-momentum satellite twist; and the sharing of one compiled function by every robot
through the ``params`` input. The attitude-disturbance objective built on this model is
tested in test_disturbance.py."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import armangle
from armangle.robots import SpaceRobot
from armangle.space import dynamics as dyn

from .helpers_dynamics import (
    ROBOT_NAMES,
    PinModel,
    centroidal_momentum,
    mass_matrix,
    pin_configuration,
    pin_satellite_twist,
    pinocchio_model,
    random_pose,
    same_entries,
    space_robot,
)

#: Entries of H_s, H_sm (up to ~1e3 kg, kg m, kg m^2): sums of ~100 float64 products,
#: so ~1e-14 relative to the largest entry (measured: < 1e-15); 1e-12 of it leaves margin.
MATRIX_REL_TOL = 1e-12
#: FK agreement on pose entries [m or 1]: two float64 chains of 7 products (measured ~1e-15).
FK_TOL = 1e-12
#: Total momentum under our satellite twist relative to the momentum of the same joint
#: motion with the satellite held still. The issue asks for 1e-9; round-off gives
#: ~1e-15 (measured < 1e-15 on both robots), so 1e-12 checks far more than the issue
#: while leaving three orders of margin.
MOMENTUM_REL_TOL = 1e-12
#: The zero-momentum twist from two code paths (a 6x6 solve of Pinocchio's or our H_s,
#: against the composite-body recursion with its 3x3 Schur solve), relative to the
#: twist's largest entry: a well-conditioned solve of ~1e-15 inputs (measured ~2e-15).
TWIST_REL_TOL = 1e-12
#: The recursion against -H_s^{-1} H_sm from the same CasADi model: no Pinocchio in
#: between, only the two solves' round-off (measured ~2e-15).
RECURSION_REL_TOL = 1e-13

SHARED_FACTORIES = (
    dyn.make_kinematics_function,
    dyn.make_momentum_function,
    dyn.make_inertia_function,
    dyn.make_generalized_jacobian_function,
    dyn.make_satellite_twist_function,
    dyn.make_satellite_rate_function,
)


@pytest.fixture(scope="module", params=ROBOT_NAMES)
def robot(request: pytest.FixtureRequest) -> SpaceRobot:
    return space_robot(request.param)


@pytest.fixture(scope="module")
def pinmodel(robot: SpaceRobot) -> PinModel:
    return pinocchio_model(robot)


def _sample_inputs(fun: ca.Function, rng: np.random.Generator) -> list[np.ndarray]:
    """Random values for every input of ``fun`` but ``params``."""
    return [rng.normal(size=fun.size_in(i)) for i in range(fun.n_in()) if fun.name_in(i) != "params"]


def _outputs(fun: ca.Function, args: list[np.ndarray]) -> list[np.ndarray]:
    """Every output of ``fun`` at ``args`` as arrays (a single output comes back bare)."""
    out = fun(*args)
    out = out if isinstance(out, (tuple, list)) else [out]
    return [np.array(x) for x in out]


def test_functions_have_named_io(robot: SpaceRobot) -> None:
    """Bound functions have the shared function's name and I/O without ``params``."""
    bound, shared = dyn.symbolic_model(robot), dyn.symbolic_model()
    assert bound.inertia.name_in() == ["q"] and bound.inertia.name_out() == ["H_s", "H_sm"]
    assert bound.satellite_twist.name_in() == ["q", "dq"]
    assert bound.satellite_twist.name_out() == ["satellite_twist"]
    assert bound.satellite_rate.name_in() == ["q", "dq"] and bound.satellite_rate.name_out() == ["w_s"]
    assert bound.generalized_jacobian.name_in() == ["q"]
    assert bound.generalized_jacobian.name_out() == ["J_star", "J_m", "J_s"]
    assert bound.momentum.name_in() == ["q", "dq", "satellite_twist"]
    assert bound.momentum.name_out() == ["momentum"]
    assert bound.kinematics.name_in() == ["q", "dq", "satellite_twist"]
    assert bound.kinematics.name_out() == [
        "frame_origins",
        "com",
        "omega",
        "com_velocity",
        "ee_pose",
        "ee_twist",
    ]
    for b, s in zip(bound, shared, strict=True):
        assert b.name() == s.name()
        assert s.name_in() == [*b.name_in(), "params"]
        assert s.size_in(s.n_in() - 1) == (dyn.N_PARAMETERS, 1)
        assert b.name_out() == s.name_out()
        assert [b.size_out(i) for i in range(b.n_out())] == [s.size_out(i) for i in range(s.n_out())]
    assert bound.inertia.size_out(0) == (6, 6) and bound.inertia.size_out(1) == (6, 7)
    assert bound.generalized_jacobian.size_out(0) == (6, 7)
    assert bound.generalized_jacobian.size_out(2) == (6, 6)
    assert bound.satellite_twist.size_out(0) == (6, 1) and bound.satellite_rate.size_out(0) == (3, 1)


def test_model_parameters_follow_the_layout(robot: SpaceRobot) -> None:
    """Each slice of the parameter vector holds the field PARAMETER_LAYOUT names
    (rotations column-major, inertias as xx, yy, zz, xy, xz, yz)."""
    p = dyn.model_parameters(robot)
    assert p.shape == (dyn.N_PARAMETERS,) == (sum(n for _, n in dyn.PARAMETER_LAYOUT),)
    parts, at = {}, 0
    for name, n in dyn.PARAMETER_LAYOUT:
        parts[name] = p[at:at + n]
        at += n
    arm = robot.arm
    dh0 = robot.mount @ arm.dh0_transform
    np.testing.assert_array_equal(robot.dh0_in_satellite, dh0)

    def sym6(m: np.ndarray) -> list[float]:
        return [m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]]

    expected = {
        "dh_lengths": [arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt],
        "joint_sign": arm.joint_sign,
        "joint_offset": arm.joint_offset,
        "dh0_rotation": dh0[:3, :3].T.ravel(),
        "dh0_position": dh0[:3, 3],
        "tool_rotation": arm.tool_transform[:3, :3].T.ravel(),
        "tool_position": arm.tool_transform[:3, 3],
        "link_mass": robot.link_mass,
        "link_com": robot.link_com.ravel(),
        "link_inertia": np.concatenate([sym6(i) for i in robot.link_inertia]),
        "satellite_mass": [robot.satellite_mass],
        "satellite_inertia": sym6(robot.satellite_inertia),
    }
    assert list(parts) == list(expected)
    for name, value in expected.items():
        np.testing.assert_array_equal(parts[name], value, err_msg=name)


def test_shared_functions_are_one_object_for_all_robots() -> None:
    """make_X_function() returns the same object every time, and symbolic_model()
    collects exactly those objects."""
    for factory in SHARED_FACTORIES:
        assert factory() is factory() is factory(None)
    model = dyn.symbolic_model()
    assert len(model) == len(SHARED_FACTORIES)
    for fun, factory in zip(model, SHARED_FACTORIES, strict=True):
        assert fun is factory()


def test_bound_functions_are_the_shared_function_with_the_robots_params() -> None:
    """Bound to either robot, every function returns exactly (bitwise: the wrapper calls
    the shared function with the DM of model_parameters) what the shared function returns
    with that robot's parameters; and the two robots' results differ, so the parameters
    are really read."""
    robots = [space_robot(name) for name in ROBOT_NAMES]
    rng = np.random.default_rng(12)
    for factory in SHARED_FACTORIES:
        shared = factory()
        args = _sample_inputs(shared, rng)
        results = []
        for r in robots:
            bound = _outputs(factory(r), args)
            direct = _outputs(shared, [*args, dyn.model_parameters(r)])
            assert len(bound) == len(direct) == shared.n_out()
            for b, d in zip(bound, direct, strict=True):
                np.testing.assert_array_equal(b, d, err_msg=shared.name())
            results.append(bound)
        assert any(np.abs(a - b).max() > 1e-3 for a, b in zip(*results, strict=True)), shared.name()


def test_new_robot_reuses_the_shared_functions(robot: SpaceRobot, monkeypatch: pytest.MonkeyPatch) -> None:
    """A robot with a new payload (a new identity and new link masses) builds no graph:
    the module cache is unchanged and the graph builder is never called, yet its
    functions compute with its own numbers."""
    shared = dyn.symbolic_model()  # build (or fetch) every shared function first
    cache_before = dict(dyn._FUNCTIONS)

    def no_build(name: str) -> None:
        raise AssertionError(f"graph {name!r} rebuilt for a new robot")

    monkeypatch.setattr(dyn, "_build", no_build)
    mass = robot.link_mass.copy()
    mass[6] += 20.0
    heavier = robot.replace(link_mass=mass)
    model = dyn.symbolic_model(heavier)
    assert same_entries(dyn._FUNCTIONS, cache_before)
    assert all(a is b for a, b in zip(dyn.symbolic_model(), shared, strict=True))

    q = robot.arm.mid_range + 0.3
    hs_new = np.array(model.inertia(q)[0])
    np.testing.assert_array_equal(hs_new, np.array(shared.inertia(q, dyn.model_parameters(heavier))[0]))
    # The total mass (H_s[0, 0]) grew by exactly the payload.
    hs_old = np.array(dyn.make_inertia_function(robot)(q)[0])
    assert hs_new[0, 0] - hs_old[0, 0] == pytest.approx(20.0, rel=1e-14)


def test_fk_matches_pinocchio_and_armangle(robot: SpaceRobot, pinmodel: PinModel) -> None:
    rng = np.random.default_rng(1)
    kin = dyn.make_kinematics_function(robot)
    for _ in range(10):
        q = rng.uniform(robot.arm.lower, robot.arm.upper)
        satellite = random_pose(rng)
        pin.framesForwardKinematics(pinmodel.model, pinmodel.data, pin_configuration(q, satellite))
        expected = satellite @ robot.mount @ armangle.fk(robot.arm, q)
        np.testing.assert_allclose(pinmodel.data.oMf[pinmodel.ee_frame].homogeneous, expected, atol=FK_TOL)
        ours = np.array(kin(q, np.zeros(7), np.zeros(6))[4])
        np.testing.assert_allclose(ours, robot.mount @ armangle.fk(robot.arm, q), atol=FK_TOL)
        com = np.array(kin(q, np.zeros(7), np.zeros(6))[1])
        for i, jid in enumerate(pinmodel.link_joints):
            lever = pinmodel.model.inertias[jid].lever
            pin_com = np.linalg.inv(satellite) @ np.append(pinmodel.data.oMi[jid].act(lever), 1.0)
            np.testing.assert_allclose(com[:, i], pin_com[:3], atol=FK_TOL)


def test_inertia_matrices_match_pinocchio_crba(robot: SpaceRobot, pinmodel: PinModel) -> None:
    """H_s and H_sm are the satellite rows of Pinocchio's joint-space inertia matrix in
    the LOCAL free-flyer convention, for any satellite pose."""
    rng = np.random.default_rng(2)
    inertia = dyn.make_inertia_function(robot)
    for _ in range(10):
        q = rng.uniform(robot.arm.lower, robot.arm.upper)
        m = mass_matrix(pinmodel, pin_configuration(q, random_pose(rng)))
        hs, hsm = (np.array(x) for x in inertia(q))
        scale = np.abs(m[:6]).max()
        np.testing.assert_allclose(hs, m[:6, :6], atol=MATRIX_REL_TOL * scale)
        np.testing.assert_allclose(hsm, m[:6, 6:], atol=MATRIX_REL_TOL * scale)


def test_momentum_function_matches_pinocchio(robot: SpaceRobot, pinmodel: PinModel) -> None:
    """[P; L about the satellite's CoM] for arbitrary (not zero-momentum) satellite twists."""
    rng = np.random.default_rng(3)
    mom = dyn.make_momentum_function(robot)
    for _ in range(10):
        q, dq, tw = rng.uniform(robot.arm.lower, robot.arm.upper), rng.normal(size=7), rng.normal(size=6)
        qp, vp = pin_configuration(q), np.concatenate([tw, dq])
        hg = centroidal_momentum(pinmodel, qp, vp)
        com = pin.centerOfMass(pinmodel.model, pinmodel.data, qp)
        expected = np.concatenate([hg[:3], hg[3:] + np.cross(com, hg[:3])])
        ours = np.array(mom(q, dq, tw)).ravel()
        # Same round-off budget as H_s [v; w] + H_sm dq (measured < 1e-15 relative); the
        # old extra factor 10 was not needed.
        np.testing.assert_allclose(ours, expected, atol=MATRIX_REL_TOL * np.abs(expected).max())


def test_satellite_twist_gives_zero_momentum_in_pinocchio(robot: SpaceRobot, pinmodel: PinModel) -> None:
    rng = np.random.default_rng(4)
    twist = dyn.make_satellite_twist_function(robot)
    for _ in range(20):
        q, dq = rng.uniform(robot.arm.lower, robot.arm.upper), rng.normal(size=7)
        qp = pin_configuration(q, random_pose(rng))
        tw = np.array(twist(q, dq)).ravel()
        h = centroidal_momentum(pinmodel, qp, np.concatenate([tw, dq]))
        h_fixed = centroidal_momentum(pinmodel, qp, np.concatenate([np.zeros(6), dq]))
        assert np.linalg.norm(h) <= MOMENTUM_REL_TOL * np.linalg.norm(h_fixed)
        np.testing.assert_allclose(
            tw, pin_satellite_twist(pinmodel, qp, dq), atol=TWIST_REL_TOL * np.abs(tw).max()
        )


def test_fast_satellite_twist_equals_minus_hs_inverse_hsm(robot: SpaceRobot) -> None:
    """The composite-body recursion against the direct sum over links (two code paths),
    for the twist and for the rate-only function."""
    rng = np.random.default_rng(5)
    model = dyn.symbolic_model(robot)
    for _ in range(10):
        q, dq = rng.uniform(-np.pi, np.pi, 7), rng.normal(size=7)
        hs, hsm = (np.array(x) for x in model.inertia(q))
        expected = -np.linalg.solve(hs, hsm @ dq)
        atol = RECURSION_REL_TOL * np.abs(expected).max()
        np.testing.assert_allclose(np.array(model.satellite_twist(q, dq)).ravel(), expected, atol=atol)
        np.testing.assert_allclose(np.array(model.satellite_rate(q, dq)).ravel(), expected[3:], atol=atol)


def test_generalized_jacobian_matches_pinocchio_frame_velocity(robot: SpaceRobot, pinmodel: PinModel) -> None:
    """J* dq is the tool twist (satellite axes) when the satellite moves with the
    zero-momentum twist; J_m and J_s are the tool twist's parts from the joints and from
    the satellite."""
    rng = np.random.default_rng(6)
    gj = dyn.make_generalized_jacobian_function(robot)
    twist = dyn.make_satellite_twist_function(robot)
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for _ in range(10):
        q, dq = rng.uniform(robot.arm.lower, robot.arm.upper), rng.normal(size=7)
        qp = pin_configuration(q)
        tw = np.array(twist(q, dq)).ravel()
        pin.forwardKinematics(pinmodel.model, pinmodel.data, qp, np.concatenate([tw, dq]))
        pin.updateFramePlacements(pinmodel.model, pinmodel.data)
        v = pin.getFrameVelocity(pinmodel.model, pinmodel.data, pinmodel.ee_frame, world)
        expected = np.concatenate([v.linear, v.angular])
        j_star, j_m, j_s = (np.array(x) for x in gj(q))
        atol = MATRIX_REL_TOL * np.abs(expected).max()
        np.testing.assert_allclose(j_star @ dq, expected, atol=atol)
        np.testing.assert_allclose(j_m @ dq + j_s @ tw, expected, atol=atol)


def test_rejects_bad_input(robot: SpaceRobot) -> None:
    with pytest.raises(TypeError, match="SpaceRobot"):
        dyn.make_inertia_function(robot.arm)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="SpaceRobot"):
        dyn.bind(dyn.make_satellite_twist_function(), robot.arm)  # type: ignore[arg-type]
