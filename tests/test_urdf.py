"""URDF import: FK and IK against an independently written iiwa URDF, the SRS check,
chain errors and the link inertials.

The URDF is pybullet's ``pybullet_data/kuka_iiwa/model.urdf`` (pybullet is a test
dependency). The 1e-9 FK reference is Pinocchio's own URDF parser and FK on that
file: pybullet's FK agrees with both only to ~1e-7 (its link states pass through
single-precision quaternions), so it is checked at that level.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet_data
import pytest

import armangle
from armangle import SRSArm
from armangle.arm import urdf
from armangle.arm.kinematics import arm_angles_from_joints
from armangle.exceptions import NotSRSError, URDFError

from .helpers import assert_poses_close

IIWA_URDF = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
TIP = "lbr_iiwa_link_7"
#: armangle's FK against Pinocchio's on the same URDF [m or 1]. The URDF writes pi/2
#: as 1.57079632679 (5e-12 off); the DH core's exact right angles give ~1e-11 misses.
URDF_FK_TOL = 1e-9
#: armangle's FK against pybullet's [m or 1]; pybullet's link states are float32-accurate.
PYBULLET_FK_TOL = 1e-6
#: Inertials after re-expression, against Pinocchio's lumped bodies [kg m or kg m^2].
INERTIAL_TOL = 1e-10


@pytest.fixture(scope="module")
def iiwa() -> SRSArm:
    return armangle.arm_from_urdf(IIWA_URDF, root_link="lbr_iiwa_link_0", tip_link=TIP)


@pytest.fixture(scope="module")
def pin_iiwa() -> tuple[pin.Model, pin.Data, int]:
    model = pin.buildModelFromUrdf(str(IIWA_URDF))
    return model, model.createData(), model.getFrameId(TIP)


def pin_fk(pin_iiwa: tuple[pin.Model, pin.Data, int], q: np.ndarray) -> np.ndarray:
    model, data, frame = pin_iiwa
    out = []
    for qi in np.reshape(q, (-1, 7)):
        pin.framesForwardKinematics(model, data, qi)
        out.append(data.oMf[frame].homogeneous.copy())
    return np.reshape(out, (*np.shape(q)[:-1], 4, 4))


def edited_urdf(tmp_path: Path, joint: str, attribute: str, old: str, new: str, tag: str = "origin") -> Path:
    """A copy of the iiwa URDF with one attribute of one joint's element changed."""
    text = IIWA_URDF.read_text()
    start = text.index(f'<joint name="{joint}"')
    end = text.index("</joint>", start)
    block = text[start:end]
    element = re.search(rf"<{tag}\b[^>]*>", block)
    assert element is not None
    changed = element.group(0).replace(f'{attribute}="{old}"', f'{attribute}="{new}"')
    assert changed != element.group(0), (joint, attribute, old)
    out = tmp_path / "edited.urdf"
    out.write_text(text[:start] + block.replace(element.group(0), changed) + text[end:])
    return out


def test_iiwa_dimensions(iiwa: SRSArm) -> None:
    assert iiwa.d_bs == pytest.approx(0.36, abs=1e-12)
    assert iiwa.d_se == pytest.approx(0.42, abs=1e-12)
    assert iiwa.d_ew == pytest.approx(0.40, abs=1e-12)
    assert iiwa.d_wt == pytest.approx(0.081, abs=1e-12)
    np.testing.assert_allclose(np.degrees(iiwa.upper), [170, 120, 170, 120, 170, 120, 175], atol=1e-8)
    np.testing.assert_array_equal(iiwa.lower, -iiwa.upper)


def test_fk_matches_pinocchio(iiwa: SRSArm, pin_iiwa: tuple[pin.Model, pin.Data, int]) -> None:
    rng = np.random.default_rng(20)
    q = rng.uniform(iiwa.lower, iiwa.upper, size=(200, 7))
    q[:20] = rng.uniform(-2 * np.pi, 2 * np.pi, size=(20, 7))  # any q, not just within the limits
    assert_poses_close(armangle.fk(iiwa, q), pin_fk(pin_iiwa, q), URDF_FK_TOL)


