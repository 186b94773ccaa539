"""The nearest in-limit, collision-free IK solution to a seed (:func:`ik_nearest_collision_free`).

The certified nearest search of :func:`armangle.arm.nearest.ik_nearest` is run over the
certified collision-free sets of the pose (:func:`~armangle.collision.free.collision_free_arm_angles_all`)
in place of the joint-limit sets: the native kernel takes the sets as given intervals per GC
(``_core.nearest_certified_given``). Its bounds hold over any subset of each GC's circle, so the
answer's ``gap`` bounds (distance - least distance over the given sets), and those sets lie
within ``tol`` of the true collision-free set at each boundary (docs/collision.md).

The function lives here rather than as a ``collision=`` argument of ``ik_nearest`` because
the arm layer sits below the collision package (tests/test_architecture.py).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._validation import check_joints, check_pose
from armangle.arm.configurations import GC, GC_SIGNS, GCS
from armangle.arm.feasible import limits_pack
from armangle.arm.intervals import IntervalSet
from armangle.arm.kinematics import ik_from_plane
from armangle.arm.nearest import DEFAULT_GAP, NearestSolution, ik_nearest
from armangle.arm.plane import arm_plane
from armangle.collision.free import DISTANCE_SLACK, CollisionFreeSets, collision_free_arm_angles_all
from armangle.collision.model import pair_distances, world_frames
from armangle.collision.scene import CollisionScene
from armangle.collision.shapes import check_clearance
from armangle.exceptions import EmptyFeasibleSetError, InvalidArgumentError, ShapeError
from armangle.robots import JointLimits, SpaceRobot, SRSArm

__all__ = ["collision_free_searched", "ik_nearest_collision_free", "nearest_over_sets"]


def _given(sets: CollisionFreeSets) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The sets as rows (K, 2) and the first row of each GC (9,), in the order of GCS."""
    rows: list[NDArray[np.float64]] = []
    start = [0]
    for gc in GCS:
        iv = sets[gc].intervals if gc in sets else np.empty((0, 2))
        rows.append(np.asarray(iv, dtype=float).reshape(-1, 2))
        start.append(start[-1] + len(rows[-1]))
    return np.ascontiguousarray(np.concatenate(rows)), np.array(start, dtype=np.int64)


def nearest_over_sets(arm: SRSArm, pose: NDArray[np.float64], seed: NDArray[np.float64],
                      sets: CollisionFreeSets, limits: JointLimits | None = None,
                      gap: float = DEFAULT_GAP) -> NearestSolution:
    """The certified nearest solution of one pose to one seed over given per-GC sets (each
    inside its GC's joint-limit set). ``found`` is False (and q NaN) when the sets are empty."""
    iv, start = _given(sets)
    pack = limits_pack(arm, limits, full=True)
    q, gc, psi, d2, g, status, _, _ = _core.nearest_certified_given(
        np.ascontiguousarray(pose, dtype=float), np.ascontiguousarray(seed, dtype=float), pack, math.inf,
        float(gap), iv, start)
    found = gc >= 0
    signs = np.array(GC_SIGNS[gc] if found else (0, 0, 0))
    return NearestSolution(np.asarray(q) if found else np.full(7, np.nan), signs,
                           np.array(psi if found else np.nan), np.array(math.sqrt(d2) if found else np.inf),
                           np.array(found), np.array(status, dtype=np.int8), np.array(g if found else np.inf))


