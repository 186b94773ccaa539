"""The native IK kernels (cpp/ik.hpp through armangle._core) against SHA-256 digests recorded
from the numba kernels they replaced, on which they were equal bit for bit.

Inputs (tests/native_cases.py): 2,000 poses per arm (iiwa14, zhou2015, and iiwa14 with
equal links and base and tool transforms), 55 % from random in-limit joints, a third with
joints at or within 1e-12..1e-6 of the singular set (theta_2 or theta_6 at 0 or pi, theta_4
at 0, joints on limits, at +-pi), the rest malformed or unreachable. Each pose is solved for
all 8 GCs at fixed arm angles (psi = +-pi among them) and at its own singular arm angles
(exactly, and 5e-15 and 1e-13 off), without seeds and with seeds (random and near the
solution), under the arm's limits and under limits wider than 2 pi (the representative
choice); every output (q, status, within) is digested, and FK of 10,000 joint vectors per
arm. Also the one-pose entries and IK from computed planes against the batch entry, strided
inputs and the bindings' errors."""

from __future__ import annotations

import numpy as np
import pytest

from armangle import _core
from armangle.arm.kinematics import arm_pack, joint_args
from armangle.arm.plane import arm_plane
from armangle.arm.window import WINDOW_BIT, window_poses
from armangle.robots import JointLimits

from .native_cases import arms, check_digest, digest, pose_set, singular_joints

N = 2000
N_FK = 10_000
ALL = np.arange(8, dtype=np.int64)
FIXED_PSI = (-np.pi, np.pi, 0.0, 0.4, -1.9, 2.6)

#: SHA-256 of the native results (native_cases.digest), per arm and limit set. Changed on
#: purpose by cpp/ik.hpp settle_onto_limits (the joints computed a little past a limit, by up to
#: 1e-12 rad, or by up to 1e-12 / |sin theta_2| rad on a side near singular, now on the limit
#: exactly): the entries of those joints and their within flags differ from the numba IK's;
#: the others are unchanged (a first form of the rule was checked bit for bit against numba's
#: results settled by a numpy copy of it, before numba went; the final bounds only recorded).
IK_DIGEST = {
    "iiwa14-own": "82e3c903fa2b53f6fcda7dd430bb33f08a4d0910c12efca6904657f549726267",
    "iiwa14-wide": "2dd234e410193adc62d1bacb8d315dd5e31a92e71ec2462f9e59c8176ef6fdc7",
    "zhou2015-own": "b91b2d5745d046ed01e5d5f20639be56b37434a197658e51cf4f385293fc7415",
    "zhou2015-wide": "3f81ac6c0a2a1f2c620bf3201fbdf534a6b78519acfd318cf1ed1066a4f6eb07",
    "equal-own": "a5ce5fa7967b06127a61a7bb6fdfb2818b7063877206ab3f5dd247169c22e466",
    "equal-wide": "9d4fc1f8ba375874d4606ea8a6c83ea711994f7c2b8415a12783eac31ec176c6",
}
FK_DIGEST = {
    "iiwa14": "3c37cd2cbdd3844436efd4944690f289d8c50a178bda37c54a359cf5842408ee",
    "zhou2015": "873f92e9eb9741be2064bbd1dc1344738a24700e5b053373d54a49f33cb8a45d",
    "equal": "411df9ac723b1d0bb23109e269a471a6145661d02b05b8ce694bb3d19e463c24",
}

ARMS = arms()


def _wide(arm):
    """Limits wider than 2 pi on joints 1, 3, 5 and 7 (several representatives in the arc)."""
    lo, hi = arm.lower.copy(), arm.upper.copy()
    for j in (0, 2, 4, 6):
        lo[j], hi[j] = -4.0, 3.5
    return JointLimits(lo, hi)


