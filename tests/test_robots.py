"""The robots as data (armangle.robots): SRSArm, SpaceRobot, JointLimits."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

import armangle
from armangle import JointLimits, SpaceRobot, SRSArm, presets
from armangle.exceptions import ArmAngleError, InvalidArmError, InvalidInertiaError, InvalidMassError

from .helpers_dynamics import twisted_space_robot


def _args(**kw):
    base = dict(name="t", d_bs=0.1, d_se=0.5, d_ew=0.4, d_wt=0.1, lower=-np.ones(7), upper=np.ones(7))
    base.update(kw)
    return base


def _kwargs(robot: SpaceRobot) -> dict:
    return {f.name: getattr(robot, f.name) for f in dataclasses.fields(robot)}


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(d_se=0.0), "positive"),
        (dict(d_bs=-0.1), "non-negative"),
        (dict(lower=np.ones(7)), "lower < upper"),
        (dict(upper=np.ones(6)), "shape"),
        (dict(joint_sign=np.full(7, 2.0)), r"\+1 or -1"),
        (dict(dh0_transform=np.diag([2.0, 1, 1, 1])), "rigid"),
        (dict(d_wt=np.nan), "finite"),
    ],
)
def test_invalid_arms_are_rejected(kw, match):
    with pytest.raises(armangle.exceptions.InvalidArmError, match=match):
        SRSArm(**_args(**kw))


def test_arm_is_immutable_and_derived_values():
    arm = presets.iiwa14()
    with pytest.raises(AttributeError):
        arm.d_se = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        arm.lower[0] = 0.0
    np.testing.assert_array_equal(arm.limits, np.stack([arm.lower, arm.upper], -1))
    np.testing.assert_array_equal(arm.dh_d, [0.36, 0, 0.42, 0, 0.4, 0, 0.126])
    assert arm.reach == pytest.approx((0.02, 0.82), abs=1e-15)
    assert arm.is_plain
    assert not arm.replace(joint_sign=np.r_[-1.0, np.ones(6)]).is_plain
    assert not arm.replace(upper=np.full(7, 4.0)).is_plain


def test_joint_limits_inward_and_around():
    arm = presets.iiwa14()
    m = arm.joint_limits.inward(np.radians(5))
    np.testing.assert_array_equal(m.upper, arm.upper - np.radians(5))
    np.testing.assert_array_equal(m.lower, arm.lower + np.radians(5))
    with pytest.raises(InvalidArmError, match="margin"):
        arm.joint_limits.inward(3.0)
    for bad in (-0.1, np.nan):
        with pytest.raises(InvalidArmError, match="non-negative"):
            arm.joint_limits.inward(bad)
    q = np.r_[arm.upper[0] - 0.05, np.zeros(6)]
    around = arm.joint_limits.around(q, 0.1)
    assert around is not None
    np.testing.assert_allclose(around.upper, np.r_[arm.upper[0], np.full(6, 0.1)], atol=0)
    np.testing.assert_allclose(around.lower, q - 0.1, atol=0)
    assert arm.joint_limits.around(np.r_[arm.upper[0] + 0.2, np.zeros(6)], 0.1) is None
    assert isinstance(m, JointLimits)


def test_joints_from_dh_picks_the_in_limit_representative():
    arm = SRSArm(**_args(lower=np.full(7, 2.5), upper=np.full(7, 4.0)))
    np.testing.assert_allclose(arm.joints_from_dh(np.full(7, -3.0)), -3.0 + 2 * np.pi, atol=1e-15)
    # With other limits, their own representative: [-4, -2.5] holds -3 itself.
    lim = JointLimits(np.full(7, -4.0), np.full(7, -2.5))
    np.testing.assert_array_equal(arm.joints_from_dh(np.full(7, -3.0), lim), np.full(7, -3.0))
    # Outside the limits even after the shift: the representative nearest the range.
    np.testing.assert_allclose(arm.joints_from_dh(np.full(7, -1.0)), -1.0 + 2 * np.pi, atol=1e-15)


def test_arm_repr_states_its_numbers():
    arm = presets.zhou2015()
    text = repr(arm)
    nums = {k: float(v) for k, v in re.findall(r"(d_\w\w)=([-\d.e]+)", text)}
    assert nums == {"d_bs": arm.d_bs, "d_se": arm.d_se, "d_ew": arm.d_ew, "d_wt": arm.d_wt}
    limits = np.array(eval(text.split("limits_deg=")[1].rstrip(")")))  # a nested list literal
    np.testing.assert_allclose(limits, np.degrees(arm.limits), atol=5e-4)


@pytest.mark.parametrize("mass", [0.0, -1.0, np.nan, np.inf])
def test_rejects_bad_link_mass(mass: float) -> None:
    kw = _kwargs(presets.zhou2015_space())
    kw["link_mass"] = kw["link_mass"].copy()
    kw["link_mass"][3] = mass
    with pytest.raises(InvalidMassError, match="link 4") as err:
        SpaceRobot(**kw)
    assert isinstance(err.value, InvalidArmError) and isinstance(err.value, ValueError)


def test_rejects_bad_satellite_mass_and_inertia() -> None:
    kw = _kwargs(presets.zhou2015_space())
    with pytest.raises(InvalidMassError, match="satellite"):
        SpaceRobot(**{**kw, "satellite_mass": 0.0})
    with pytest.raises(InvalidInertiaError, match="satellite") as err:
        SpaceRobot(**{**kw, "satellite_inertia": np.diag([1.0, 1.0, 3.0])})
    assert isinstance(err.value, ArmAngleError)
    link = kw["link_inertia"].copy()
    link[2] = np.diag([1.0, 1.0, -0.5])
    with pytest.raises(InvalidInertiaError, match="link 3"):
        SpaceRobot(**{**kw, "link_inertia": link})


def test_rejects_bad_shapes_and_mount() -> None:
    kw = _kwargs(presets.zhou2015_space())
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
    robot = presets.zhou2015_space()
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.satellite_mass = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        robot.link_mass[0] = 1.0
    other = presets.zhou2015_space()
    assert robot != other and hash(robot) != hash(other)
    assert len({robot, other, robot}) == 2


def test_space_robot_derived_values_and_repr() -> None:
    """total_mass, dh0_in_satellite, and a repr whose numbers are the robot's."""
    robot = twisted_space_robot(np.random.default_rng(0))
    assert robot.total_mass == pytest.approx(robot.satellite_mass + robot.link_mass.sum(), rel=1e-15)
    np.testing.assert_allclose(robot.dh0_in_satellite, robot.mount @ robot.arm.dh0_transform, atol=1e-15)
    text = repr(robot)
    sat = float(re.search(r"satellite_mass=([-\d.e]+)", text).group(1))
    arm_mass = float(re.search(r"arm_mass=([-\d.e]+)", text).group(1))
    mount = np.array(eval(re.search(r"mount_xyz=(\[[^\]]*\])", text).group(1)))
    assert sat == robot.satellite_mass
    assert arm_mass == pytest.approx(robot.link_mass.sum(), rel=1e-6)  # printed with 6 digits
    np.testing.assert_array_equal(mount, robot.mount[:3, 3])
    assert robot.replace(satellite_mass=2.0).satellite_mass == 2.0
