"""IK at a configuration's own arm angle with a joint exactly on a limit, near the singular
set: the returned joints are never past a limit (cpp/ik.hpp, settle_onto_limits).

Why they landed past it: with theta_2 (theta_6) within ~1e-8 of 0 or pi, theta_1 and theta_3
(theta_5, theta_7) turn at up to 1 / |sin theta_2| rad per rad of psi, and the own arm angle,
like any endpoint of a set, is known to ~eps; the computed joint of q on its limit was up to
eps / |sin theta_2| past it (measured before the rule: 121 of 400 and 567 of 2,000 of the cases
below, by up to 1.7e-2 rad at |sin theta_2| = 1e-12). Turning theta_1 back onto the limit and
theta_3 the other way keeps the sum that the pose fixes: the pose moves by at most
2 |sin theta_2| times the turn (<= 2e-12 by the rule's bound, as a split in the singular
window), well within POSE_TOL.

Tolerances: POSE_TOL (1e-10, tests/helpers.py) on FK; none on the limits (strictly within
[lower, upper]: a settled joint is the limit itself).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import armangle
import armangle.arm.plane
from armangle import GCS, presets

from .helpers import POSE_TOL, examples
from .test_singular import PRESETS, PROPERTY_SETTINGS, PSI_ROUND_OFF, UNRESOLVED_ELBOW, arms, joints


class _Fixed:
    """A stand-in for hypothesis' data object that draws one fixed joint vector (for @example)."""

    def __init__(self, q):
        self.q = np.array(q, dtype=float)

    def draw(self, strategy):
        return self.q.copy()


NEAR = [0.0, 1e-12, -1e-12, 1e-10, -1e-10, 1e-9, -1e-9, 1e-8, -1e-8]


