r"""The stretched (folded) elbow window: the poses whose elbow the plane solves as exactly
stretched (folded), and the union over bends that their sets, IK and arm angles are
(docs/singular.md, "Inside the window").

Within the window (cos theta_4 within STRETCH_TOL of +-1, cpp/plane.hpp) the pose fixes the
bend t = |theta_4| (pi - |theta_4| folded) only to [0, BEND_MAX]: every bend there puts the
wrist within 2.1e-13 m of the pose's. The plane of bend t (``_core.arm_plane_bent``) has the
reference shoulder rotation R_s0(t) = R1(theta_1^0) R2(theta_2^0(t)) R3(0) and the arm angle
psi is the rotation about u from it, so the pose stands for the family q(psi, t), and a GC's
set is its projection

.. math:: P = \{\psi : q(\psi, t) \text{ within the limits for some } t \in [0, T]\}.

How P is computed (:func:`window_sets`), from two facts: (1) at a fixed psi each joint is
monotone in t over [0, T] (theta_1, theta_3 and theta_5, theta_7 are azimuths of points
that move along a line to O(t^2), the other joints move by O(t)); (2) the sets of one bend
are exact (the sweep). So:

* U, the union of the exact sets of the table bends: a grid of GRID + 1 bends on [0, T] and
  the side-singular bends t_2, t_6 where the family passes theta_2 (theta_6) = 0 or pi, where
  every split of the joint sum is allowed (:func:`special_bends`);
* O, the intersection over the joints of the union over the table bends of each joint's own
  set: by (1) a joint in limits at some bend between two table bends is in limits at one of
  them, so P lies in O;
* on O \ U (the corners, where two joints reach their limits at one (psi, t) between table
  bends, and the isolated members of such points) psi is decided by :func:`oracle`: the
  bends between consecutive table bends where a joint crosses a limit, found by bisection
  in t, cut the strip into pieces on each of which every joint is in or out; psi is in P
  when a piece or a cut is in limits. The boundary of P in O \ U is found by bisection in
  psi between samples (every joint's roots at the table bends among them).

IK at psi (:meth:`Window.solve`) takes bend 0 when its joints are within the limits, else the
least bend :func:`oracle` finds. :func:`window_arm_angle` is a configuration's own arm angle,
taken at its own bend.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from armangle import _core
from armangle.arm.feasible_results import FeasibleBatch, batch_from_flat, select_flat
from armangle.arm.intervals import IntervalSet
from armangle.arm.plane import ArmPlane, plane_args, pose_stack
from armangle.robots import SRSArm

__all__ = ["BEND_MAX", "GRID", "WINDOW_BIT", "Window", "bent_planes", "own_bend", "own_planes",
           "special_bends", "window_of", "window_poses", "window_solutions"]

_CONST = _core.plane_constants()
#: Or-ed into the status of the one-pose kernels for a pose in a window (cpp/plane.hpp).
WINDOW_BIT = int(_CONST["WINDOW_BIT"])
#: The largest bend of the window [rad]: sqrt(2 STRETCH_TOL) (1.414e-6) with 1 % for the
#: round-off of the window's test (cos theta_4 from |x_sw|^2, ~2e-15), so that every
#: configuration the pose takes into the window has its own bend in [0, BEND_MAX].
BEND_MAX = 1.01 * math.sqrt(2.0 * float(_CONST["STRETCH_TOL"]))
#: Strips of the bend grid: 64 (2.2e-8 rad each).
GRID = 64


def bent_planes(arm: SRSArm, pose: NDArray[np.float64], bends: NDArray[np.float64]
                ) -> tuple[ArmPlane, NDArray[np.int8]]:
    """The planes of one pose (4, 4) at bends (m,) [rad] (the window's bend where the pose is
    in a window, else ignored), as a batch (m,), and the window flags (m,): 0 none, 1
    stretched, 2 folded."""
    b = np.ascontiguousarray(bends, dtype=float).ravel()
    stack = np.ascontiguousarray(np.broadcast_to(pose_stack(pose)[0], (len(b), 4, 4)))
    out = _core.arm_plane_bent(stack, b, *plane_args(arm))
    return ArmPlane(*out[:10]), out[10]


def window_poses(arm: SRSArm, poses: NDArray[np.float64]) -> NDArray[np.int64]:
    """Indices of the poses (n, 4, 4) in a window: those whose cos theta_4 (from |x_sw|,
    numpy) is within twice STRETCH_TOL of +-1, confirmed by the plane kernel's own test."""
    args = plane_args(arm)
    d_bs, d_se, d_ew, d_wt = (float(v) for v in args.geom[:4])
    with np.errstate(all="ignore"):  # malformed poses (NaN, huge) are never near
        t = args.dh0_inv @ poses if args.use_dh0 else poses
        t = t @ args.tool_inv if args.use_tool else t
        x = t[:, :3, 3] - d_wt * t[:, :3, 2]
        x[:, 2] -= d_bs
        cos4 = ((x * x).sum(-1) - d_se * d_se - d_ew * d_ew) / (2.0 * d_se * d_ew)
        near = np.nonzero(np.abs(cos4) >= 1.0 - 2.0 * float(_CONST["STRETCH_TOL"]))[0]
    return near[[window_of(arm, poses[i]) != 0 for i in near]] if len(near) else near