def ik_nearest_collision_free(robot: SRSArm | SpaceRobot, pose: ArrayLike, q_seed: ArrayLike,
                              scene: CollisionScene, clearance: float = 0.0, tol: float = 1e-4,
                              limits: JointLimits | None = None, gap: float = DEFAULT_GAP) -> NearestSolution:
    """The in-limit, collision-free solution of one pose nearest the seed, certified.

    Distance is the Euclidean norm of ``q - q_seed`` [rad]. The minimum is taken over the
    certified collision-free sets of all 8 GCs (every arm angle in them is free; each
    boundary lies within ``tol`` inside a true one), unless the in-limit nearest solution
    (:func:`~armangle.arm.nearest.ik_nearest`) is itself free: it is then the answer. So:

    * the answer is collision-free (at least ``clearance`` apart on every checked pair),
      within the limits, and reaches the pose;
    * its ``gap`` bounds its distance minus the least distance over those sets; against the
      true collision-free set the bound is ``gap + tol * R``, R the largest joint rate
      ``|d q_j / d psi|`` of the arcs given up at the boundaries (the joints move at most
      ``tol * R`` across a lost strip of width ``tol``, and the distance is 1-Lipschitz in q
      up to the joints' combination: the bound used in the tests is ``gap + tol * sqrt(7) * R``).

    Args:
        robot: The arm, or a space robot (its arm).
        pose: One tool pose (4, 4) in the arm's world frame.
        q_seed: The seed [rad], shape (7,).
        scene: A collision scene built for this arm (:func:`armangle.collision.scene.scene_for`).
        clearance: The least distance of every checked pair [m] (>= 0).
        tol: Boundary tolerance of the collision-free sets [rad].
        limits: Joint limits (default the arm's).
        gap: The bound asked of (distance - minimum over the sets) [rad].

    Returns:
        A :class:`~armangle.arm.nearest.NearestSolution` with 0-d and (7,) fields.

    Raises:
        EmptyFeasibleSetError: No in-limit collision-free solution (every GC's set is empty).
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError: A pose IK cannot take.
        ShapeError, InvalidArgumentError: Shapes, the scene, clearance, tol or gap.
    """
    arm = robot.arm if isinstance(robot, SpaceRobot) else robot
    pose_arr = check_pose(pose)
    seed = check_joints(q_seed, "q_seed")
    if pose_arr.shape != (4, 4):
        raise ShapeError("pose", pose_arr.shape, "(4, 4): one pose")
    if seed.shape != (7,):
        raise ShapeError("q_seed", seed.shape, "(7,): one seed")
    try:
        g = float(gap)
    except (TypeError, ValueError):
        raise InvalidArgumentError("gap", gap, "a positive number [rad]") from None
    if not (g > 0.0 and math.isfinite(g)):
        raise InvalidArgumentError("gap", gap, "a positive number [rad]")
    if not isinstance(scene, CollisionScene) or scene.arm is not arm:
        raise InvalidArgumentError("scene", scene, f"a CollisionScene built for this arm ({arm.name!r})")
    c = check_clearance(clearance)
    # The in-limit nearest solution, if it is free, is the answer (its gap bounds it against
    # every in-limit solution, free ones included); this also keeps a seed's own solution at
    # a singular arm angle, which the collision-free sets leave out by up to tol.
    plain = ik_nearest(arm, pose_arr, seed, None, limits, g)
    dist, _ = pair_distances(scene, world_frames(scene, plain.q[None]))
    if bool(((dist - c) > DISTANCE_SLACK).all()):
        return plain
    sets = collision_free_arm_angles_all(arm, pose_arr, scene, c, tol, limits)
    out = nearest_over_sets(arm, pose_arr, seed, sets, limits, g)
    if not bool(out.found):
        raise EmptyFeasibleSetError(list(sets), [()] * 8,
                                    "no in-limit arm angle is collision-free in any GC")
    return _certified_split(scene, pose_arr, seed, out, c)


def _certified_split(scene: CollisionScene, pose: NDArray[np.float64], seed: NDArray[np.float64],
                     out: NearestSolution, clearance: float) -> NearestSolution:
    """The answer as the covering evaluated it. Within 1e-12 of theta_2 (theta_6) = 0 the
    search takes the split of theta_1 +- theta_3 nearest the seed, the covering IK's own; if
    that configuration is not free, the covering's configuration at the same arm angle is
    returned, its gap grown by the distance it adds (the proven lower bound stays)."""
    dist, _ = pair_distances(scene, world_frames(scene, out.q[None]))
    if bool(((dist - clearance) > DISTANCE_SLACK).all()):
        return out
    gc = tuple(int(s) for s in out.gc)
    q = ik_from_plane(scene.arm, arm_plane(scene.arm, pose), np.array([float(out.arm_angle)]),
                      [GCS.index(gc)]).q[0, 0]
    d = float(np.linalg.norm(q - seed))
    return out._replace(q=q, distance=np.array(d), gap=np.array(float(out.gap) + d - float(out.distance)))


def collision_free_searched(robot: SRSArm | SpaceRobot, pose: NDArray[np.float64],
                            sets: dict[GC, IntervalSet], scene: CollisionScene, clearance: float = 0.0,
                            tol: float = 1e-4, limits: JointLimits | None = None) -> dict[GC, IntervalSet]:
    """``sets`` (per GC, each inside its joint-limit set under ``limits``) less every arm angle
    that is not certified collision-free: what :func:`armangle.search.solver.solve` searches
    with ``collision=``.

    Raises:
        EmptyFeasibleSetError: No arm angle of any GC is left.
    """
    free = collision_free_arm_angles_all(robot, pose, scene, clearance, tol, limits, list(sets))
    out = {g: s.intersection(free[g]) for g, s in sets.items()}
    if all(s.is_empty for s in out.values()):
        raise EmptyFeasibleSetError(list(sets), [()] * len(sets),
                                    "no searched arm angle is collision-free")
    return out
