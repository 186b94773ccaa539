"""The inertial model: validation, the paper's preset, the chain-length reading of Table 3."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from armangle import models
from armangle.exceptions import ArmAngleError, InvalidArmError
from armangle.space_robot import (
    INERTIA_TOL,
    InvalidInertiaError,
    InvalidMassError,
    SpaceRobot,
    check_inertia,
    coms_from_chain_lengths,
    zhou2015_space,
)

from .helpers_dynamics import random_inertia, random_rotation, twisted_space_robot

#: Geometric identities on metre-scale lengths, computed in float64.
LENGTH_TOL = 1e-12


def _kwargs(robot: SpaceRobot) -> dict:
    return {f.name: getattr(robot, f.name) for f in dataclasses.fields(robot)}


def test_preset_masses_and_base() -> None:
    robot = zhou2015_space()
    assert robot.link_mass.sum() == pytest.approx(109.635, abs=1e-9)
    assert robot.total_mass == pytest.approx(1146.347, abs=1e-9)
    assert robot.base_mass == pytest.approx(1036.712, abs=1e-9)
    np.testing.assert_array_equal(robot.base_inertia, robot.base_inertia.T)
    assert robot.base_inertia[1, 2] == pytest.approx(-4.55)
    np.testing.assert_array_equal(robot.mount[:3, 3], models.ZHOU2015_MOUNT)
    np.testing.assert_array_equal(robot.mount[:3, :3], np.eye(3))
    for i in range(7):
        np.testing.assert_array_equal(robot.link_inertia[i], np.diag(np.diag(robot.link_inertia[i])))


def test_preset_centres_of_mass_lie_at_piece_midpoints() -> None:
    """Each CoM, mapped to frame 0 by FK of the DH frames, sits on its segment at the
    midpoint of its piece: distances to the segment's ends are as the lengths say."""
    import casadi  # noqa: F401  (the kinematics function is CasADi)

    from armangle.dynamics import make_kinematics_function

    robot = zhou2015_space()
    lengths = np.array([0.130, 1.500, 0.120, 1.240, 0.220, 0.070, 0.010])
    rng = np.random.default_rng(3)
    kin = make_kinematics_function(robot)
    for q in rng.uniform(robot.arm.lower, robot.arm.upper, (5, 7)):
        out = kin(q, np.zeros(7), np.zeros(6))
        org, com = np.array(out[0]), np.array(out[1])
        ends = [
            (org[:, 0], org[:, 1]),
            (org[:, 2], org[:, 3]),
            (org[:, 4], org[:, 5]),
            (org[:, 6], org[:, 7]),
        ]
        seg_of_link = [0, 1, 1, 2, 2, 3, 3]
        start_of_link = [0.0, 0.0, lengths[1], 0.0, lengths[3], 0.0, lengths[5]]
        for i in range(7):
            a, b = ends[seg_of_link[i]]
            along = start_of_link[i] + 0.5 * lengths[i]
            assert np.linalg.norm(com[:, i] - a) == pytest.approx(along, abs=LENGTH_TOL)
            assert np.linalg.norm(com[:, i] - b) == pytest.approx(
                np.linalg.norm(b - a) - along, abs=LENGTH_TOL
            )


def test_chain_lengths_must_add_up() -> None:
    arm = models.zhou2015()
    with pytest.raises(InvalidArmError, match="l2 \\+ l3"):
        coms_from_chain_lengths(arm, [0.13, 1.5, 0.2, 1.24, 0.22, 0.07, 0.01])
    with pytest.raises(InvalidArmError, match="non-negative"):
        coms_from_chain_lengths(arm, [0.13, -1.5, 3.12, 1.24, 0.22, 0.07, 0.01])


@pytest.mark.parametrize("mass", [0.0, -1.0, np.nan, np.inf])
def test_rejects_bad_link_mass(mass: float) -> None:
    kw = _kwargs(zhou2015_space())
    kw["link_mass"] = kw["link_mass"].copy()
    kw["link_mass"][3] = mass
    with pytest.raises(InvalidMassError, match="link 4") as err:
        SpaceRobot(**kw)
    assert isinstance(err.value, InvalidArmError) and isinstance(err.value, ValueError)


def test_rejects_bad_base_mass() -> None:
    kw = _kwargs(zhou2015_space())
    kw["base_mass"] = 0.0
    with pytest.raises(InvalidMassError, match="base"):
        SpaceRobot(**kw)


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
    kw = _kwargs(zhou2015_space())
    if inertia.shape == (3, 3):
        kw["link_inertia"] = kw["link_inertia"].copy()
        kw["link_inertia"][2] = inertia
        with pytest.raises(InvalidInertiaError, match="link 3"):
            SpaceRobot(**kw)
        kw = _kwargs(zhou2015_space())
    kw["base_inertia"] = inertia
    with pytest.raises(InvalidInertiaError, match="base") as err:
        SpaceRobot(**kw)
    assert isinstance(err.value, ArmAngleError)


def test_triangle_inequality_violation_just_past_tolerance_is_caught() -> None:
    """Rods and plates sit on the boundary and pass; a hair beyond does not."""
    rng = np.random.default_rng(5)
    rot = random_rotation(rng)
    plate = rot @ np.diag([1.0, 2.0, 3.0]) @ rot.T
    check_inertia(plate)
    check_inertia(np.diag([1.0, 1.0, 2.0]))
    with pytest.raises(InvalidInertiaError, match="triangle"):
        check_inertia(np.diag([1.0, 2.0, 3.0 + 1e3 * INERTIA_TOL * 6.0]))


def test_accepts_random_physical_inertias() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        check_inertia(random_inertia(rng, 1.0))


def test_rejects_bad_shapes_and_mount() -> None:
    kw = _kwargs(zhou2015_space())
    with pytest.raises(InvalidArmError, match="link_com"):
        SpaceRobot(**{**kw, "link_com": np.zeros((6, 3))})
    with pytest.raises(InvalidArmError, match="link_mass"):
        SpaceRobot(**{**kw, "link_mass": np.ones(6)})
    bad = np.eye(4)
    bad[0, 0] = 1.1
    with pytest.raises(InvalidArmError, match="mount"):
        SpaceRobot(**{**kw, "mount": bad})
    with pytest.raises(InvalidArmError, match="SRSArm"):
        SpaceRobot(**{**kw, "arm": "zhou2015"})


def test_frozen_and_identity_hashed() -> None:
    robot = zhou2015_space()
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.base_mass = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        robot.link_mass[0] = 1.0
    other = zhou2015_space()
    assert robot != other and hash(robot) != hash(other)
    assert len({robot, other, robot}) == 2


def test_pose_in_arm_frame_removes_mount() -> None:
    robot = zhou2015_space()
    sat = models.zhou2015_target("satellite")
    np.testing.assert_allclose(robot.pose_in_arm_frame(sat), models.zhou2015_target("arm"), atol=LENGTH_TOL)


def test_twisted_robot_builds() -> None:
    robot = twisted_space_robot(np.random.default_rng(0))
    assert "twisted" in repr(robot)
    assert robot.total_mass > robot.base_mass
