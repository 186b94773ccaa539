"""The native covering (cpp/collision.hpp) against the frozen numpy covering (tests/oracles/
collision_cover.py): the same certified free pieces and the same evaluations.

Both loops make the same queries (the native one gap by gap, depth first, the numpy one
round by round) with the same formulas in the same order, so every decision (free ball,
colliding ball, given-up gap) is the same unless a distance or a rate bound falls on the other
side of a threshold by round-off: numpy's matmul and einsum may round the frames and hull
points differently from the native loops, by ~1e-16 m. Such a flip moves one ball's edge by
at most the ball itself and is then bounded by tol (the boundary rule), so a differing set
must still agree with the oracle's to within tol at each boundary and in measure; the test
counts such cases and prints them (none were seen in the cases drawn here).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import armangle
from armangle import _core, presets
from armangle.arm.configurations import GCS
from armangle.arm.feasible import feasible_arm_angles_all
from armangle.arm.intervals import IntervalSet
from armangle.collision.distance import segment_box_distance, segment_distance
from armangle.collision.free import collision_free_arm_angles_all, collision_free_batch_arrays
from armangle.collision.scene import obstacle_box, scene_for

from .helpers import examples, random_joints
from .oracles.collision_cover import cover

IIWA = presets.iiwa14()
ZHOU = presets.zhou2015_space()
TOL = 1e-4
#: Agreement of the free pieces' ends [rad]: both are the same arithmetic; 1e-9 leaves
#: room only for round-off of the ~1e-16 m kind in the distances (divided by speeds ~0.1-1 m/rad).
PIECE_TOL = 1e-9
POSES = 80  # per case; 5 cases: 400 poses


def _wall(x: float, z: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (x, 0.0, z)
    return pose


CASES = {
    "iiwa14": (IIWA, scene_for(IIWA), 0.0),
    "iiwa14 wall clearance": (IIWA, scene_for(IIWA).add(
        obstacle_box("wall", [0.02, 0.8, 0.8], _wall(0.45, 0.5))), 0.02),
    "iiwa14 clearance": (IIWA, scene_for(IIWA), 0.05),
    "zhou2015 satellite": (ZHOU, scene_for(ZHOU), 0.0),
    "zhou2015 satellite wall clearance": (ZHOU, scene_for(ZHOU).add(
        obstacle_box("wall", [0.03, 1.5, 1.5], _wall(1.2, 0.0))), 0.03),
}


def _compare(free, ref, tol):
    """'same' (every end within PIECE_TOL), 'near' (the same count of pieces, ends within tol,
    measures within 2 tol per piece) or 'different'."""
    if free.shape == ref.shape and (free.size == 0 or np.abs(free - ref).max() <= PIECE_TOL):
        return "same"
    if free.shape == ref.shape and np.abs(free - ref).max() <= tol:
        m1, m2 = np.sum(free[:, 1] - free[:, 0]), np.sum(ref[:, 1] - ref[:, 0])
        if abs(m1 - m2) <= 2 * tol * len(free):
            return "near"
    return "different"


@pytest.mark.parametrize("name", list(CASES))
def test_native_covering_matches_the_numpy_oracle(name):
    robot, scene, clearance = CASES[name]
    arm = robot.arm if isinstance(robot, armangle.SpaceRobot) else robot
    rng = np.random.default_rng(20261221 + len(name))
    q = random_joints(arm, rng, POSES)
    tally = {"same": 0, "near": 0, "different": 0}
    evaluations = 0
    for qi in q:
        pose = armangle.fk(arm, qi)
        feasible = feasible_arm_angles_all(arm, pose)
        sets = [feasible[g] for g in GCS]
        ref, ref_evals = cover(arm, scene, pose, sets, list(range(8)), clearance, TOL)
        mine = collision_free_arm_angles_all(robot, pose, scene, clearance, TOL)
        for k, gc in enumerate(GCS):
            r = IntervalSet(np.array(ref[k]).reshape(-1, 2)).intervals
            verdict = _compare(mine[gc].intervals, r, TOL)
            tally[verdict] += 1
            if verdict != "same":
                print(f"{name}: q = {qi.tolist()}, GC {gc}: {verdict}\n  native {mine[gc].intervals.tolist()}"
                      f"\n  numpy  {r.tolist()}")
            else:
                assert mine[gc].evaluations == int(ref_evals[k]), (qi.tolist(), gc)
            assert mine[gc].queries == mine[gc].evaluations * len(scene.pairs)
            evaluations += mine[gc].evaluations
    print(f"{name}: {POSES} poses x 8 GCs: {tally}, {evaluations} evaluations")
    assert tally["different"] == 0
    assert evaluations > 0  # the scenes are checked, not skipped
    assert tally["same"] >= 0.99 * 8 * POSES  # a round-off flip is rare


@pytest.mark.parametrize("name", ["iiwa14 wall clearance", "zhou2015 satellite"])
def test_batch_equals_one_pose_calls(name):
    """collision_free_batch_arrays over 24 poses (two threads) gives each pose's sets and
    evaluations of collision_free_arm_angles_all, bit for bit."""
    robot, scene, clearance = CASES[name]
    arm = robot.arm if isinstance(robot, armangle.SpaceRobot) else robot
    q = random_joints(arm, np.random.default_rng(5), 24)
    poses = np.stack([armangle.fk(arm, qi) for qi in q])
    free, count, evals = collision_free_batch_arrays(robot, poses, scene, clearance, TOL, threads=2)
    for i, pose in enumerate(poses):
        one = collision_free_arm_angles_all(robot, pose, scene, clearance, TOL)
        for k, gc in enumerate(GCS):
            assert count[i, k] == len(one[gc].intervals)
            assert np.array_equal(free[i, k, :count[i, k]], one[gc].intervals)
            assert evals[i, k] == one[gc].evaluations


def test_native_entries_refuse_bad_input():
    scene = scene_for(IIWA)
    from armangle.arm.kinematics import arm_pack
    from armangle.collision.model import native_scene

    pose = armangle.fk(IIWA, np.zeros(7))
    iv, count = np.zeros((8, 1, 2)), np.zeros(8, dtype=np.int64)
    with pytest.raises(ValueError, match="scene must be the tuple"):
        _core.collision_free_one(pose, iv, count, arm_pack(IIWA), (1, 2), 0.0, TOL)
    with pytest.raises(ValueError, match="tol must be > 0"):
        _core.collision_free_one(pose, iv, count, arm_pack(IIWA), native_scene(scene), 0.0, 0.0)
    with pytest.raises(ValueError, match="count must be"):
        _core.collision_free_one(pose, iv, count + 2, arm_pack(IIWA), native_scene(scene), 0.0, TOL)
    bad = list(native_scene(scene))
    bad[5] = np.array([[0, 99]], dtype=np.int64)
    bad[6] = np.zeros(1, dtype=np.int8)
    with pytest.raises(ValueError, match="pairs must index"):
        _core.collision_free_one(pose, iv, count, arm_pack(IIWA), tuple(bad), 0.0, TOL)


# -- the native distances against distance.py, aimed at their singular sets ----------------

#: Agreement of the native and numpy distances [m]: the same formulas in the same order;
#: numpy's einsum may sum a dot product in another order, a few ulps of lengths ~1 m.
DIST_TOL = 1e-12

_coord = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
_point = st.tuples(_coord, _coord, _coord).map(np.array)
_scale = st.one_of(st.just(0.0), st.just(1.0), st.just(-1.0), st.floats(-3.0, 3.0))


@st.composite
def _segment_pairs(draw):
    """Two segments: general, parallel (the second a multiple of the first), collinear,
    zero-length, or sharing an end."""
    p1, q1, p2 = draw(_point), draw(_point), draw(_point)
    kind = draw(st.sampled_from(["any", "parallel", "collinear", "point1", "point2", "shared"]))
    if kind == "parallel":
        q2 = p2 + draw(_scale) * (q1 - p1)
    elif kind == "collinear":
        p2 = p1 + draw(_scale) * (q1 - p1)
        q2 = p1 + draw(_scale) * (q1 - p1)
    elif kind == "point1":
        q1, q2 = p1.copy(), draw(_point)
    elif kind == "point2":
        q2 = p2.copy()
    elif kind == "shared":
        p2, q2 = q1.copy(), draw(_point)
    else:
        q2 = draw(_point)
    return p1, q1, p2, q2


@settings(max_examples=examples(400))
@given(_segment_pairs())
@example((np.zeros(3), np.array([1.0, 0, 0]), np.array([0.5, 1.0, 0]), np.array([1.5, 1.0, 0])))  # parallel
@example((np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)))  # two points, the same
def test_native_segment_distance_equals_numpy(segs):
    p1, q1, p2, q2 = (np.asarray(x, dtype=float)[None] for x in segs)
    mine = _core.segment_distances(p1, q1, p2, q2)[0]
    ref = float(segment_distance(p1[0], q1[0], p2[0], q2[0]))
    assert abs(mine - ref) <= DIST_TOL, (segs, mine, ref)


@st.composite
def _segment_boxes(draw):
    """A box (rotated or not) and a segment: general, with an end on a face or corner, along
    an edge, parallel to a face (a zero direction component in the box's frame), or inside."""
    half = np.array([draw(st.floats(0.05, 1.0)) for _ in range(3)])
    pose = np.eye(4)
    if draw(st.booleans()):
        a = draw(st.floats(-np.pi, np.pi))
        pose[:3, :3] = [[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]
    pose[:3, 3] = draw(_point) * 0.5
    kind = draw(st.sampled_from(["any", "face", "corner", "edge", "flat", "inside"]))
    p, q = draw(_point), draw(_point)
    if kind == "face":
        p = np.array([half[0], draw(st.floats(-1, 1)) * half[1], draw(st.floats(-1, 1)) * half[2]])
    elif kind == "corner":
        p = half * np.array(draw(st.tuples(*[st.sampled_from([-1.0, 1.0])] * 3)))
    elif kind == "edge":
        p, q = np.array([-half[0], half[1], half[2]]), np.array([half[0], half[1], half[2]]) * draw(_scale)
    elif kind == "flat":
        q = p.copy()
        q[draw(st.integers(0, 2))] = p[draw(st.integers(0, 2))] + draw(_coord)
        p[1] = q[1] = draw(st.sampled_from([half[1], -half[1], 1.5 * half[1]]))
    elif kind == "inside":
        p, q = 0.5 * half * np.sign(p + 1e-3), -0.3 * half
    if kind != "any":  # given in the box's frame: into the world
        p, q = pose[:3, :3] @ p + pose[:3, 3], pose[:3, :3] @ q + pose[:3, 3]
    return p, q, pose, half


@settings(max_examples=examples(400))
@given(_segment_boxes())
# a segment lying in a face of the box
@example((np.array([1.0, 0, 0]), np.array([1.0, 2.0, 0]), np.eye(4), np.array([1.0, 1.0, 1.0])))
def test_native_segment_box_distance_equals_numpy(case):
    p, q, pose, half = case
    inv = np.linalg.inv(pose)
    mine = _core.segment_box_distances(p[None], q[None], inv[None], half[None])[0]
    ref = float(segment_box_distance(p, q, inv, half))
    assert abs(mine - ref) <= DIST_TOL, (case, mine, ref)


# -- convex pairs (cpp/gjk.hpp) --------------------------------------------------------------

HAVE_GJK = bool(_core.collision_constants()["HAVE_GJK"])


@pytest.mark.skipif(not HAVE_GJK, reason="this build of the core has no convex distance (cpp/gjk.hpp): "
                    "scenes with convex pairs take the numpy covering, tested against coal in "
                    "tests/test_collision_urdf.py")
def test_native_convex_pairs_against_dense_coal(monkeypatch):
    """The kuka URDF's convex meshes on the native path (gjk's lower bound certifying free balls,
    its upper bound colliding ones) and on the numpy one, 2 random poses x 8 GCs each: against
    dense sampling (every 2e-3 rad) of coal's collide on the same hulls
    (tests/collision_oracle.py): no sample reported free collides, and every free sample left
    out lies within tol + step of a transition. (Not against the numpy covering with coal's
    distances to 1e-9: coal's distance is 0 within ~1e-6 m of contact, where gjk's is not, so
    the two sets differ by up to tol at boundaries and by the native set's gaps narrower than
    FLOOR x tol there.)"""
    import os

    from .collision_oracle import check_against_dense

    pybullet_data = pytest.importorskip("pybullet_data", reason="pybullet provides kuka_iiwa/model.urdf")
    from armangle.collision import free
    from armangle.collision.urdf import urdf_scene

    scene = urdf_scene(os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf"))
    assert free.native_covering(scene)  # the default (free.NATIVE_CONVEX)
    arm = scene.arm
    samples = 0
    for native in (True, False):  # and the numpy covering with coal's distances, switched to
        monkeypatch.setattr(free, "NATIVE_CONVEX", native)
        assert free.native_covering(scene) == native
        for qi in random_joints(arm, np.random.default_rng(11), 2):
            pose = armangle.fk(arm, qi)
            mine = collision_free_arm_angles_all(arm, pose, scene, 0.0, TOL)
            for gc in GCS:
                n, _ = check_against_dense(scene, pose, gc, mine[gc], step=2e-3)
                samples += n
    assert samples > 0


@pytest.mark.parametrize("name", ["iiwa14 wall clearance", "zhou2015 satellite wall clearance"])
def test_native_pair_distances_equal_the_numpy_placement(name):
    """The bodies placed natively (IK at psi, DH frames, hull points) and their pair distances
    at 40 arm angles of 10 poses: those of model.pair_distances at the joints of ik_from_plane,
    to DIST_TOL (the same formulas; numpy's matmul may round the frames differently)."""
    from armangle.arm.kinematics import arm_pack, ik_from_plane
    from armangle.arm.plane import arm_plane
    from armangle.collision.model import native_scene, pair_distances, world_frames

    robot, scene, _ = CASES[name]
    arm = robot.arm if isinstance(robot, armangle.SpaceRobot) else robot
    rng = np.random.default_rng(8)
    for qi in random_joints(arm, rng, 10):
        pose = armangle.fk(arm, qi)
        psi = rng.uniform(-np.pi, np.pi, 40)
        for k in (0, 3, 6):
            lower, upper = _core.collision_distances_at(pose, psi, k, arm_pack(arm), native_scene(scene))
            q = ik_from_plane(arm, arm_plane(arm, pose), psi, [k]).q[:, 0]
            ref, _ = pair_distances(scene, world_frames(scene, q))
            assert np.array_equal(lower, upper)
            assert np.abs(lower - ref).max() <= DIST_TOL, (name, qi.tolist(), k)


def test_results_pickle_with_their_feasible_sets():
    """A result's feasible set is built when first read; a pickled result keeps its sets,
    counts and feasible set."""
    import pickle

    pose = armangle.fk(IIWA, np.radians([10, 50, 0, -80, 0, 40, 0]))
    sets = collision_free_arm_angles_all(IIWA, pose, scene_for(IIWA))
    for gc, s in sets.items():
        back = pickle.loads(pickle.dumps(s))
        assert type(back) is type(s) and back.gc == gc
        assert np.array_equal(back.intervals, s.intervals) and not back.intervals.flags.writeable
        assert (back.evaluations, back.queries, back.clearance, back.tol) == (s.evaluations, s.queries,
                                                                              s.clearance, s.tol)
        assert np.array_equal(back.feasible.intervals, feasible_arm_angles_all(IIWA, pose)[gc].intervals)
