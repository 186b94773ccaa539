"""A URDF of an SRS arm's own kinematics, so that URDF-reading IK solvers (pybullet, ikpy,
roboticstoolbox, an IPOPT model of :func:`armangle.arm.urdf.chain_fk`) solve the same arm as
armangle and the analytic peers (the peers benchmark, :mod:`armangle.bench.peers`).

Each standard-DH step ``Rz(theta_i) Tz(d_i) Rx(alpha_i)`` becomes a revolute joint about its
frame's z axis (turned by ``joint_sign``, the zero moved by ``joint_offset`` folded into the
joint's origin), followed by the constant ``Tz(d_i) Rx(alpha_i)`` as the next joint's origin;
``dh0_transform`` is the first joint's origin and ``Tz(d_7) Rx(alpha_7) tool_transform`` a
fixed joint to the link :data:`TIP`. :func:`check_urdf` compares the file's chain FK with
``armangle.fk`` on random joints; the benchmark stops when they differ by more than
:data:`FK_TOL`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

import armangle
from armangle import SRSArm
from armangle.arm import urdf
from armangle.arm.dh import DH_ALPHA

__all__ = ["BASE", "FK_TOL", "LINKS", "TIP", "check_urdf", "urdf_from_arm", "write_urdf"]

#: Root link, the 7 moving links and the tool link of the generated URDF.
BASE = "base_link"
LINKS = tuple(f"link_{i}" for i in range(1, 8))
TIP = "tool"
#: Largest accepted gap between a peer's FK of the URDF and ``armangle.fk`` (translation
#: [m] and rotation entries alike).
FK_TOL = 1e-12


def _rz(angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    out = np.eye(4)
    out[:2, :2] = [[c, -s], [s, c]]
    return out


def _dh_constant(d: float, alpha: float, cos_alpha: float, sin_alpha: float) -> NDArray[np.float64]:
    """``Tz(d) Rx(alpha)`` with the twist's exact cosine and sine."""
    out = np.eye(4)
    out[1:3, 1:3] = [[cos_alpha, -sin_alpha], [sin_alpha, cos_alpha]]
    out[2, 3] = d
    return out


def _rpy(rot: NDArray[np.float64]) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a rotation: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    pitch = math.atan2(-rot[2, 0], math.hypot(rot[0, 0], rot[1, 0]))
    if math.hypot(rot[0, 0], rot[1, 0]) < 1e-12:  # gimbal lock: put the turn in the roll
        return math.atan2(-rot[1, 2], rot[1, 1]), pitch, 0.0
    return math.atan2(rot[2, 1], rot[2, 2]), pitch, math.atan2(rot[1, 0], rot[0, 0])


def _origin(pose: NDArray[np.float64]) -> str:
    xyz = " ".join(repr(float(v)) for v in pose[:3, 3])
    rpy = " ".join(repr(v) for v in _rpy(pose[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _link(name: str) -> str:
    # pybullet wants some inertial; the kinematics ignore it.
    return (f'  <link name="{name}"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')


def urdf_from_arm(arm: SRSArm) -> str:
    """The URDF text of ``arm``'s kinematic chain and joint limits (module docstring); link
    names :data:`BASE`, :data:`LINKS`, :data:`TIP`, joints ``joint_1`` .. ``joint_7`` and
    ``tool_joint``."""
    cos_a, sin_a = np.cos(DH_ALPHA).round(), np.sin(DH_ALPHA).round()
    steps = [_dh_constant(float(d), float(a), float(c), float(s))
             for d, a, c, s in zip(arm.dh_d, DH_ALPHA, cos_a, sin_a, strict=True)]
    parts = [f'<?xml version="1.0"?>\n<robot name="{arm.name}">', _link(BASE)]
    parent, before = BASE, np.asarray(arm.dh0_transform, dtype=float)
    for i in range(7):
        origin = before @ _rz(float(arm.joint_offset[i]))
        parts.append(_link(LINKS[i]))
        parts.append(
            f'  <joint name="joint_{i + 1}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{LINKS[i]}"/>{_origin(origin)}<axis xyz="0 0 {float(arm.joint_sign[i]):g}"/>'
            f'<limit lower="{float(arm.lower[i])!r}" upper="{float(arm.upper[i])!r}" effort="100" '
            'velocity="2"/></joint>')
        parent, before = LINKS[i], steps[i]
    parts.append(_link(TIP))
    parts.append(f'  <joint name="tool_joint" type="fixed"><parent link="{parent}"/><child link="{TIP}"/>'
                 f'{_origin(before @ np.asarray(arm.tool_transform, dtype=float))}</joint>')
    parts.append("</robot>\n")
    return "\n".join(parts)


def write_urdf(arm: SRSArm, path: Path) -> Path:
    """Write :func:`urdf_from_arm` of ``arm`` to ``path`` and return the path."""
    path = Path(path)
    path.write_text(urdf_from_arm(arm))
    return path


def check_urdf(arm: SRSArm, path: Path, samples: int = 200, seed: int = 0) -> float:
    """The largest gap between the URDF's chain FK (:func:`armangle.arm.urdf.chain_fk`) and
    ``armangle.fk`` over ``samples`` random joint vectors within the limits.

    Raises:
        RuntimeError: The gap exceeds :data:`FK_TOL`, or the URDF's limits are not the arm's.
    """
    chain = urdf.chain_from_urdf(path, root_link=BASE, tip_link=TIP)
    if not (np.array_equal(chain.lower, arm.lower) and np.array_equal(chain.upper, arm.upper)):
        raise RuntimeError(f"{path}: joint limits {chain.lower}, {chain.upper} are not the arm's")
    q = np.random.default_rng(seed).uniform(arm.lower, arm.upper, (samples, 7))
    gap = float(np.abs(urdf.chain_fk(chain, q) - armangle.fk(arm, q)).max())
    if not gap <= FK_TOL:
        raise RuntimeError(f"{path}: the URDF's FK differs from armangle.fk by {gap:.2e} > {FK_TOL:g}")
    return gap
