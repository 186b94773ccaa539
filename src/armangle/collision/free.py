r"""Collision-free arm angles, certified: the exact joint-limit sets less every arm angle at
which a checked pair of the scene is closer than the clearance.

Certificate (docs/collision.md). Over an arc of arm angles every body moves at most at its
speed bound v (:mod:`armangle.collision.model`), so a pair at distance d at psi_0 with
g = d - clearance stays farther than the clearance for :math:`|\psi - \psi_0| < g / (v_a + v_b)`,
and a pair with g < 0 stays closer for :math:`|\psi - \psi_0| < -g / (v_a + v_b)`. Each
feasible interval starts as one uncertain gap; every round queries the distances at the
midpoints of all gaps at once (all GCs together) with the speed bounds over each gap, marks
the certified ball around each midpoint free or colliding, and keeps the rest as new gaps.
A gap next to something not free (a collision, a joint limit, a singular point) is given
up as not free once it is at most ``tol`` wide: the boundary there is located within
``tol``. A gap between free arcs is queried on down to :data:`FLOOR` x ``tol`` (it closes
unless a pair grazes the clearance there). Nothing is ever sampled: every arm angle
reported free lies in a certified ball.

The covering runs natively (``armangle._core.collision_free_one`` and
``collision_free_batch``, cpp/collision.hpp) with the same certificate, rules and
arithmetic, each gap queried on its own (depth first) instead of a round at a time: the
same queries and the same free pieces. Scenes with convex pairs take the numpy loop here
(:func:`_cover`, coal's signed distances) unless :data:`NATIVE_CONVEX` is set.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._parallel import check_threads
from armangle.arm.configurations import GC, GC4_INDEX, GCS, gc_index
from armangle.arm.feasible import FeasibleArmAngles, feasible_arm_angles_all, feasible_arm_angles_batch
from armangle.arm.feasible_results import FeasibleSets
from armangle.arm.intervals import IntervalSet
from armangle.arm.kinematics import arm_pack, ik_from_plane
from armangle.arm.plane import arm_plane
from armangle.collision.model import (
    body_speeds,
    convex_vertices_known,
    native_scene,
    pair_distances,
    scene_arrays,
    world_frames,
)
from armangle.collision.rates import joint_rate_bounds
from armangle.collision.scene import CollisionScene
from armangle.collision.shapes import check_clearance
from armangle.exceptions import InvalidArgumentError
from armangle.robots import JointLimits, SpaceRobot, SRSArm

__all__ = [
    "DISTANCE_SLACK",
    "FLOOR",
    "MAX_ROUNDS",
    "NATIVE_CONVEX",
    "CollisionFreeArmAngles",
    "CollisionFreeSets",
    "collision_free_arm_angles",
    "collision_free_arm_angles_all",
    "collision_free_batch_arrays",
    "native_covering",
]

#: Taken off every distance before it certifies anything [m]: the closed-form distances
#: are exact to ~1e-15 m for lengths of metres; 1e-12 m is far above that.
DISTANCE_SLACK = 1e-12
#: A gap between two free arcs is queried on until it is FLOOR * tol wide.
FLOOR = 1e-3
#: Rounds of queries before the gaps still open are given up as not free.
MAX_ROUNDS = 200

_F = NDArray[np.float64]
_I = NDArray[np.int64]

#: Whether the native core computes convex pairs' distances (cpp/gjk.hpp built in).
_HAVE_GJK = bool(_core.collision_constants()["HAVE_GJK"])
#: Whether scenes with convex pairs take the native covering (gjk's bounds: the lower one
#: certifies free balls, the upper one colliding balls, with a penetration bound from GJK's
#: enclosing tetrahedron where hulls overlap; a convex pair whose bounding spheres are apart
#: is not given to GJK unless the ball needs it). On by default: on the kuka URDF's meshes it
#: is ~20 x the numpy covering with coal's distances on poses without collisions and 8-15 x
#: on poses with them (where it makes 2.5-4 x the evaluations, its penetration bound being
#: weaker than coal's depth). False: such scenes take the numpy covering.
NATIVE_CONVEX = True


def native_covering(scene: CollisionScene) -> bool:
    """Whether the native covering takes ``scene``: every scene without convex pairs, and,
    with :data:`NATIVE_CONVEX` and the core's convex distance, those whose convex bodies are
    meshes or boxes."""
    if not len(scene_arrays(scene).cx):
        return True
    return NATIVE_CONVEX and _HAVE_GJK and convex_vertices_known(scene)


class CollisionFreeArmAngles(IntervalSet):
    """The collision-free, in-limit arm angles of one pose and GC: an IntervalSet.

    Attributes:
        gc: The global configuration.
        feasible: The joint-limit feasible set it was cut from.
        clearance: The clearance asked for [m].
        tol: The tolerance of the boundaries [rad].
        evaluations: Arm angles at which the scene's distances were computed.
        queries: Pair distance queries (evaluations x checked pairs).
    """

    __slots__ = ("gc", "_feasible", "clearance", "tol", "evaluations", "queries")

    gc: GC
    _feasible: FeasibleArmAngles | FeasibleSets
    clearance: float
    tol: float
    evaluations: int
    queries: int

    @property
    def feasible(self) -> FeasibleArmAngles:
        """The joint-limit feasible set it was cut from (built when first read)."""
        source = self._feasible
        return source if isinstance(source, FeasibleArmAngles) else source[self.gc]

    def __reduce__(self) -> tuple[object, ...]:
        return (_rebuild, (self.intervals.copy(), self.gc, self.feasible, self.clearance, self.tol,
                           self.evaluations, self.queries))

    @classmethod
    def _make(cls, pieces: _F, gc: GC, feasible: FeasibleArmAngles | FeasibleSets, clearance: float,
              tol: float, evaluations: int, queries: int, merged: bool = False) -> CollisionFreeArmAngles:
        if merged:  # sorted, merged and within [-pi, pi] already (the native covering's)
            iv = np.array(pieces, dtype=float).reshape(-1, 2)
            iv.setflags(write=False)
            obj = cls.from_sorted(iv, _NO_POINTS)
        else:
            base = IntervalSet(pieces)
            obj = cls.from_sorted(base.intervals, base.excluded)
        obj.gc, obj._feasible, obj.clearance, obj.tol = gc, feasible, clearance, tol
        obj.evaluations, obj.queries = evaluations, queries
        return obj


def _rebuild(iv: _F, gc: GC, feasible: FeasibleArmAngles, clearance: float, tol: float, evaluations: int,
             queries: int) -> CollisionFreeArmAngles:
    """A pickled CollisionFreeArmAngles (its feasible set built)."""
    return CollisionFreeArmAngles._make(iv, gc, feasible, clearance, tol, evaluations, queries, True)


class CollisionFreeSets(Mapping[GC, CollisionFreeArmAngles]):
    """The collision-free sets of one pose for the GCs asked for (a read-only mapping in the
    order of :data:`~armangle.arm.configurations.GCS`), with the totals of the work."""

    def __init__(self, sets: dict[GC, CollisionFreeArmAngles]) -> None:
        self._sets = sets

    def __getitem__(self, gc: GC) -> CollisionFreeArmAngles:
        return self._sets[GCS[gc_index(gc)]]

    def __iter__(self) -> Iterator[GC]:
        return iter(self._sets)

    def __len__(self) -> int:
        return len(self._sets)

    @property
    def evaluations(self) -> int:
        """Arm angles evaluated over all GCs."""
        return sum(s.evaluations for s in self._sets.values())

    @property
    def queries(self) -> int:
        """Pair distance queries over all GCs."""
        return sum(s.queries for s in self._sets.values())


_NO_POINTS = np.empty(0)
_NO_POINTS.setflags(write=False)


def _initial_gaps(sets: list[FeasibleArmAngles], ks: list[int]) -> tuple[_F, ...]:
    """Every feasible interval, cut at its excluded points, as a gap: (GC index, lo, hi,
    left free?, right free?). An end at +-pi where the set goes on through the wrap counts
    as free (the other side is covered by its own gap)."""
    rows = []
    for k, s in zip(ks, sets, strict=True):
        iv = s.intervals
        wraps = len(iv) > 0 and iv[0, 0] == -np.pi and iv[-1, 1] == np.pi
        for lo, hi in iv:
            cuts = [float(e) for e in s.excluded if lo < e < hi]
            ends = [float(lo), *cuts, float(hi)]
            for a, b in zip(ends[:-1], ends[1:], strict=True):
                left = 1.0 if (a == -np.pi and wraps and a == lo) else 0.0
                right = 1.0 if (b == np.pi and wraps and b == hi) else 0.0
                rows.append((k, a, b, left, right))
    arr = np.array(rows, dtype=float).reshape(-1, 5)
    return tuple(arr.T)


def _cover(arm: SRSArm, scene: CollisionScene, pose: _F, sets: list[FeasibleArmAngles], ks: list[int],
           clearance: float, tol: float) -> tuple[dict[int, list[tuple[float, float]]], _F]:
    """The certified free pieces per GC index and the evaluations per GC index (8,)."""
    plane = arm_plane(arm, pose)
    arrays = scene_arrays(scene)
    pair_bodies = np.concatenate([arrays.cc, arrays.cb, arrays.cx])
    k_float, lo, hi, left, right = _initial_gaps(sets, ks)
    k = k_float.astype(np.int64)
    free: dict[int, list[tuple[float, float]]] = {kk: [] for kk in ks}
    evals = np.zeros(8)
    if not len(pair_bodies):  # nothing to check: the feasible sets are free
        for kk, s in zip(ks, sets, strict=True):
            free[kk] = [(float(a), float(b)) for a, b in s.intervals]
        return free, evals
    for _ in range(MAX_ROUNDS):
        if not len(k):
            break
        mid = 0.5 * (lo + hi)
        gcs = np.unique(k)
        sol = ik_from_plane(arm, plane, mid, [int(g) for g in gcs])
        q = sol.q[np.arange(len(k)), np.searchsorted(gcs, k)]
        frames = world_frames(scene, q)
        dist, hull = pair_distances(scene, frames)
        rates = joint_rate_bounds(plane, GC4_INDEX[k], lo, hi)
        speed = body_speeds(arrays, rates, hull, frames)
        v = speed[:, pair_bodies[:, 0]] + speed[:, pair_bodies[:, 1]]
        g = dist - clearance
        evals += np.bincount(k, minlength=8)
        is_free = (g > DISTANCE_SLACK).all(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            r_free = np.where(v > 0, (g - DISTANCE_SLACK) / v, np.inf).min(axis=1)
            hit = np.where(v > 0, (-g - DISTANCE_SLACK) / v, np.inf)
            r_hit = np.where(g < -DISTANCE_SLACK, hit, 0.0).max(axis=1)
        radius = np.where(is_free, r_free, r_hit)
        radius = np.where(np.isnan(radius), 0.0, radius)
        a, b = np.maximum(lo, mid - radius), np.minimum(hi, mid + radius)
        cls = is_free.astype(float)
        for kk, pa, pb in zip(k[is_free & (b > a)], a[is_free & (b > a)], b[is_free & (b > a)], strict=True):
            free[int(kk)].append((float(pa), float(pb)))
        # the two gaps left of each query
        k2 = np.concatenate([k, k])
        lo2, hi2 = np.concatenate([lo, b]), np.concatenate([a, hi])
        left2, right2 = np.concatenate([left, cls]), np.concatenate([cls, right])
        floor = np.where((left2 > 0) & (right2 > 0), FLOOR * tol, tol)
        keep = (hi2 - lo2) > floor
        k, lo, hi, left, right = k2[keep], lo2[keep], hi2[keep], left2[keep], right2[keep]
    return free, evals


def _check(robot: SRSArm | SpaceRobot, scene: CollisionScene, clearance: object,
           tol: object) -> tuple[SRSArm, float, float]:
    arm = robot.arm if isinstance(robot, SpaceRobot) else robot
    if not isinstance(scene, CollisionScene):
        raise InvalidArgumentError("scene", scene, "a CollisionScene (armangle.collision.scene_for)")
    if scene.arm is not arm:
        raise InvalidArgumentError("scene", scene, f"a scene built for this arm ({arm.name!r})")
    c = check_clearance(clearance)
    try:
        t = float(tol)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidArgumentError("tol", tol, "a positive number of radians") from None
    if not (np.isfinite(t) and t > 0):
        raise InvalidArgumentError("tol", tol, "a positive finite number of radians")
    return arm, c, t


def collision_free_arm_angles_all(robot: SRSArm | SpaceRobot, pose: ArrayLike, scene: CollisionScene,
                                  clearance: float = 0.0, tol: float = 1e-4,
                                  limits: JointLimits | None = None,
                                  gcs: list[GC] | None = None) -> CollisionFreeSets:
    """The collision-free in-limit arm angles of one pose for all 8 GCs (or ``gcs``), certified.

    Args:
        robot: The arm, or a space robot (its arm; the pose is in the arm's world frame).
        pose: The tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        scene: The scene (:func:`armangle.collision.scene.scene_for`), built for this arm.
        clearance: The least distance every checked pair must keep [m] (>= 0).
        tol: How far a reported boundary may lie inside the true one [rad].
        limits: Joint limits (default the arm's).
        gcs: The GCs to compute (default all 8).

    Returns:
        A :class:`CollisionFreeSets`: every arm angle in a set is certified free; each
        boundary lies within ``tol`` of a true boundary (a joint limit, a singular point or
        a pair reaching the clearance).

    Raises:
        InvalidArgumentError: A negative or non-finite clearance, a bad tol, a scene of
            another arm.
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError: A pose IK cannot take.
    """
    arm, c, t = _check(robot, scene, clearance, tol)
    pose_arr = np.asarray(pose, dtype=float)
    feasible = feasible_arm_angles_all(arm, pose_arr, limits)
    ks = list(range(8)) if gcs is None else sorted({gc_index(g) for g in gcs})
    native = native_covering(scene)
    if native:  # the feasible sets' arrays as they are (a FeasibleArmAngles is built when read)
        batch = feasible.batch
        count = np.zeros(8, dtype=np.int64)
        count[ks] = batch.count[ks]
        out_iv, n, evals = _core.collision_free_one(pose_arr, batch.intervals, count, arm_pack(arm),
                                                    native_scene(scene), c, t)
        free = {kk: out_iv[kk, :n[kk]] for kk in ks}
    else:
        free_lists, evals_f = _cover(arm, scene, pose_arr, [feasible[GCS[kk]] for kk in ks], ks, c, t)
        free = {kk: np.array(v).reshape(-1, 2) for kk, v in free_lists.items()}
        evals = evals_f.astype(np.int64)
    n_pairs = len(scene.pairs)
    out = {GCS[kk]: CollisionFreeArmAngles._make(free[kk], GCS[kk], feasible, c, t, int(evals[kk]),
                                                 int(evals[kk]) * n_pairs, native)
           for kk in ks}
    return CollisionFreeSets(out)


def collision_free_batch_arrays(robot: SRSArm | SpaceRobot, poses: ArrayLike, scene: CollisionScene,
                                clearance: float = 0.0, tol: float = 1e-4, limits: JointLimits | None = None,
                                threads: int | None = None) -> tuple[_F, _I, _I]:
    """The collision-free sets of a batch of poses for all 8 GCs as arrays, in one native call
    split over ``threads`` threads (the same sets as :func:`collision_free_arm_angles_all`
    pose by pose; poses no GC reaches get empty sets).

    Args:
        robot: The arm, or a space robot (its arm).
        poses: Tool poses in the arm's world frame, shape (n, 4, 4).
        scene: The scene, built for this arm.
        clearance: The least distance every checked pair must keep [m] (>= 0).
        tol: How far a reported boundary may lie inside the true one [rad].
        limits: Joint limits (default the arm's).
        threads: Threads of the native loop (None or 0: the default).

    Returns:
        A tuple of the NaN-padded free intervals (n, 8, W, 2) [rad], their counts (n, 8)
        and the arm angles evaluated (n, 8).

    Raises:
        InvalidArgumentError: As :func:`collision_free_arm_angles_all`; a scene with convex
            pairs while the core has no convex distance (:func:`native_covering`).
    """
    arm, c, t = _check(robot, scene, clearance, tol)
    nt = check_threads(threads)
    if not native_covering(scene):
        raise InvalidArgumentError("scene", scene, "a scene without convex pairs (the native core has no "
                                   "convex distance yet; use collision_free_arm_angles_all)")
    stack = np.ascontiguousarray(poses, dtype=float).reshape(-1, 4, 4)
    if not len(stack):
        return np.zeros((0, 8, 1, 2)), np.zeros((0, 8), dtype=np.int64), np.zeros((0, 8), dtype=np.int64)
    feasible = feasible_arm_angles_batch(arm, stack, limits, threads=nt)
    iv = np.where(np.isnan(feasible.intervals), 0.0, feasible.intervals)
    count = np.where(feasible.status[:, None] == 0, feasible.count, 0).astype(np.int64)
    free, n, evals = _core.collision_free_batch(stack, iv, count, arm_pack(arm), native_scene(scene), c, t,
                                                nt)
    return free, n, evals


def collision_free_arm_angles(robot: SRSArm | SpaceRobot, pose: ArrayLike, scene: CollisionScene,
                              gc: GC | str = (1, 1, 1), clearance: float = 0.0, tol: float = 1e-4,
                              limits: JointLimits | None = None) -> CollisionFreeArmAngles:
    """The collision-free in-limit arm angles of one pose and one GC, certified; arguments,
    result and errors as :func:`collision_free_arm_angles_all`."""
    g = GCS[gc_index(gc)]
    return collision_free_arm_angles_all(robot, pose, scene, clearance, tol, limits, [g])[g]
