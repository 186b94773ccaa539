"""Deterministic inputs of the native-core parity tests of the arm plane
(tests/test_native_plane.py, tests/test_native_singular.py): poses from joints by a numpy
DH chain written out here (no compiled kernel makes the inputs, so that they stay the ones
the digests were recorded on), a third of them at or near the singular set, plus malformed
and unreachable poses, and a SHA-256 of arrays for the recorded digests."""

from __future__ import annotations

import hashlib
import os

import numpy as np
from numpy.typing import NDArray

import armangle
from armangle import SRSArm
from armangle.arm.dh import DH_COS_ALPHA, DH_SIN_ALPHA

#: Offsets [rad] put on a joint at a special value: exact, then 1e-12 .. 1e-6 either side.
OFFSETS = np.array([0.0, 1e-12, -1e-12, 1e-10, -1e-10, 1e-8, -1e-8, 1e-6, -1e-6])


def arms() -> dict[str, SRSArm]:
    """The two presets, and iiwa14 with a base and a tool transform and equal links
    (d_se = d_ew: the wrist can reach the shoulder), so that every branch of the plane runs."""
    iiwa = armangle.presets.iiwa14()
    c, s = np.cos(0.3), np.sin(0.3)
    dh0 = np.array([[c, -s, 0.0, 0.1], [s, c, 0.0, -0.2], [0.0, 0.0, 1.0, 0.05], [0.0, 0.0, 0.0, 1.0]])
    tool = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, c, -s, 0.01], [0.0, s, c, 0.0], [0.0, 0.0, 0.0, 1.0]])
    equal = iiwa.replace(name="equal", d_ew=iiwa.d_se, dh0_transform=dh0, tool_transform=tool)
    return {"iiwa14": iiwa, "zhou2015": armangle.presets.zhou2015(), "equal": equal}