def test_fk_matches_pybullet(iiwa: SRSArm) -> None:
    import pybullet

    client = pybullet.connect(pybullet.DIRECT)
    try:
        robot = pybullet.loadURDF(str(IIWA_URDF), useFixedBase=True, physicsClientId=client)
        rng = np.random.default_rng(21)
        for q in rng.uniform(iiwa.lower, iiwa.upper, size=(20, 7)):
            for j in range(7):
                pybullet.resetJointState(robot, j, q[j], physicsClientId=client)
            state = pybullet.getLinkState(robot, 6, computeForwardKinematics=True, physicsClientId=client)
            pose = np.eye(4)
            pose[:3, :3] = np.reshape(pybullet.getMatrixFromQuaternion(state[5]), (3, 3))
            pose[:3, 3] = state[4]
            assert_poses_close(armangle.fk(iiwa, q), pose, PYBULLET_FK_TOL)
    finally:
        pybullet.disconnect(client)


def test_chain_fk_matches_pinocchio(pin_iiwa: tuple[pin.Model, pin.Data, int]) -> None:
    chain = urdf.chain_from_urdf(IIWA_URDF, "lbr_iiwa_link_0", TIP)
    q = np.random.default_rng(22).uniform(-np.pi, np.pi, size=(50, 7))
    assert_poses_close(urdf.chain_fk(chain, q), pin_fk(pin_iiwa, q), 1e-12)


def test_ik_reaches_pose_in_urdf_fk(iiwa: SRSArm, pin_iiwa: tuple[pin.Model, pin.Data, int]) -> None:
    rng = np.random.default_rng(23)
    q = rng.uniform(iiwa.lower, iiwa.upper, size=(40, 7))
    poses = pin_fk(pin_iiwa, q)
    arm_angles = np.linspace(-np.pi, np.pi, 9)
    sol = armangle.ik_all(iiwa, poses[:, None], arm_angles)  # batch (40, 9), then the 8 GCs
    ok = sol.valid & sol.within_limits
    assert ok.any(axis=(1, 2)).all()
    assert_poses_close(
        pin_fk(pin_iiwa, sol.q[ok]), np.broadcast_to(poses[:, None, None], ok.shape + (4, 4))[ok], URDF_FK_TOL
    )
    # The sampled joints come back at their own arm angle and global configuration.
    psi, gc = arm_angles_from_joints(iiwa, q)
    for i in range(len(q)):
        back = armangle.ik(iiwa, poses[i], psi[i], tuple(int(g) for g in gc[i]))
        np.testing.assert_allclose(back.q, q[i], atol=1e-9)


def test_srs_check_accepts_iiwa() -> None:
    chain = urdf.chain_from_urdf(IIWA_URDF)
    geom = urdf.srs_geometry(chain)
    assert chain.root_link == "lbr_iiwa_link_0" and chain.tip_link == TIP
    assert max(value for _, _, value, _ in geom.checks) < 1e-10
    np.testing.assert_allclose(geom.shoulder, [0, 0, 0.36], atol=1e-11)
    np.testing.assert_allclose(geom.elbow, [0, 0, 0.78], atol=1e-11)
    np.testing.assert_allclose(geom.wrist, [0, 0, 1.18], atol=1e-11)


@pytest.mark.parametrize(
    ("joint", "attribute", "old", "new", "axes", "message"),
    [
        (
            "lbr_iiwa_joint_2",
            "xyz",
            "0 0 0.2025",
            "0.01 0 0.2025",
            (1, 2),
            r"shoulder: axes 1 and 2 miss each other by 0\.01 m",
        ),
        (
            "lbr_iiwa_joint_4",
            "xyz",
            "0 0 0.2155",
            "0.01 0 0.2155",
            (3, 4),
            r"elbow: axes 3 and 4 miss each other by 0\.01 m",
        ),
        (
            "lbr_iiwa_joint_5",
            "xyz",
            "0 0.1845 0",
            "0 0.1845 0.01",
            (3, 4, 5),
            r"elbow: axes 3 and 5 cross axis 4 at points apart by 0\.01 m",
        ),
        (
            "lbr_iiwa_joint_6",
            "xyz",
            "0 0 0.2155",
            "0.02 0 0.2155",
            (5, 6),
            r"wrist: axes 5 and 6 miss each other by 0\.02 m",
        ),
        (
            "lbr_iiwa_joint_2",
            "rpy",
            "1.57079632679   0 3.14159265359",
            "1.5 0 3.14159265359",
            (1, 2),
            r"axes 1 and 2 are off perpendicular by 0\.0708 rad",
        ),
    ],
)
def test_srs_check_rejects_offset_copy(tmp_path, joint, attribute, old, new, axes, message) -> None:
    path = edited_urdf(tmp_path, joint, attribute, old, new)
    with pytest.raises(NotSRSError, match=message) as info:
        armangle.arm_from_urdf(path, tip_link=TIP)
    assert axes in [a for _, a, _, _ in info.value.misses]
    assert isinstance(info.value, ValueError)


