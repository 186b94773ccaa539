"""The lazy certified search (cpp/certified.hpp with the seed's arm angle, GC bounds before any
set and arcs of the whole circle before a set is swept) against the search it replaced, kept
callable as ``lazy=False`` of ``_core.nearest_certified`` (every GC it reaches swept, its set's
pieces bounded): each is a proof, so each distance is within the larger of the two gaps of the
other's. ROUND (1e-12 rad) is the round-off of two distances of order 1 computed from joints
that IK gives at arm angles a few ulp apart, and the ~1e-12 by which an in-limit solution at
an arm angle just outside an exact set (IK settling a joint onto its limit) may be nearer
than the set's minimum; it is the reference tolerance of tests/test_nearest_certified.py.

The pairs: random joints (a third with joints within 1e-3 rad of a limit), joints on the
singular set (tests/native_cases.singular_joints: theta_2 or theta_6 at 0 or pi exactly or
within 1e-12..1e-6, the stretched elbow, limits, +-pi, both sides at once) and the home pose;
seeds 0.01 and 0.1 rad off the joints, from other random joints, with one to three joints
exactly on a limit, and with joints exactly 0.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings

import armangle
from armangle import _core, presets
from armangle.arm.nearest import _pack

from .helpers import examples, random_joints
from .native_cases import singular_joints
from .test_nearest_certified import _ARMS, singular_cases

N = 2400
ROUND = 1e-12
#: ik.hpp's LIMIT_TOL [rad]: IK's joints count as within a limit to this, and answers are then
#: put onto it, which moves a distance by at most sqrt(7) LIMIT_TOL.
LIMIT_TOL = 1e-10
#: The stretched elbow's window (|theta_4| up to sqrt(2 STRETCH_TOL), docs/singular.md) [rad].
WINDOW = 1.5e-6


def _slack(arm, q, on_limit):
    """How far the two searches' answers may differ beyond their gaps [rad] for joints q: ROUND;
    where either answer has a joint on a limit (``on_limit``), sqrt(7) LIMIT_TOL more: the
    bounds count the limits widened by LIMIT_TOL, as IK does, and an answer found within it is
    put onto the limit, nearer the seed by up to that (an exploring run found 4.8e-11 at
    theta_4 = 0 with q_1 on its limit); inside the stretched window (0 < |theta_4| <= WINDOW),
    where the sets are known to miss configurations (issue 26 item 2; the strict xfails of
    tests/test_limit_settle.py) and IK is past a limit by up to 2 |theta_4| (1 + 1 / |sin
    theta_2| + 1 / |sin theta_6|) per joint (test_the_stretched_window), each search may
    settle a different such solution onto the limits: sqrt(7) times that and LIMIT_TOL more."""
    th = arm.dh_from_joints(q)
    t4 = np.abs(th[..., 3])
    s2, s6 = np.abs(np.sin(th[..., 1])), np.abs(np.sin(th[..., 5]))
    with np.errstate(divide="ignore", invalid="ignore"):
        window = 2.0 * t4 * (1.0 + 1.0 / s2 + 1.0 / s6) + LIMIT_TOL
    return (ROUND + np.where((t4 > 0.0) & (t4 <= WINDOW), np.sqrt(7.0) * window, 0.0)
            + np.where(on_limit, np.sqrt(7.0) * LIMIT_TOL, 0.0))


def _urdf_arm():
    pybullet_data = pytest.importorskip("pybullet_data", reason="pybullet provides the iiwa URDF")
    from pathlib import Path

    return armangle.arm_from_urdf(Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf",
                                  tip_link="lbr_iiwa_link_7")


def _arm(name):
    return {"iiwa14": presets.iiwa14, "zhou2015": presets.zhou2015, "urdf iiwa": _urdf_arm}[name]()


def _pairs(arm, rng, n):
    """(joints, seeds) (n, 7) each: see the module docstring."""
    q = np.concatenate([random_joints(arm, rng, n - n // 3 - 8), singular_joints(arm, rng, n // 3),
                        np.zeros((8, 7))])
    q = np.clip(q, arm.lower, arm.upper)
    kind = np.arange(n) % 5
    other = random_joints(arm, rng, n)
    seeds = np.where((kind == 0)[:, None], q + 0.01 * rng.normal(size=(n, 7)),
                     np.where((kind == 1)[:, None], q + 0.1 * rng.normal(size=(n, 7)), other))
    for i in np.flatnonzero(kind == 3):  # one to three joints exactly on a limit
        for j in rng.choice(7, size=rng.integers(1, 4), replace=False):
            seeds[i, j] = arm.lower[j] if rng.random() < 0.5 else arm.upper[j]
    for i in np.flatnonzero(kind == 4):  # seeds near the joints with one to three exactly 0
        seeds[i] = q[i] + 0.1 * rng.normal(size=7)
        seeds[i, rng.choice(7, size=rng.integers(1, 4), replace=False)] = 0.0
    return q, seeds


def _both(arm, poses, seeds):
    """(lazy, reference) results of _core.nearest_certified: dicts of q, gc, d, gap, status."""
    out = []
    n = len(poses)
    pack = _pack(arm)
    for lazy in (True, False):
        q, gc = np.empty((n, 7)), np.empty(n, dtype=np.int64)
        psi, d2, gap, status = np.empty(n), np.empty(n), np.empty(n), np.empty(n, dtype=np.int8)
        _core.nearest_certified(np.ascontiguousarray(poses), np.ascontiguousarray(seeds), pack, np.inf, 1e-9,
                                q, gc, psi, d2, gap, status, 0, n, lazy)
        out.append({"q": q, "gc": gc, "psi": psi, "d": np.sqrt(d2), "gap": gap, "status": status})
    return out


def _check(arm, q, seeds):
    """Both searches on the poses of joints q (n, 7): equal within their gaps and _slack."""
    poses = armangle.fk(arm, q)
    new, old = _both(arm, poses, seeds)
    found = old["gc"] >= 0
    assert np.array_equal(new["gc"] >= 0, found)
    assert np.array_equal(new["status"], old["status"])
    on_limit = np.zeros(len(q), dtype=bool)
    for r in (new, old):
        on_limit |= ((r["q"] == arm.lower) | (r["q"] == arm.upper)).any(axis=-1)
    tol = (np.maximum(new["gap"], old["gap"]) + _slack(arm, q, on_limit))[found]
    dn, do = new["d"][found], old["d"][found]
    assert (dn <= do + tol).all(), np.max(dn - do - tol)
    # The other way, a lazy answer may be nearer: the circle's arcs offer every arm angle where
    # IK is within the limits, so it can find a solution just outside its GC's exact set (on the
    # singular set, where the joints turn at ~1 / |sin theta_2| rad per rad, 1e-12 rad past a
    # set's end is 1e-3 rad nearer). Each such answer must be a solution outside that set.
    for i in np.flatnonzero(found)[do > dn + tol]:
        assert np.abs(armangle.fk(arm, new["q"][i]) - poses[i]).max() < 1e-9
        gc = armangle.GCS[int(new["gc"][i])]
        assert not armangle.feasible_arm_angles(arm, poses[i], gc).contains(float(new["psi"][i]), tol=0.0)
    q = new["q"][found]
    assert ((arm.lower <= q) & (q <= arm.upper)).all()
    return new, old


@pytest.mark.parametrize("name", ["iiwa14", "zhou2015", "urdf iiwa"])
def test_lazy_search_is_the_reference_within_their_gaps(name):
    arm = _arm(name)
    rng = np.random.default_rng(2600 + len(name))
    q, seeds = _pairs(arm, rng, N)
    poses = armangle.fk(arm, q)
    new, old = _check(arm, q, seeds)
    found = old["gc"] >= 0
    assert found.mean() > 0.9
    # Off the singular set both are proven to the gap asked.
    regular = np.arange(N) < N - N // 3 - 8
    assert (new["gap"][found & regular] <= 1e-9).mean() > 0.99
    # The lazy search's answers reach their poses.
    for i in np.flatnonzero(found)[::97]:
        assert np.abs(armangle.fk(arm, new["q"][i]) - poses[i]).max() < 1e-9


@settings(max_examples=examples(200), suppress_health_check=[HealthCheck.too_slow])
@given(case=singular_cases())
# Found by an exploring run (20,000 examples): theta_4 = 0, q_1 1e-10 below its lower limit;
# the reference answered 2.8e-10 farther with a gap of 2.3e-10, both answers on the limit.
@example(case=("iiwa14",
               [-2.9670597284903604, 1.84915996040631, -2.069367378355432, 0.0, -1.0942823489431799,
                -0.31474603111966737, 1.96178480571587],
               [-2.908947918070725, 1.8856172000249176, -2.0399541286898795, 0.002842224131579679,
                -1.0396110502819351, -0.38839143981983404, 1.9454938109165647]))
def test_lazy_search_on_the_singular_set(case):
    """The singular set as tests/test_nearest_certified.py draws it, one pair per example."""
    name, q, s = case
    arm = _ARMS[name]
    q, s = np.array(q), np.array(s)
    _check(arm, q[None], s[None])


def test_a_solution_just_past_its_set_on_the_singular_set():
    """tests/test_native_nearest.py's iiwa14 pair 1221 (theta_2 = 1e-10): the reference search
    answers 1.08e-3 rad with gap 2e-5 (over the exact sets); the lazy one finds a solution
    9.3e-6 rad from the seed, within the limits and reaching the pose, at an arm angle 9e-13
    rad past its set's end."""
    arm = presets.iiwa14()
    pose = np.eye(4)
    pose[:3] = [[-0.059012242083486065, -0.3173712304255194, -0.946463447462432, -0.46798857231658075],
                [0.14996215648264982, 0.9345381184419105, -0.32272256940308164, -0.10960136539154386],
                [0.9869290283031266, -0.16097828200488876, -0.007555515561576687, 0.9624382472887364]]
    seed = np.array([1.9245902547763993, 1e-10, 1.4121677136270634, 1.0945171833905984, 0.2809169329821972,
                     0.5005552160238427, 3.054326190991077])
    new, old = _both(arm, pose[None], seed[None])
    assert old["d"][0] > 1e-3 and new["d"][0] < 1e-5
    near = armangle.ik_nearest(arm, pose, seed)
    assert float(near.distance) == new["d"][0]
    assert np.abs(armangle.fk(arm, near.q) - pose).max() < 1e-9
    assert ((arm.lower <= near.q) & (near.q <= arm.upper)).all()
    sets = armangle.feasible_arm_angles(arm, pose, tuple(int(v) for v in near.gc))
    psi = float(near.arm_angle)
    assert not sets.contains(psi, tol=0.0) and sets.contains(psi, tol=1e-11)
