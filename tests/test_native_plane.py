"""The native plane kernels (cpp/plane.hpp, cpp/rates.hpp through armangle._core) against
SHA-256 digests recorded from the numba kernels they replaced, on which they were equal bit
for bit, for both presets and an arm with a base and a tool transform: pose_defects on 2,300
poses per arm (well-formed and malformed: NaN, inf, a zero matrix, a scaled or reflected
rotation, a bad last row, overflowing entries), the DH chain (dh_frames) and fk on 2,000
in-limit and near-singular joints per arm, and joint_rates at 20,000 angles on the arm
planes of 400 poses per arm. Also the bindings' shape errors and strided inputs."""

from __future__ import annotations

import numpy as np
import pytest

from armangle import _core
from armangle.arm.dh import DH_COS_ALPHA, DH_SIN_ALPHA
from armangle.arm.plane import arm_plane, plane_args

from .native_cases import arms, check_digest, digest, pose_set, singular_joints

N = 2000
TOL = 1e-9

#: SHA-256 of the native results (native_cases.digest), per arm.
DEFECTS_DIGEST = {
    "iiwa14": "333691e7bee1fac34fd459caaf20d7799f13e37434a75408a450aa832a5a4bd9",
    "zhou2015": "fb17e732a6c9caff641e679c0ccd2fffb6808e41bbd64e653a9a28e145b5ce37",
    "equal": "bb6d5c103eb1c2976353ad848a282e5cf38bcfbef2223bc35bd4a3939938fffc",
}
CHAIN_DIGEST = {
    "iiwa14": "e4818015f5461bd2dbbd47adff463537db9526844440ca4cd61ae953c9380058",
    "zhou2015": "f103018bfbc885463ceed90e880a511ed42248c1d87185a5c5c25371824bcaf7",
    "equal": "b88e022983f6ebee3adf5c9b642597dacbece9eab95397ee13ceaca892cbd6c9",
}
RATES_DIGEST = {
    "iiwa14": "480194d33f90319a9b5c1dc6cfd796242d5c790a4b527d8bf75582780deb8df5",
    "zhou2015": "e7fa80cf9baeddc079d9f76e2712ce2297d19c2638996e93d07e666e8a8b026a",
    "equal": "a5f99d32ea4d909b439456b8c1f564076bcb1e42842738d0d8d7a9fa5d3f80d1",
}

ARMS = arms()


