"""Property tests aimed at the singular set (issue 14): joints exactly 0, on a limit, at
+-pi and within 1e-12 of those, stretched and folded elbows, the wrist on the joint-1
axis, on the presets and on random SRS arms with signs, offsets, base and tool.

Properties:

* own: the joints' own arm angle is in the set of their own GC, and IK there reaches the
  pose;
* members: every member of every set (endpoints, isolated points, midpoints, interior
  points) gives joints within the limits and reaching the pose;
* batch: the batch of poses gives what the poses give one by one, bit for bit.

Tolerances: the pose is reached to 1e-10 (IK is exact to round-off; at a singular arm
angle a split of the sum is exact there, and within the singular window, where
|sin theta_2| <= 1e-12, it moves the tool by at most 2e-12 times the arm's length). A
joint is within its limits to 1e-9 rad, plus, for theta_1, theta_3 (theta_5, theta_7),
1e-12 rad / |sin theta_2| (|sin theta_6|): near a singular point those joints turn at up
to 1 / |sin theta_2| rad per rad of psi, and an interval endpoint, a root of
coefficients of order 1 with cancellation, is known to ~1e-12 rad of psi; so at |sin theta_2| = 1e-12
the joint itself is not determined by the pose at all. That is the conditioning
of the problem, not of the method; away from the singular set the bound is 1e-9 + 1e-12.

Every counterexample hypothesis found while this module was written is kept as an
entry of :data:`FOUND`, run by :func:`test_found_counterexamples` (the fixed example
database), with what it exposed.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armangle
from armangle import GCS, SRSArm, presets
from armangle.arm.feasible import feasible_arm_angles_batch
from armangle.arm.plane import arm_plane

from .helpers import examples

#: Examples per property: thousands in CI (about 20 s for all three), fewer with
#: ARMANGLE_QUICK=1 for local iterations.
EXAMPLES = 300 if os.environ.get("ARMANGLE_QUICK") else 2500
POSE_TOL = 1e-10
LIMIT_TOL = 1e-9
#: Arm-angle uncertainty of an endpoint [rad], times a tan-type joint's rate 1/|sin|.
PSI_ROUND_OFF = 1e-12

_HALF = np.array([np.radians(170), np.radians(120)] + [np.radians(170)] * 5)
_RZ_PI = np.diag([-1.0, -1.0, 1.0, 1.0])
PRESETS = {
    "iiwa14": presets.iiwa14(), "zhou2015": presets.zhou2015(),
    # A random arm hypothesis drew: d_se = d_ew, joint 4 turned, base and tool turned by pi.
    "flipped": SRSArm("flipped", 0.5, 1.0, 1.0, 0.25, -_HALF, _HALF,
                      joint_sign=np.array([1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0]),
                      dh0_transform=_RZ_PI, tool_transform=_RZ_PI),
    "folded": SRSArm("folded", 0.5, 1.0, 1.0, 0.25, -np.full(7, np.radians(170)), np.full(7, np.radians(170)),
                     joint_offset=np.array([0.0, 0.0, 0.0, -np.pi, 0.0, 0.0, 0.0]), dh0_transform=_RZ_PI),
}
PROPERTY_SETTINGS = settings(max_examples=examples(EXAMPLES),
                             suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def _rotation(rng_vec: list[float]) -> np.ndarray:
    q = np.asarray(rng_vec, dtype=float)
    q = q / np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _transform(data: st.DataObject, identity_chance: bool = True) -> np.ndarray:
    if identity_chance and data.draw(st.booleans()):
        return np.eye(4)
    quat = data.draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
        lambda v: np.linalg.norm(v) > 0.1))
    t = data.draw(st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3))
    out = np.eye(4)
    out[:3, :3] = _rotation(quat)
    out[:3, 3] = t
    return out


@st.composite
def arms(draw: st.DrawFn) -> SRSArm:
    """A preset, or a random SRS arm: lengths (d_se = d_ew a third of the time), joint
    signs and offsets, limits some of which exceed pi, a base and a tool transform."""
    kind = draw(st.sampled_from(["iiwa14", "zhou2015", "random"]))
    if kind != "random":
        return PRESETS[kind]
    data = draw(st.data())
    d_se = draw(st.floats(0.2, 1.0))
    d_ew = d_se if draw(st.integers(0, 2)) == 0 else draw(st.floats(0.2, 1.0))
    half = np.array([draw(st.sampled_from([np.radians(170), np.pi, 4.0, np.radians(120)]))
                     for _ in range(7)])
    sign = np.array([draw(st.sampled_from([1.0, -1.0])) for _ in range(7)])
    offset = np.array([draw(st.sampled_from([0.0, 0.0, np.pi / 2, -np.pi, 0.3])) for _ in range(7)])
    return SRSArm("random", draw(st.floats(0.1, 0.5)), d_se, d_ew, draw(st.floats(0.05, 0.3)),
                  -half, half, joint_sign=sign, joint_offset=offset,
                  dh0_transform=_transform(data), tool_transform=_transform(data))


@st.composite
def joints(draw: st.DrawFn, arm: SRSArm, near: bool = True) -> np.ndarray:
    """Joint vectors within the limits aimed at the singular set: each joint exactly at
    a special value (0 of the DH angle, a limit, +-pi of the DH angle), within 1e-12 of
    one (``near``), or uniform; joints 2, 4, 6 most often at their singular values."""
    lo, hi = arm.lower, arm.upper
    q = np.empty(7)
    for j in range(7):
        zero = (0.0 - arm.joint_offset[j]) * arm.joint_sign[j]  # q where the DH angle is 0
        pi_q = (np.pi - arm.joint_offset[j]) * arm.joint_sign[j]
        special = [zero, lo[j], hi[j], pi_q, -pi_q, zero + 2 * np.pi, zero - 2 * np.pi]
        weight = 6 if j in (1, 3, 5) else 2
        choice = draw(st.integers(0, weight + 2))
        if choice < weight:
            v = draw(st.sampled_from(special))
            if near:
                v += draw(st.sampled_from([0.0, 0.0, 1e-12, -1e-12, 1e-15]))
        else:
            v = draw(st.floats(lo[j], hi[j]))
        if not lo[j] <= v <= hi[j]:
            v = draw(st.floats(lo[j], hi[j]))
        q[j] = v
    return q


def _tan_tolerance(arm: SRSArm, q: np.ndarray) -> np.ndarray:
    """The per-joint limit tolerance of the module docstring, for joints (..., 7)."""
    th = arm.dh_from_joints(q)
    tol = np.full(q.shape, LIMIT_TOL + PSI_ROUND_OFF)
    for cos_j, pair in ((1, [0, 2]), (5, [4, 6])):
        tol[..., pair] += PSI_ROUND_OFF / np.maximum(np.abs(np.sin(th[..., cos_j:cos_j + 1])), 1e-300)
    return tol


#: theta_4 comes from |x_sw| through cos theta_4 = 1 - theta_4^2 / 2 + ..., which rounds
#: to 1 below ~1e-8 rad; the plane takes cos theta_4 within 1e-12 of +-1 as exactly +-1
#: (theta_4 below 1.4e-6 rad). Such elbows are exempt from the own-angle property.
UNRESOLVED_ELBOW = 1.5e-6
#: How far a side's tilt (|sin theta_2|, |sin theta_6|) is fixed by the pose next to a nearly
#: stretched (folded) elbow, times |sin theta_4| (docs/singular.md): the round-off of the
#: elbow's offset from the shoulder-wrist line, ~2.5e-16 m over the lengths.
TILT_ROUND_OFF = 2.5e-16
#: Slowest limit crossing the own-arm-angle property allows for [rad of joint per rad].
MIN_RATE = 1e-3


def _psi_tolerance(arm: SRSArm, q: np.ndarray) -> float:
    """1e-9 rad, or more where a joint of q sits on a limit and is itself uncertain (near
    a singular point, :func:`_tan_tolerance`): a boundary is where the computed joint
    meets its limit, so it moves by the joint's uncertainty over its rate dq/dpsi, taken
    as at least MIN_RATE (near the singular point the rate itself is ill-defined)."""
    uncertain = _tan_tolerance(arm, q) - LIMIT_TOL - PSI_ROUND_OFF
    # A nearly stretched (folded) elbow defines the arm's plane by an offset of the elbow
    # of ~d sin(theta_4) from the shoulder-wrist line: psi and every boundary inherit a
    # 1 / |sin theta_4| amplification of round-off.
    uncertain = uncertain + PSI_ROUND_OFF / max(abs(np.sin(arm.dh_from_joints(q)[3])), 1e-300)
    on_limit = (np.abs(q - arm.lower) <= uncertain) | (np.abs(q - arm.upper) <= uncertain)
    return 1e-9 + float(np.max(np.where(on_limit, uncertain, 0.0))) / MIN_RATE


def _tangent_tolerance(arm: SRSArm, pose: np.ndarray, psi: float, gc: tuple[int, int, int],
                       q: np.ndarray) -> float:
    """Where a joint of q on its limit crosses it slowly (``|dq/dpsi| < MIN_RATE``, next to a
    tangency of the joint's curve with its limit), the crossing is a near-double root of the
    boundary equation, placed only to ``sqrt(2 e / |q''|)`` for a joint uncertainty e (the
    limit tolerance and the round-off of :func:`_psi_tolerance`): that, else 0. The rate and
    the curvature are central differences of IK over 1e-4 rad."""
    h = 1e-4
    qs = armangle.ik(arm, pose, psi + np.array([-h, 0.0, h]), gc).q
    rate, curv = (qs[2] - qs[0]) / (2 * h), (qs[2] - 2 * qs[1] + qs[0]) / h ** 2
    e = LIMIT_TOL + PSI_ROUND_OFF / max(abs(np.sin(arm.dh_from_joints(q)[3])), 1e-300)
    on_limit = (np.abs(q - arm.lower) <= e) | (np.abs(q - arm.upper) <= e)
    slow = on_limit & (np.abs(rate) < MIN_RATE)
    if not slow.any():
        return 0.0
    return float(np.sqrt(2.0 * e / np.maximum(np.abs(curv[slow]), 1e-6)).max())


def _pose_error(arm: SRSArm, q: np.ndarray, pose: np.ndarray) -> np.ndarray:
    return np.abs(armangle.fk(arm, q) - pose).max(axis=(-1, -2))


#: Counterexamples found while writing this module (arm preset, q), each a fixed example.
FOUND = [
    # iiwa home pose: wrist on the joint-1 axis, elbow stretched; every set was empty.
    ("iiwa14", [0, 0, 0, 0, 0, 0, 0]),
    # The paper's start: shoulder and wrist singular at the same arm angle.
    ("iiwa14", list(np.radians([0, 0, 0, 90, 0, 0, 0]))),
    # A member at -180 deg gave q3 = -180 deg beyond the -170 deg limit.
    ("iiwa14", list(np.radians([-170, 0, 170, 120, -170, -120, -175]))),
    # Three joints on limits: the feasible set is one isolated point.
    ("iiwa14", [-2.755198373934715, 2.0943951023931953, 2.9670597283903604, 1.5210176620278455,
                -0.7330055783542551, -0.47481142588384384, 3.0543261909900767]),
    # Joint 1 leaves its range as joint 5 enters it, at one arm angle.
    ("iiwa14", [-2.9670597283903604, 1.4876061301347638, 1.244954252262633, -2.0943951023931953,
                2.9670597283903604, -0.657601167879525, 3.016067400442651]),
    # Joint 4 exactly on its limit: theta_4's test had no slack.
    ("iiwa14", [-2.492661829245133, 1.2538160201288897, 2.9670597283903604, 2.0943951023931953,
                -2.1496389551993036, -2.0943951023931953, -2.8041811901709535]),
    # theta_2 touches its limit from outside at psi = pi: the set is the point [-pi, -pi]
    # (its double root at pi was taken for the padding at pi).
    ("flipped", [0.0, -2.0943951023931953, 0.0, 1.0, 0.0, 0.5, 0.0]),
    ("flipped", [0.0, -2.0943951023931953, 0.0, 2.0, 0.0, -2.9670597283903604, 0.0]),
    # A cos-type joint touching a limit, with symmetric limits: its equal roots are one run.
    ("zhou2015", [0.0, 2.6179938779914944, 0.0, 0.5235987755982988, 0.0, -2.9670597283903604, 0.0]),
    # Folded elbow 1e-7 from the fold with d_se = d_ew (wrist 1e-7 m from the shoulder):
    # snapping cos(theta_4) to -1 moved the wrist by 1e-7 m; theta_4 from Kahan's formula.
    ("folded", [0.0, 0.0, 0.0, 1e-7, 0.0, 0.0, 0.0]),
    # Joints 1 and 3 on their upper limits, one crossing slowly (root known to 1e-11).
    ("iiwa14", [2.9670597283903604, 0.09293005320242997, 2.9670597283903604, -0.0027786023089437784,
                -1.7850666805828732, 0.386709734186403, -0.37953975070967294]),
    # theta_2 one ulp inside its limit with the elbow 0.005 rad from stretched: cos(theta_2)
    # swings by only 2e-3 over psi, so the tangent root's 2e-14 of round-off (in the constant
    # term, of size 0.5) was 1e-11 of the amplitude, beyond the tangent test: no root, and the
    # one piece's midpoint, psi = 0, was the tangent point itself (a set of 320 deg for a point).
    ("iiwa14", [0.96582051, 2.094395102393195, 0.0, 0.005, 0.0, 0.0, 0.0]),
    # q1, q4, q6 on their lower limits at psi = pi: q1 leaves its range just above -pi (its
    # root computed as -pi), q6 just below pi (its roots one ulp below pi), so the set's one
    # member there is a run of boundaries through the seam; the sweep only looked for runs
    # between -pi and pi and lost it (the set was [-22.8, 168.4] deg without pi).
    ("iiwa14", [-2.9670597283903604, 0.5, 0.0, -2.0943951023931953, -0.5, -2.0943951023931953, 0.0]),
    # An exploring run: theta_2 = -1e-12 beside an elbow 1e-5 rad from stretched; the pose
    # fixes the tilt only to ~2.5e-11, so the GC (-,+,+) family at the own arm angle has
    # theta_1 = pi, past its limit: the own arm angle is in the (+,+,+) set (TILT_ROUND_OFF).
    ("iiwa14", [0.0, -1e-12, 0.0, 1e-05, 0.0, 1.0, 0.0]),
]


def _check_own(arm: SRSArm, q: np.ndarray) -> None:
    pose = armangle.fk(arm, q)
    plane = arm_plane(arm, pose)
    assert plane.status == armangle.IKStatus.OK  # FK from in-limit joints is always reachable
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    if plane.distance == 0:
        # The wrist on the shoulder (d_se = d_ew, folded): the self-motion is three
        # dimensional and the arm angle covers one family of it (README, special cases).
        sol = armangle.ik(arm, pose, 0.3, tuple(gc))
        assert _pose_error(arm, sol.q, pose) <= POSE_TOL
        return
    theta4 = abs(arm.dh_from_joints(q)[3]) % np.pi
    if 0.0 < min(theta4, np.pi - theta4) < UNRESOLVED_ELBOW:
        # An elbow this close to stretched (folded) is solved as exactly stretched: the
        # pose does not resolve it, and q need not lie on that family.
        return
    fs = armangle.feasible_arm_angles(arm, pose, tuple(gc))
    tol = _psi_tolerance(arm, q)
    th = arm.dh_from_joints(q)
    s4 = abs(np.sin(th[3]))
    for k, j in ((0, 1), (2, 5)):
        if 0.0 < abs(np.sin(th[j])) < 10.0 * TILT_ROUND_OFF / max(s4, 1e-300):
            # The side's tilt below what a nearly stretched elbow lets the pose resolve
            # (docs/singular.md, near stretched with a side singular): the sign of that side,
            # and theta_1 (theta_5) with it, is round-off. The own arm angle is then in the set
            # of one of the two signs, and IK there reaches the pose.
            other = list(gc)
            other[k] = -other[k]
            sets = [fs, armangle.feasible_arm_angles(arm, pose, tuple(other))]
            signs = (tuple(gc), tuple(other))
            held = [g for g, f in zip(signs, sets, strict=True) if f.contains(psi, tol=tol)]
            assert held, str((q.tolist(), np.degrees(psi), [f.intervals.tolist() for f in sets]))
            assert _pose_error(arm, armangle.ik(arm, pose, psi, held[0]).q, pose) <= POSE_TOL
            return
    if fs.is_empty and tol > 1e-6:
        # A joint of q on its limit and undetermined there by more than the slack (a joint
        # of a side within 1e-12 of singular turns at 1e12 rad per rad): whether the set
        # reaches it is the problem's conditioning. The pose is still solved.
        assert _pose_error(arm, armangle.ik(arm, pose, psi, tuple(gc)).q, pose) <= POSE_TOL
        return
    tol = max(tol, _tangent_tolerance(arm, pose, psi, tuple(gc), q))
    assert fs.contains(psi, tol=tol), str((q.tolist(), np.degrees(psi), fs.intervals.tolist()))
    sol = armangle.ik(arm, pose, psi, tuple(gc))
    assert _pose_error(arm, sol.q, pose) <= POSE_TOL
    seeded = armangle.ik(arm, pose, psi, tuple(gc), seed=q)
    assert _pose_error(arm, seeded.q, pose) <= POSE_TOL


def _check_members(arm: SRSArm, q: np.ndarray) -> None:
    pose = armangle.fk(arm, q)
    batch = feasible_arm_angles_batch(arm, pose)
    for k, gc in enumerate(GCS):
        iv = batch.intervals[k, : batch.count[k]]
        if not len(iv):
            continue
        width = iv[:, 1] - iv[:, 0]
        assert (width >= 0).all()
        points = np.concatenate([iv.ravel(), iv.mean(axis=1), 0.9 * iv[:, 0] + 0.1 * iv[:, 1],
                                 0.1 * iv[:, 0] + 0.9 * iv[:, 1]])
        sol = armangle.ik(arm, pose, points, gc)
        err = _pose_error(arm, sol.q, pose)
        assert (err <= POSE_TOL).all(), str((q.tolist(), gc, points[~(err <= POSE_TOL)].tolist(), err.max()))
        over = np.maximum(arm.lower - sol.q, sol.q - arm.upper) - _tan_tolerance(arm, sol.q)
        assert (over <= 0).all(), (gc, np.degrees(points[(over > 0).any(-1)]), over.max())
        # Sorted, disjoint; a zero-width interval is an isolated member, never a repeat.
        assert (np.diff(iv.ravel()) >= 0).all()
        assert len(np.unique(iv[width == 0, 0])) == int((width == 0).sum())


@pytest.mark.parametrize("name, q", FOUND, ids=[f"found{i}" for i in range(len(FOUND))])
def test_found_counterexamples(name, q):
    """The fixed example database: every counterexample found, both properties."""
    arm, q = PRESETS[name], np.array(q, dtype=float)
    _check_own(arm, q)
    _check_members(arm, q)


@PROPERTY_SETTINGS
@given(arm=arms(), data=st.data())
def test_own_arm_angle_is_in_own_set_and_ik_reaches_the_pose(arm, data):
    _check_own(arm, data.draw(joints(arm)))


@PROPERTY_SETTINGS
@given(arm=arms(), data=st.data())
def test_every_member_is_within_limits_and_reaches_the_pose(arm, data):
    """Exact special values only: within 1e-12 of a singular value, but not at it, the
    joints of theta_1, theta_3 (theta_5, theta_7) at an endpoint inside the singular
    window are not determined by the pose (the module docstring); the own-angle property
    and the FK property of test_kinematics cover those poses."""
    _check_members(arm, data.draw(joints(arm, near=False)))


@PROPERTY_SETTINGS
@given(arm=arms(), data=st.data(), n=st.integers(2, 5))
def test_a_batch_is_the_poses_one_by_one(arm, data, n):
    q = np.stack([data.draw(joints(arm)) for _ in range(n)])
    poses = armangle.fk(arm, q)
    whole = feasible_arm_angles_batch(arm, poses)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    sols = armangle.ik_all(arm, poses, psi)
    for i in range(n):
        one = feasible_arm_angles_batch(arm, poses[i])
        k = int(one.intervals.shape[-2])
        np.testing.assert_array_equal(whole.count[i], one.count)
        np.testing.assert_array_equal(whole.intervals[i, :, :k], one.intervals)
        assert np.isnan(whole.intervals[i, :, k:]).all()
        np.testing.assert_array_equal(armangle.ik_all(arm, poses[i], psi[i]).q, sols.q[i])


#: The seam counterexample of FOUND (own arm angle pi) and its mirror (q1 on its upper
#: limit, q5 negated: own arm angle -pi), both iiwa14: one isolated member at +-pi.
SEAM = {
    "pi": [-2.9670597283903604, 0.5, 0.0, -2.0943951023931953, -0.5, -2.0943951023931953, 0.0],
    "minus_pi": [2.9670597283903604, 0.5, 0.0, -2.0943951023931953, 0.5, -2.0943951023931953, 0.0],
}


def _within(arm, q, tol):
    return bool(((q >= arm.lower - tol) & (q <= arm.upper + tol)).all())


@pytest.mark.parametrize("which", SEAM)
def test_a_member_at_the_seam_is_in_the_set(which):
    """Against IK and FK alone: at the own arm angle (+-pi) the joints are q, on their limits
    (within LIMIT_TOL, IK's round-off), while 1e-6 rad to either side of the seam a joint is
    beyond its limit by ~1e-6 rad (q1 and q6 turn at rates of order 1): so +-pi is an
    isolated member, and the set must hold it (to 1e-9 rad, an endpoint's round-off) and not
    the angles 1e-6 away."""
    arm, q = presets.iiwa14(), np.array(SEAM[which])
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    assert abs(psi) == np.pi
    for p in (np.pi, -np.pi):
        sol = armangle.ik(arm, pose, p, tuple(gc))
        assert _pose_error(arm, sol.q, pose) <= POSE_TOL and _within(arm, sol.q, LIMIT_TOL)
    for p in (np.pi - 1e-6, -np.pi + 1e-6):
        assert not _within(arm, armangle.ik(arm, pose, p, tuple(gc)).q, 1e-8)
    fs = armangle.feasible_arm_angles(arm, pose, tuple(gc))
    assert fs.contains(psi, tol=1e-9) and fs.contains(-psi, tol=1e-9)
    assert not fs.contains(np.pi - 1e-6, tol=1e-9) and not fs.contains(-np.pi + 1e-6, tol=1e-9)
    # The rest of the set is what dense IK samples say (away from its endpoints).
    grid = np.linspace(-np.pi, np.pi, 721)[1:-1]
    ends = fs.intervals.ravel()
    grid = grid[np.min(np.abs(grid[:, None] - ends[None, :]), axis=1) > 1e-6]
    sols = armangle.ik(arm, pose, grid, tuple(gc))
    inside = ((sols.q >= arm.lower - LIMIT_TOL) & (sols.q <= arm.upper + LIMIT_TOL)).all(axis=-1)
    np.testing.assert_array_equal(fs.contains(grid, tol=0.0), inside)


@pytest.mark.parametrize("name", ["iiwa14", "zhou2015"])
def test_own_arm_angle_at_the_seam_with_joints_on_limits(name):
    """300 configurations per preset with the DH angle of joint 3 at 0 (then the own arm
    angle is 0 or +-pi; about half are at +-pi) and two or three other joints exactly on a
    limit, random elsewhere: at +-pi the own arm angle is a member (to 1e-9 rad, as in the
    own-angle property), which the seam bug broke for 8 of them (both signs of psi)."""
    arm = PRESETS[name]
    rng = np.random.default_rng(14)
    q = rng.uniform(arm.lower, arm.upper, size=(300, 7))
    q[:, 2] = (0.0 - arm.joint_offset[2]) * arm.joint_sign[2]
    for row in q:
        js = rng.choice([0, 1, 3, 4, 5, 6], size=rng.integers(2, 4), replace=False)
        row[js] = np.where(rng.random(len(js)) < 0.5, arm.lower[js], arm.upper[js])
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    at_seam = np.abs(np.abs(psi) - np.pi) <= 1e-12
    assert at_seam.sum() > 100
    poses = armangle.fk(arm, q)
    missing = []
    for k in np.nonzero(at_seam)[0]:
        fs = armangle.feasible_arm_angles(arm, poses[k], tuple(gc[k]))
        if not fs.contains(psi[k], tol=1e-9):
            missing.append((q[k].tolist(), float(psi[k]), fs.intervals.tolist()))
    assert not missing, missing


def test_a_slow_crossing_of_a_limit_at_the_own_arm_angle():
    """An exploring run's counterexample (a random arm hypothesis drew): q6 on its lower limit
    where theta_6's curve nearly touches it, so the set is a sliver [7.0e-9, 3.9e-7] rad and
    the own arm angle 0 lies 7e-9 outside it, beyond the rate-based tolerance (2.2e-9); the
    crossing's place is fixed only to sqrt(2 e / |q6''|) (:func:`_tangent_tolerance`)."""
    arm = SRSArm(name="random", d_bs=0.5, d_se=1.0, d_ew=1.0, d_wt=0.25,
                 lower=np.array([-2.96705973, -2.96705973, -2.96705973, -2.96705973, -2.96705973,
                                 -2.0943951023931953, -2.96705973]),
                 upper=np.array([2.96705973, 2.96705973, 2.96705973, 2.96705973, 2.96705973,
                                 2.0943951023931953, 2.96705973]),
                 joint_sign=np.ones(7), joint_offset=np.array([0.0, np.pi / 2, 0.0, 0.0, -np.pi, 0.0, 0.0]),
                 dh0_transform=np.eye(4), tool_transform=np.diag([-1.0, -1.0, 1.0, 1.0]))
    q = np.array([0.0, 0.0, 0.0, 1.0, 1.192092896e-07, -2.0943951023931953, 0.0])
    _check_own(arm, q)


#: Counterexamples of the last exploring run, both with the elbow 1e-5 rad from stretched,
#: above the window (docs/singular.md, near stretched with a side singular): open.
_L170 = np.radians(170)
NEAR_STRETCHED_OPEN = {
    # theta_2 = 0 exactly, q6 on its upper limit: IK at members of (+,+,+) near +-160 and
    # +-128 deg puts q6 4.9e-5 rad past its limit (the tilt, and theta_1, from round-off)
    "members": (presets.iiwa14(), [0.0, 0.0, 0.0, 4.92e-05, 0.0, 2.0943951023931953, 0.0], _check_members),
    # a random arm (q7 negated, the base turned by pi) with q5, q6, q7 on limits: the own arm
    # angle 0 is not in the set, which is one point at 20.0 deg
    "own": (SRSArm(name="random", d_bs=0.5, d_se=1.0, d_ew=1.0, d_wt=0.25, lower=np.full(7, -_L170),
                   upper=np.full(7, _L170), joint_sign=np.array([1.0] * 6 + [-1.0]), joint_offset=np.zeros(7),
                   dh0_transform=np.diag([-1.0, -1.0, 1.0, 1.0]), tool_transform=np.eye(4)),
            [0.0, 1.0, 0.0, 1e-05, -_L170, -_L170, _L170], _check_own),
}


@pytest.mark.xfail(strict=True, reason="near-stretched elbow above the window with limits or a singular "
                                       "side: open (docs/singular.md)")
@pytest.mark.parametrize("which", NEAR_STRETCHED_OPEN)
def test_near_stretched_counterexamples(which):
    arm, q, check = NEAR_STRETCHED_OPEN[which]
    check(arm, np.array(q))
