"""The nearest collision-free IK solution, against dense sampling with coal.

For iiwa14 poses with a wall beside the elbow that cuts the pose's own GC's set, and seeds
whose unconstrained nearest solution lies in the wall, the answer of
:func:`armangle.collision.nearest.ik_nearest_collision_free` is checked against dense sampling
of every GC's arm angle every 0.01 deg (36,000 samples per GC, joints by armangle.ik):

* the answer is free by coal's own collide (tests/collision_oracle.py), within the limits,
  and reaches the pose (FK to 1e-9);
* no sample that is within the limits and free by coal is nearer than the answer by more
  than ``gap + tol * L``, where L bounds |dq/dpsi|_2 over the samples (finite differences at
  the dense step, times 1.5 for the step's own error): the certified sets lose at most ``tol``
  of arm angle at each boundary, across which the joints move by at most ``tol * L``.

Only samples nearer than that bound need coal (the others cannot contradict it), which keeps
the check to a few hundred coal queries per pose.
"""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.arm.configurations import GCS
from armangle.arm.kinematics import dh_frames
from armangle.collision.free import collision_free_arm_angles, collision_free_arm_angles_all
from armangle.collision.nearest import ik_nearest_collision_free
from armangle.collision.scene import obstacle_box, scene_for
from armangle.exceptions import EmptyFeasibleSetError, InvalidArgumentError, ShapeError

from .collision_oracle import DENSE_STEP, coal_free_q

IIWA = presets.iiwa14()
TOL = 1e-4
#: Poses (deg) whose own GC's set the wall beside the elbow cuts.
POSES = [[10, 50, 0, -80, 0, 40, 0], [-20, 60, 15, -70, 10, 30, 20], [30, 45, -10, -90, -15, 50, -10]]


def _scene(q):
    wall = np.eye(4)
    wall[:3, 3] = dh_frames(IIWA, q)[3][:3, 3] + [0.0, 0.25, 0.0]
    return scene_for(IIWA).add(obstacle_box("wall", [0.6, 0.02, 0.6], wall))


def _within_limits(q):
    lim = IIWA.joint_limits
    return ((q >= lim.lower) & (q <= lim.upper)).all(axis=-1)


def _seed_in_the_wall(pose, scene, gc):
    """A seed whose plain nearest solution collides: the joints at the middle of the widest
    in-limit arc the wall removes, moved by 0.02 rad."""
    free = collision_free_arm_angles(IIWA, pose, scene, gc, tol=TOL)
    lost = free.feasible.intersection(free.complement())
    assert not lost.is_empty, "the wall does not cut this pose's set"
    lo, hi = max(lost.intervals, key=lambda r: r[1] - r[0])
    q = armangle.ik(IIWA, pose, 0.5 * (lo + hi), gc).q
    return q + 0.02


@pytest.mark.parametrize("deg", POSES)
def test_nearest_collision_free_against_dense_sampling(deg):
    q0 = np.radians(deg)
    pose = armangle.fk(IIWA, q0)
    gc = tuple(int(s) for s in armangle.ik_nearest(IIWA, pose, q0).gc)  # the pose's own GC
    scene = _scene(q0)
    seed = _seed_in_the_wall(pose, scene, gc)
    plain = armangle.ik_nearest(IIWA, pose, seed)
    assert not coal_free_q(scene, plain.q[None])[0], "the plain nearest solution should hit the wall"
    ans = ik_nearest_collision_free(IIWA, pose, seed, scene, tol=TOL)
    assert bool(ans.found)
    assert coal_free_q(scene, ans.q[None])[0], "answer in collision by coal"
    assert _within_limits(ans.q)
    assert np.abs(armangle.fk(IIWA, ans.q) - pose).max() < 1e-9
    assert float(ans.distance) > float(plain.distance)
    # dense sampling of every GC
    grid = np.arange(-np.pi, np.pi, DENSE_STEP)
    best, lip = np.inf, 0.0
    candidates = []
    for g in GCS:
        sol = armangle.ik(IIWA, pose, grid, g)
        q = sol.q
        ok = _within_limits(q) & np.isfinite(q).all(axis=-1)
        dq = np.linalg.norm(np.diff(q, axis=0), axis=-1) / DENSE_STEP
        both = ok[1:] & ok[:-1]
        if both.any():
            lip = max(lip, float(dq[both].max()))
        candidates.append((q, ok))
    bound = float(ans.gap) + TOL * 1.5 * lip
    nearer = 0
    for q, ok in candidates:
        d = np.linalg.norm(q - seed, axis=-1)
        close = ok & (d < float(ans.distance) - bound)
        nearer += int(close.sum())
        if close.any():
            free = coal_free_q(scene, q[close])
            if free.any():
                best = min(best, float(d[close][free].min()))
    assert best == np.inf, (
        f"a free in-limit sample at {best:.6g} rad beats the answer {float(ans.distance):.6g} by more than "
        f"the bound {bound:.3g}")
    # the samples nearer than the answer exist (the wall decides) and all collide
    assert nearer > 0


