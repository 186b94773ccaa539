"""Collision-free bands and paths: the certified collision-free sets of every pose of a path
(:func:`collision_free_band`) in place of its feasible sets, for
:func:`armangle.paths.plan.plan_path` and :func:`armangle.paths.tracking.track`, and the check
of the steps between consecutive joint vectors (:func:`first_colliding_step`) with
:func:`armangle.collision.segment.segment_collision_free`, and what a colliding step says of
the steps near it (:class:`Refusal`), with which the planner takes them out of its graph.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle.arm.configurations import GCS
from armangle.arm.intervals import IntervalSet
from armangle.collision.free import (
    DISTANCE_SLACK,
    collision_free_arm_angles_all,
    collision_free_batch_arrays,
    native_covering,
)
from armangle.collision.model import pair_distances, scene_arrays, world_frames
from armangle.collision.scene import CollisionScene
from armangle.collision.segment import segment_collision_free, segment_speed_factors
from armangle.paths.band import FeasibleBand
from armangle.robots import JointLimits, SRSArm

__all__ = ["Refusal", "collision_free_band", "first_colliding_step", "refusal", "refused"]


def collision_free_band(arm: SRSArm, band: FeasibleBand, scene: CollisionScene, clearance: float = 0.0,
                        tol: float = 1e-4, limits: JointLimits | None = None) -> FeasibleBand:
    """``band`` with each reachable pose's sets replaced by their certified collision-free
    part (:func:`armangle.collision.free.collision_free_arm_angles_all`, intersected with the
    band's own sets, which may keep a singularity margin); the result is ``restricted``."""
    sets = band.sets
    n = len(band)
    todo = [k for k in range(n) if band.reachable[k] and (sets.count[k] > 0).any()]
    cut: dict[int, list[NDArray[np.float64]]] = {}
    if todo and native_covering(scene):  # one native call for the whole band
        iv, cnt, _ = collision_free_batch_arrays(arm, band.poses[todo], scene, clearance, tol, limits)
        for i, k in enumerate(todo):
            cut[k] = [iv[i, g, : int(cnt[i, g])] for g in range(8)]
    else:
        for k in todo:
            free = collision_free_arm_angles_all(arm, band.poses[k], scene, clearance, tol, limits)
            cut[k] = [free[gc].intervals for gc in GCS]
    free_sets: list[list[NDArray[np.float64]]] = []
    for k in range(n):
        row = [np.zeros((0, 2)) for _ in range(8)]
        for g in range(8) if k in cut else ():
            own = IntervalSet(sets.intervals[k, g, : int(sets.count[k, g])])
            row[g] = (IntervalSet(cut[k][g]) & own).intervals
        free_sets.append(row)
    width = max([1] + [len(iv) for row in free_sets for iv in row])
    intervals = np.full((n, 8, width, 2), np.nan)
    count = np.zeros((n, 8), dtype=sets.count.dtype)
    binding = np.zeros((n, 8, width, 2), dtype=sets.binding.dtype)
    for k, row in enumerate(free_sets):
        for g, iv in enumerate(row):
            intervals[k, g, : len(iv)] = iv
            count[k, g] = len(iv)
    new = sets._replace(intervals=intervals, count=count, binding=binding)
    return FeasibleBand(band.poses, band.plane, new, band.near_arm_angle, band.near_angle, True)


def first_colliding_step(arm: SRSArm, q_start: NDArray[np.float64], q: NDArray[np.float64],
                         scene: CollisionScene, clearance: float = 0.0) -> tuple[int, str, float] | None:
    """The first pose k whose step from the joints before it (``q_start`` for k = 0) along the
    straight joint segment is not certified free, with the reason as text and where along the
    segment its least distance was found; None when all are."""
    prev = q_start
    for k, qk in enumerate(q):
        check = segment_collision_free(arm, prev, qk, scene, clearance)
        if not check:
            text = (f"pose {k}: the joint segment into it is not certified collision-free (least pair "
                    f"distance found {check.least_distance:.4g} m past the clearance, "
                    f"{check.evaluations} configurations checked)")
            if check.at == 0.0 and check.least_distance < 0.0:
                text += "; the joints it leaves from already collide" + (" (q_start)" if k == 0 else "")
            return k, text, check.at
        prev = qk
    return None


class Refusal(NamedTuple):
    """A step found to collide, and what certifies its neighbours collide too.

    At ``at`` along the step's segment a pair is closer than the clearance by ``-gap``; the
    same pair moves by at most ``weight @ |dq|`` under a joint change dq (the speed factors
    of :func:`armangle.collision.segment.segment_speed_factors`, both bodies), so any step
    whose configuration at the same ``at`` lies within that of the colliding one collides as
    well (:func:`refused`).

    Attributes:
        q_from: Joints before the step, shape (7,).
        q_to: Joints after it, shape (7,).
        at: Where along the segment the collision was found (t in [0, 1]).
        gap: distance - clearance [m] of each pair closer than the clearance there, shape (p,)
            (empty when the check gave up without finding one).
        weight: Both bodies' speed factors per joint for those pairs [m/rad], shape (p, 7).
    """

    q_from: NDArray[np.float64]
    q_to: NDArray[np.float64]
    at: float
    gap: NDArray[np.float64]
    weight: NDArray[np.float64]


def refusal(arm: SRSArm, scene: CollisionScene, q_from: NDArray[np.float64], q_to: NDArray[np.float64],
            at: float, clearance: float = 0.0) -> Refusal:
    """The :class:`Refusal` of the step ``q_from -> q_to`` whose check failed at ``at``."""
    arrays = scene_arrays(scene)
    pairs = np.concatenate([arrays.cc, arrays.cb, arrays.cx])
    q = q_from + at * (q_to - q_from)
    g = pair_distances(scene, world_frames(scene, q[None]))[0][0] - clearance + DISTANCE_SLACK
    hit = g < 0.0
    factors = segment_speed_factors(scene)
    weight = factors[pairs[hit, 0]] + factors[pairs[hit, 1]]
    return Refusal(np.array(q_from, dtype=float), np.array(q_to, dtype=float), float(at), g[hit], weight)


def refused(r: Refusal, q_from: NDArray[np.float64], q_to: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each step ``q_from[m] -> q_to[m]`` (M, 7) is the refused one or is certified to
    collide by it (its configuration at ``r.at`` within a colliding pair's margin), shape (M,)."""
    same = (q_from == r.q_from).all(axis=1) & (q_to == r.q_to).all(axis=1)
    if not len(r.gap):
        return same
    c = q_from + r.at * (q_to - q_from)
    moved = np.abs(c - (r.q_from + r.at * (r.q_to - r.q_from)))  # (M, 7)
    return same | (r.gap[None, :] + moved @ r.weight.T < 0.0).any(axis=1)
