"""ik_nearest's certificate: the distance it returns is never farther than an independent
reference's by more than its own ``gap``.

The reference samples each GC's arm angle densely (REF_SAMPLES over the circle), takes the
joints armangle.ik_all returns there, keeps those strictly within the limits
(``lower < q < upper``, no tolerance: every kept sample is an in-limit solution, so the
reference is an upper bound of the true minimum), and polishes the best samples by
golden-section search. Its own error is only ever in one direction (it can be farther than
the minimum, never nearer), so the check is ``distance <= reference + gap + ROUND`` with
ROUND the round-off of two distances of order 1 computed from joints (1e-12 [rad] leaves
room for the ~1e-15 of each sum and for the few ulps by which IK's joints at one arm angle
differ between the reference's call and the search's).
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import armangle
import armangle.arm.nearest
from armangle import presets

from .helpers import assert_poses_close, examples, random_joints
from .native_cases import singular_joints
from .test_nearest import FAILED_ONCE

QUICK = os.environ.get("ARMANGLE_QUICK") == "1"
#: Samples of arm angle per GC (spacing 3.1e-4 rad).
REF_SAMPLES = 20_000
#: Golden-section steps of the polish, each over +-1 sample step around a best sample: the
#: bracket shrinks to 3.1e-4 * 0.618^40 ~ 1e-12 rad.
GOLD_STEPS = 40
#: Best samples polished per pair (each with its GC).
POLISHED = 6
ROUND = 1e-12


def _strict(arm, q):
    """Strictly inside the limits: IK settles a joint computed up to ALONE_TOL past a limit
    onto it (ik.hpp settle_onto_limits), at an arm angle just outside the exact set; such a
    sample is no exact solution and may be ~1e-12 nearer than the set's minimum."""
    return ((q > arm.lower) & (q < arm.upper)).all(axis=-1)


def reference(arm, pose, seed):
    """(distance, q) of the reference nearest in-limit solution; (inf, None) where none."""
    psi = np.linspace(-np.pi, np.pi, REF_SAMPLES, endpoint=False)
    sol = armangle.ik_all(arm, pose, psi)  # q (n, 8, 7)
    q = sol.q
    d = np.where(_strict(arm, q), np.linalg.norm(q - seed, axis=-1), np.inf)
    best = float(d.min())
    best_q = None if not np.isfinite(best) else q[np.unravel_index(np.argmin(d), d.shape)]
    flat = np.argsort(d, axis=None)[:POLISHED]
    step = psi[1] - psi[0]
    gcs = armangle.GCS
    for k in flat:
        i, g = np.unravel_index(k, d.shape)
        if not np.isfinite(d[i, g]):
            continue

        def f(x, g=g):
            s = armangle.ik(arm, pose, np.array([x]), gcs[g])
            qq = s.q[0]
            return (float(np.linalg.norm(qq - seed)), qq) if _strict(arm, qq) else (np.inf, None)

        a, b = psi[i] - step, psi[i] + step
        r = (np.sqrt(5.0) - 1.0) / 2.0
        x1, x2 = b - r * (b - a), a + r * (b - a)
        f1, f2 = f(x1), f(x2)
        for _ in range(GOLD_STEPS):
            for v in (f1, f2):
                if v[0] < best:
                    best, best_q = v
            if f1[0] <= f2[0]:
                b, x2, f2 = x2, x1, f1
                x1 = b - r * (b - a)
                f1 = f(x1)
            else:
                a, x1, f1 = x1, x2, f2
                x2 = a + r * (b - a)
                f2 = f(x2)
        for v in (f1, f2):
            if v[0] < best:
                best, best_q = v
    return best, best_q


