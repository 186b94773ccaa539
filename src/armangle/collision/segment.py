r"""Certified collision checks of straight joint-space segments (:func:`segment_collision_free`).

Along ``q(t) = q_a + t (q_b - q_a)``, t in [0, 1], joint j turns DH frames j..7 about the z
axis of DH frame j - 1 through its origin o_{j-1}. A point p fixed in DH frame i therefore
moves at most at the rate

.. math:: |dp/dt| \le \sum_{j \le i} |\Delta q_j| \, r_{ij}, \qquad
          r_{ij} = R_i + \sum_{m=j}^{i} |o_m - o_{m-1}|,

where R_i bounds ``|p - o_i|`` over the body (its hull points' farthest plus its radius) and the
sum is the chain of frame origins from o_i back to o_{j-1}, each a fixed length (o_{m-1} lies
on joint m's axis, about which frame m turns). r_ij bounds ``|p - o_{j-1}|``, which is at least
the distance of p from joint j's axis. A pair at distance d at t_0 with g = d - clearance > 0
stays farther than the clearance for ``|t - t_0| < g / (v_a + v_b)``. The segment is split by
bisection until the certified balls of the ends of every piece cover it; a piece whose end
is not farther than the clearance, or more than ``max_evaluations`` configurations in all,
make the answer "not certified".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_joints
from armangle.arm.kinematics import dh_frames
from armangle.collision.model import pair_distances, scene_arrays, world_frames
from armangle.collision.scene import CollisionScene
from armangle.collision.shapes import check_clearance
from armangle.exceptions import InvalidArgumentError
from armangle.robots import SpaceRobot, SRSArm

__all__ = ["SEGMENT_MAX_EVALUATIONS", "SegmentCheck", "segment_collision_free", "segment_speed_factors"]

#: Configurations a segment check may evaluate before it gives up (not certified).
SEGMENT_MAX_EVALUATIONS = 4096
#: Taken off every distance before it certifies anything [m] (as the arm-angle covering).
_SLACK = 1e-12

_F = NDArray[np.float64]


@dataclass(frozen=True)
class SegmentCheck:
    """The answer of :func:`segment_collision_free`; true when the segment is certified free.

    Attributes:
        free: Every configuration of the segment keeps every checked pair farther apart than
            the clearance (certified).
        evaluations: Configurations at which the scene's distances were computed.
        least_distance: The least pair distance minus the clearance over those [m].
        at: Where along the segment (t in [0, 1]) that least distance was found.
    """

    free: bool
    evaluations: int
    least_distance: float
    at: float

    def __bool__(self) -> bool:
        return self.free


def segment_speed_factors(scene: CollisionScene) -> _F:
    """r_ij of the module docstring per body and joint, shape (n_bodies, 7) [m]: body i's
    points move at most ``sum_j |dq_j| r_ij`` per unit of t along a straight joint segment."""
    arrays = scene_arrays(scene)
    arm = scene.arm
    f0 = dh_frames(arm, arm.joints_from_dh(np.zeros(7)))
    link = np.linalg.norm(np.diff(f0[:, :3, 3], axis=0), axis=-1)  # |o_m - o_{m-1}|, m = 1..7
    out = np.zeros((len(arrays.frame), 7))
    for b, frame in enumerate(arrays.frame):
        if frame in (0, 8):  # fixed to the base or the world
            continue
        reach = float(np.linalg.norm(arrays.ends[b], axis=-1).max()) + float(arrays.radius[b])
        for j in range(1, int(frame) + 1):
            out[b, j - 1] = reach + float(link[j - 1:int(frame)].sum())
    return out


def segment_collision_free(robot: SRSArm | SpaceRobot, q_a: ArrayLike, q_b: ArrayLike, scene: CollisionScene,
                           clearance: float = 0.0,
                           max_evaluations: int = SEGMENT_MAX_EVALUATIONS) -> SegmentCheck:
    """Whether the straight joint segment from ``q_a`` to ``q_b`` is collision-free, certified
    (module docstring): true only when every configuration on it keeps every checked pair of
    ``scene`` farther apart than ``clearance`` [m].

    Raises:
        InvalidArgumentError: A scene of another arm, a bad clearance or joints.
    """
    arm = robot.arm if isinstance(robot, SpaceRobot) else robot
    if not isinstance(scene, CollisionScene) or scene.arm is not arm:
        raise InvalidArgumentError("scene", scene, f"a CollisionScene built for this arm ({arm.name!r})")
    c = check_clearance(clearance)
    qa, qb = check_joints(q_a, "q_a"), check_joints(q_b, "q_b")
    if qa.shape != (7,) or qb.shape != (7,):
        raise InvalidArgumentError("q_a/q_b", (qa.shape, qb.shape), "two joint vectors of shape (7,)")
    arrays = scene_arrays(scene)
    pairs = np.concatenate([arrays.cc, arrays.cb, arrays.cx])
    if not len(pairs):
        return SegmentCheck(True, 0, np.inf, 0.0)
    rate = segment_speed_factors(scene) @ np.abs(qb - qa)  # per body [m per unit t]
    v = rate[pairs[:, 0]] + rate[pairs[:, 1]]

    def radii(t: _F) -> tuple[_F, _F]:
        q = qa + t[:, None] * (qb - qa)
        g = pair_distances(scene, world_frames(scene, q))[0] - c - _SLACK
        with np.errstate(divide="ignore"):
            r = np.where(v > 0, g / np.where(v > 0, v, 1.0), np.inf).min(axis=1)
        return g.min(axis=1) + _SLACK, np.where((g > 0).all(axis=1), r, -1.0)

    ends = np.array([0.0, 1.0])
    gmin, rad = radii(ends)
    evaluations, least, at = 2, float(gmin.min()), float(ends[np.argmin(gmin)])
    if (rad < 0).any():
        return SegmentCheck(False, evaluations, least, at)
    lo, hi, r_lo, r_hi = ends[:1], ends[1:], rad[:1], rad[1:]
    while len(lo):
        open_ = r_lo + r_hi < hi - lo
        lo, hi, r_lo, r_hi = lo[open_], hi[open_], r_lo[open_], r_hi[open_]
        if not len(lo):
            break
        if evaluations + len(lo) > max_evaluations:
            return SegmentCheck(False, evaluations, least, at)
        mid = 0.5 * (lo + hi)
        gm, rm = radii(mid)
        evaluations += len(mid)
        if gm.min() < least:
            least, at = float(gm.min()), float(mid[np.argmin(gm)])
        if (rm < 0).any():
            return SegmentCheck(False, evaluations, least, at)
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
        r_lo, r_hi = np.concatenate([r_lo, rm]), np.concatenate([rm, r_hi])
    return SegmentCheck(True, evaluations, least, at)