def _joints(arm, seed, n=N):
    rng = np.random.default_rng(seed)
    q = np.concatenate([rng.uniform(arm.lower, arm.upper, size=(n - n // 3 - 10, 7)),
                        singular_joints(arm, rng, n // 3),
                        rng.uniform(-1e3, 1e3, size=(10, 7))])
    return np.ascontiguousarray(arm.dh_from_joints(q))


def _malformed():
    """Poses that fail each check, and some that pass it just so."""
    rng = np.random.default_rng(7)
    out = []
    base = np.eye(4)
    for v in (np.nan, np.inf, -np.inf):
        for i in range(4):
            for j in range(4):
                b = base.copy()
                b[i, j] = v
                out.append(b)
    out.append(np.zeros((4, 4)))
    z = np.zeros((4, 4))
    z[3, 3] = 1.0
    out.append(z)
    for e in (1e-12, 1e-10, 1e-9, 1.0000001e-9, 1e-8, 1e-3):
        for i in range(4):
            b = base.copy()
            b[3, i] += e
            out.append(b)
            b = base.copy()
            b[:3, :3] *= 1.0 + e
            out.append(b)
    r = base.copy()
    r[:3, 0] = -r[:3, 0]
    out.append(r)
    big = base.copy()
    big[:3, :3] = 1e200
    out.append(big)
    for _ in range(200):
        out.append(rng.normal(size=(4, 4)))
    return np.array(out)


@pytest.mark.parametrize("name", list(ARMS))
def test_pose_defects(name):
    arm = ARMS[name]
    poses = np.concatenate([pose_set(arm, 11, N), _malformed()])
    status, dev = _core.pose_defects(poses, TOL)
    assert status.dtype == np.int8 and dev.dtype == np.float64
    assert set(np.unique(status)) >= {0, 2, 3, 4}
    check_digest(digest(status, dev), DEFECTS_DIGEST, name, "DEFECTS")


@pytest.mark.parametrize("name", list(ARMS))
def test_dh_frames_and_fk(name):
    arm = ARMS[name]
    theta = _joints(arm, 12)
    frames = _core.dh_frames(theta, arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA)
    args = (arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA, arm.dh0_transform, arm.tool_transform)
    tool = _core.fk(theta, *args, True, True)
    flags = [_core.fk(theta, *args, u0, u1) for u0, u1 in ((False, False), (True, False), (False, True))]
    assert frames.shape == (N, 8, 4, 4) and tool.shape == (N, 4, 4)
    check_digest(digest(frames, tool, *flags), CHAIN_DIGEST, name, "CHAIN")


@pytest.mark.parametrize("name", list(ARMS))
def test_joint_rates(name):
    arm = ARMS[name]
    plane = arm_plane(arm, pose_set(arm, 13, 400))
    coef = np.ascontiguousarray(plane.coefficients)
    rng = np.random.default_rng(14)
    m = 20000
    psi = rng.uniform(-np.pi, np.pi, m)
    psi[:400] = np.nan_to_num(plane.singular[:, 0, 0])  # at singular points
    psi[400:800] = np.nan_to_num(plane.singular[:, 1, 2])
    psi[800:900] = [-np.pi, np.pi, 0.0, np.nan, np.inf] * 20
    pose = rng.integers(0, 400, m)
    pose[:400] = np.arange(400)
    pose[400:800] = np.arange(400)
    gc4 = rng.integers(0, 2, m)
    gc4[:400] = 0
    gc4[400:800] = 1
    out = np.empty(m)
    _core.joint_rates(coef, psi, pose, gc4, out)
    check_digest(digest(out), RATES_DIGEST, name, "RATES")


def test_constants():
    c = _core.plane_constants()
    from armangle.exceptions import IKStatus
    for code in IKStatus:
        assert c[code.name] == int(code)
    assert c["STRETCH_TOL"] == 1e-12 and c["FOLD_TOL"] == 1e-12


def test_strided_inputs():
    arm = ARMS["equal"]
    poses = pose_set(arm, 15, 300)
    wide = np.zeros((300, 8, 8))
    wide[:, ::2, ::2] = poses
    strided = wide[:, ::2, ::2]
    assert not strided.flags.c_contiguous
    for a, b in zip(_core.pose_defects(strided, TOL), _core.pose_defects(poses, TOL), strict=True):
        assert np.array_equal(a, b)
    theta = _joints(arm, 16, 300)
    fortran = np.asfortranarray(theta)
    spread = np.full((300, 14), 0.3)
    spread[:, ::2] = theta
    d = np.full(14, 9.0)
    d[::2] = arm.dh_d
    ref = _core.dh_frames(theta, arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA)
    assert np.array_equal(_core.dh_frames(fortran, arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA), ref)
    assert np.array_equal(_core.dh_frames(spread[:, ::2], d[::2], DH_COS_ALPHA, DH_SIN_ALPHA), ref)
    args = (arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA)
    ref = _core.fk(theta, *args, arm.dh0_transform, arm.tool_transform, True, True)
    got = _core.fk(spread[:, ::2], *args, np.asfortranarray(arm.dh0_transform), arm.tool_transform.T.copy().T,
                   True, True)
    assert np.array_equal(got, ref)
    plane = arm_plane(arm, poses)
    coef = np.ascontiguousarray(plane.coefficients)
    psi = np.linspace(-3, 3, 600)
    idx = np.arange(600) % 300
    g = np.arange(600) % 2
    out, out2 = np.empty(600), np.empty((600, 2))
    _core.joint_rates(coef, psi, idx, g, out)
    _core.joint_rates(np.asfortranarray(coef), np.repeat(psi, 2)[::2], np.repeat(idx, 2)[::2], g, out2[:, 1])
    assert np.array_equal(out, out2[:, 1])


def test_shape_errors():
    arm = ARMS["iiwa14"]
    with pytest.raises(ValueError, match="pose"):
        _core.pose_defects(np.zeros((3, 4, 3)), TOL)
    with pytest.raises(TypeError):
        _core.pose_defects(np.zeros((4, 4)), TOL)
    with pytest.raises(ValueError, match="theta"):
        _core.dh_frames(np.zeros((3, 6)), arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA)
    with pytest.raises(ValueError, match="d"):
        _core.dh_frames(np.zeros((3, 7)), arm.dh_d[:6], DH_COS_ALPHA, DH_SIN_ALPHA)
    with pytest.raises(ValueError, match="dh0"):
        _core.fk(np.zeros((3, 7)), arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA, np.eye(3), np.eye(4), True, True)
    with pytest.raises(ValueError, match="tool"):
        _core.fk(np.zeros((3, 7)), arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA, np.eye(4), np.eye(5), True, True)
    coef = np.zeros((2, 2, 6, 2, 3))
    with pytest.raises(ValueError, match="coef"):
        _core.joint_rates(np.zeros((2, 2, 6, 2, 2)), np.zeros(3), np.zeros(3, np.int64),
                          np.zeros(3, np.int64), np.empty(3))
    with pytest.raises(ValueError, match="out"):
        _core.joint_rates(coef, np.zeros(3), np.zeros(3, np.int64), np.zeros(3, np.int64), np.empty(2))
    with pytest.raises(ValueError, match="pose"):
        _core.joint_rates(coef, np.zeros(3), np.full(3, 2, np.int64), np.zeros(3, np.int64), np.empty(3))
    with pytest.raises(ValueError, match="gc4"):
        _core.joint_rates(coef, np.zeros(3), np.zeros(3, np.int64), np.full(3, 2, np.int64), np.empty(3))
    with pytest.raises(TypeError):  # an output that would be converted (a copy) is refused
        _core.joint_rates(coef, np.zeros(3), np.zeros(3, np.int64), np.zeros(3, np.int64),
                          np.empty(3, np.float32))
    # plane_args reach the kernels as their fields
    assert len(plane_args(arm)) == 9