def _entries(arm, seed):
    """Poses (n, 4, 4), and entries (pose index, psi): each pose at the fixed arm angles and
    at its singular arm angles (exactly and just off)."""
    poses = pose_set(arm, seed, N)
    sing = arm_plane(arm, poses).singular.reshape(len(poses), -1)
    idx, psi = [], []
    for i in range(len(poses)):
        pts = [float(p) for p in sing[i] if np.isfinite(p)]
        for a in [*FIXED_PSI, *pts, *(p + 5e-15 for p in pts), *(p - 1e-13 for p in pts)]:
            idx.append(i)
            psi.append(a)
    return poses, np.array(idx, dtype=np.int64), np.array(psi)


def _seeds(arm, m, seed):
    """DH-angle seeds (m, 7): random ones, a quarter of them near mid-range."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(arm.lower, arm.upper, size=(m, 7))
    q[::4] = 0.5 * (arm.lower + arm.upper) + rng.normal(scale=1e-3, size=(len(q[::4]), 7))
    return np.ascontiguousarray(arm.dh_from_joints(q))


def _native_ik(poses, idx, psi, gcs, pack, seeds, has_seed):
    m = len(psi)
    q, st, w = np.empty((m, len(gcs), 7)), np.empty(m, np.int8), np.empty((m, len(gcs)), bool)
    _core.ik_packed(poses, idx, psi, gcs, pack, seeds, has_seed, q, st, w, 0, m)
    return q, st, w


def _same(a, b):
    for x, y in zip(a, b, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape
        nan = np.isnan(x) & np.isnan(y) if x.dtype.kind == "f" else False
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f"{np.sum(~((x == y) | nan))} differ"


def test_constants():
    c = _core.ik_constants()
    from armangle.arm.configurations import GC_SIGNS
    assert c["GC_SIGNS"] == [tuple(int(v) for v in r) for r in GC_SIGNS]
    from armangle.arm import kinematics
    assert (c["NEAR_SINGULAR"], c["LIMIT_TOL"], c["SPLIT_TOL"]) == (
        kinematics.NEAR_SINGULAR, kinematics.LIMIT_TOL, kinematics.SPLIT_TOL)
    assert len(arm_pack(ARMS["iiwa14"])) == c["PACK_SIZE"]


@pytest.mark.parametrize("name", list(ARMS))
@pytest.mark.parametrize("limits", ["own", "wide"])
def test_ik_packed(name, limits):
    """All 8 GCs of 2,000 poses at ~8 arm angles each, unseeded and seeded."""
    arm = ARMS[name]
    lim = None if limits == "own" else _wide(arm)
    pack = arm_pack(arm, lim)
    poses, idx, psi = _entries(arm, 11 + len(name))
    no_seed = np.zeros((1, 7))
    seeds = _seeds(arm, len(psi), 5)
    # near the unseeded solution of GC 0: the seeded split then moves little
    base = _native_ik(poses, idx, psi, ALL, pack, no_seed, False)
    solved = np.isfinite(base[0][:, 0])
    near = arm.dh_from_joints(np.nan_to_num(base[0][:, 0])) + 1e-3
    near = np.ascontiguousarray(np.where(solved, near, seeds))
    runs = [(no_seed, False), (seeds, True), (near, True)]
    outs = [_native_ik(poses, idx, psi, ALL, pack, s, h) for s, h in runs]
    _same(outs[0], base)
    # entries out of pose order (the plane recomputed at every change of pose)
    perm = np.random.default_rng(3).permutation(len(psi))
    shuffled = _native_ik(poses, idx[perm], psi[perm], ALL, pack, no_seed, False)
    _same(shuffled, tuple(o[perm] for o in base))
    # fewer GCs (one GC4 only): the same rows
    for gcs in (np.array([5], np.int64), np.array([0, 3], np.int64), np.array([6, 2, 6], np.int64)):
        _same(_native_ik(poses, idx, psi, gcs, pack, no_seed, False),
              (base[0][:, gcs], base[1], base[2][:, gcs]))
    assert (base[1] != 0).any() and (base[1] == 0).mean() > 0.5
    # the seeds pick other splits at some singular entries (the seeded branch runs)
    assert (np.nan_to_num(outs[1][0]) != np.nan_to_num(base[0])).any(axis=(1, 2)).sum() > 20
    check_digest(digest(*outs[0], *outs[1], *outs[2]), IK_DIGEST, f"{name}-{limits}", "test_ik_packed")


@pytest.mark.parametrize("name", list(ARMS))
def test_ik_single_and_poses(name):
    """The one-pose entry (every GC as an array and each as an int) and ik_poses equal the
    batch entry at every pose."""
    arm = ARMS[name]
    pack = arm_pack(arm)
    poses, idx, psi = _entries(arm, 21)
    keep = np.random.default_rng(1).choice(len(psi), 1500, replace=False)
    idx, psi = idx[keep], psi[keep]
    batch = _native_ik(poses, idx, psi, ALL, pack, np.zeros((1, 7)), False)
    _same(_core.ik_poses(poses, idx, psi, ALL, pack, np.zeros((1, 7)), False), batch)
    window = np.zeros(len(poses), dtype=bool)
    window[window_poses(arm, poses)] = True
    assert window.any()
    for k in range(len(psi)):
        pose = poses[idx[k]]
        q, st, w = _core.ik_single(pose, float(psi[k]), ALL, pack)
        # a pose in the elbow window has WINDOW_BIT in its status (the wrapper's cue), and
        # bend 0's joints, the batch kernel's
        assert bool(st & WINDOW_BIT) == window[idx[k]]
        st &= ~WINDOW_BIT
        _same((q, np.int8(st), w), (batch[0][k], batch[1][k], batch[2][k]))
        g = k % 8
        q1, st1, w1 = _core.ik_single(pose, float(psi[k]), g, pack)
        assert q1.shape == (7,) and w1.shape == () and st1 & ~WINDOW_BIT == st
        _same((q1, w1), (batch[0][k, g], batch[2][k, g]))


@pytest.mark.parametrize("name", list(ARMS))
def test_one_call_entries(name):
    """ik_one / fk_one (the one-call path of armangle.ik, ik_all, fk) equal the batch entry bit
    for bit at every solvable entry, build IKSolutions sharing read-only constants, and return
    None for every call they leave to the general path."""
    from armangle.arm.configurations import GCS
    from armangle.arm.kinematics import IKSolutions
    arm = ARMS[name]
    fresh = arms()[name]  # no pack cached on it yet
    assert _core.ik_one(fresh, np.eye(4), 0.0) is None and _core.fk_one(fresh, np.zeros(7)) is None
    pack = arm_pack(arm)
    poses, idx, psi = _entries(arm, 23)
    keep = np.random.default_rng(2).choice(len(psi), 1200, replace=False)
    idx, psi = idx[keep], psi[keep]
    q, st, w = _native_ik(poses, idx, psi, ALL, pack, np.zeros((1, 7)), False)
    ok = 0
    window = np.zeros(len(poses), dtype=bool)
    window[window_poses(arm, poses)] = True
    for k in range(len(psi)):
        pose, a, g = poses[idx[k]], float(psi[k]), k % 8
        every, one = _core.ik_one(arm, pose, a), _core.ik_one(arm, pose, a, GCS[g])
        if st[k] != 0 or window[idx[k]]:  # the elbow window goes to the general path too
            assert every is None and one is None
            continue
        ok += 1
        assert type(every) is IKSolutions and type(one) is IKSolutions
        _same((every.q, every.within_limits), (q[k], w[k]))
        _same((one.q, one.within_limits), (q[k, g], w[k, g]))
        assert every.valid.all() and every.valid.shape == (8,) and one.valid.shape == () and one.valid
        assert every.status == 0 and one.status == 0 and every.status.dtype == np.int8
        for shared in (one.valid, one.within_limits, one.status, every.valid, every.within_limits):
            assert not shared.flags.writeable
    assert ok > 500
    # the public calls on the one-call path equal their general path (limits given) bit for bit
    import armangle
    for k in np.flatnonzero(st == 0)[:40]:
        pose, a, g = poses[idx[k]], float(psi[k]), GCS[k % 8]
        _same(armangle.ik(arm, pose, a, g), armangle.ik(arm, pose, a, g, limits=arm.joint_limits))
        _same(armangle.ik_all(arm, pose, a), armangle.ik_all(arm, pose, a, limits=arm.joint_limits))
    pose, a = poses[idx[np.flatnonzero(st == 0)[0]]], 0.3
    assert _core.ik_one(arm, pose, a) is not None
    plus = (1, 1, 1)
    bad_calls = [(p, a, plus) for p in (pose.tolist(), pose.astype(np.float32), pose[:3])]
    bad_calls += [(pose, x, plus) for x in (np.nan, np.inf, "0", np.float32(a))]
    bad_calls += [(pose, a, g) for g in ((1.0, 1, 1), [1, 1, 1], (1, 0, 1), (1, 1), None,
                                         (np.int64(1), 1, 1), (2**70, 1, 1))]
    for bad_pose, bad_psi, bad_gc in bad_calls:
        assert _core.ik_one(arm, bad_pose, bad_psi, bad_gc) is None
    qs = np.random.default_rng(4).uniform(arm.lower, arm.upper, size=(50, 7))
    fk = _core.fk_packed(qs, pack)
    for i in range(len(qs)):
        _same((_core.fk_one(arm, qs[i]),), (fk[i],))
    inf = np.where(np.arange(7) == 2, np.inf, qs[0])
    for bad in (qs[0].tolist(), qs[0, :6], qs[0].astype(np.float32), inf):
        assert _core.fk_one(arm, bad) is None
    with pytest.raises(TypeError):
        _core.ik_one(arm, pose)


@pytest.mark.parametrize("name", list(ARMS))
def test_ik_from_planes(name):
    arm = ARMS[name]
    poses, idx, psi = _entries(arm, 31)
    plane = arm_plane(arm, poses)
    f = np.ascontiguousarray
    arrays = (f(plane.coefficients), f(plane.split_coefficients), f(plane.singular), f(plane.degenerate),
              f(plane.theta4), f(plane.status))
    for lim in (None, _wide(arm)):
        ja = joint_args(arm, lim)
        seeds = _seeds(arm, len(psi), 9)
        for s, h in ((np.zeros((1, 7)), False), (seeds, True)):
            got = _core.ik_from_planes(*arrays, idx, psi, ALL, *ja, s, h)
            _same(got, _native_ik(poses, idx, psi, ALL, arm_pack(arm, lim), s, h))


@pytest.mark.parametrize("name", list(ARMS))
def test_fk(name):
    """FK of 10,000 joint vectors (in limits, near the singular set, large, non-finite)."""
    arm = ARMS[name]
    rng = np.random.default_rng(41)
    n_sing = N_FK // 3
    q = np.concatenate([rng.uniform(arm.lower, arm.upper, size=(N_FK - n_sing - 20, 7)),
                        singular_joints(arm, rng, n_sing), rng.uniform(-1e3, 1e3, size=(20, 7))])
    pack = arm_pack(arm)
    got = _core.fk_packed(q, pack)
    assert got.shape == (N_FK, 4, 4)
    for i in range(0, N_FK, 7):
        _same((_core.fk_single(q[i], pack),), (got[i],))
    bad = q[0].copy()
    bad[3] = np.nan
    assert _core.fk_single(bad, pack) is None
    bad[3] = np.inf
    assert _core.fk_single(bad, pack) is None
    check_digest(digest(got), FK_DIGEST, name, "test_fk")


def test_strided_inputs():
    """Non-contiguous and Fortran-ordered inputs give the contiguous copies' results."""
    arm = ARMS["iiwa14"]
    pack = arm_pack(arm)
    poses, idx, psi = _entries(arm, 51)
    poses, idx, psi = poses[:200], idx[idx < 200], psi[idx < 200]
    base = _native_ik(poses, idx, psi, ALL, pack, np.zeros((1, 7)), False)
    fortran = np.asfortranarray(poses)
    wide_psi = np.repeat(psi, 3)[::3]
    wide_idx = np.repeat(idx, 2)[::2]
    gcs = np.repeat(ALL, 2)[::2]
    wide_pack = np.repeat(pack, 2)[::2]
    _same(_native_ik(fortran, wide_idx, wide_psi, gcs, wide_pack, np.zeros((1, 7)), False), base)
    # outputs of any strides too
    m = len(psi)
    q, st, w = np.empty((m, 8, 14))[:, :, ::2], np.empty(2 * m, np.int8)[::2], np.empty((8, m), bool).T
    _core.ik_packed(poses, idx, psi, ALL, pack, np.zeros((1, 7)), False, q, st, w, 0, m)
    _same((q, st, w), base)
    for k in range(0, m, 17):
        p = fortran[idx[k]]
        assert not p.flags.c_contiguous
        _same(_core.ik_single(p, psi[k], ALL, wide_pack)[::2], (base[0][k], base[2][k]))
    qs = np.random.default_rng(2).uniform(arm.lower, arm.upper, size=(50, 7))
    ref = _core.fk_packed(qs, pack)
    _same((_core.fk_packed(np.asfortranarray(qs), pack),), (ref,))
    _same((_core.fk_packed(np.repeat(qs, 2, axis=1)[:, ::2], wide_pack),), (ref,))
    for i in range(50):
        row_f = np.asfortranarray(qs)[i]
        strided = np.repeat(qs[i], 2)[::2]
        _same((_core.fk_single(row_f, pack),), (ref[i],))
        _same((_core.fk_single(strided, wide_pack),), (ref[i],))
    assert _core.fk_single(np.full(14, 0.3)[::2], pack) is not None


