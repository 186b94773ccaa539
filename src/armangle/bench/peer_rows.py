"""The rows of the peers benchmark (:mod:`armangle.bench.peers`): armangle's calls, the check
of every returned answer in the URDF's chain FK, and the per-row statistics.

A row is the median one-pose time, the batched throughput where there is a batch call, and
the answers of every pose. An answer passes when, with its joints wrapped into [-pi, pi), it
reaches the pose to :data:`TOL` m and :data:`TOL` rad in :func:`armangle.arm.urdf.chain_fk` of the
generated URDF (a product of axis rotations, not armangle's DH code) and lies within the
limits to 1e-12 rad.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

import armangle
from armangle import SRSArm
from armangle.arm import urdf
from armangle.bench.analytic_peers import gc_signs, median_time, wrap_joints
from armangle.bench.common import timeit

__all__ = ["LOOSE", "TOL", "armangle_rows", "passing", "pose_gaps", "row_stats", "timed_row"]

TOL = 1e-9
LOOSE = 1e-6
#: The arm angles of armangle's ``ik_all`` rows.
ARM_ANGLES = np.linspace(-np.pi, np.pi, 8, endpoint=False)


def passing(chain: urdf.URDFChain, arm: SRSArm, q: np.ndarray, pose: np.ndarray,
            tol: float = TOL) -> np.ndarray:
    """Which answers q (k, 7) of one pose pass at ``tol`` (module docstring)."""
    q = wrap_joints(_finite(q))
    dp, ang = pose_gaps(chain, q, pose)
    return (dp < tol) & (ang < tol) & arm.within_limits(q, 1e-12)


def pose_gaps(chain: urdf.URDFChain, q: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation [rad] errors of the chain FK of q (k, 7) against one pose
    (the angle from atan2 of the axis and cosine parts, accurate near 0)."""
    if not len(q):
        return np.zeros(0), np.zeros(0)
    f = urdf.chain_fk(chain, q)
    dp = np.linalg.norm(f[:, :3, 3] - pose[:3, 3], axis=-1)
    rel = np.swapaxes(f[:, :3, :3], -1, -2) @ pose[:3, :3]
    vee = np.stack([rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0],
                    rel[:, 1, 0] - rel[:, 0, 1]], -1)
    ang = np.arctan2(0.5 * np.linalg.norm(vee, axis=-1), 0.5 * (np.trace(rel, axis1=-2, axis2=-1) - 1))
    return dp, ang


def _finite(q: np.ndarray | None) -> np.ndarray:
    if q is None:
        return np.empty((0, 7))
    q = np.asarray(q, dtype=float).reshape(-1, 7)
    return q[np.isfinite(q).all(axis=-1)]


def row_stats(chain: urdf.URDFChain, arm: SRSArm, answers: list[Any], poses: np.ndarray,
              q_true: np.ndarray, nonempty: np.ndarray) -> dict[str, float]:
    """Answers per call; the share of poses with a passing answer at TOL and at LOOSE; the
    share of answers passing; the share of poses whose own GC is among the passing answers';
    the mean share of each pose's non-empty GC families that the passing answers cover; the
    median over poses of the smallest pose error among the answers."""
    n_ans, n_pass, solved, loose, own, cover = 0, 0, 0, 0, 0, 0.0
    best_dp, best_ang = [], []
    for a, pose, q, ne in zip(answers, poses, q_true, nonempty, strict=True):
        a = _finite(a)
        ok = passing(chain, arm, a, pose)
        dp, ang = pose_gaps(chain, wrap_joints(a), pose)
        best_dp.append(dp.min() if len(a) else np.inf)
        best_ang.append(ang.min() if len(a) else np.inf)
        n_ans, n_pass = n_ans + len(a), n_pass + int(ok.sum())
        solved += bool(ok.any())
        loose += bool(passing(chain, arm, a, pose, LOOSE).any())
        gcs = {tuple(g) for g in gc_signs(wrap_joints(a[ok])).tolist()}
        own += tuple(gc_signs(q).tolist()) in gcs
        fams = {armangle.GCS[k] for k in np.nonzero(ne)[0]}
        cover += len(gcs & fams) / max(len(fams), 1)
    n = len(answers)
    return {"poses": n, "answers_per_call": n_ans / n, "success": solved / n, "success_1e-6": loose / n,
            "answers_passing": n_pass / max(n_ans, 1), "same_gc": own / n, "families_covered": cover / n,
            # the smallest error among a pose's answers (limits ignored), median over the poses
            "median_position_error_m": float(np.median(best_dp)),
            "median_rotation_error_rad": float(np.median(best_ang))}


