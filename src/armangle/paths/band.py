r"""The feasible band of a pose sequence: every pose's exact feasible arm-angle sets for all
8 GCs (one batched call), and the places where families join.

A family (one GC) of a pose's self-motion meets its sign twin where theta_2 (theta_6) passes
through 0: there theta_1 and theta_3 jump by pi within one GC as psi crosses the point, and the
twin's joints continue them, so a joint path that moves theta_2 through 0 changes its GC2
label with continuous joints. cos(theta_2) is a sinusoid of psi, ``a sin + b cos + c``, so
the arm angle where theta_2 comes nearest 0 (pi) is ``atan2(a, b)`` (its antipode) and the
least ``|theta_2|`` there is ``arccos(min(1, sqrt(a^2 + b^2) + c))`` in closed form; likewise
for theta_6. Along a path of poses the family passes to its twin between two poses where
that least angle shrinks to 0 and grows again; :meth:`FeasibleBand.joins` lists the poses and
arm angles where it is small, with the twins they connect.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle._validation import check_pose
from armangle.arm.configurations import GC, GC4_INDEX, GCS, gc_index
from armangle.arm.feasible import FeasibleBatch, feasible_from_plane
from armangle.arm.feasible_results import FeasibleArmAngles
from armangle.arm.intervals import member, wrap_angle
from armangle.arm.plane import ArmPlane, arm_plane
from armangle.exceptions import InvalidArgumentError, ShapeError
from armangle.robots import JointLimits, SRSArm

__all__ = ["SIDES", "FeasibleBand", "Join", "feasible_band"]

#: The singular sides of the self-motion: the shoulder (theta_2) and the wrist (theta_6),
#: each at 0 and at pi.
SIDES = ("shoulder 0", "shoulder pi", "wrist 0", "wrist pi")


class Join(NamedTuple):
    """A place where a family comes near its sign twin.

    Attributes:
        index: Pose index.
        arm_angle: psi where theta_2 (theta_6) is nearest its singular value [rad].
        gc: The GC.
        twin: The GC it joins (GC2 or GC6 flipped).
        side: One of :data:`SIDES`.
        angle: Least distance of theta_2 (theta_6) from 0 (pi) over psi [rad]; 0 at an
            algorithmic singular point.
        feasible: Whether ``arm_angle`` is in the feasible set of ``gc`` at this pose.
    """

    index: int  # type: ignore[assignment]  # the field shadows tuple.index by design
    arm_angle: float
    gc: GC
    twin: GC
    side: str
    angle: float
    feasible: bool


class FeasibleBand(NamedTuple):
    """The exact feasible sets along a pose sequence (:func:`feasible_band`).

    Attributes:
        poses: The poses, shape (N, 4, 4) (translation [m]).
        plane: Their arm planes (:class:`~armangle.arm.plane.ArmPlane`), batch (N,).
        sets: Their feasible sets, all 8 GCs (:class:`~armangle.arm.feasible.FeasibleBatch`),
            batch (N,).
        near_arm_angle: psi where theta_2 (theta_6) is nearest 0 and pi [rad], per pose and
            GC4, shape (N, 2, 4) (order of :data:`SIDES`).
        near_angle: The least distance of theta_2 (theta_6) from 0 and pi there [rad],
            shape (N, 2, 4).
        restricted: The sets are a certified part of the feasible sets (e.g. the
            collision-free ones, :mod:`armangle.collision.band`): states found from the
            arm planes alone must also lie in them (:meth:`keep`).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> band = armangle.feasible_band(arm, armangle.fk(arm, q + np.linspace(0, 0.2, 5)[:, None]))
        >>> psi, gc = armangle.arm_angles_from_joints(arm, q)
        >>> print(len(band), band.feasible.all(), bool(band.contains(0, psi, armangle.GCS.index(tuple(gc)))))
        5 True True
    """

    poses: NDArray[np.float64]
    plane: ArmPlane
    sets: FeasibleBatch
    near_arm_angle: NDArray[np.float64]
    near_angle: NDArray[np.float64]
    restricted: bool = False

    def __len__(self) -> int:
        return int(self.poses.shape[0])

    @property
    def measure(self) -> NDArray[np.float64]:
        """Measure of each pose's and GC's feasible set [rad], shape (N, 8)."""
        return self.sets.measure

    @property
    def reachable(self) -> NDArray[np.bool_]:
        """Whether each pose is in the workspace (ignoring joint limits), shape (N,)."""
        return np.asarray(self.sets.status == 0)

    @property
    def feasible(self) -> NDArray[np.bool_]:
        """Whether each pose has an in-limit solution in some GC, shape (N,)."""
        return np.asarray((self.sets.count > 0).any(axis=-1))

    def select(self, index: int, gc: GC | str) -> FeasibleArmAngles:
        """The feasible set of pose ``index`` in GC ``gc``."""
        return self.sets.select(self._index(index), gc)

    def contains(self, index: ArrayLike, arm_angle: ArrayLike, gc: ArrayLike,
                 tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether (pose index, psi [rad], GC index into ``GCS``) lies in the band, each
        broadcasting, with membership tolerance ``tol`` [rad] (-pi and pi are one angle)."""
        k, psi, g = np.broadcast_arrays(np.asarray(index), np.asarray(arm_angle, dtype=float), np.asarray(gc))
        if k.dtype.kind not in "iu" or g.dtype.kind not in "iu":
            raise InvalidArgumentError("index/gc", (k.dtype.name, g.dtype.name),
                                       "integer pose and GC indices")
        n = len(self)
        if k.size and (k.min() < -n or k.max() >= n) or g.size and (g.min() < 0 or g.max() > 7):
            raise InvalidArgumentError("index/gc", (k.tolist(), g.tolist()),
                                       f"pose indices below {len(self)} and GC indices below 8")
        if not np.isfinite(psi).all():
            raise InvalidArgumentError("arm_angle", psi.tolist(), "finite arm angles [rad]")
        return member(self.sets.intervals[k, g], wrap_angle(psi), tol)

    def keep(self, index: NDArray[np.int64], arm_angle: NDArray[np.float64],
             gc: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Which states (pose index, psi, GC index) a restricted band admits (all for a
        band of feasible sets): membership with no tolerance."""
        if not self.restricted:
            return np.ones(np.broadcast(np.asarray(index), np.asarray(arm_angle)).shape, dtype=bool)
        k, psi, g = np.broadcast_arrays(np.asarray(index, np.int64), np.asarray(arm_angle, dtype=float),
                                        np.asarray(gc, np.int64))
        ok = np.isfinite(psi) & (g >= 0)
        out = np.zeros(psi.shape, dtype=bool)
        out[ok] = self.contains(k[ok], psi[ok], g[ok], tol=0.0)
        return out

    def joins(self, max_angle: float = np.radians(5.0)) -> list[Join]:
        """Every place, pose by pose, where a family comes within ``max_angle`` [rad] of
        its sign twin (theta_2 or theta_6 within ``max_angle`` of 0 or pi), sorted by pose."""
        out = []
        for k, e, s in zip(*np.nonzero(self.near_angle <= max_angle), strict=True):
            for g in GCS:
                if GC4_INDEX[gc_index(g)] != e:
                    continue
                twin = (-g[0], g[1], g[2]) if s < 2 else (g[0], g[1], -g[2])
                psi = float(self.near_arm_angle[k, e, s])
                out.append(Join(int(k), psi, g, twin, SIDES[s], float(self.near_angle[k, e, s]),
                                bool(self.contains(k, psi, gc_index(g)))))
        return out

    def _index(self, index: int) -> int:
        if not -len(self) <= int(index) < len(self):
            raise InvalidArgumentError("index", index, f"a pose index below {len(self)}")
        return int(index) % len(self)


def near_singular(plane: ArmPlane) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """psi where theta_2 (theta_6) is nearest 0 and pi, and the least distance there [rad],
    each of shape (..., 2, 4) (GC4, :data:`SIDES`)."""
    coef = plane.coefficients[..., [1, 1, 4, 4], 0, :]  # cos(theta_2), cos(theta_6): (..., 2, 4, 3)
    a, b, c = coef[..., 0], coef[..., 1], coef[..., 2]
    amp = np.hypot(a, b)
    top = np.arctan2(a, b)
    to_pi = np.array([False, True, False, True])
    psi = np.where(to_pi, wrap_angle(top + np.pi), top)
    extreme = np.where(to_pi, c - amp, c + amp)  # cos theta at psi
    angle = np.where(to_pi, np.pi - np.arccos(np.clip(extreme, -1.0, 1.0)),
                     np.arccos(np.clip(extreme, -1.0, 1.0)))
    singular = plane.singular  # exact points where the kernel found them
    exact = np.isfinite(singular)
    return np.where(exact, singular, psi), np.where(exact, 0.0, angle)


def feasible_band(arm: SRSArm, poses: ArrayLike, limits: JointLimits | None = None,
                  singularity_margin: ArrayLike | None = None) -> FeasibleBand:
    """The exact feasible sets of a pose sequence for all 8 GCs, in one batched call, and
    where families come near their sign twins.

    Args:
        arm: The arm.
        poses: Tool poses in the arm's world frame, shape (N, 4, 4) (translation [m]).
        limits: Joint limits (default the arm's).
        singularity_margin: See :func:`armangle.arm.feasible.feasible_arm_angles`.

    Returns:
        A :class:`FeasibleBand`; poses out of reach or malformed have a non-zero
        ``sets.status`` and empty sets.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> poses = armangle.fk(arm, q + np.linspace(0, 0.2, 5)[:, None])
        >>> band = armangle.feasible_band(arm, poses)
        >>> print(type(band).__name__, band.sets.count.shape)
        FeasibleBand (5, 8)
    """
    p = check_pose(poses, "poses")
    if p.ndim != 3 or p.shape[0] < 1:
        raise ShapeError("poses", p.shape, "(N, 4, 4) with N >= 1")
    plane = arm_plane(arm, p)
    sets = feasible_from_plane(arm, plane, limits, singularity_margin)
    psi, angle = near_singular(plane)
    bad = (np.asarray(plane.status) != 0)[..., None, None]  # placeholders of poses out of reach
    return FeasibleBand(p, plane, sets, np.where(bad, np.nan, psi), np.where(bad, np.nan, angle))