def window_of(arm: SRSArm, pose: NDArray[np.float64]) -> int:
    """0, or 1 (2) for a pose (4, 4) in the stretched (folded) window."""
    return int(bent_planes(arm, pose, np.array([np.nan]))[1][0])


def own_bend(theta4: NDArray[np.float64]) -> NDArray[np.float64]:
    """The bend of DH elbow angles: |theta_4| near stretched, pi - |theta_4| near folded."""
    w = np.abs(np.mod(np.asarray(theta4, dtype=float) + np.pi, 2 * np.pi) - np.pi)
    return np.minimum(w, np.pi - w)


def special_bends(arm: SRSArm, plane0: ArmPlane, pose_dh: NDArray[np.float64]) -> list[float]:
    """The bends in (0, BEND_MAX) of a stretched pose where the family passes a side singular
    point: theta_2 = 0 or pi (the upper arm along the joint-1 axis) and theta_6 = 0 or pi
    (the forearm along the joint-7 axis).

    With a the angle between u and the axis, the triangle shoulder-elbow-wrist with angle a
    at the shoulder (at the wrist) and pi - t at the elbow has, by the sine rule,
    sin(t - a) = d_se sin(a) / d_ew (d_ew sin(a) / d_se): t_2 = a + asin(d_se sin a / d_ew)
    and t_6 = a + asin(d_ew sin a / d_se). ``pose_dh``: DH frame 7 in DH frame 0 (4, 4).
    """
    d_se, d_ew = float(arm.d_se), float(arm.d_ew)
    u = np.asarray(plane0.x_sw, dtype=float).reshape(3)
    u = u / np.linalg.norm(u)
    out = []
    for axis, ratio in ((np.array([0.0, 0.0, 1.0]), d_se / d_ew), (pose_dh[:3, 2], d_ew / d_se)):
        for sgn in (1.0, -1.0):
            v = sgn * axis
            a = math.atan2(float(np.linalg.norm(np.cross(u, v))), float(u @ v))
            s = ratio * math.sin(a)
            if a < 0.5 and s <= 1.0:
                t = a + math.asin(s)
                if 0.0 < t < BEND_MAX:
                    out.append(t)
    return out


#: Illinois steps of a crossing bend between two table bends (superlinear; the bracket's ends
#: are both tried), and bisection steps of a boundary of the set in psi between samples.
CROSS_STEPS, EDGE_STEPS = 30, 60
#: A boundary's bracket in psi this narrow [rad] ends its steps (sets are asked to 1e-9).
EDGE_RESOLUTION = 1e-12
#: A crossing bend's bracket this narrow [rad] ends its steps: 1e-22, where a joint moving at
#: up to 1e6 rad per rad of bend (a tilt of 1e-6) is fixed to 1e-16.
BEND_RESOLUTION = 1e-22
#: Samples of each piece of O \ U (psi), besides every joint's roots at the table bends there.
PIECE_SAMPLES = 9
_NO_SEED = np.zeros((1, 7))