def test_srs_tolerance_is_relative(tmp_path) -> None:
    # A 1e-4 m shoulder offset on a ~1.1 m arm: rejected at the default, accepted at 1e-3.
    path = edited_urdf(tmp_path, "lbr_iiwa_joint_2", "xyz", "0 0 0.2025", "0.0001 0 0.2025")
    with pytest.raises(NotSRSError, match=r"axes 1 and 2 miss each other by 0\.0001 m"):
        armangle.arm_from_urdf(path)
    arm = armangle.arm_from_urdf(path, tol=1e-3)
    chain = urdf.chain_from_urdf(path)
    q = np.random.default_rng(24).uniform(arm.lower, arm.upper, size=(20, 7))
    assert np.abs(armangle.fk(arm, q) - urdf.chain_fk(chain, q)).max() < 1e-3


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"tip_link": "no_such_link"},
            r"tip_link 'no_such_link' is not a link of the URDF; its links are: lbr_iiwa_link_0",
        ),
        ({"root_link": "lbr_iiwa_link_7", "tip_link": "lbr_iiwa_link_0"}, r"is not below root_link"),
        (
            {"tip_link": "lbr_iiwa_link_6"},
            r"exactly 7 revolute or continuous joints .* it has 6 moving joints",
        ),
    ],
)
def test_chain_errors(kwargs, message) -> None:
    with pytest.raises(URDFError, match=message):
        armangle.arm_from_urdf(IIWA_URDF, **kwargs)


def test_prismatic_joint_rejected(tmp_path) -> None:
    path = edited_urdf(tmp_path, "lbr_iiwa_joint_3", "type", "revolute", "prismatic", tag="joint")
    with pytest.raises(URDFError, match=r"unsupported type \['lbr_iiwa_joint_3 \(prismatic\)'\]"):
        armangle.arm_from_urdf(path)


def test_unreadable_urdf(tmp_path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x"><link name="a"></robot>')
    with pytest.raises(URDFError, match="cannot read URDF"):
        armangle.arm_from_urdf(bad)
    with pytest.raises(URDFError, match="cannot read URDF"):
        armangle.arm_from_urdf(tmp_path / "missing.urdf")
    shortened = tmp_path / "shortened.urdf"
    shortened.write_text(IIWA_URDF.read_text()[:3000])
    with pytest.raises(URDFError, match="cannot read URDF"):
        armangle.arm_from_urdf(shortened)


def test_inertials_match_pinocchio(pin_iiwa: tuple[pin.Model, pin.Data, int]) -> None:
    model, data, _ = pin_iiwa
    robot = armangle.space_robot_from_urdf(
        IIWA_URDF, satellite_mass=500.0, satellite_inertia=np.diag([50.0, 60.0, 70.0]), mount=np.eye(4),
        tip_link=TIP,
    )
    arm = robot.arm
    np.testing.assert_allclose(robot.link_mass, [4, 4, 3, 2.7, 1.7, 1.8, 0.3])
    for q in np.random.default_rng(25).uniform(arm.lower, arm.upper, size=(5, 7)):
        pin.forwardKinematics(model, data, q)
        frames = arm.dh0_transform @ armangle.arm.kinematics.dh_frames(arm, q)
        for i in range(7):
            world = data.oMi[i + 1].act(model.inertias[i + 1])
            rot = frames[i + 1][:3, :3]
            com = rot @ robot.link_com[i] + frames[i + 1][:3, 3]
            np.testing.assert_allclose(com, world.lever, atol=INERTIAL_TOL)
            np.testing.assert_allclose(rot @ robot.link_inertia[i] @ rot.T, world.inertia, atol=INERTIAL_TOL)


def test_massless_link_rejected(tmp_path) -> None:
    text = IIWA_URDF.read_text()
    start = text.index('<link name="lbr_iiwa_link_3">')
    end = text.index("</inertial>", start) + len("</inertial>")
    inertial_start = text.index("<inertial>", start)
    path = tmp_path / "massless.urdf"
    path.write_text(text[:inertial_start] + text[end:])
    armangle.arm_from_urdf(path)  # kinematics need no inertials
    with pytest.raises(URDFError, match=r"links \['lbr_iiwa_link_3'\] .* have no mass"):
        urdf.link_inertials_from_urdf(path)


def test_public_names() -> None:
    for name in urdf.__all__:
        assert hasattr(urdf, name), name
    assert IIWA_URDF.is_file()