def _pairs(arm, rng, n):
    """(joints, seeds) of n pairs: random joints and joints on the singular set (theta_2,
    theta_6 at 0 or pi exactly or within 1e-12..1e-6, stretched elbow, on limits, +-pi),
    with seeds 0.01 and 0.1 rad off the joints and from other random joints."""
    q = np.concatenate([random_joints(arm, rng, n - n // 2), singular_joints(arm, rng, n // 2)])
    kind = np.arange(n) % 3
    noise = np.where(kind[:, None] == 0, 0.01, 0.1) * rng.normal(size=(n, 7))
    seeds = np.where(kind[:, None] == 2, random_joints(arm, rng, n), q + noise)
    return q, seeds


def check_against_reference(arm, pose, seed, res=None, regular=True):
    """ik_nearest (res, else its batch path on the one pair) against the reference: never
    farther by more than its gap; the gap at most DEFAULT_GAP where ``regular`` (poses away
    from theta_2, theta_6 = 0, pi: elsewhere the pose fixes theta_1, theta_3 only to
    ~1e-16 / |sin theta_2| rad and the gap says how near). Returns the gap."""
    res = armangle.ik_nearest(arm, pose[None], seed[None]) if res is None else res
    ref, _ = reference(arm, pose, seed)
    found, dist, gap = bool(res.found[0]), float(res.distance[0]), float(res.gap[0])
    if not found:
        assert not np.isfinite(ref), f"none returned, the reference found one {ref:.6g} rad away"
        return 0.0
    q = res.q[0]
    assert (arm.lower <= q).all() and (q <= arm.upper).all(), q  # on limits, never past them
    assert_poses_close(armangle.fk(arm, q), pose, 1e-9)
    assert abs(dist - np.linalg.norm(q - seed)) <= 1e-15 * (1 + dist) * 8
    assert gap >= 0.0
    if regular:
        assert gap <= armangle.arm.nearest.DEFAULT_GAP
    assert dist <= ref + gap + ROUND, (dist, ref, gap, dist - ref)
    return gap


@pytest.mark.parametrize("name", ["iiwa14", "zhou2015"])
def test_certified_distance_is_within_its_gap_of_dense_sampling(name):
    arm = getattr(presets, name)()
    rng = np.random.default_rng(20240 + len(name))
    n = 60 if QUICK else 400
    q, seeds = _pairs(arm, rng, n)
    poses = armangle.fk(arm, q)
    res = armangle.ik_nearest(arm, poses, seeds)  # the batch path
    gaps = []
    for i in range(n):
        one = armangle.NearestSolution(*(np.asarray(f)[i:i + 1] for f in res))
        gaps.append(check_against_reference(arm, poses[i], seeds[i], one, regular=i < n - n // 2))
    # On the singular set most gaps still meet the default.
    assert np.mean(np.array(gaps) <= armangle.arm.nearest.DEFAULT_GAP) > 0.8


def test_answers_are_within_the_limits_strictly_on_thousands_of_poses():
    """Every answer, with joints on limits wherever the set ends at one, satisfies
    lower <= q <= upper with no tolerance (IK lands a joint at a limit's root up to ~1e-13
    past it; the answer is clamped onto it)."""
    for name in ("iiwa14", "zhou2015"):
        arm = getattr(presets, name)()
        rng = np.random.default_rng(7)
        n = 1000 if QUICK else 4000
        q = np.concatenate([random_joints(arm, rng, n // 2, near_limit_fraction=1.0),
                            singular_joints(arm, rng, n // 2)])
        # Seeds beyond the limits pull answers onto them.
        seeds = q + rng.normal(0.0, 0.3, q.shape)
        res = armangle.ik_nearest(arm, armangle.fk(arm, q), seeds)
        ok = res.found
        assert ok.mean() > 0.5
        assert ((arm.lower <= res.q[ok]) & (res.q[ok] <= arm.upper)).all()
        regular = ok & (np.arange(n) < n // 2)  # away from the singular set: the default gap
        assert (res.gap[regular] <= armangle.arm.nearest.DEFAULT_GAP).all()
        assert_poses_close(armangle.fk(arm, res.q[ok]), armangle.fk(arm, q)[ok], 1e-9)
        on_limit = (res.q[ok] == arm.lower) | (res.q[ok] == arm.upper)
        assert on_limit.any()  # the clamp is exercised


def test_home_pose_and_stretched_elbow():
    """theta_2 = theta_6 = 0 and the elbow stretched (both sides degenerate at once), and an
    elbow 1e-9 .. 1e-6 from stretched: certified against the reference."""
    for name in ("iiwa14", "zhou2015"):
        arm = getattr(presets, name)()
        rng = np.random.default_rng(3)
        for elbow in (0.0, 1e-9, 1e-6):
            q = np.zeros(7)
            q[3] = elbow
            for seed in (q + 0.1 * rng.normal(size=7), random_joints(arm, rng, 1)[0]):
                # Degenerate sides have no ill-conditioned split: the default gap holds.
                check_against_reference(arm, armangle.fk(arm, q), seed)


def test_a_joint_wider_than_two_pi_is_certified():
    base = presets.iiwa14()
    lo, hi = base.lower.copy(), base.upper.copy()
    lo[[0, 6]], hi[[0, 6]] = -4.0, 4.2
    arm = armangle.SRSArm("wide", base.d_bs, base.d_se, base.d_ew, base.d_wt, lo, hi,
                          joint_sign=np.array([-1.0, 1, 1, 1, 1, 1, 1]),
                          joint_offset=np.array([0.7, 0, 0, 0, 0, 0, -1.0]))
    rng = np.random.default_rng(11)
    n = 12 if QUICK else 40
    q, seeds = _pairs(arm, rng, n)
    for i in range(n):
        check_against_reference(arm, armangle.fk(arm, q[i]), seeds[i], regular=i < n - n // 2)


def test_gap_option_trades_gap_for_work():
    arm = presets.iiwa14()
    rng = np.random.default_rng(5)
    q = random_joints(arm, rng, 50)
    poses = armangle.fk(arm, q)
    seeds = random_joints(arm, rng, 50)
    fine = armangle.ik_nearest(arm, poses, seeds)
    coarse = armangle.ik_nearest(arm, poses, seeds, gap=1e-3)
    assert (coarse.gap <= 1e-3).all() and (fine.gap <= 1e-9).all()
    # Both are proofs: each is within its gap of the other's distance.
    assert (coarse.distance <= fine.distance + coarse.gap + ROUND).all()
    assert (fine.distance <= coarse.distance + fine.gap + ROUND).all()
    with pytest.raises(armangle.InvalidArgumentError, match="gap"):
        armangle.ik_nearest(arm, poses[0], seeds[0], gap=0.0)
    with pytest.raises(armangle.InvalidArgumentError, match="gap"):
        armangle.ik_nearest(arm, poses[0], seeds[0], gap="x")


def test_a_pose_with_a_bad_last_row_is_rejected_even_when_the_seed_reaches_it():
    arm = presets.iiwa14()
    q = np.array([0.3, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2])
    bad = armangle.fk(arm, q)
    bad[3, 3] = 2.0
    with pytest.raises(armangle.exceptions.InvalidPoseError):
        armangle.ik_nearest(arm, bad, q)
    batch = armangle.ik_nearest(arm, np.stack([armangle.fk(arm, q), bad]), q)
    assert batch.found.tolist() == [True, False]
    assert batch.status.tolist() == [armangle.IKStatus.OK, armangle.IKStatus.INVALID_LAST_ROW]
    assert np.isnan(batch.arm_angle[1]) and np.isnan(batch.q[1]).all() and batch.gap[1] == np.inf


_OFFSET = st.sampled_from([0.0, 0.0, 1e-12, -1e-12, 1e-10, -1e-10, 1e-8, -1e-8, 1e-6, -1e-6])
_ARMS = {"iiwa14": presets.iiwa14(), "zhou2015": presets.zhou2015()}


@st.composite
def singular_cases(draw):
    """(arm name, joints, seed) with joints on the singular set: theta_2 and / or theta_6 at
    0 or pi (DH) exactly or within 1e-12..1e-6, the elbow stretched, joints on a limit or at
    +-pi; seeds 0.01 or 0.1 rad off, or from other random joints."""
    name = draw(st.sampled_from(sorted(_ARMS)))
    arm = _ARMS[name]
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    q = rng.uniform(arm.lower, arm.upper) * 0.98
    for kind in draw(st.lists(st.sampled_from(["t2", "t6", "both", "elbow", "limit", "pi"]), min_size=1,
                              max_size=3)):
        off = draw(_OFFSET)
        value = draw(st.sampled_from([0.0, 0.0, np.pi]))
        if kind in ("t2", "t6", "both"):
            for j in ([1] if kind == "t2" else [5] if kind == "t6" else [1, 5]):
                q[j] = arm.joint_sign[j] * (value + off - arm.joint_offset[j])
        elif kind == "elbow":
            q[3] = arm.joint_sign[3] * (off - arm.joint_offset[3])
        elif kind == "limit":
            j = draw(st.integers(0, 6))
            q[j] = (arm.lower[j] if draw(st.booleans()) else arm.upper[j]) - abs(off)
        else:
            j = draw(st.integers(0, 6))
            q[j] = (np.pi if draw(st.booleans()) else -np.pi) + off
    how = draw(st.sampled_from([0.01, 0.1, "other"]))
    seed = random_joints(arm, rng, 1)[0] if how == "other" else q + how * rng.normal(size=7)
    return name, q.tolist(), seed.tolist()


def _ci_failure():
    """The CI failure of the grid search (test_nearest's property with joint=5, tiny=0.0,
    seed=17, at_limit=[]): 0.34038 rad returned, fine sampling 0.33748."""
    arm = _ARMS["iiwa14"]
    rng = np.random.default_rng(17)
    q = rng.uniform(arm.lower, arm.upper) * 0.98
    q[5] = 0.0
    s = np.clip(q + rng.normal(0.0, 0.1, 7), arm.lower, arm.upper)
    return "iiwa14", q.tolist(), s.tolist()


def _with_examples(test):
    for q, s in FAILED_ONCE:
        test = example(case=("iiwa14", q, s))(test)
    return example(case=_ci_failure())(test)


@settings(max_examples=examples(30), suppress_health_check=[HealthCheck.too_slow])
@given(case=singular_cases())
@_with_examples
def test_certificate_holds_on_the_singular_set(case):
    """On the singular set, ik_nearest is never farther than the reference by more than its
    gap (which may exceed the default there: the pose fixes theta_1 and theta_3 only to
    ~1e-16 / |sin theta_2| rad), and its answer is strictly within the limits."""
    name, q, s = case
    arm = _ARMS[name]
    q, s = np.array(q), np.array(s)
    check_against_reference(arm, armangle.fk(arm, q), s, regular=False)


def test_a_degenerate_wrist_beside_a_stretched_elbow_is_not_missed():
    """theta_4 = 0 and theta_6 = 4.9e-13 (the wrist degenerate: IK splits theta_5 + theta_7
    nearest the seed at every arm angle). The second-order bound once counted the window's
    pair twice and dropped the piece holding this solution (returned 0.0025 rad farther with
    a gap of 1e-12); the grid search it replaced found it (tests/test_native_nearest.py
    compares the two on 1,200 pairs per arm)."""
    arm = presets.iiwa14()
    q = np.array([0.37053686892596105, 1.1683903864961802, -1.9705377138351128, 0.0, -0.33037118895547657,
                  4.879365246399458e-13, 3.0543261909900767])
    seed = np.array([2.9670597282903604, -1.6863865096034225, -2.5385517882910165, -1e-08,
                     -0.8983853245268687, 1.4226909054115602, 2.49150156668098])
    pose = armangle.fk(arm, q)
    res = armangle.ik_nearest(arm, pose, seed)
    alt = armangle.ik(arm, pose, np.array([-1.9705377138351126]), (1, 1, 1), seed=seed)
    assert alt.within_limits[0]  # an in-limit solution, with the seed's split
    assert float(res.distance) <= np.linalg.norm(alt.q[0] - seed) + float(res.gap) + ROUND
    check_against_reference(arm, pose, seed, regular=False)