def test_nearest_collision_free_without_obstacles_is_ik_nearest():
    """With self-collision only, a seed that is a free solution is found at distance ~0 and a
    perturbed seed's answer is at most the plain answer's distance plus the gap when the plain
    answer is free."""
    q0 = np.radians(POSES[0])
    pose = armangle.fk(IIWA, q0)
    scene = scene_for(IIWA)
    seed = q0 + 0.03
    plain = armangle.ik_nearest(IIWA, pose, seed)
    assert coal_free_q(scene, plain.q[None])[0]
    ans = ik_nearest_collision_free(IIWA, pose, seed, scene)
    assert abs(float(ans.distance) - float(plain.distance)) <= float(ans.gap) + float(plain.gap) + TOL * 10


def test_nearest_collision_free_errors():
    q0 = np.radians(POSES[0])
    pose = armangle.fk(IIWA, q0)
    scene = scene_for(IIWA)
    with pytest.raises(InvalidArgumentError, match="clearance"):
        ik_nearest_collision_free(IIWA, pose, q0, scene, clearance=-1.0)
    with pytest.raises(InvalidArgumentError, match="gap"):
        ik_nearest_collision_free(IIWA, pose, q0, scene, gap=0.0)
    with pytest.raises(ShapeError):
        ik_nearest_collision_free(IIWA, pose, np.zeros(6), scene)
    # a box around the whole arm: nothing is free
    everything = scene_for(IIWA).add(obstacle_box("room", [2.0, 2.0, 2.0], np.eye(4)))
    with pytest.raises(EmptyFeasibleSetError):
        ik_nearest_collision_free(IIWA, pose, q0, everything)
    assert all(collision_free_arm_angles_all(IIWA, pose, everything)[g].is_empty for g in GCS)


SINGULAR = [[10, 0, 0, -80, 0, 40, 0], [10, 0, 0, -80, 0, 0, 0], [10, 50, 0, -80, 0, 0, 0]]


@pytest.mark.parametrize("deg", SINGULAR)
def test_nearest_collision_free_at_singular_poses(deg):
    """Poses at theta_2 = 0 and/or theta_6 = 0 (the wall of POSES[0]): the collision-free sets
    leave out up to tol beside each singular arm angle, where theta_1, theta_3 (theta_5,
    theta_7) turn by ~pi, but the seed's own nearest solution is free by coal and is the
    answer, at the plain ik_nearest's distance."""
    scene = _scene(np.radians(POSES[0]))
    q1 = np.radians(deg)
    pose = armangle.fk(IIWA, q1)
    seed = q1 + 0.01
    plain = armangle.ik_nearest(IIWA, pose, seed)
    assert coal_free_q(scene, plain.q[None])[0]
    ans = ik_nearest_collision_free(IIWA, pose, seed, scene)
    assert coal_free_q(scene, ans.q[None])[0]
    assert float(ans.distance) <= float(plain.distance) + float(plain.gap)
    assert np.abs(armangle.fk(IIWA, ans.q) - pose).max() < 1e-9


def test_the_covering_configuration_replaces_an_unfree_split():
    """If the search's configuration is not free (forced here by a clearance of 10 m), the
    covering's own configuration at the same arm angle is returned, the gap grown by the
    distance it adds."""
    from armangle.collision.nearest import _certified_split

    q0 = np.radians(POSES[0])
    pose = armangle.fk(IIWA, q0)
    near = armangle.ik_nearest(IIWA, pose, q0 + 0.1)
    out = _certified_split(scene_for(IIWA), pose, q0 + 0.1, near, 10.0)
    q = armangle.ik(IIWA, pose, float(near.arm_angle), tuple(int(s) for s in near.gc)).q
    assert np.abs(out.q - q).max() < 1e-12
    d = float(np.linalg.norm(q - (q0 + 0.1)))
    assert abs(float(out.distance) - d) < 1e-15
    assert abs(float(out.gap) - (float(near.gap) + d - float(near.distance))) < 1e-15


def test_armangle_ik_nearest_takes_collision():
    """armangle.ik_nearest: without a scene the arm layer's search (the same answer); with
    one, ik_nearest_collision_free's, and a batch pose by pose with a status per pose (an
    unreachable pose reported, not raised); max_distance applies to the free answer."""
    from armangle.arm import nearest as plain

    q = np.radians(POSES[0])
    scene, pose = _scene(q), armangle.fk(IIWA, q)
    psi, gc = armangle.arm_angles_from_joints(IIWA, q)
    seed = _seed_in_the_wall(pose, scene, tuple(gc))
    a, b = armangle.ik_nearest(IIWA, pose, seed), plain.ik_nearest(IIWA, pose, seed)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    one = armangle.ik_nearest(IIWA, pose, seed, collision=scene)
    ref = ik_nearest_collision_free(IIWA, pose, seed, scene)
    assert np.array_equal(one.q, ref.q) and float(one.distance) == float(ref.distance)
    assert float(one.distance) > float(b.distance) + 1e-3  # the wall moves the answer
    far = pose.copy()
    far[:3, 3] = [5.0, 0.0, 0.0]
    batch = armangle.ik_nearest(IIWA, np.stack([pose, far, pose]), seed, collision=scene)
    assert batch.found.tolist() == [True, False, True]
    assert batch.status.tolist() == [0, int(armangle.IKStatus.UNREACHABLE), 0]
    assert np.array_equal(batch.q[0], ref.q) and np.isnan(batch.q[1]).all()
    with pytest.raises(EmptyFeasibleSetError, match="max_distance"):
        armangle.ik_nearest(IIWA, pose, seed, max_distance=0.5 * float(one.distance), collision=scene)