def test_not_taken_and_errors():
    arm = ARMS["iiwa14"]
    pack = arm_pack(arm)
    pose = np.eye(4)
    pose[:3, 3] = (0.3, 0.1, 0.6)
    # arguments the one-pose entries leave to the general path
    assert _core.fk_single([0.1] * 7, pack) is None
    assert _core.fk_single(np.zeros(7, np.float32), pack) is None
    assert _core.fk_single(np.zeros(6), pack) is None
    assert _core.ik_single(pose.tolist(), 0.1, 0, pack) is None
    assert _core.ik_single(pose[:3], 0.1, 0, pack) is None
    assert _core.ik_single(pose, np.array([0.1]), 0, pack) is None
    assert _core.ik_single(pose, float("nan"), 0, pack) is None
    assert _core.ik_single(pose, 10**400, 0, pack) is None
    assert _core.ik_single(pose, 1, 0, pack) is not None
    with pytest.raises(ValueError, match="pack"):
        _core.fk_single(np.zeros(7), pack[:-1])
    with pytest.raises(ValueError, match="pack"):
        _core.ik_single(pose, 0.1, 0, pack[:-1])
    with pytest.raises(ValueError, match="gcs"):
        _core.ik_single(pose, 0.1, 8, pack)
    with pytest.raises(ValueError, match="gcs"):
        _core.ik_single(pose, 0.1, np.array([0, 1], np.int32), pack)
    poses = pose[None].repeat(3, 0)
    idx, psi = np.array([0, 1, 2]), np.zeros(3)
    seed = np.zeros((1, 7))

    def call(poses=poses, idx=idx, psi=psi, gcs=ALL, pack=pack, seed=seed, has_seed=False, m=3, first=0,
             stop=3, g=8):
        q, st, w = np.empty((m, g, 7)), np.empty(m, np.int8), np.empty((m, g), bool)
        _core.ik_packed(poses, idx, psi, gcs, pack, seed, has_seed, q, st, w, first, stop)

    call()
    for kw, what in [(dict(poses=poses[:, :3]), "pose"), (dict(idx=idx[:2]), "pose_idx"),
                     (dict(idx=np.array([0, 1, 3])), "pose_idx"),
                     (dict(gcs=np.array([0, 1, 2, 3, 4, 5, 6, 9])), "gcs"),
                     (dict(pack=pack[:100]), "pack"), (dict(has_seed=True), "seed"), (dict(m=4), "q"),
                     (dict(stop=4), "first"), (dict(g=7), "q")]:
        with pytest.raises(ValueError, match=what):
            call(**kw)
    with pytest.raises(TypeError):  # an output of the wrong dtype is not converted behind the caller's back
        _core.ik_packed(poses, idx, psi, ALL, pack, seed, False, np.empty((3, 8, 7), np.float32),
                        np.empty(3, np.int8), np.empty((3, 8), bool), 0, 3)
    with pytest.raises(ValueError, match="q"):
        _core.fk_packed(np.zeros((3, 6)), pack)
    plane = arm_plane(arm, poses)
    ja = joint_args(arm)
    f = np.ascontiguousarray
    arrays = [f(plane.coefficients), f(plane.split_coefficients), f(plane.singular), f(plane.degenerate),
              f(plane.theta4), f(plane.status)]
    _core.ik_from_planes(*arrays, idx, psi, ALL, *ja, seed, False)
    with pytest.raises(ValueError, match="plane_idx"):
        _core.ik_from_planes(*arrays, np.array([0, 5, 1]), psi, ALL, *ja, seed, False)
    bad = list(arrays)
    bad[2] = bad[2][:2]
    with pytest.raises(ValueError, match="sing"):
        _core.ik_from_planes(*bad, idx, psi, ALL, *ja, seed, False)
    with pytest.raises(ValueError, match="lower"):
        _core.ik_from_planes(*arrays, idx, psi, ALL, ja[0], ja[1], ja[2][:6], *ja[3:], seed, False)


