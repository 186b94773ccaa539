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
from hypothesis import example, given
from hypothesis import strategies as st

import armangle
from armangle import GCS, presets

from .helpers import POSE_TOL
from .test_singular import PRESETS, PROPERTY_SETTINGS, UNRESOLVED_ELBOW, arms, joints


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
        return  # solved as exactly stretched (folded): the open window (test_stretched_window)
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


#: The stretched-elbow window, open (README, special cases): the first three as reported, the
#: last one hypothesis found (theta_4 = 1.2e-6, q2 and q6 on their limits; the snapped plane
#: puts q2 5.8e-7 rad past its limit at the own arm angle).
STRETCHED = [
    (2.0, 0, 1.0, 1e-7, 0.2, 0.5, 0.1),
    (1.0, 0, 1.0, -1e-7, 0.2, 0.5, 0.1),
    (0.0, -2.0943951023931953, -2.9670597283903604, 1.209789175606073e-06, 0.0, -2.0943951023931953, 0.0),
]


@pytest.mark.xfail(strict=True, reason="stretched-elbow window open: theta_4 below 1.4e-6 rad is solved as 0")
@pytest.mark.parametrize("q", STRETCHED, ids=["joint1-blocks", "own-pi-missing", "q2-past-limit"])
def test_stretched_window(q):
    """The own arm angle in its own GC's set (to 1e-9 rad) and IK there within the limits."""
    arm = presets.iiwa14()
    q = np.array(q)
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    assert armangle.feasible_arm_angles(arm, pose, tuple(gc)).contains(psi, tol=1e-9)
    sol = armangle.ik(arm, pose, psi, tuple(gc))
    assert (sol.q >= arm.lower).all() and (sol.q <= arm.upper).all()
