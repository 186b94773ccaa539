"""The native nearest-solution kernels (cpp/nearest.hpp, seeds.hpp, track.hpp through
armangle._core) against SHA-256 digests recorded from the numba kernels they replaced, on
which they were equal bit for bit: the batch search (nearest_range, then own_seeds) and the
one-call search (nearest_packed) on 1,200 (pose, seed) pairs per arm, seeds 0.01 and 0.1 rad
off the pose's joints and from another random pose (a third of the joints at or near
theta_2 / theta_6 = 0 or pi, theta_4 = 0, a limit or +-pi), plus seeds that solve their pose,
non-finite seeds and malformed poses; ik_nearest's answers on them; and the nearest-step walk
(walk_nearest) on straight-line paths. Also the bindings' shape errors and strided inputs."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import _core
from armangle.arm.kinematics import arm_pack
from armangle.arm.nearest import _pack
from armangle.arm.window import window_poses

from .helpers import line_path
from .native_cases import arms, bad_poses, check_digest, digest, poses_from_joints, singular_joints

N = 1200
ARMS = arms()
NAMES = ["iiwa14", "zhou2015", "equal"]

#: SHA-256 of the native results (native_cases.digest), per arm.
RANGE_DIGEST = {
    "iiwa14": "99d2f52b1794931121b779659ffc4d4ce5f1767d9972b16490fbb3b37840887f",
    "zhou2015": "ef5726f29055e86f49c6b177f624cbc4369c9169bd0fe03f14942f8e3617c6cf",
    "equal": "be124a8cdf54895ffefc202cd5b5e3a4cf2747e3b9de70e197cf5d78860981b2",
}
PACKED_DIGEST = {
    "iiwa14": "a0cfbfcca24325114614f9be81d65cdc4dc0eafd0351e7f36ddd56678be3364b",
    "zhou2015": "727612d0480d9c6c7f586d865f60027e712104370421b09ffb76e623cc9328c4",
    "equal": "08c37a85840385008fe90fc3f7c96c92d61c462f0220bd3631e7564cfbd6b5b1",
}
#: ik_nearest's answers. Recorded again for the lazy certified search (cpp/certified.hpp): against
#: the search before it, the same pairs found and the same GCs; 577, 528 and 539 of the 1,296
#: answers per arm moved (by at most 7.6e-4 rad in a joint), never farther by more than 1.5e-15
#: rad, nearer by at most 9.8e-10 (within the gaps), except two: iiwa14 pair 1221 (theta_2 =
#: 1e-10) 1.08e-3 -> 9.3e-6 rad, a solution at an arm angle 9e-13 past its set's end (in the
#: limits, FK to 1e-12) that the old search had bounded out, and zhou2015 pair 1003 1.7e-11
#: nearer (joint 4 on its limit: LIMIT_TOL settling).
ANSWER_DIGEST = {
    "iiwa14": "b476ec87d8462f490b7d7ad68156f8305d8463c7a55c86adc8d508d39f4be876",
    "zhou2015": "5ddbd6d67e69e5831ca6f79122b5f0c7696d4eab5a368b9e2d2951ae3a54f4e7",
    "equal": "bd1b8ea06bcd3c8f450f1b9f1c4989e32a0f0aca0e960fa059a1ceccc5e466bd",
}
WALK_DIGEST = {
    "iiwa14": "3db7ee3e4f2946db01029934d0a961b1441ca595609ef5054254fd0a1c5d8b20",
    "zhou2015": "775dc800e6b412a03c99bd431e021a0230b08455e44b1e72a37fdea76c9115bd",
    "equal": "dc043d0a5005b319da70bbf08fb86ebf8080f2fac856827441973ab937c7a18e",
}


def _pairs(name):
    """(poses (m, 4, 4), seeds (m, 7)): N pairs with seeds 0.01 rad, 0.1 rad off the pose's joints
    and from another pose, then seeds equal to the joints, non-finite seeds and bad poses."""
    arm = ARMS[name]
    rng = np.random.default_rng(400 + NAMES.index(name))
    q = np.concatenate([rng.uniform(arm.lower, arm.upper, size=(N - N // 3, 7)),
                        singular_joints(arm, rng, N // 3)])
    q = q[rng.permutation(N)]
    poses = poses_from_joints(arm, q)
    direction = rng.normal(size=(N, 7))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    kind = np.arange(N) % 3
    seeds = np.where((kind == 0)[:, None], q + 0.01 * direction,
                     np.where((kind == 1)[:, None], q + 0.1 * direction, q[rng.permutation(N)]))
    own = q[:60]
    nonfinite = q[60:70].copy()
    nonfinite[np.arange(10), np.arange(10) % 7] = np.nan
    nonfinite[5:, 2] = np.inf
    bad = bad_poses(arm, rng, poses[100:136])
    poses = np.concatenate([poses, poses[:60], poses[60:70], bad])
    seeds = np.concatenate([seeds, own, nonfinite, seeds[100:136]])
    return np.ascontiguousarray(poses), np.ascontiguousarray(seeds)


def _range(name, poses, seeds):
    """nearest_range then own_seeds over all pairs with finite seeds: (q, gc, psi, d2)."""
    arm = ARMS[name]
    ok = np.isfinite(seeds).all(axis=1)
    poses, seeds = np.ascontiguousarray(poses[ok]), np.ascontiguousarray(seeds[ok])
    dh = np.ascontiguousarray(arm.dh_from_joints(seeds))
    n = len(poses)
    q, gc, psi, d2 = np.empty((n, 7)), np.empty(n, dtype=np.int64), np.empty(n), np.empty(n)
    pack = _pack(arm)
    _core.nearest_range(poses, seeds, dh, pack, np.inf, q, gc, psi, d2, 0, n)
    _core.own_seeds(poses, seeds, dh, pack, q, gc, psi, d2)
    return q, gc, psi, d2


def _packed(fn, name, poses, seeds, max_d2=np.inf):
    pack = _pack(ARMS[name])
    rows = [fn(p, s, pack, max_d2) for p, s in zip(poses, seeds, strict=True)]
    return (np.array([r[0] for r in rows]), np.array([r[1] for r in rows], dtype=np.int64),
            np.array([r[2] for r in rows]), np.array([r[3] for r in rows]))


def _same(a, b):
    for x, y in zip(a, b, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.shape == y.shape
        assert np.array_equal(x, y, equal_nan=True)


def test_constants():
    assert _core.SEED_TOL == 1e-12


@pytest.mark.parametrize("name", NAMES)
def test_nearest_range(name):
    poses, seeds = _pairs(name)
    got = _range(name, poses, seeds)
    assert (got[1] >= 0).mean() > 0.5
    check_digest(digest(*got), RANGE_DIGEST, name, "test_nearest_range")


@pytest.mark.parametrize("name", NAMES)
def test_nearest_packed(name):
    poses, seeds = _pairs(name)
    got = _packed(_core.nearest_packed, name, poses, seeds)
    assert (got[1][N + 60:N + 70] == -2).all()
    # The one-call search is the batch's arithmetic.
    ok = np.isfinite(seeds).all(axis=1)
    _same([g[ok] for g in got], _range(name, poses, seeds))
    check_digest(digest(*got), PACKED_DIGEST, name, "test_nearest_packed")


@pytest.mark.parametrize("name", NAMES)
def test_ik_nearest_answers(name):
    arm = ARMS[name]
    poses, seeds = _pairs(name)
    ok = np.isfinite(seeds).all(axis=1)
    res = armangle.ik_nearest(arm, poses[ok], seeds[ok])
    # ik_nearest is the certified search (cpp/certified.hpp), no longer nearest_range: it
    # finds what the grid search found, and is never farther than it by more than its gap.
    q, gc, psi, d2 = _range(name, poses, seeds)
    found = gc >= 0
    # in the elbow window the sets are the union over bends (armangle.arm.window), which holds
    # bend 0's, the grid search's: there it may find more, never less
    window = np.zeros(len(found), dtype=bool)
    window[window_poses(arm, poses[ok])] = True
    assert window.any()
    assert np.array_equal(res.found[~window], found[~window]) and (res.found | ~found).all()
    assert (res.distance[found] <= np.sqrt(d2[found]) + res.gap[found] + 1e-12).all()
    # The one-pose fast path gives the batch's answers.
    for i in range(0, N, 37):
        if not res.found[i]:
            continue
        one = armangle.ik_nearest(arm, poses[i], seeds[i])
        assert np.array_equal(one.q, res.q[i]) and one.arm_angle == res.arm_angle[i]
        assert tuple(one.gc) == tuple(res.gc[i]) and one.distance == res.distance[i] and one.gap == res.gap[i]
    check_digest(digest(res.q, res.gc, res.arm_angle, res.distance, res.found, res.status, res.gap),
                 ANSWER_DIGEST, name, "test_ik_nearest_answers")


def _walks(name):
    """walk_nearest on straight-line paths from four start joints: (q, psi, gc, reached) stacked."""
    arm = ARMS[name]
    rng = np.random.default_rng(90 + NAMES.index(name))
    outs = []
    for w in range(4):
        q0 = rng.uniform(arm.lower, arm.upper) * 0.8
        if w == 3:
            q0[1] = arm.joint_sign[1] * (1e-9 - arm.joint_offset[1])  # theta_2 near 0
        path = line_path(arm, q0, rng.normal(size=3) * 0.1, 40)
        stack = np.ascontiguousarray(path.reshape(-1, 4, 4))
        step = np.full(7, 0.05 if w < 2 else 0.2)
        q, psi, gc = np.full((40, 7), np.nan), np.full(40, np.nan), np.full(40, -9, dtype=np.int64)
        f = np.ascontiguousarray
        lo, hi = f(arm.joint_limits.lower, dtype=float), f(arm.joint_limits.upper, dtype=float)
        sign, off = f(arm.joint_sign, dtype=float), f(arm.joint_offset, dtype=float)
        k = _core.walk_nearest(stack, f(q0), step, sign, off, lo, hi, arm_pack(arm), q, psi, gc)
        outs.append((q, psi, gc, np.array([k])))
    return [np.concatenate([o[i] for o in outs]) for i in range(4)]


@pytest.mark.parametrize("name", NAMES)
def test_walk_nearest(name):
    got = _walks(name)
    assert got[3].max() > 0
    check_digest(digest(*got), WALK_DIGEST, name, "test_walk_nearest")


def test_strided_inputs():
    name = "iiwa14"
    arm = ARMS[name]
    poses, seeds = _pairs(name)
    poses, seeds = poses[:30], seeds[:30]
    dh = arm.dh_from_joints(seeds)
    pack = _pack(arm)

    def run(p, s, d):
        q, gc, psi, d2 = np.empty((30, 7)), np.empty(30, dtype=np.int64), np.empty(30), np.empty(30)
        _core.nearest_range(p, s, d, pack, np.inf, q, gc, psi, d2, 0, 30)
        return q, gc, psi, d2

    wide = np.zeros((30, 14))
    wide[:, ::2] = seeds
    wide_dh = np.zeros((30, 14))
    wide_dh[:, ::2] = dh
    _same(run(np.asfortranarray(poses), wide[:, ::2], wide_dh[:, ::2]),
          run(poses, seeds, np.ascontiguousarray(dh)))
    for i in range(30):
        _same(_core.nearest_packed(np.asfortranarray(poses[i]), wide[i, ::2], pack, np.inf),
              _core.nearest_packed(poses[i], seeds[i], pack, np.inf))


def test_shape_errors():
    arm = ARMS["iiwa14"]
    pack = _pack(arm)
    pose = np.eye(4)
    with pytest.raises(ValueError, match="seed_q"):
        _core.nearest_packed(pose, np.zeros(6), pack, np.inf)
    with pytest.raises(ValueError, match="pack"):
        _core.nearest_packed(pose, np.zeros(7), arm_pack(arm), np.inf)
    poses = np.broadcast_to(pose, (3, 4, 4))
    z7 = np.zeros((3, 7))
    with pytest.raises(ValueError, match="gc_out"):
        _core.nearest_range(poses, z7, z7, pack, np.inf, np.empty((3, 7)), np.empty(2, dtype=np.int64),
                            np.empty(3), np.empty(3), 0, 3)
    with pytest.raises(ValueError, match="stop"):
        _core.nearest_range(poses, z7, z7, pack, np.inf, np.empty((3, 7)), np.empty(3, dtype=np.int64),
                            np.empty(3), np.empty(3), 0, 4)
    with pytest.raises(ValueError, match="thetas"):
        _core.own_seeds(poses, z7, np.zeros((3, 6)), pack, np.empty((3, 7)), np.empty(3, dtype=np.int64),
                        np.empty(3), np.empty(3))
    with pytest.raises(ValueError, match="step"):
        _core.walk_nearest(poses, np.zeros(7), np.zeros(6), np.ones(7), np.zeros(7), -np.ones(7), np.ones(7),
                           arm_pack(arm), np.empty((3, 7)), np.empty(3), np.empty(3, dtype=np.int64))
