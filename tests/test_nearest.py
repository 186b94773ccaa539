"""ik_nearest: the in-limit solution nearest a seed over all GCs and the exact sets,
checked against dense sampling of every GC's arm angle and an independent FK."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import armangle
from armangle import GCS, SRSArm, presets
from armangle.arm.kinematics import LIMIT_TOL
from armangle.arm.plane import arm_plane

from .helpers import assert_poses_close, examples, random_joints

#: Dense sampling: 0.05 deg steps of psi over all 8 GCs. Its minimum is an upper bound of
#: the true one, which the search must reach: it refines to ~1e-5 rad of arm angle, where
#: the distance, flat at its minimum, differs from it by far less than SLACK [rad].
DENSE = np.linspace(-np.pi, np.pi, 7201)
SLACK = 1e-6


def _dense_nearest(arm: SRSArm, pose: np.ndarray, seed: np.ndarray) -> float:
    sol = armangle.ik_all(arm, pose, DENSE)
    d = np.where(sol.within_limits, np.linalg.norm(sol.q - seed, axis=-1), np.inf)
    return float(d.min())


@pytest.mark.parametrize("noise", [0.05, 0.5, 2.0])
def test_nearest_is_at_least_as_near_as_dense_sampling(noise):
    arm = presets.iiwa14()
    rng = np.random.default_rng(11)
    q = random_joints(arm, rng, 40)
    poses = armangle.fk(arm, q)
    seeds = q + rng.normal(0.0, noise, q.shape)
    res = armangle.ik_nearest(arm, poses, seeds)
    assert res.found.all()  # q itself is an in-limit solution of its pose
    assert_poses_close(armangle.fk(arm, res.q), poses, 1e-10)
    assert arm.within_limits(res.q, 1e-9).all()
    assert np.allclose(res.distance, np.linalg.norm(res.q - seeds, axis=-1), atol=1e-12)
    assert (res.distance <= np.linalg.norm(q - seeds, axis=-1) + SLACK).all()
    for i in range(len(q)):
        assert res.distance[i] <= _dense_nearest(arm, poses[i], seeds[i]) + SLACK, i
    # The GC and arm angle returned are the joints'.
    psi, gc = armangle.arm_angles_from_joints(arm, res.q)
    assert np.abs(np.mod(psi - res.arm_angle + np.pi, 2 * np.pi) - np.pi).max() < 1e-8


def test_seed_that_is_a_solution_is_returned():
    arm = presets.iiwa14()
    q = np.array([0.3, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])
    res = armangle.ik_nearest(arm, armangle.fk(arm, q), q)
    assert res.distance == 0.0 and np.array_equal(res.q, q)  # returned itself (ik_nearest's docstring)
    assert tuple(res.gc.tolist()) == (1, 1, -1)


def _own_seed(case: int) -> np.ndarray:
    """Seeds that solve their poses with joints on limits next to theta_2 = 0 (iiwa14): the
    search alone returned solutions 4.44 and 4.5e-4 rad away (joints 1, 3 turned by pi, or
    by round-off), the seed sitting on an isolated member that round-off puts out of limits."""
    up = presets.iiwa14().upper
    return [np.array([up[0], -1e-10, 2.82596753, up[3], -1.90308176, -1.93945868, up[6]]),
            np.array([-0.5749391122334679, -1e-12, -1.410461031101236, 1.0487250883373154,
                      -1.3030806617736845, -0.06203190124319846, up[6]])][case]


@pytest.mark.parametrize("case", [0, 1])
def test_a_seed_that_solves_its_pose_within_limits_is_its_own_nearest(case):
    arm = presets.iiwa14()
    q = _own_seed(case)
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    one = armangle.ik_nearest(arm, pose, q)  # the one-call path
    general = armangle.ik_nearest(arm, pose.tolist(), q.tolist())  # the batch path
    batch = armangle.ik_nearest(arm, np.stack([pose, pose]), np.stack([q, q + 0.01]))
    for res in (one, general):
        np.testing.assert_array_equal(res.q, q)
        assert res.distance == 0.0 and res.found
        # The compiled formula of arm_angles_from_joints: equal to its round-off (entries of order 1).
        assert abs(res.arm_angle - psi) < 1e-12 and tuple(res.gc.tolist()) == tuple(gc.tolist())
        assert res.arm_angle == one.arm_angle  # one-pose and batch paths: bit for bit
    np.testing.assert_array_equal(batch.q[0], q)
    assert batch.distance[0] == 0.0 and batch.distance[1] > 0.0


def test_a_seed_past_a_limit_or_off_its_pose_is_not_its_own_answer():
    arm = presets.iiwa14()
    q = _own_seed(0)
    pose = armangle.fk(arm, q)
    past = q.copy()
    past[6] += 1e-9  # still reaches the pose to 1e-9, but out of limits
    res = armangle.ik_nearest(arm, armangle.fk(arm, past), past)
    assert res.distance > 0.0 and arm.within_limits(res.q, LIMIT_TOL)
    off = q.copy()
    off[4] += 1e-9  # within limits, 1e-9 m off the pose: searched, not returned as itself
    res = armangle.ik_nearest(arm, pose, off)
    assert res.distance > 0.0
    assert_poses_close(armangle.fk(arm, res.q), pose, 1e-10)


def test_batch_is_the_poses_one_by_one():
    arm = presets.zhou2015()
    rng = np.random.default_rng(2)
    q = random_joints(arm, rng, 6)
    poses = armangle.fk(arm, q)
    seeds = q + rng.normal(0.0, 0.3, q.shape)
    whole = armangle.ik_nearest(arm, poses.reshape(2, 3, 4, 4), seeds.reshape(2, 3, 7))
    for i in range(6):
        one = armangle.ik_nearest(arm, poses[i], seeds[i])  # the one-call fast path
        general = armangle.ik_nearest(arm, poses[i].tolist(), seeds[i].tolist())  # lists: the batch path
        np.testing.assert_array_equal(whole.q.reshape(6, 7)[i], one.q)
        assert whole.distance.reshape(6)[i] == one.distance
        for field in one._fields:
            a, b = getattr(one, field), getattr(general, field)
            np.testing.assert_array_equal(a, b, err_msg=field)
            assert a.shape == b.shape and a.dtype == b.dtype, field


def test_a_joint_wider_than_two_pi_takes_the_representative_nearest_the_seed():
    base = presets.iiwa14()
    lower, upper = base.lower.copy(), base.upper.copy()
    lower[0], upper[0] = -4.0, 4.0
    arm = SRSArm("wide", base.d_bs, base.d_se, base.d_ew, base.d_wt, lower, upper)
    q = np.array([3.5, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])  # joint 1 beyond pi
    res = armangle.ik_nearest(arm, armangle.fk(arm, q), q)
    assert res.distance < 1e-7 and abs(res.q[0] - 3.5) < 1e-7


def test_max_distance_and_errors():
    arm = presets.iiwa14()
    q = np.array([0.3, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])
    pose = armangle.fk(arm, q)
    far = q + 0.3
    near = armangle.ik_nearest(arm, pose, far)
    ok = armangle.ik_nearest(arm, pose, far, max_distance=near.distance + 1e-6)
    assert ok.found and ok.distance == near.distance
    with pytest.raises(armangle.EmptyFeasibleSetError, match="within max_distance .* rad away"):
        armangle.ik_nearest(arm, pose, far, max_distance=0.5 * float(near.distance))
    per_joint = np.abs(near.q - far) + 1e-6
    assert armangle.ik_nearest(arm, pose, far, max_distance=per_joint).found
    tight = per_joint.copy()
    tight[2] = 0.5 * abs(near.q[2] - far[2])
    batch = armangle.ik_nearest(arm, pose[None], far[None], max_distance=tight)
    assert not batch.found[0] and np.isnan(batch.q).all() and batch.distance[0] == np.inf
    with pytest.raises(armangle.InvalidArgumentError, match="max_distance"):
        armangle.ik_nearest(arm, pose, far, max_distance=-1.0)
    # The one-call path hands what it cannot solve to the general one, which names it.
    with pytest.raises(armangle.exceptions.NonFiniteInputError):
        armangle.ik_nearest(arm, pose, np.full(7, np.nan))
    bad = pose.copy()
    bad[0, 3] = np.inf
    with pytest.raises(armangle.exceptions.NonFiniteInputError):
        armangle.ik_nearest(arm, bad, far)
    out_of_reach = pose.copy()
    out_of_reach[:3, 3] *= 10.0
    with pytest.raises(armangle.UnreachablePoseError):
        armangle.ik_nearest(arm, out_of_reach, far)
    with pytest.raises(armangle.exceptions.ShapeError, match="q_seed"):
        armangle.ik_nearest(arm, np.stack([pose] * 3), np.zeros((2, 7)))
    unreachable = np.eye(4)
    unreachable[:3, 3] = (2.0, 0.0, 0.5)
    with pytest.raises(armangle.UnreachablePoseError):
        armangle.ik_nearest(arm, unreachable, q)
    batch = armangle.ik_nearest(arm, np.stack([pose, unreachable]), q)
    assert batch.found.tolist() == [True, False]
    assert batch.status.tolist() == [armangle.IKStatus.OK, armangle.IKStatus.UNREACHABLE]


def test_no_in_limit_solution_names_the_blocking_joints():
    arm = presets.iiwa14()
    lower, upper = arm.lower.copy(), arm.upper.copy()
    lower[3], upper[3] = -0.6, -0.5  # neither elbow family (theta_4 = +-1.1) fits
    q = np.array([0.3, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])
    with pytest.raises(armangle.EmptyFeasibleSetError, match="blocking GC .*joints 4"):
        armangle.ik_nearest(arm, armangle.fk(arm, q), q, limits=armangle.JointLimits(lower, upper))


@pytest.mark.parametrize("joint", [1, 5])
def test_near_a_singular_point_it_is_never_farther_than_the_poses_own_joints(joint):
    """theta_2 (theta_6) within 1e-6 of 0: theta_1 and theta_3 swing through pi within a
    window of ~1e-6 rad of arm angle, too narrow for any grid; the pose's own joints are an
    in-limit solution, so the nearest is at most their distance from the seed."""
    arm = presets.iiwa14()
    rng = np.random.default_rng(5 + joint)
    q = random_joints(arm, rng, 60, near_limit_fraction=0.0)
    q[:, joint] = rng.uniform(-1e-6, 1e-6, len(q))
    seeds = np.clip(q + rng.normal(0.0, 0.1, q.shape), arm.lower, arm.upper)
    res = armangle.ik_nearest(arm, armangle.fk(arm, q), seeds)
    assert res.found.all()
    own = np.linalg.norm(q - seeds, axis=-1)
    assert (res.distance <= own + 1e-9).all(), np.max(res.distance - own)


#: Poses (by their joints) and seeds on which ik_nearest once failed, all with theta_2 within
#: 1e-6 of 0 (found by the peers benchmark's hard set): (1) a GC whose only near interval is
#: 4.3e-9 rad wide was skipped, its ends out of limits by round-off and no sample inside;
#: (2) joint 3 at 7.3e-12 rad past its limit (within LIMIT_TOL); (3) the nearest point is an interval
#: end where theta_1 turns at ~4e7 rad per rad of arm angle, and the end itself evaluates
#: 1e-8 rad past the limit, so the search stopped 1.3e-9 rad of arm angle inside it.
FAILED_ONCE = [
    ([-2.962732458000561, 5.3490600971733975e-08, -2.928695250894892, 1.1664103186852346,
      -0.8927198248222066, -0.6317906936500728, -0.05977957144831603],
     [-2.8529287964832752, 0.12344900488737433, -2.904374169326723, 1.1396791372562998,
      -1.0329744391432047, -0.7662045502803936, -0.2261223398905074]),
    ([0.0020447313211309215, 6.422024465667349e-07, -2.886884902320561, 0.11266457930828633,
      -1.8365830766025955, -1.6825081012814722, -1.5132100417222043],
     [0.14078779790002088, 0.13554043534395477, -2.9409695434218945, 0.11079060442337517,
      -1.6882690379861751, -1.7853021997762317, -1.3542775706789763]),
    ([-2.93594096127428, 1.3884979579159438e-07, 2.870742392984268, 1.1469639768392028,
      -2.6195576358524844, 1.5780052610816817, -0.20919643882350725],
     [-2.9670597283903604, -0.16070242725272807, 2.9333304128357987, 1.1316014697334167,
      -2.6030832454767285, 1.3210878807822009, -0.18184195850305523]),
    # (4) theta_6 = 0 exactly: the singular point's own split, an isolated value below its
    # neighbours', was the refinement's start and hid a regular minimum 0.028 rad away.
    ([-0.43322896618406126, 1.0361709770407923, -2.368661886929903, 1.2997177687675878,
      1.6497367464863997, 0.0, 0.8449757192241165],
     [-0.30789330640035073, 0.9669612441962723, -2.329517297601742, 1.2211124808831737,
      1.684948494002473, 0.07574726996636708, 1.077561767620679]),
]
#: Fine sampling where theta_2 and theta_6 come nearest 0 and pi (the extremes of their
#: cosines, sinusoids in psi): +-1e-5 and +-1e-7 rad of arm angle in 10,000 steps each
#: (spacing 2e-9 and 2e-11 rad, below the ~1e-8 rad over which the joints swing where
#: ``|sin theta_2|`` is ~1e-8), beside a 40,000-step grid of the whole circle.
FINE = (np.linspace(-1e-5, 1e-5, 10001), np.linspace(-1e-7, 1e-7, 10001))


def _fine_nearest(arm: SRSArm, pose: np.ndarray, seed: np.ndarray) -> float:
    """The fine sampling's nearest in-limit solution, under limits shrunk by 2 LIMIT_TOL: IK
    counts joints up to LIMIT_TOL past a limit as within, which near theta_2 = 0 (joints
    turning at ~1e8 rad per rad) reaches arm angles outside the exact sets that ik_nearest
    searches, and a reference there could be nearer by ~1e-6."""
    coef = np.asarray(arm_plane(arm, pose).coefficients)  # (2, 6, 2, 3): GC4, psi joint, row
    top = np.arctan2(coef[:, [1, 4], 0, 0], coef[:, [1, 4], 0, 1]).ravel()
    centres = np.concatenate([top, top + np.pi])
    psi = np.concatenate([np.linspace(-np.pi, np.pi, 40001)] + [c + w for c in centres for w in FINE])
    psi = np.mod(psi + np.pi, 2 * np.pi) - np.pi
    poses = np.broadcast_to(pose, psi.shape + (4, 4))
    strict = armangle.JointLimits(arm.lower + 2 * LIMIT_TOL, arm.upper - 2 * LIMIT_TOL)
    best = np.inf
    for gc in GCS:
        sol = armangle.ik(arm, poses, psi, gc, limits=strict)
        d = np.where(sol.within_limits, np.linalg.norm(sol.q - seed, axis=-1), np.inf)
        best = min(best, float(d.min()))
    return best


def _check_nearest(arm: SRSArm, q: np.ndarray, seed: np.ndarray) -> None:
    pose = armangle.fk(arm, q)
    res = armangle.ik_nearest(arm, pose, seed)
    assert res.found
    assert arm.within_limits(res.q, LIMIT_TOL)
    assert_poses_close(armangle.fk(arm, res.q), pose, 1e-9)
    # The fine sampling's minimum bounds the true one from above; the search's distance is
    # its own point's, refined far below 1e-9 (flat at a minimum, exact at an interval end).
    # The certificate: within its gap of any in-limit solution.
    assert float(res.distance) <= _fine_nearest(arm, pose, seed) + max(1e-9, float(res.gap))
    assert float(res.distance) <= np.linalg.norm(q - seed) + max(1e-9, float(res.gap))
    assert (arm.lower <= res.q).all() and (res.q <= arm.upper).all()


@pytest.mark.parametrize("case", range(len(FAILED_ONCE)))
def test_nearest_cases_that_failed_once(case):
    q, seed = (np.array(v) for v in FAILED_ONCE[case])
    _check_nearest(presets.iiwa14(), q, seed)


_TINY = st.sampled_from([0.0, 1e-12, -1e-12, 1e-9, -1e-8, 5e-8, -1.4e-7, 6.4e-7, -1e-6])


@settings(max_examples=examples(25), suppress_health_check=[HealthCheck.too_slow])
@given(joint=st.sampled_from([1, 5]), tiny=_TINY, seed=st.integers(0, 2**32 - 1),
       at_limit=st.lists(st.sampled_from([0, 2, 4, 6]), max_size=2))
# A CI failure of the grid search it replaced: 0.34038 rad returned, fine sampling 0.33748.
@example(joint=5, tiny=0.0, seed=17, at_limit=[])
def test_nearest_near_singular_points_and_limits_is_as_near_as_fine_sampling(joint, tiny, seed, at_limit):
    """theta_2 (theta_6) at or within 1e-6 of 0, other joints within 1e-3 rad of a limit:
    the nearest in-limit solution to a seed 0.1 rad away is never farther than fine
    sampling around the singular points finds (by more than its gap, which the sampling's
    1e-9 covers where the pose is regular)."""
    arm = presets.iiwa14()
    rng = np.random.default_rng(seed)
    q = rng.uniform(arm.lower, arm.upper) * 0.98
    q[joint] = tiny
    for j in at_limit:
        off = rng.uniform(0.0, 1e-3)
        q[j] = arm.upper[j] - off if rng.random() < 0.5 else arm.lower[j] + off
    s = np.clip(q + rng.normal(0.0, 0.1, 7), arm.lower, arm.upper)
    _check_nearest(arm, q, s)


def test_nearest_split_of_a_joint_wider_than_two_pi_is_its_in_limit_representative():
    """Joints 1 and 7 over [-4, 4.2] (with a sign and offsets): at the singular point the
    split nearest the seed must be measured on the representative within the limits (it was
    measured on one 2 pi away, and a solution 0.135 rad away returned for the seed's own
    joints)."""
    base = presets.iiwa14()
    lo, hi = base.lower.copy(), base.upper.copy()
    lo[[0, 6]], hi[[0, 6]] = -4.0, 4.2
    arm = SRSArm("wide", base.d_bs, base.d_se, base.d_ew, base.d_wt, lo, hi,
                 joint_sign=np.array([-1.0, 1, 1, 1, 1, 1, 1]),
                 joint_offset=np.array([0.7, 0, 0, 0, 0, 0, -1.0]))
    q = np.array([4.2, 1.000088900582341e-12, 0.05397249563782758, 0.597282939549999, 2.10018822089589, 0.0,
                  -1.1210827766191955])
    res = armangle.ik_nearest(arm, armangle.fk(arm, q), q)
    assert float(res.distance) < 1e-9
    assert_poses_close(armangle.fk(arm, res.q), armangle.fk(arm, q), 1e-9)


def test_nearest_lower_bound_of_an_offset_elbow_is_on_the_circle():
    """Joint 4's DH arc crosses pi (offset pi/2): the elbow term of a GC's lower bound is the
    circular distance, else the right GC4 is pruned (3.9 rad returned instead of 0.129)."""
    base = presets.iiwa14()
    arm = SRSArm("offset elbow", base.d_bs, base.d_se, base.d_ew, base.d_wt, base.lower, base.upper,
                 joint_sign=np.ones(7), joint_offset=np.array([0, 0, 0, np.pi / 2, 0, 0, 0]))
    q = np.array([0.7314723122109833, -0.867883642557827, -2.4515261485089455, 1.675395873180798,
                  1.6730847195018181, 1.5560518671646855, 0.5862607970800362])
    seed = np.array([0.6962855504206337, -0.9311547161101297, -2.482689871635813, 1.6774621721481602,
                     1.5568331807698765, 1.5451122839680582, 0.5239652497173829])
    _check_nearest(arm, q, seed)
