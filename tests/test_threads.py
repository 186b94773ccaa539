"""Batch calls split over threads inside the native core (cpp/parallel.hpp).

Every threaded entry computes each entry (a pose, or a pose at an arm angle) on its own and
writes only that entry's outputs, so its result must not depend on the thread count or on
where the batch is cut: the results of threads = 1, 2, 3 and 7 are compared bit for bit
(np.array_equal, NaN equal to NaN: no tolerance), on a few thousand poses of both presets
with bad poses mixed in. Python threads calling the same entries at once, on one arm whose
cached packs they share, get the single-threaded answers. Bad thread counts raise.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import armangle
from armangle import _core, presets
from armangle._parallel import THREADS, check_threads
from armangle.arm.feasible import feasible_from_plane, limit_args
from armangle.arm.kinematics import ik_from_plane
from armangle.arm.limit_avoidance import limit_avoiding_arm_angle_batch
from armangle.arm.plane import arm_plane, plane_args
from armangle.collision.free import collision_free_batch_arrays
from armangle.collision.scene import scene_for
from armangle.exceptions import InvalidArgumentError
from armangle.maps.values import block_values, map_bounds, orientations

from .helpers import examples, random_joints

COUNTS = (1, 2, 3, 7)
N_POSES = 3500
PSI_PER_POSE = 5
ARMS = {"iiwa14": presets.iiwa14, "zhou2015": presets.zhou2015}


def _poses(arm, rng, n):
    """n poses: FK of joints within limits (a third near a limit), some at theta_2 = 0 or
    theta_6 = 0 (singular arm angles: the split rule), some at theta_4 = 0 clipped to the
    limits (stretched elbow), and 1% bad: NaN, a skewed rotation, a bad last row, out of reach."""
    q = random_joints(arm, rng, n)
    rows = rng.permutation(n)
    q[rows[:n // 20], 1] = 0.0
    q[rows[n // 20:n // 10], 5] = 0.0
    q[rows[n // 10:n // 8], 3] = np.clip(0.0, arm.lower[3], arm.upper[3])
    poses = armangle.fk(arm, q)
    bad = rows[-n // 100:]
    for k, i in enumerate(bad):
        kind = k % 4
        if kind == 0:
            poses[i, 1, 2] = np.nan
        elif kind == 1:
            poses[i, :3, :3] *= 1.01
        elif kind == 2:
            poses[i, 3, 0] = 0.5
        else:
            poses[i, :3, 3] += 10.0
    return q, poses


@pytest.fixture(scope="module", params=sorted(ARMS))
def case(request):
    arm = ARMS[request.param]()
    rng = np.random.default_rng(2024)
    q, poses = _poses(arm, rng, N_POSES)
    psi = rng.uniform(-np.pi, np.pi, size=PSI_PER_POSE)
    psi_each = rng.uniform(-np.pi, np.pi, size=N_POSES)
    return request.param, arm, q, poses, psi, psi_each


def _block_inputs(arm):
    """40 positions (some out of reach) x 60 orientations: 2,400 pairs for capability_range."""
    bounds = map_bounds(arm)
    rng = np.random.default_rng(7)
    positions = rng.uniform(bounds[:, 0], bounds[:, 1], size=(40, 3))
    return positions, orientations(60)


def _calls(arm, q, poses, psi, psi_each):
    """name -> call(threads) of every public function over a threaded native entry, with the
    entries it splits and the least part a thread takes (cpp/parallel.hpp)."""
    sol_min, pose_min = _core.MIN_SOLUTIONS_PER_THREAD, _core.MIN_POSES_PER_THREAD
    narrow = arm.joint_limits.inward(0.05)
    plane = arm_plane(arm, poses)
    positions, rotations = _block_inputs(arm)
    scene = scene_for(arm)
    return {
        # one GC, every pose at 5 arm angles: consecutive entries share a pose, cut anywhere
        "ik": (lambda t: armangle.ik(arm, poses[:, None], psi, (1, -1, 1), threads=t),
               N_POSES * PSI_PER_POSE, sol_min),
        "ik_all": (lambda t: armangle.ik_all(arm, poses, psi_each, threads=t), N_POSES, sol_min // 8),
        "ik_seed_limits": (lambda t: armangle.ik_all(arm, poses, psi_each, limits=narrow, seed=q, threads=t),
                           N_POSES, sol_min // 8),
        "ik_from_plane": (lambda t: ik_from_plane(arm, plane, psi_each, range(8), threads=t), N_POSES,
                          sol_min // 8),
        "feasible_batch": (lambda t: armangle.feasible_arm_angles_batch(arm, poses, threads=t), N_POSES,
                           pose_min),
        "feasible_margin": (lambda t: armangle.feasible_arm_angles_batch(arm, poses, narrow, 0.05, threads=t),
                            N_POSES,
                            pose_min),
        "feasible_from_plane": (lambda t: feasible_from_plane(arm, plane, narrow, threads=t), N_POSES,
                                pose_min),
        "limit_avoiding": (lambda t: limit_avoiding_arm_angle_batch(arm, poses, threads=t), N_POSES,
                           pose_min),
        "block_values": (lambda t: block_values(arm, positions, rotations, threads=t),
                         len(positions) * len(rotations), pose_min),
        # the covering's batch (~0.1 ms a pose): the first 280 poses (the singular and bad ones are spread
        # over the batch)
        "collision_batch": (lambda t: collision_free_batch_arrays(arm, poses[:280], scene, threads=t), 280,
                            int(_core.collision_constants()["MIN_COLLISION_POSES_PER_THREAD"])),
    }


def _leaves(res):
    if isinstance(res, dict):
        return [res[k] for k in sorted(res)]
    if isinstance(res, tuple):
        return [x for r in res for x in _leaves(r)]
    return [res]


def _assert_same(a, b, what):
    la, lb = _leaves(a), _leaves(b)
    assert len(la) == len(lb), what
    for k, (x, y) in enumerate(zip(la, lb, strict=True)):
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape, (what, k)
        assert np.array_equal(x, y, equal_nan=x.dtype.kind in "fc"), (what, k)


NAMES = ["ik", "ik_all", "ik_seed_limits", "ik_from_plane", "feasible_batch", "feasible_margin",
         "feasible_from_plane", "limit_avoiding", "block_values", "collision_batch"]


@pytest.mark.parametrize("name", NAMES)
def test_results_do_not_depend_on_the_thread_count(case, name):
    arm_name, arm, q, poses, psi, psi_each = case
    call, entries, least = _calls(arm, q, poses, psi, psi_each)[name]
    # Every count is really used: the batch is long enough for 7 parts of the least size.
    assert entries // least >= max(COUNTS), (name, entries, least)
    one = call(1)
    for t in COUNTS[1:]:
        _assert_same(one, call(t), f"{arm_name} {name} threads={t}")


def test_the_batches_hold_bad_poses_and_empty_sets(case):
    """The inputs above reach every kind of result: bad statuses, solutions out of limits,
    empty and non-empty sets."""
    _, arm, _, poses, _, psi_each = case
    sol = armangle.ik_all(arm, poses, psi_each)
    sets = armangle.feasible_arm_angles_batch(arm, poses)
    assert set(np.unique(sol.status)) >= {0, 1, 2, 3, 4}
    assert sol.within_limits.any() and not sol.within_limits[sol.valid].all()
    assert (sets.count == 0).any() and (sets.count > 0).any()


def test_default_and_zero_threads_equal_one_thread(case):
    _, arm, _, poses, _, psi_each = case
    one = armangle.ik_all(arm, poses, psi_each, threads=1)
    for t in (None, 0, np.int64(2), THREADS):
        _assert_same(one, armangle.ik_all(arm, poses, psi_each, threads=t), f"threads={t!r}")
    sets = armangle.feasible_arm_angles_batch(arm, poses[:300], threads=1)
    _assert_same(sets, armangle.feasible_arm_angles_batch(arm, poses[:300]), "feasible default")
    # One pose: the one-call path whatever the count.
    _assert_same(armangle.ik(arm, poses[0], 0.3), armangle.ik(arm, poses[0], 0.3, threads=3), "one pose")


def test_concurrent_python_threads_get_the_single_threaded_answers(case):
    """4 Python threads at once, each on its own part of the inputs, on one fresh arm (equal to
    the case's) whose packs they build and share, each call also split natively (threads=2)."""
    arm_name, arm, q, poses, psi, psi_each = case
    parts = np.array_split(np.arange(N_POSES), 4)

    def calls_of(a, i):
        p = parts[i]
        return _calls(a, q[p], poses[p], psi, psi_each[p])

    names = ["ik", "ik_all", "ik_seed_limits", "feasible_batch", "feasible_margin", "limit_avoiding"]
    expected = [{n: calls_of(arm, i)[n][0](1) for n in names} for i in range(4)]
    positions, rotations = _block_inputs(arm)
    expected_block = block_values(arm, positions, rotations, threads=1)
    shared = ARMS[arm_name]()
    start = threading.Barrier(4)
    got: list[dict[str, object]] = [{} for _ in range(4)]
    errors: list[BaseException] = []

    def work(i):
        try:
            start.wait()
            for _ in range(2):
                calls = calls_of(shared, i)
                for n in names:
                    got[i][n] = calls[n][0](2)
                got[i]["block_values"] = block_values(shared, positions, rotations, threads=2)
        except BaseException as exc:  # re-raised below, in the test's thread
            errors.append(exc)

    workers = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert not errors, errors
    for i in range(4):
        for n in names:
            _assert_same(expected[i][n], got[i][n], f"{arm_name} thread {i} {n}")
        _assert_same(expected_block, got[i]["block_values"], f"{arm_name} thread {i} block_values")


BAD = [-1, -7, 1.5, 2.0, "2", True, np.float64(2.0), [2]]


@pytest.mark.parametrize("bad", BAD, ids=repr)
def test_bad_thread_counts_raise(bad):
    arm = presets.iiwa14()
    pose = armangle.fk(arm, arm.mid_range)
    poses = np.stack([pose, pose])
    plane = arm_plane(arm, poses)
    positions, rotations = np.array([[0.3, 0.0, 0.6]]), orientations(2)
    for call in (
        lambda: armangle.ik(arm, pose, 0.1, threads=bad),
        lambda: armangle.ik(arm, poses, 0.1, threads=bad),
        lambda: armangle.ik_all(arm, pose, 0.1, threads=bad),
        lambda: armangle.ik_all(arm, poses, 0.1, threads=bad),
        lambda: ik_from_plane(arm, plane, 0.1, range(8), threads=bad),
        lambda: armangle.feasible_arm_angles_batch(arm, pose, threads=bad),
        lambda: armangle.feasible_arm_angles_batch(arm, poses, threads=bad),
        lambda: feasible_from_plane(arm, plane, threads=bad),
        lambda: limit_avoiding_arm_angle_batch(arm, poses, threads=bad),
        lambda: block_values(arm, positions, rotations, threads=bad),
    ):
        with pytest.raises(InvalidArgumentError, match="threads"):
            call()


def test_check_threads():
    assert check_threads(None) == 0 and check_threads(0) == 0
    assert check_threads(3) == 3 and check_threads(np.int32(5)) == 5
    assert check_threads(10**30) == 1 << 16
    assert THREADS == _core.default_threads() >= 1


def test_the_native_entries_refuse_a_negative_count():
    with pytest.raises(ValueError, match="threads must be at least 0"):
        _core.parallel_parts(10, -1, 1)
    arm = presets.iiwa14()
    poses = armangle.fk(arm, arm.mid_range)[None]
    with pytest.raises(ValueError, match="threads must be at least 0"):
        _core.feasible_sets(poses, plane_args(arm), limit_args(arm), -2)


@settings(max_examples=examples(300), deadline=None)
@given(n=st.integers(0, 5000), threads=st.integers(0, 40), least=st.integers(1, 800))
@example(n=0, threads=7, least=1)
@example(n=1, threads=7, least=1)
@example(n=13, threads=7, least=2)
@example(n=999, threads=2, least=500)
@example(n=1000, threads=2, least=500)
@example(n=5000, threads=1, least=1)
def test_parallel_for_cuts_into_contiguous_balanced_parts(n, threads, least):
    """The parts cover [0, n) in order, without gaps or overlaps; there are min(threads,
    n // least) of them (one, or none for n = 0, below 2), of sizes differing by at most one."""
    parts = _core.parallel_parts(n, threads, least)
    count = min(threads or THREADS, n // least)
    if count < 2:
        assert parts == ([(0, n)] if n > 0 else [])
        return
    assert len(parts) == count
    assert parts[0][0] == 0 and parts[-1][1] == n
    assert all(a[1] == b[0] for a, b in zip(parts[:-1], parts[1:], strict=True))
    sizes = [b - a for a, b in parts]
    assert max(sizes) - min(sizes) <= 1 and min(sizes) >= least


@pytest.mark.parametrize("fail_at", [0, 499, 500, 2999])
def test_an_exception_in_any_part_reaches_the_caller(fail_at):
    """The failing part's exception is rethrown in the calling thread, whichever part fails:
    the first (run by the caller), an inner one or the last (each run by its own thread)."""
    with pytest.raises(RuntimeError, match="failed"):
        _core.parallel_parts(3000, 6, 100, fail_at)
    assert _core.parallel_parts(3000, 6, 100) == [(k * 500, (k + 1) * 500) for k in range(6)]