def test_public_entries_strided_and_single():
    """armangle.fk / arm_angles_from_joints take joint vectors of any strides (a strided view,
    a row of a Fortran-ordered array), and the one-pose IK path equals the batch path."""
    import armangle
    from armangle.arm.kinematics import arm_angles_from_joints

    arm = ARMS["iiwa14"]
    q = np.full(14, 0.3)[::2]
    assert not q.flags.c_contiguous
    _same((armangle.fk(arm, q),), (armangle.fk(arm, q.copy()),))
    _same(arm_angles_from_joints(arm, q), arm_angles_from_joints(arm, q.copy()))
    rows = np.asfortranarray(np.random.default_rng(4).uniform(arm.lower, arm.upper, size=(6, 7)))
    for row in rows:
        assert not row.flags.c_contiguous
        _same((armangle.fk(arm, row),), (armangle.fk(arm, row.copy()),))
        _same(arm_angles_from_joints(arm, row), arm_angles_from_joints(arm, row.copy()))
    _same((armangle.fk(arm, rows),), (armangle.fk(arm, np.ascontiguousarray(rows)),))
    _same(arm_angles_from_joints(arm, rows), arm_angles_from_joints(arm, np.ascontiguousarray(rows)))
    wide = np.full((3, 14), 0.3)[:, ::2]
    _same((armangle.fk(arm, wide),), (armangle.fk(arm, np.ascontiguousarray(wide)),))
    poses = armangle.fk(arm, rows)
    for pose, psi in zip(poses, (0.3, -np.pi, np.pi, 0.0, 2, -1.2), strict=True):
        for gc in ((1, 1, 1), (-1, 1, -1), (1, -1, 1)):
            one = armangle.ik(arm, pose, psi, gc)
            general = armangle.ik(arm, pose, psi, gc, limits=arm.joint_limits)  # the batch path
            for a, b in zip(one, general, strict=True):
                _same((a,), (b,))
            _same(tuple(armangle.ik(arm, np.asfortranarray(pose), psi, gc)), tuple(one))
        every = armangle.ik_all(arm, pose, psi)
        general = armangle.ik_all(arm, pose, psi, limits=arm.joint_limits)
        for a, b in zip(every, general, strict=True):
            _same((a,), (b,))