def _mm(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Stacked matrix products, summed in a fixed order (no BLAS)."""
    out = a[..., :, 0, None] * b[..., None, 0, :]
    for k in range(1, a.shape[-1]):
        out = out + a[..., :, k, None] * b[..., None, k, :]
    return out


def poses_from_joints(arm: SRSArm, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Tool poses (n, 4, 4) of joints q (n, 7) by a numpy DH chain."""
    theta = arm.dh_from_joints(q)
    n = theta.shape[0]
    t = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    for k in range(7):
        c, s = np.cos(theta[:, k]), np.sin(theta[:, k])
        step = np.zeros((n, 4, 4))
        step[:, 0, 0], step[:, 0, 1], step[:, 0, 2] = c, -s * DH_COS_ALPHA[k], s * DH_SIN_ALPHA[k]
        step[:, 1, 0], step[:, 1, 1], step[:, 1, 2] = s, c * DH_COS_ALPHA[k], -c * DH_SIN_ALPHA[k]
        step[:, 2, 1], step[:, 2, 2] = DH_SIN_ALPHA[k], DH_COS_ALPHA[k]
        step[:, 2, 3], step[:, 3, 3] = arm.dh_d[k], 1.0
        t = _mm(t, step)
    dh0, tool = np.broadcast_to(arm.dh0_transform, t.shape), np.broadcast_to(arm.tool_transform, t.shape)
    return _mm(_mm(dh0, t), tool)


def singular_joints(arm: SRSArm, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
    """Joints (n, 7) in the limits with one to three joints put at or within 1e-12..1e-6 of
    a special value: theta_2 or theta_6 at 0 or pi, theta_4 at 0, a limit, +-pi."""
    q = rng.uniform(arm.lower, arm.upper, size=(n, 7))
    for i in range(n):
        for _ in range(int(rng.integers(1, 4))):
            kind = int(rng.integers(0, 5))
            off = OFFSETS[int(rng.integers(0, OFFSETS.size))]
            if kind == 0:  # theta_2 or theta_6 at 0 or pi (in DH angles)
                j = 1 if rng.random() < 0.5 else 5
                value = 0.0 if rng.random() < 0.6 else np.pi
                q[i, j] = arm.joint_sign[j] * (value + off - arm.joint_offset[j])
            elif kind == 1:  # the elbow stretched
                q[i, 3] = arm.joint_sign[3] * (off - arm.joint_offset[3])
            elif kind == 2:  # on a limit
                j = int(rng.integers(0, 7))
                q[i, j] = (arm.lower[j] if rng.random() < 0.5 else arm.upper[j]) + off
            elif kind == 3:  # at +-pi
                j = int(rng.integers(0, 7))
                q[i, j] = (np.pi if rng.random() < 0.5 else -np.pi) + off
            else:  # both sides singular together
                q[i, 1] = arm.joint_sign[1] * (off - arm.joint_offset[1])
                q[i, 5] = arm.joint_sign[5] * (-off - arm.joint_offset[5])
    return q


def bad_poses(arm: SRSArm, rng: np.random.Generator, good: NDArray[np.float64]) -> NDArray[np.float64]:
    """Malformed and unreachable poses made from good ones (m, 4, 4)."""
    out = []
    reach = arm.d_se + arm.d_ew
    for i, p in enumerate(good):
        b = p.copy()
        kind = i % 12
        if kind == 0:
            b[int(rng.integers(0, 4)), int(rng.integers(0, 4))] = np.nan
        elif kind == 1:
            b[int(rng.integers(0, 3)), int(rng.integers(0, 4))] = np.inf * (1 if rng.random() < 0.5 else -1)
        elif kind == 2:
            b[:] = 0.0
        elif kind == 3:
            b[:3, :3] *= 1.0 + 10.0 ** rng.uniform(-10, -3)  # not orthonormal (or just within)
        elif kind == 4:
            b[:3, 0] = -b[:3, 0]  # a reflection
        elif kind == 5:
            b[3, int(rng.integers(0, 4))] += 10.0 ** rng.uniform(-11, -3)  # the last row
        elif kind == 6:
            b[:3, 3] *= 10.0  # far out of reach
        elif kind == 7:
            b[:3, 3] = rng.normal(size=3) * 1e-3  # near the base (too near for unequal links)
        elif kind == 8:
            b[:3, :3] = 1e200  # overflowing entries
        elif kind == 9:
            b[:3, 3] += rng.normal(size=3) * 1e-13 * reach
        elif kind == 10:
            b[2, 2] = np.nextafter(b[2, 2], 2.0)
        else:
            b[:3, 3] = b[:3, 3] * (1.0 + 1e-12 * rng.normal())
        out.append(b)
    return np.array(out)


def pose_set(arm: SRSArm, seed: int, n: int = 2000) -> NDArray[np.float64]:
    """n poses of the arm: 55 % random in the limits, a third near the singular set, the
    rest malformed or unreachable (bad_poses) and a few exactly stretched or folded."""
    rng = np.random.default_rng(seed)
    n_sing = n // 3
    n_bad = n // 10
    n_rand = n - n_sing - n_bad
    q = np.concatenate([rng.uniform(arm.lower, arm.upper, size=(n_rand, 7)),
                        singular_joints(arm, rng, n_sing)])
    good = poses_from_joints(arm, q)
    bad = bad_poses(arm, rng, good[rng.integers(0, len(good), n_bad)])
    poses = np.concatenate([good, bad])
    return np.ascontiguousarray(poses[rng.permutation(len(poses))])


def digest(*arrays: NDArray[np.generic]) -> str:
    """SHA-256 of the arrays' dtypes, shapes and bytes (C order)."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def check_digest(got: str, table: dict[str, str], key: str, test: str) -> None:
    """Assert that ``got`` is the digest recorded in ``table[key]``; with the environment
    variable ARMANGLE_RECORD_DIGESTS set to a file, append ``test key got`` to it instead
    (to record new digests after a deliberate change of results)."""
    record = os.environ.get("ARMANGLE_RECORD_DIGESTS")
    if record:
        with open(record, "a") as f:
            f.write(f"{test} {key} {got}\n")
        return
    assert got == table[key], f"{test}[{key}]: digest {got}"