def _cases(arm, n, seed):
    """n joint vectors within the limits: theta_2 or theta_6 (q of DH angle 0) within 1e-8 of
    0, and one or two of the other joints (mostly of the near-singular side) exactly on a
    limit."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(arm.lower, arm.upper, size=(n, 7))
    for i in range(n):
        s = rng.choice([1, 5])
        q[i, s] = (rng.choice(NEAR) - arm.joint_offset[s]) * arm.joint_sign[s]
        pair = [s - 1, s + 1]
        for j in rng.choice(pair if rng.random() < 0.8 else [0, 2, 4, 6, 6 - s],
                            size=rng.integers(1, 3), replace=False):
            q[i, j] = arm.upper[j] if rng.random() < 0.5 else arm.lower[j]
    return q


def _check(arm, q):
    """IK at each q's own arm angle and GC: FK to POSE_TOL, joints within the limits exactly.
    Returns how many joints came back exactly on a limit."""
    poses = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    on = 0
    for g in GCS:
        rows = (gc == np.array(g)).all(axis=1)
        if not rows.any():
            continue
        sol = armangle.ik(arm, poses[rows], psi[rows], g)
        err = np.abs(armangle.fk(arm, sol.q) - poses[rows]).max(axis=(-1, -2))
        assert (err <= POSE_TOL).all(), (g, err.max())
        low, high = sol.q < arm.lower, sol.q > arm.upper
        assert not (low | high).any(), (g, q[rows][(low | high).any(-1)][:3].tolist(),
                                        np.maximum(arm.lower - sol.q, sol.q - arm.upper).max())
        assert sol.within_limits.all()
        on += int(((sol.q == arm.lower) | (sol.q == arm.upper)).sum())
    return on


@pytest.mark.parametrize("name", ["iiwa14", "zhou2015", "flipped"])
def test_own_arm_angle_on_a_limit_near_singular(name):
    """3,000 configurations per arm (the module docstring)."""
    arm = PRESETS[name]
    assert _check(arm, _cases(arm, 3000, 7)) > 1000


def test_reported_cases():
    """A joint on a limit with theta_6 = 1e-12 and with theta_2 = 1e-10: before the rule IK
    returned q7 6.8e-3 rad and q1 3.8e-6 rad past their limits."""
    arm = presets.iiwa14()
    rng = np.random.default_rng(1)
    q = rng.uniform(arm.lower, arm.upper, size=(2, 7))
    q[0, 5], q[0, 6] = 1e-12, arm.upper[6]
    q[1, 1], q[1, 0] = -1e-10, arm.lower[0]
    _check(arm, q)


#: theta_4 within this of 0 or pi (|sin theta_4|) with theta_2 or theta_6 within
#: SIDE_EXEMPT of 0 or pi: the pose fixes theta_4 only to ~1e-16 m / (d |sin theta_4|), which
#: moves the tilt |sin theta_2| at the own arm angle by ~2.5e-16 / |sin theta_4|, beyond the
#: singular window (1e-12) below |sin theta_4| ~ 2.5e-4; IK there takes theta_1 from that
#: round-off and may leave the limits. The open stretched-elbow problem (README, special
#: cases); exempt from the limit half of the property here.
ELBOW_EXEMPT, SIDE_EXEMPT = 1e-3, 1e-9
#: 1e-15 [rad]: twice the theta_4 resolution's numerator (~5e-16 rad at |sin theta_4| = 1).
ELBOW_SLACK = 1e-15


@PROPERTY_SETTINGS
@given(arm=arms(), data=st.data())
@example(arm=PRESETS["iiwa14"], data=_Fixed([0.0, -2.0943951023931953, 0.0, -1e-05, 0.0, 1.0, 0.0]))
def test_ik_at_own_arm_angle_never_past_a_limit(arm, data):
    """The strategies of test_singular (joints at 0, on limits, +-pi, within 1e-12 of them)."""
    q = data.draw(joints(arm))
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    sol = armangle.ik(arm, pose, psi, tuple(gc))
    assert np.abs(armangle.fk(arm, sol.q) - pose).max() <= POSE_TOL
    th = arm.dh_from_joints(q)
    if 0.0 < abs(np.sin(th[3])) < UNRESOLVED_ELBOW:
        return  # in the window: its own tests (test_window_configurations_are_in_their_sets)
    if abs(np.sin(th[3])) < ELBOW_EXEMPT and min(abs(np.sin(th[1])), abs(np.sin(th[5]))) < SIDE_EXEMPT:
        return
    if armangle.arm.plane.arm_plane(arm, pose).distance == 0:
        return  # the wrist on the shoulder: psi covers one family of a 3-D self-motion
    # Near stretched (folded) the pose fixes theta_4 only to ~5e-16 / |sin theta_4| rad, and
    # the joints at the own arm angle move with it by up to about as much (ELBOW_SLACK times
    # that, with room for theta_2's factor d_ew / (d_se + d_ew) <= 1 and the arm's lengths):
    # a joint on its limit may land that far past it (found: theta_4 = -1e-5, q2 on its limit,
    # 9.8e-12 rad past). Elsewhere no slack at all.
    s4 = abs(np.sin(th[3]))
    slack = ELBOW_SLACK / s4 if 0.0 < s4 < ELBOW_EXEMPT else 0.0  # exactly 0: on the plane's family
    within = (sol.q >= arm.lower - slack).all() and (sol.q <= arm.upper + slack).all()
    assert within, (q.tolist(), sol.q.tolist())


#: The stretched-elbow window (docs/singular.md, "Inside the window"): the issue's three
#: reproducers and one case hypothesis found (theta_4 = 1.2e-6, q2, q3 and q6 on their
#: limits; bend 0 puts q2 5.8e-7 rad past its limit at the own arm angle, and the own arm
#: angle, 10 deg, is an isolated member of the union over bends, at its own bend only).
STRETCHED = [
    (0.5, 0, 0.5, 1e-7, 0, 0.5, 0),
    (2.0, 0, 1.0, 1e-7, 0.2, 0.5, 0.1),
    (1.0, 0, 1.0, -1e-7, 0.2, 0.5, 0.1),
    (0.0, -2.0943951023931953, -2.9670597283903604, 1.209789175606073e-06, 0.0, -2.0943951023931953, 0.0),
]


@pytest.mark.parametrize("q", STRETCHED,
                         ids=["nearest-farther", "joint1-blocks", "own-pi-missing", "q2-past-limit"])
def test_stretched_window(q):
    """The own arm angle in its own GC's set (to 1e-9 rad), IK there within the limits and
    reaching the pose (POSE_TOL), and ik_nearest from q + 0.01 no farther than q itself
    (0.0265 rad; to its gap)."""
    arm = presets.iiwa14()
    q = np.array(q)
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    assert armangle.feasible_arm_angles(arm, pose, tuple(gc)).contains(psi, tol=1e-9)
    sol = armangle.ik(arm, pose, psi, tuple(gc))
    assert np.abs(armangle.fk(arm, sol.q) - pose).max() <= POSE_TOL
    assert (sol.q >= arm.lower).all() and (sol.q <= arm.upper).all()
    seed = q + 0.01
    near = armangle.ik_nearest(arm, pose, seed)
    assert near.distance <= np.linalg.norm(seed - q) + near.gap


#: How far a configuration of the window may put the wrist from where its pose has it [m]:
#: the window's premise, STRETCH_TOL d_se d_ew / (d_se + d_ew) (2.05e-13 m on the iiwa14),
#: plus FK round-off (~1e-15 m).
WINDOW_REACH = 2.1e-13


def test_a_single_bend_cannot_hold_the_window():
    """Why no single theta_4 serves the window (docs/singular.md): q (theta_2 = 0, theta_4 =
    1e-7) and the plane's own solution at q's arm angle and GC (theta_4 = 0) both reach
    q's pose, both within the limits, and differ by more than 0.1 rad in theta_1 and in
    theta_2 (0 against ~5e-8): two configurations at one arm angle and GC, which one family
    of one bend never has (it has one there, or, at a singular point, splits of one
    theta_1 + theta_3 at one theta_2). Checked by FK alone, independently of the plane."""
    arm = presets.iiwa14()
    q = np.array(STRETCHED[0])
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    other = armangle.ik(arm, pose, psi, tuple(gc))
    assert other.within_limits and other.q[3] == 0.0
    assert abs(armangle.arm_angles_from_joints(arm, other.q)[0] - psi) <= 1e-9
    for r in (q, other.q):
        assert np.abs(armangle.fk(arm, r) - pose).max() <= WINDOW_REACH
    assert abs(other.q[0] - q[0]) > 0.1 and abs(other.q[1] - q[1]) > 1e-8


def _undetermined(arm, q):
    """Whether a tan-type joint of q (theta_1, theta_3; theta_5, theta_7) lies on a limit to
    within its own uncertainty PSI_ROUND_OFF / |sin theta_2| (|sin theta_6|), that side tiny
    but not exactly 0 (test_singular's conditioning). With the elbow stretched the tilt is
    the same at every arm angle, so such a joint is on or past its limit at every psi as
    round-off has it (found: theta_2 = 1e-8, q1 on its upper limit, own arm angle 70 deg
    from the set): whether the set holds q is not decided by the pose."""
    th = arm.dh_from_joints(q)
    for side, pair in ((1, (0, 2)), (5, (4, 6))):
        s = abs(np.sin(th[side]))
        if s > 0.0:
            slack = PSI_ROUND_OFF / max(s, 1e-300)  # (a subnormal tilt: no overflow)
            if any(min(abs(q[j] - arm.lower[j]), abs(q[j] - arm.upper[j])) <= slack for j in pair):
                return True
    return False


#: [rad times |sin theta_2|]: the azimuth of a side's tilt, theta_1 (theta_5), is fixed by
#: pose entries carrying ~1e-16 m of round-off per metre only to ~1e-16 / |sin theta_2|; ten
#: times that. At theta_4 = 0 the tilt is the same at every arm angle, so q's own theta_1
#: and theta_3 may differ from the plane's by that much (measured: 6.4e-8 rad beyond the
#: gap at theta_2 = -1e-10).
TILT_ROUND_OFF = 1e-15


def _conditioning(arm, q):
    """How much farther than q ik_nearest may be [rad]: theta_1 and theta_3 (theta_5 and
    theta_7) each off by TILT_ROUND_OFF / |sin| of their side, a side exactly 0 adding
    nothing (any split is exact there)."""
    th = arm.dh_from_joints(q)
    total = 0.0
    for side in (1, 5):
        s = abs(np.sin(th[side]))
        if s > 0.0:
            total += np.sqrt(2.0) * TILT_ROUND_OFF / s
    return total


#: theta_4 (DH) in the window: exactly 0 a third of the time (the part that is asserted).
_WINDOW_T4 = st.one_of(st.just(0.0),
                       st.sampled_from([-0.0, 1e-7, -1e-7, 1.4e-6, -1.4e-6, 1.5e-6, 3e-8, -1e-9]),
                       st.floats(-1.5e-6, 1.5e-6))
_WINDOW_Q2 = st.one_of(st.sampled_from([0.0, -0.0, 1e-12, -1e-12, 1e-10, -1e-8, 1e-6]), st.floats(-2.0, 2.0))


@settings(max_examples=examples(300), suppress_health_check=[HealthCheck.too_slow])
@given(t4=_WINDOW_T4, q2=_WINDOW_Q2, u=st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7),
       on_limit=st.lists(st.tuples(st.sampled_from([0, 2, 4, 5, 6]), st.booleans()), max_size=2))
# Found: theta_2 = 1e-8 with q1 on its upper limit, stretched: q1 undetermined (_undetermined).
@example(t4=0.0, q2=1e-8, u=[0.3] * 7, on_limit=[(0, True)])
def test_the_stretched_window(t4, q2, u, on_limit):
    """iiwa14 (DH angles are its joints), theta_4 in [-1.5e-6, 1.5e-6], theta_2 exactly 0,
    tiny or anywhere, other joints random and on limits. Everywhere: IK at the own arm angle
    reaches the pose (POSE_TOL: the plane's bend is one the pose allows, WINDOW_REACH).
    At theta_4 = 0 exactly (the plane's own bend, so q lies on the plane's family): the own
    arm angle is in its own set (1e-9 rad), IK there is within the limits exactly, and
    ik_nearest from a seed 0.01 rad off is no farther than q by more than its gap and the
    pose's conditioning (_conditioning; 1e-12 for the distance's round-off), unless
    a joint is on a limit to within its own conditioning (_undetermined). Inside the window
    (0 < |theta_4|) the last three are test_window_configurations_are_in_their_sets'; there, away
    from the side singularities, IK at the own arm angle is past a limit by at most the
    bend's first-order move (below)."""
    arm = presets.iiwa14()
    q = arm.lower + np.array(u) * (arm.upper - arm.lower)
    q[1], q[3] = q2, t4
    for j, up in on_limit:
        q[j] = arm.upper[j] if up else arm.lower[j]
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    sol = armangle.ik(arm, pose, psi, tuple(gc))
    assert np.abs(armangle.fk(arm, sol.q) - pose).max() <= POSE_TOL
    th = arm.dh_from_joints(q)
    s2, s6 = abs(np.sin(th[1])), abs(np.sin(th[5]))
    if t4 != 0.0 and min(s2, s6) >= 100.0 * abs(t4):
        # Inside the window, away from the side singularities: the plane's bend (0) differs
        # from q's by |theta_4|, which at the own arm angle tilts the upper arm and the
        # forearm by at most that, so moves theta_2, theta_4, theta_6 by at most |theta_4|
        # and theta_1, theta_3 (theta_5, theta_7), azimuths of tilts of size |sin theta_2|
        # (|sin theta_6|), by at most |theta_4| / |sin| (to first order: |theta_4| / |sin|
        # <= 1e-2 here); twice that.
        slack = 2.0 * abs(t4) * (1.0 + 1.0 / max(s2, 1e-300) + 1.0 / max(s6, 1e-300))
        assert (sol.q >= arm.lower - slack).all() and (sol.q <= arm.upper + slack).all(), q.tolist()
    if t4 != 0.0 or _undetermined(arm, q):
        return
    assert armangle.feasible_arm_angles(arm, pose, tuple(gc)).contains(psi, tol=1e-9), q.tolist()
    assert sol.within_limits and (sol.q >= arm.lower).all() and (sol.q <= arm.upper).all(), q.tolist()
    seed = np.clip(q + 0.01 * np.where(np.arange(7) % 2 == 0, 1.0, -1.0), arm.lower, arm.upper)
    near = armangle.ik_nearest(arm, pose, seed)
    bound = np.linalg.norm(seed - q) + near.gap + _conditioning(arm, q) + 1e-12
    assert near.distance <= bound, (q.tolist(), near.distance, bound)


#: The window property's elbows (DH theta_4: inside the window, both GC4) and sides (theta_2 or
#: theta_6: exactly 0, -0, or within 1e-9 of 0).
_IN_WINDOW_T4 = st.sampled_from([1e-7, -1e-7, 1e-6, -1e-6, 1.2e-6, -1.2e-6, 1e-12, -1e-12, 3e-9])
_SIDE_ZERO = st.sampled_from([0.0, -0.0, 1e-9, -1e-9, 1e-10, -1e-12])


@settings(max_examples=examples(30), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(t4=_IN_WINDOW_T4, sides=st.sampled_from([(1,), (5,), (1, 5)]), s2=_SIDE_ZERO, s6=_SIDE_ZERO,
       u=st.lists(st.floats(0.001, 0.999), min_size=7, max_size=7),
       on_limit=st.lists(st.tuples(st.sampled_from([0, 1, 2, 4, 5, 6]), st.booleans()), max_size=2))
# Found: theta_2 = -1e-9, q6 on its upper limit, theta_4 = 1.2e-6: the nearest sits on a cliff in
# the bend (past the limit one ulp of bend later), 1.9e-10 rad from the side-singular bend t_2.
@example(t4=1.2e-6, sides=(1,), s2=-1e-9, s6=0.0,
         u=[0.129, 0.5, 0.3, 0.5, 0.91, 0.5, 0.0026], on_limit=[(5, True)])
def test_window_configurations_are_in_their_sets(t4, sides, s2, s6, u, on_limit):
    """iiwa14 (DH angles are its joints), theta_4 inside the window, theta_2 and/or theta_6
    exactly 0 or within 1e-9 of it, up to two other joints exactly on limits (the rest at
    least 0.1 % of their range inside: WINDOW_MANY_LIMITS has the cases of five): the
    configuration's own arm angle lies in its own GC's set (1e-9 rad), IK there reaches the
    pose (POSE_TOL) strictly within the limits, and ik_nearest from q + 0.01 is no farther
    than q by more than its gap and the pose's conditioning (_conditioning: theta_1, theta_3 of
    a side at 1e-10 are fixed by the pose only to 1e-5 rad; nothing at exactly 0)."""
    arm = presets.iiwa14()
    q = arm.lower + np.array(u) * (arm.upper - arm.lower)
    q[3] = t4
    for side, value in ((1, s2), (5, s6)):
        if side in sides:
            q[side] = value
    for j, up in on_limit:
        if j not in sides:
            q[j] = arm.upper[j] if up else arm.lower[j]
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    assert armangle.feasible_arm_angles(arm, pose, tuple(gc)).contains(psi, tol=1e-9), q.tolist()
    sol = armangle.ik(arm, pose, psi, tuple(gc))
    assert np.abs(armangle.fk(arm, sol.q) - pose).max() <= POSE_TOL, q.tolist()
    assert (sol.q >= arm.lower).all() and (sol.q <= arm.upper).all(), q.tolist()
    seed = q + 0.01
    near = armangle.ik_nearest(arm, pose, seed)
    bound = np.linalg.norm(seed - q) + near.gap + _conditioning(arm, q) + 1e-12
    assert near.distance <= bound, (q.tolist(), float(near.distance), bound)


@pytest.mark.parametrize("q", STRETCHED)
def test_window_sets_hold_every_bend(q):
    """The dense check of the window's sets against the sets of single bends: at 1,000 bends
    evenly over [0, BEND_MAX] (the window's table has 65 and the side-singular ones), every
    arm angle of the exact set of that bend (its ends and 64 points between, per interval) is
    in the window's set of the same GC (1e-9 rad), for all 8 GCs. Each bend's set is the
    sweep's of that bend's plane, independent of the window's computation."""
    from armangle import _core
    from armangle.arm.feasible import feasible_pack
    from armangle.arm.feasible_results import select_flat
    from armangle.arm.window import BEND_MAX
    arm = presets.iiwa14()
    pose = armangle.fk(arm, np.array(q))
    sets = armangle.feasible_arm_angles_all(arm, pose)
    checked = 0
    for t in np.linspace(0.0, BEND_MAX, 1000):
        f, n = _core.feasible_flat(pose, feasible_pack(arm), 0, 2, float(t))
        for k, g in enumerate(GCS):
            one = select_flat(f, n, k)
            for lo, hi in one.intervals:
                psi = np.linspace(lo, hi, 66)
                assert sets[g].contains(psi, tol=1e-9).all(), (t, g, lo, hi)
                checked += len(psi)
    assert checked > 0


#: Found by test_window_configurations_are_in_their_sets before its other joints were kept off
#: the limits: every joint but theta_2 (1e-9; 0) and theta_4 (1e-7) on its lower limit.
WINDOW_MANY_LIMITS = {
    # The own arm angle (-0.0036 rad) is an isolated member of P at a corner of five limits
    # whose root curves move with the bend: the oracle says yes there (ik at it is within the
    # limits), but no sample of O minus U lands on it, so the set misses it.
    "five-limits-corner": (1e-9, "contains"),
    # At the side-singular point every split theta_1 + theta_3 = -340 deg is allowed, and the
    # nearest is q's own (-170, -170); the kernels' split nearest the seed takes the sum's
    # representative in (-pi, pi] (20 deg), 3.6 rad away. The same at theta_4 = 1e-3, outside
    # the window: a limit of the seeded split, not of the window.
    "wrapped-sum-split": (0.0, "nearest"),
}


@pytest.mark.xfail(strict=True, reason="open: see WINDOW_MANY_LIMITS")
@pytest.mark.parametrize("case", list(WINDOW_MANY_LIMITS))
def test_window_many_limits(case):
    q2, what = WINDOW_MANY_LIMITS[case]
    arm = presets.iiwa14()
    q = arm.lower.copy()
    q[1], q[3] = q2, 1e-7
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    sol = armangle.ik(arm, pose, psi, tuple(gc))
    assert (sol.q >= arm.lower).all() and (sol.q <= arm.upper).all()  # holds in both cases
    if what == "contains":
        assert armangle.feasible_arm_angles(arm, pose, tuple(gc)).contains(psi, tol=1e-9)
    else:
        near = armangle.ik_nearest(arm, pose, q + 0.01)
        assert near.distance <= np.linalg.norm(0.01 * np.ones(7)) + near.gap
