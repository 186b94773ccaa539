"""The native packed kernels (cpp/packed.hpp through armangle._core) against SHA-256 digests
recorded from the numba kernels they replaced, on which they were equal bit for bit: the
one-pose feasible sets (feasible_flat, both GC4 and each alone), the limit-avoiding arm angle
(avoiding_range for all GCs and one, avoiding_one) and a capability map's values
(capability_range), on 2,000 poses per arm (native_cases.pose_set: random in-limit joints, a
third at or near the singular set and the limits, malformed and unreachable poses), under the
arm's limits and under limits with singularity margins. Also the constants, the bindings'
shape errors and strided inputs."""

from __future__ import annotations

import numpy as np
import pytest

from armangle import _core
from armangle.arm.feasible import feasible_pack, limit_args, pack_limits
from armangle.arm.kinematics import arm_pack
from armangle.arm.limit_avoidance import avoidance_pack, mid_rotations

from .native_cases import arms, check_digest, digest, pose_set

N = 2000
ARMS = arms()
PLANE_PACK_SIZE = 56

#: SHA-256 of the native results (native_cases.digest), per arm and limits.
FLAT_DIGEST = {
    "iiwa14": "6b3d522762f4e549142396330133cd5243c763e19f678ea3e65eaa7ba1ac53e0",
    "zhou2015": "e9a0c29f74cd89b7e6dad9d4882c83661d0d4e48f41ab96f5e60967d733ae876",
    "equal": "7e61cafa871afcadab1a07411fe4f7eea9abab08dff1a3bae016562559dcb4ae",
    "iiwa14-margin": "cc312a2d65b6bcffdb3f776e3f738cc0dad95c09e11bbddd7cba17e4da54afa3",
    "zhou2015-margin": "bcf4dec28a7d9caa3bd38cc2d00d9d4c3350e60080ea39bad7b180e19330356d",
    "equal-margin": "1187440e0a005ee39419a18063ac99bd7d05785f0a8d3613a5958691352ec1d3",
}
AVOID_DIGEST = {
    "iiwa14": "3acee61e1a3a03ad71d67c80060aa046467e4a86b6827d88149675ec04f873a0",
    "zhou2015": "042d57936f304cc39aede2f8e836514cd454082f29b72a9c20b2472a8f2c3d4e",
    "equal": "192f916cb7fcffece2c1a9902d1de4aa53d2f035fcf4199a96fe7eba8b335b91",
    "iiwa14-margin": "09f48d42912f533a355af443fbaf4aeb3062683f5427f5db9d729a8cfd494003",
    "zhou2015-margin": "ab3a0b1540fab60d12a3c555cbdd6f6c2608e6c3474f5be6c60c99bd15b28d31",
    "equal-margin": "d9e20cbf1f63a77565d92dd0ad3ae276e7c264aadf4e59e7daaa285bb07da12c",
}
CAPABILITY_DIGEST = {
    "iiwa14": "eaae217f586540403dbe3509079c2471e1588bd7fadd1b07a9894d6af1959e6e",
    "zhou2015": "ae4c46b45dcf2e3350c01101da71968fa43204e481b2d5ab17581f5dee2b68d2",
    "equal": "13947d892a381a38776e7c15376aa885f65763f68dc6867dfcd306c8095f501c",
    "iiwa14-margin": "3e18467bf64dd1a5a3c19591e92507a6902fb40e9b95b4f6a5ace096140786f5",
    "zhou2015-margin": "535cd14010db333a0ca5d64090b83b04f60c40164cf4ee0fecafbdc6652b3e8e",
    "equal-margin": "b47edf41cb2de9286f971c583eaf0fc3e8199a84a6f5c9b4345e409f352db14f",
}

CASES = [(name, margin) for margin in (False, True) for name in ARMS]


def _key(name, margin):
    return name + ("-margin" if margin else "")


def _packs(name, margin):
    """(feasible pack, avoidance pack) of the arm's limits, or of its limits with margins."""
    arm = ARMS[name]
    if not margin:
        return feasible_pack(arm), avoidance_pack(arm)
    base = np.concatenate([arm_pack(arm)[:PLANE_PACK_SIZE],
                           pack_limits(limit_args(arm, None, [0.0, 0.05, 0.0, 0.1, 0.0, 0.02, 0.0]))])
    rs_d, rw_d = mid_rotations(arm)
    return base, np.concatenate([base, rs_d.ravel(), rw_d.ravel()])


def _poses(name, margin):
    return pose_set(ARMS[name], 1000 + 17 * list(ARMS).index(name) + (5 if margin else 0), N)


def _flat_all(fn, poses, pack):
    """fn's (f, n) of every pose for GC4 (0, 2), (0, 1), (1, 2), concatenated."""
    fs, ns = [], []
    for p in poses:
        for g_lo, g_hi in ((0, 2), (0, 1), (1, 2)):
            f, n = fn(p, pack, g_lo, g_hi)
            fs.append(np.asarray(f))
            ns.append(np.asarray(n))
    return np.concatenate(fs), np.concatenate(ns), np.array([len(f) for f in fs])


def _avoid(fn, poses, pack, gcs):
    n = len(poses)
    ps, pf, st = np.empty((n, 8)), np.empty((n, 8)), np.empty(n, dtype=np.int64)
    fn(poses, pack, gcs, ps, pf, st)
    return ps, pf, st