def timed_row(fn: Callable[..., Any], *columns: np.ndarray | Sequence[Any],
              batch: Callable[[], float] | None = None) -> dict[str, Any]:
    """``fn`` timed one pose at a time over the rows of ``columns`` (median) with its answers,
    and ``batch()`` (answers per second of the batched call), if any."""
    t, answers = median_time(fn, *columns)
    return {"time_s": t, "answers": answers, "batch_per_s": None if batch is None else batch()}


def _throughput(fn: Callable[[], Any], answers: int, repeats: int) -> Callable[[], float]:
    return lambda: answers / timeit(fn, repeats=repeats)["median"]


def armangle_rows(arm: SRSArm, poses: np.ndarray, q_true: np.ndarray, guesses: np.ndarray,
                  repeats: int) -> dict[str, dict[str, Any]]:
    """armangle's rows: ``ik`` at each pose's own arm angle and GC, ``ik_all`` at 8 arm angles,
    exact sets with one solution in each non-empty family, ``ik_nearest`` from the guesses."""
    n = len(poses)
    psi, gc = armangle.arm_angles_from_joints(arm, q_true)
    gcs = [tuple(int(s) for s in g) for g in gc]
    rows: dict[str, dict[str, Any]] = {}

    def ik_one(pose: np.ndarray, a: float, g: tuple[int, int, int]) -> np.ndarray:
        return armangle.ik(arm, pose, a, g).q

    rows["armangle `ik`, one GC at one arm angle (the pose's own)"] = timed_row(
        ik_one, poses, psi, gcs,
        batch=_throughput(lambda: armangle.ik(arm, poses, psi), n, repeats))

    def ik_all_one(pose: np.ndarray) -> np.ndarray:
        s = armangle.ik_all(arm, pose, ARM_ANGLES)
        return s.q[s.valid]

    rows["armangle `ik_all`, 8 GCs at 8 arm angles"] = timed_row(
        ik_all_one, poses,
        batch=_throughput(lambda: armangle.ik_all(arm, poses[:, None], ARM_ANGLES), 64 * n, repeats))

    def exact_one(pose: np.ndarray) -> np.ndarray:
        b = armangle.feasible_arm_angles_batch(arm, pose)
        k = np.nonzero(b.count > 0)[0]
        if not len(k):
            return np.empty((0, 7))
        mid = _widest_middle(b.intervals[k])  # one one-pose ik call per family (the fast path)
        return np.array([armangle.ik(arm, pose, float(m), armangle.GCS[g]).q
                         for m, g in zip(mid, k, strict=True)])

    def exact_batch() -> int:
        b = armangle.feasible_arm_angles_batch(arm, poses)
        mid = np.where(b.count > 0, _widest_middle(b.intervals), 0.0)
        for k, g in enumerate(armangle.GCS):
            armangle.ik(arm, poses, mid[:, k], g)
        return int((b.count > 0).sum())

    per_batch = exact_batch()
    rows["armangle exact feasible sets + 1 solution per non-empty family"] = timed_row(
        exact_one, poses, batch=_throughput(exact_batch, per_batch, repeats))

    def nearest_one(pose: np.ndarray, seed: np.ndarray) -> np.ndarray | None:
        try:
            return armangle.ik_nearest(arm, pose, seed).q
        except armangle.EmptyFeasibleSetError:
            return None

    rows["armangle `ik_nearest` from the initial guess"] = timed_row(
        nearest_one, poses, guesses,
        batch=_throughput(lambda: armangle.ik_nearest(arm, poses, guesses), n, repeats))
    return rows


def _widest_middle(intervals: np.ndarray) -> np.ndarray:
    """The middle of the widest interval of each set, intervals (..., K, 2) NaN-padded."""
    width = intervals[..., 1] - intervals[..., 0]
    widest = np.argmax(np.where(np.isfinite(width), width, -1.0), axis=-1)
    return np.take_along_axis(intervals.mean(axis=-1), widest[..., None], axis=-1)[..., 0]