class Window:
    """One window pose's table: its bends (the grid and the special bends), their planes
    and the feasible arrays of each (``feasible_flat``), and the joint map ``ja``
    (:class:`~armangle.arm._core_args.JointArgs`) of the limits."""

    def __init__(self, arm: SRSArm, pose: NDArray[np.float64], fpack: NDArray[np.float64] | None, ja: tuple
                 ) -> None:
        self.arm, self.pose, self.ja, self.fpack = arm, np.ascontiguousarray(pose, dtype=float), ja, fpack
        self.lo, self.hi = np.asarray(ja[2], dtype=float), np.asarray(ja[3], dtype=float)
        plane0, kind = bent_planes(arm, self.pose, np.array([np.nan]))
        self.kind = int(kind[0])
        pdh = self.pose
        args = plane_args(arm)
        if args.use_dh0:
            pdh = args.dh0_inv @ pdh
        if args.use_tool:
            pdh = pdh @ args.tool_inv
        grid = np.linspace(0.0, BEND_MAX, GRID + 1)
        self.special = special_bends(arm, plane0.at(0), pdh) if self.kind == 1 else []
        self.bends = np.unique(np.concatenate([grid, self.special]))
        self.planes, _ = bent_planes(arm, self.pose, self.bends)
        #: per GC index, the intervals of P that :meth:`sets` found in O minus U (the oracle's)
        self.found: dict[int, NDArray[np.float64]] = {}

    @property
    def flats(self) -> list[tuple[NDArray[np.float64], NDArray[np.int64]]]:
        """``feasible_flat`` of each table bend (the limits of ``fpack``)."""
        if not hasattr(self, "_flats"):
            self._flats = [_core.feasible_flat(self.pose, self.fpack, 0, 2, float(b)) for b in self.bends]
        return self._flats

    def ik(self, planes: ArmPlane, idx: NDArray[np.int64], psi: NDArray[np.float64], k: int,
           seed_dh: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Joints (E, 7) of GC index k at entries (plane idx, psi) of a batch of planes (at a
        singular point the split nearest ``seed_dh``, DH angles (1, 7), if given)."""
        f = np.ascontiguousarray
        seeds = _NO_SEED if seed_dh is None else f(np.broadcast_to(seed_dh, (len(psi), 7)), dtype=float)
        q, _, _ = _core.ik_from_planes(
            f(planes.coefficients).reshape(-1, 2, 6, 2, 3),
            f(planes.split_coefficients).reshape(-1, 2, 6, 2, 3),
            f(planes.singular).reshape(-1, 2, 4), f(planes.degenerate).reshape(-1, 2, 2),
            f(planes.theta4).reshape(-1, 2), f(planes.status).reshape(-1), f(idx, dtype=np.int64),
            f(psi, dtype=float), np.array([k], dtype=np.int64), *self.ja, seeds, seed_dh is not None, 1)
        return q[:, 0, :]

    def margin(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each joint's distance inside its limits (negative outside) [rad], (..., 7)."""
        return np.minimum(q - self.lo, self.hi - q)

    def at_bends(self, bends: NDArray[np.float64], psi: NDArray[np.float64], k: int) -> NDArray[np.float64]:
        """Joints (E, 7) of GC index k at entries (bend, psi) (E,), each at its own plane."""
        planes, _ = bent_planes(self.arm, self.pose, bends)
        return self.ik(planes, np.arange(len(bends)), psi, k)

    def oracle(self, psi: NDArray[np.float64], k: int) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
        """Whether some bend in [0, BEND_MAX] puts GC index k within the limits at each psi
        (N,), and the least such bend (NaN where none) [rad] (:meth:`scored`)."""
        ok, bend, _ = self.scored(psi, k)
        return ok, bend

    def scored(self, psi: NDArray[np.float64], k: int
               ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`oracle`'s verdicts and bends, and a score: the largest least margin
        (min over the joints of :meth:`margin`) over the bends tried [rad], at least 0 where
        the verdict is yes (the boundary's steps in psi interpolate it).

        At a table bend, the IK there. Between two (a strip), each joint is monotone in t,
        so it crosses each limit at most once: the crossings, found by Illinois steps on
        the joint's margin (both ends of the last bracket kept), cut the strip into pieces
        on each of which every joint is in or out, and a piece's midpoint or a cut decides.
        """
        psi = np.asarray(psi, dtype=float)
        n, m1 = len(psi), len(self.bends)
        q = self.ik(self.planes, np.repeat(np.arange(m1), n), np.tile(psi, m1), k).reshape(m1, n, 7)
        mg = self.margin(q)
        inside = (mg >= 0.0).all(-1)
        ok: NDArray[np.bool_] = np.asarray(inside.any(0))
        score = mg.min(-1).max(0)
        bend = np.where(ok, self.bends[np.argmax(inside, 0)], np.nan)
        # by the monotony a psi where some joint is out at every table bend is out (P lies in O)
        inner = ~ok & (mg >= 0.0).any(0).all(-1)
        change = ((mg[1:] >= 0.0) != (mg[:-1] >= 0.0)) & inner[None, :, None]
        sm, si, sj = np.nonzero(change)
        if not len(sm):
            return ok, bend, score
        a, b = self.bends[sm].copy(), self.bends[sm + 1].copy()
        fa, fb = mg[sm, si, sj].copy(), mg[sm + 1, si, sj].copy()
        live = np.ones(len(a), dtype=bool)
        for _ in range(CROSS_STEPS):
            r = np.nonzero(live)[0]
            if not len(r):
                break
            ar, br, far, fbr = a[r], b[r], fa[r], fb[r]
            c = np.clip(np.where(fbr != far, (ar * fbr - br * far) / (fbr - far), 0.5 * (ar + br)),
                        np.minimum(ar, br), np.maximum(ar, br))
            fc = self.margin(self.at_bends(c, psi[si[r]], k))[np.arange(len(c)), sj[r]]
            flip = (fc >= 0.0) != (fbr >= 0.0)
            # Illinois: the end kept twice has its value halved
            fa[r] = np.where(flip, fbr, 0.5 * far)
            a[r] = np.where(flip, br, ar)
            b[r], fb[r] = c, fc
            live[r] = (np.abs(b[r] - a[r]) > BEND_RESOLUTION) & (fc != 0.0)
        # candidate bends per strip of each psi: the cuts' bracket ends and the midpoints
        cand_t, cand_i = [], []
        for key in set(zip(si.tolist(), sm.tolist(), strict=True)):
            i, s = key
            sel = (si == i) & (sm == s)
            cuts = np.sort(np.concatenate([a[sel], b[sel]]))
            edges = np.concatenate([[self.bends[s]], cuts, [self.bends[s + 1]]])
            ts = np.concatenate([cuts, 0.5 * (edges[1:] + edges[:-1])])
            cand_t.append(ts)
            cand_i.append(np.full(len(ts), i))
        ct, ci = np.concatenate(cand_t), np.concatenate(cand_i)
        least = self.margin(self.at_bends(ct, psi[ci], k)).min(-1)
        np.maximum.at(score, ci, least)
        good = least >= 0.0
        for i in np.unique(ci[good]):
            ok[i] = True
            bend[i] = ct[good & (ci == i)].min()
        return ok, bend, score

    def sets(self) -> list[NDArray[np.float64]]:
        """The window's set of each GC (order of GCS) as sorted, merged intervals (k, 2)."""
        if not hasattr(self, "_sets"):
            self._sets = self._compute_sets()
        return self._sets

    def _compute_sets(self) -> list[NDArray[np.float64]]:
        out = []
        for k in range(8):
            sl = [select_flat(f, n, k) for f, n in self.flats]
            u = np.concatenate([s.intervals for s in sl]).reshape(-1, 2)
            outer = IntervalSet.full()
            for j in range(7):
                own = np.concatenate([s.per_joint[j].intervals for s in sl]).reshape(-1, 2)
                outer = outer & IntervalSet(own)
            rest = outer & IntervalSet(u).complement() if len(u) else outer
            roots = np.unique(np.concatenate([s.per_joint[j].intervals.ravel()
                                              for s in sl for j in range(7)]))
            extra = self._found(rest.intervals, roots, k)
            self.found[k] = extra
            out.append(_merge(np.concatenate([u, extra]).reshape(-1, 2)))
        return out

    def _found(self, pieces: NDArray[np.float64], roots: NDArray[np.float64], k: int) -> NDArray[np.float64]:
        """The arm angles of P in the pieces (k, 2) of O minus U, as intervals: the oracle at
        samples of each piece (every root there among them), each boundary between a
        sample in P and one not found by bisection, kept on P's side."""
        if not len(pieces):
            return np.empty((0, 2))
        pts = []
        for a, b in pieces:
            inner = roots[(roots >= a) & (roots <= b)]
            pts.append(np.unique(np.concatenate([np.linspace(a, b, PIECE_SAMPLES), inner])))
        flat = np.concatenate(pts)
        ok, _ = self.oracle(flat, k)
        found: list[tuple[float, float]] = []
        start = 0
        for p in pts:
            f = ok[start:start + len(p)]
            start += len(p)
            if not f.any():
                continue
            # boundaries: between consecutive samples of different verdicts
            j = np.nonzero(f[1:] != f[:-1])[0]
            inn = np.where(f[j], p[j], p[j + 1])
            out = np.where(f[j], p[j + 1], p[j])
            edge = self._edges(inn, out, k)
            ends = dict(zip(j.tolist(), edge.tolist(), strict=True))
            lo = math.nan
            for i in range(len(p)):
                if f[i] and math.isnan(lo):
                    lo = float(ends.get(i - 1, p[i]))
                if f[i] and (i == len(p) - 1 or not f[i + 1]):
                    found.append((lo, float(ends.get(i, p[i]))))
                    lo = math.nan
        return np.array(found, dtype=float).reshape(-1, 2)

    def _edges(self, inn: NDArray[np.float64], out: NDArray[np.float64], k: int) -> NDArray[np.float64]:
        """The boundary between arm angles in P (inn) and not (out), kept on P's side:
        steps interpolating the oracle's score (regula falsi), every third one a bisection,
        until the bracket is EDGE_RESOLUTION wide (or EDGE_STEPS)."""
        inn, out = inn.copy(), out.copy()
        if not len(inn):
            return inn
        _, _, fi = self.scored(inn, k)
        _, _, fo = self.scored(out, k)
        for step in range(EDGE_STEPS):
            live = np.abs(out - inn) > EDGE_RESOLUTION
            if not live.any():
                break
            w = np.clip(np.where(fi > fo, fi / np.maximum(fi - fo, 1e-300), 0.5), 0.02, 0.98)
            mid = np.where(live, inn + (w if step % 3 != 2 else 0.5) * (out - inn), inn)
            ok, _, fm = self.scored(mid, k)
            fi, fo = np.where(ok, fm, fi), np.where(ok, fo, fm)
            inn, out = np.where(ok, mid, inn), np.where(ok, out, mid)
        return inn

    def batch(self) -> FeasibleBatch:
        """The window's sets as a one-pose FeasibleBatch: the intervals of :meth:`sets`, the
        per-joint arrays of bend 0 (their joints' own sets at that bend), bindings 0."""
        base = batch_from_flat(*self.flats[0])
        sets = self.sets()
        width = max(1, max(len(s) for s in sets))
        iv = np.full((8, width, 2), np.nan)
        for k, s in enumerate(sets):
            iv[k, :len(s)] = s
        count = np.array([len(s) for s in sets], dtype=np.int64)
        return base._replace(intervals=iv, count=count, binding=np.zeros((8, width, 2), dtype=np.int64),
                             status=np.array(0, dtype=np.int8))

    def solve(self, psi: NDArray[np.float64], k: int) -> NDArray[np.float64]:
        """IK of GC index k at arm angles psi (m,): bend 0 where its joints are within the
        limits, else the least bend the oracle finds (bend 0 where none); joints (m, 7)."""
        psi = np.asarray(psi, dtype=float)
        q = self.ik(self.planes, np.zeros(len(psi), dtype=np.int64), psi, k)
        out = ~(self.margin(q) >= 0.0).all(-1)
        if out.any():
            ok, bend = self.oracle(psi[out], k)
            rows = np.nonzero(out)[0][ok]
            if len(rows):
                q[rows] = self.at_bends(bend[ok], psi[rows], k)
        return q


_WINDOWS: dict[tuple, Window] = {}
#: Windows kept for repeated calls on one pose (a search calling ik at one arm angle at a time).
WINDOW_CACHE = 8


def cached_window(arm: SRSArm, pose: NDArray[np.float64], fpack: NDArray[np.float64] | None, ja: tuple
                  ) -> Window:
    """A :class:`Window` of the pose, arm, limits and ``fpack``, kept for the next calls (the
    last WINDOW_CACHE; an arm is immutable, its limits are in ``ja``)."""
    key = (id(arm), np.asarray(pose, dtype=float).tobytes(), np.asarray(ja[2]).tobytes(),
           np.asarray(ja[3]).tobytes(), None if fpack is None else np.asarray(fpack).tobytes())
    w = _WINDOWS.get(key)
    if w is None or w.arm is not arm:
        if len(_WINDOWS) >= WINDOW_CACHE:
            _WINDOWS.pop(next(iter(_WINDOWS)))
        w = _WINDOWS[key] = Window(arm, pose, fpack, ja)
    return w


def window_solutions(arm: SRSArm, stack: NDArray[np.float64], idx: NDArray[np.int64],
                     psi: NDArray[np.float64], gcs: NDArray[np.int64], ja: tuple, q: NDArray[np.float64],
                     within: NDArray[np.bool_]) -> None:
    """IK of the entries (pose idx, psi) (m,) of poses (n, 4, 4) in a window, GC indices gcs
    (G,) (:meth:`Window.solve`), written into q (m, G, 7) and within (m, G) (within the limits
    to the IK's LIMIT_TOL, 1e-10); the other entries are left as they are."""
    for i in window_poses(arm, stack):
        rows = idx == i
        w = cached_window(arm, stack[i], None, tuple(ja))
        got = np.stack([w.solve(psi[rows], int(k)) for k in gcs], axis=1)
        q[rows] = got
        within[rows] = ((got >= w.lo - 1e-10) & (got <= w.hi + 1e-10)).all(-1)


def own_planes(arm: SRSArm, poses: NDArray[np.float64], theta4: NDArray[np.float64]) -> ArmPlane:
    """The planes of poses (..., 4, 4), each in a window at the bend of its elbow angle
    theta4 (...) [rad] (:func:`own_bend`; elsewhere the plane itself), batch shape (...)."""
    batch = poses.shape[:-2]
    bend = np.ascontiguousarray(np.broadcast_to(own_bend(theta4), batch), dtype=float).ravel()
    out = _core.arm_plane_bent(pose_stack(poses), bend, *plane_args(arm))
    shapes = [(3,), (), (2,), (2, 3, 3, 3), (2, 3, 3, 3), (2, 6, 2, 3), (2, 6, 2, 3), (2, 4), (2, 2), ()]
    return ArmPlane(*(a.reshape(batch + s) for a, s in zip(out[:10], shapes, strict=True)))


def _merge(iv: NDArray[np.float64]) -> NDArray[np.float64]:
    """Sorted intervals (k, 2), overlapping or touching ones merged."""
    if not len(iv):
        return np.empty((0, 2))
    iv = iv[np.argsort(iv[:, 0], kind="stable")]
    out = [list(iv[0])]
    for lo, hi in iv[1:]:
        if lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return np.array(out, dtype=float)