def _gcs(n):
    return np.random.default_rng(3).integers(-1, 8, n).astype(np.int64)


def _capability(fn, poses, pack):
    n = len(poses)
    out = (np.empty((n, 8), dtype=np.int64), np.empty((n, 8)), np.empty((n, 8)), np.empty((n, 8)))
    fn(poses, pack, *out)
    return out


def _same(a, b):
    for x, y in zip(a, b, strict=True):
        assert x.dtype == y.dtype and x.shape == y.shape
        assert np.array_equal(x, y, equal_nan=True)


def test_constants():
    assert (_core.LIMIT_PACK_SIZE, _core.FLAT_FIXED, _core.INT_FIXED, _core.MID_PACK_SIZE,
            _core.MAX_INTERVALS) == (84, 104, 46, 18, 29)
    assert len(pack_limits(limit_args(ARMS["iiwa14"]))) == _core.LIMIT_PACK_SIZE


@pytest.mark.parametrize(("name", "margin"), CASES)
def test_feasible_flat(name, margin):
    poses = _poses(name, margin)
    pack, _ = _packs(name, margin)
    got = _flat_all(_core.feasible_flat, poses, pack)
    assert got[1].dtype == np.int64
    check_digest(digest(*got), FLAT_DIGEST, _key(name, margin), "test_feasible_flat")


@pytest.mark.parametrize(("name", "margin"), CASES)
def test_avoiding(name, margin):
    poses = _poses(name, margin)
    _, pack = _packs(name, margin)
    gcs = _gcs(len(poses))
    got = _avoid(_core.avoiding_range, poses, pack, gcs)
    got_all = _avoid(_core.avoiding_range, poses, pack, np.full(len(poses), -1, dtype=np.int64))
    one = np.array([_core.avoiding_one(p, pack, int(g) % 8)
                    for p, g in zip(poses[:300], gcs[:300], strict=True)])
    # avoiding_one is avoiding_range of one pose and GC.
    g1 = (gcs[:300] % 8).astype(np.int64)
    ref1 = _avoid(_core.avoiding_range, poses[:300], pack, g1)
    assert np.array_equal(one[:, 0], ref1[2])
    assert np.array_equal(one[:, 1], ref1[1][np.arange(300), g1], equal_nan=True)
    check_digest(digest(*got, *got_all, one), AVOID_DIGEST, _key(name, margin), "test_avoiding")


@pytest.mark.parametrize(("name", "margin"), CASES)
def test_capability(name, margin):
    poses = _poses(name, margin)
    _, pack = _packs(name, margin)
    got = _capability(_core.capability_range, poses, pack)
    check_digest(digest(*got), CAPABILITY_DIGEST, _key(name, margin), "test_capability")


def test_strided_inputs():
    arm = ARMS["iiwa14"]
    poses = pose_set(arm, 5, 40)
    pack, apack = feasible_pack(arm), avoidance_pack(arm)
    wide = np.zeros((40, 4, 8))
    wide[:, :, ::2] = poses
    strided = wide[:, :, ::2]
    fortran = np.asfortranarray(poses[3])
    for a, b in ((_core.feasible_flat(fortran, pack, 0, 2), _core.feasible_flat(poses[3], pack, 0, 2)),
                 (_core.feasible_flat(poses[3], np.repeat(pack, 2)[::2], 0, 2),
                  _core.feasible_flat(poses[3], pack, 0, 2))):
        _same(a, b)
    _same(_avoid(_core.avoiding_range, strided, apack, _gcs(40)),
          _avoid(_core.avoiding_range, poses, apack, _gcs(40)))
    _same(_capability(_core.capability_range, strided, apack),
          _capability(_core.capability_range, poses, apack))
    for i in range(40):
        assert np.array_equal(_core.avoiding_one(strided[i], apack, i % 8),
                              _core.avoiding_one(poses[i], apack, i % 8), equal_nan=True)


def test_shape_errors():
    arm = ARMS["iiwa14"]
    pack, apack = feasible_pack(arm), avoidance_pack(arm)
    pose = np.eye(4)
    with pytest.raises(ValueError, match="pose"):
        _core.feasible_flat(np.eye(3), pack, 0, 2)
    with pytest.raises(ValueError, match="pack"):
        _core.feasible_flat(pose, pack[:100], 0, 2)
    with pytest.raises(ValueError, match="g_lo"):
        _core.feasible_flat(pose, pack, 1, 3)
    with pytest.raises(ValueError, match="pack"):
        _core.avoiding_one(pose, pack, 0)  # no mid-range rotations
    with pytest.raises(ValueError, match="gc"):
        _core.avoiding_one(pose, apack, 8)
    poses = np.broadcast_to(pose, (3, 4, 4))
    with pytest.raises(ValueError, match="psi_star"):
        _core.avoiding_range(poses, apack, np.zeros(3, dtype=np.int64), np.empty((3, 7)), np.empty((3, 8)),
                             np.empty(3, dtype=np.int64))
    with pytest.raises(ValueError, match="gcs"):
        _core.avoiding_range(poses, apack, np.full(3, 9, dtype=np.int64), np.empty((3, 8)), np.empty((3, 8)),
                             np.empty(3, dtype=np.int64))
    with pytest.raises(ValueError, match="value"):
        _core.capability_range(poses, apack, np.empty((3, 8), dtype=np.int64), np.empty((3, 8)),
                               np.empty((3, 8)), np.empty((2, 8)))
