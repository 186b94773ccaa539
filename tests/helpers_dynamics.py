"""An independent Pinocchio model of a SpaceRobot, and the robots of the dynamics and
disturbance tests.

The Pinocchio model is built from the same parameters but not from armangle's
kinematics: a free-flyer root whose body is the satellite (its frame at the satellite's
centre of mass), then seven revolute joints placed by the DH chain. Pinocchio joint i's
frame is DH frame i-1 turned by ``Rz(joint_offset_i)``; it turns about
``joint_sign_i * z``, so its motion is ``Rz(theta_i)`` with theta = sign q + offset.
Link i (in DH frame i) sits at ``Tz(d_i) Rx(alpha_i)`` in joint i's frame. Pinocchio's
free-flyer configuration is ``[x, y, z, qx, qy, qz, qw]`` and its velocity ``[v; w]`` in
the satellite (LOCAL) frame, which is armangle's satellite twist ``[v_s; w_s]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from armangle import presets
from armangle.arm.dh import DH_ALPHA
from armangle.robots import SpaceRobot

#: The robots the model tests run on: the paper's, and one that exercises every frame
#: option (:func:`twisted_space_robot`).
ROBOT_NAMES = ("zhou2015", "twisted")


class PinModel(NamedTuple):
    model: pin.Model
    data: pin.Data
    ee_frame: int
    link_joints: list[int]


def _rz(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def pinocchio_model(robot: SpaceRobot) -> PinModel:
    arm = robot.arm
    model = pin.Model()
    satellite = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "satellite")
    model.appendBodyToJoint(
        satellite, pin.Inertia(robot.satellite_mass, np.zeros(3), robot.satellite_inertia), pin.SE3.Identity()
    )
    # Written out rather than robot.dh0_in_satellite, so that the property is checked too.
    dh0 = robot.mount @ arm.dh0_transform
    placement = pin.SE3(dh0[:3, :3] @ _rz(arm.joint_offset[0]), dh0[:3, 3])
    parent = satellite
    joints = []
    for i in range(7):
        axis = np.array([0.0, 0.0, arm.joint_sign[i]])
        jid = model.addJoint(parent, pin.JointModelRevoluteUnaligned(axis), placement, f"joint{i + 1}")
        link_in_joint = pin.SE3(_rx(DH_ALPHA[i]), np.array([0.0, 0.0, arm.dh_d[i]]))
        inertia = pin.Inertia(robot.link_mass[i], robot.link_com[i], robot.link_inertia[i])
        model.appendBodyToJoint(jid, link_in_joint.act(inertia), pin.SE3.Identity())
        if i < 6:
            placement = link_in_joint * pin.SE3(_rz(arm.joint_offset[i + 1]), np.zeros(3))
        joints.append(jid)
        parent = jid
    tool = pin.SE3(arm.tool_transform[:3, :3], arm.tool_transform[:3, 3])
    ee = model.addFrame(pin.Frame("ee", parent, link_in_joint * tool, pin.FrameType.OP_FRAME))
    return PinModel(model, model.createData(), ee, joints)


def pin_configuration(
    q: NDArray[np.float64], satellite_pose: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Pinocchio configuration for arm joints q and a satellite pose (4x4, identity by default)."""
    pose = np.eye(4) if satellite_pose is None else satellite_pose
    quat = pin.Quaternion(pose[:3, :3])
    return np.concatenate([pose[:3, 3], [quat.x, quat.y, quat.z, quat.w], q])


def mass_matrix(pm: PinModel, q_pin: NDArray[np.float64]) -> NDArray[np.float64]:
    """The full joint-space inertia matrix (Pinocchio fills only the upper triangle)."""
    m = pin.crba(pm.model, pm.data, q_pin)
    return np.triu(m) + np.triu(m, 1).T


def pin_satellite_twist(
    pm: PinModel, q_pin: NDArray[np.float64], dq: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Zero-momentum satellite twist from Pinocchio's mass matrix: -M_ss^{-1} M_sm dq."""
    m = mass_matrix(pm, q_pin)
    return np.asarray(-np.linalg.solve(m[:6, :6], m[:6, 6:] @ dq), dtype=np.float64)


def centroidal_momentum(
    pm: PinModel, q_pin: NDArray[np.float64], v_pin: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Pinocchio's total momentum at the system's centre of mass, world axes, [linear; angular]."""
    h = pin.computeCentroidalMomentum(pm.model, pm.data, q_pin, v_pin)
    return np.concatenate([h.linear, h.angular])


def random_rotation(rng: np.random.Generator) -> NDArray[np.float64]:
    """A uniformly random rotation matrix (QR of a Gaussian matrix, sign-fixed)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def random_pose(rng: np.random.Generator) -> NDArray[np.float64]:
    """A random rigid transform (e.g. a satellite pose in the inertial frame), shape (4, 4)."""
    pose = np.eye(4)
    pose[:3, :3] = random_rotation(rng)
    pose[:3, 3] = rng.normal(size=3)
    return pose


def random_inertia(rng: np.random.Generator, scale: float) -> NDArray[np.float64]:
    """A physical inertia tensor with random principal axes (moments from point masses)."""
    pts = rng.normal(size=(4, 3)) * np.sqrt(scale)
    w = rng.uniform(0.5, 1.5, 4)
    return sum(wi * (p @ p * np.eye(3) - np.outer(p, p)) for wi, p in zip(w, pts, strict=True))


def twisted_space_robot(rng: np.random.Generator) -> SpaceRobot:
    """A robot that exercises every frame option: joint signs and offsets, DH-frame-0 and
    tool transforms, a rotated mount, off-centre link masses and full inertia tensors."""
    arm = presets.iiwa14()
    dh0_tf = np.eye(4)
    dh0_tf[:3, :3] = random_rotation(rng)
    dh0_tf[:3, 3] = rng.normal(size=3) * 0.1
    tool_tf = np.eye(4)
    tool_tf[:3, :3] = random_rotation(rng)
    tool_tf[:3, 3] = (0.01, -0.02, 0.05)
    arm = arm.replace(
        joint_sign=np.where(rng.random(7) < 0.5, -1.0, 1.0),
        joint_offset=rng.uniform(-1, 1, 7),
        dh0_transform=dh0_tf,
        tool_transform=tool_tf,
    )
    mount = np.eye(4)
    mount[:3, :3] = random_rotation(rng)
    mount[:3, 3] = (0.3, -0.5, 0.8)
    return SpaceRobot(
        arm=arm,
        link_mass=rng.uniform(1.0, 8.0, 7),
        link_com=rng.normal(size=(7, 3)) * 0.05,
        link_inertia=np.stack([random_inertia(rng, 0.01) for _ in range(7)]),
        satellite_mass=150.0,
        satellite_inertia=random_inertia(rng, 5.0),
        mount=mount,
        name="twisted",
    )


def same_entries(cache: Mapping[Any, object], snapshot: Mapping[Any, object]) -> bool:
    """Whether a module cache holds exactly the snapshot's keys, each with the same object."""
    return cache.keys() == snapshot.keys() and all(cache[k] is v for k, v in snapshot.items())


def space_robot(name: str) -> SpaceRobot:
    """One of :data:`ROBOT_NAMES` (a fresh instance)."""
    if name == "zhou2015":
        return presets.zhou2015_space()
    if name == "twisted":
        return twisted_space_robot(np.random.default_rng(11))
    raise ValueError(f"unknown robot {name!r}; choices: {ROBOT_NAMES}")
