"""The argument records of the native kernels (:mod:`armangle._core`): an arm's constants for
the arm plane, a set of joint limits as arcs for the sweep, the per-pose arrays of the sweep,
the joint map for the IK, and the flat pack of all of them that the one-pose entries take.

The layout of the pack is the native core's (``_core.ik_constants()``: PACK_SIZE,
PLANE_PACK_SIZE, OFFSET_AT, D_AT); :func:`pack_args` writes the records in that order.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["FeasibleArrays", "JointArgs", "LimitArgs", "PlaneArgs", "pack_args"]


class PlaneArgs(NamedTuple):
    """An arm's constants for :func:`arm_plane` (built by ``armangle.arm.plane.plane_args``).

    Attributes:
        dh0_inv: Inverse of the pose of DH frame 0 in the arm's world frame, (4, 4)
            (translation [m]).
        tool_inv: Inverse of the tool transform, (4, 4) (translation [m]).
        use_dh0: Whether to apply ``dh0_inv`` (False for the identity).
        use_tool: Whether to apply ``tool_inv`` (False for the identity).
        geom: (d_bs, d_se, d_ew, d_wt, min reach, max reach) [m], (6,).
        cos_alpha: The DH twists' cosines, (7,).
        sin_alpha: The DH twists' sines, (7,).
        orth_tol: Orthonormality tolerance of the pose check.
        reach_tol: Relative tolerance at the edge of the workspace.
    """

    dh0_inv: NDArray[np.float64]
    tool_inv: NDArray[np.float64]
    use_dh0: bool
    use_tool: bool
    geom: NDArray[np.float64]
    cos_alpha: NDArray[np.float64]
    sin_alpha: NDArray[np.float64]
    orth_tol: float
    reach_tol: float


class LimitArgs(NamedTuple):
    """Joint limits as arcs of DH angle, for the sweep of the feasible sets (built by
    ``armangle.arm.feasible.limit_args``).

    Attributes:
        start: Start of each psi joint's arc [rad], (6,).
        width: Its width [rad], (6,).
        cos_end: Cosine of both ends of each arc, (6, 2).
        sin_end: Sine of both ends of each arc, (6, 2).
        plain: Every arc lies within [-pi, pi] (a plain comparison is the arc test).
        start4: Start of the elbow's arc [rad].
        width4: Its width [rad].
        margin: Singularity margin of each psi joint [rad] (0 but for theta_2, theta_6), (6,).
        cos_margin: Its cosine, (6,).
        margin4: The elbow's singularity margin [rad].
        split_start: Start [rad] of the arc of theta_1 + theta_3 and theta_1 - theta_3
            (shoulder) and of theta_5 + theta_7 and theta_5 - theta_7 (wrist): the sum and
            difference of the two joints' arcs, (2, 2).
        split_width: Their widths [rad], (2, 2).
        mid_bounds: What the midpoint test compares with, (6, 4)
            (``_core.midpoint_bounds`` with the sweep's MIDPOINT_TOL).
    """

    start: NDArray[np.float64]
    width: NDArray[np.float64]
    cos_end: NDArray[np.float64]
    sin_end: NDArray[np.float64]
    plain: bool
    start4: float
    width4: float
    margin: NDArray[np.float64]
    cos_margin: NDArray[np.float64]
    margin4: float
    split_start: NDArray[np.float64]
    split_width: NDArray[np.float64]
    mid_bounds: NDArray[np.float64]


class FeasibleArrays(NamedTuple):
    """Per-pose outputs of the native sweep (``_core.sweep_range`` / ``_core.feasible_range``)
    for n poses (allocated by ``_core.feasible_arrays``).

    Attributes:
        status: (n,) int8 status codes.
        roots: (n, 2, 6, 8) sorted boundary candidates per GC4 and psi joint [rad].
        bits: (n, 2, 2, 6) piece bits per GC4, sign of the joint's GC entry and joint.
        singular: (n, 2, 4) algorithmic singular points per GC4 [rad] (shoulder at
            theta_2 = 0, at pi, wrist at theta_6 = 0, at pi), NaN where none.
        degenerate: (n, 2, 2) per GC4 and side: 1 (2) where theta_2 (theta_6) is 0 (pi)
            at every arm angle, else 0.
        theta4_ok: (n, 8) whether each GC's elbow angle is within its limits.
        order: (n, 2, 48) the boundaries of each GC4 in increasing order.
        starts: (n, 8) bit masks of the pieces that start an interval.
        ends: (n, 8) bit masks of the pieces that end an interval.
        count: (n, 8) number of intervals, isolated points included.
        points: (n, 8, 4) isolated members per GC [rad], NaN-padded.
        point_joints: (n, 8, 4, 2) the 1-based joints whose boundaries meet at each.
    """

    status: NDArray[np.int8]
    roots: NDArray[np.float64]
    bits: NDArray[np.int64]
    singular: NDArray[np.float64]
    degenerate: NDArray[np.int8]
    theta4_ok: NDArray[np.bool_]
    order: NDArray[np.int8]
    starts: NDArray[np.int64]
    ends: NDArray[np.int64]
    count: NDArray[np.int64]  # type: ignore[assignment]  # the field shadows tuple.count by design
    points: NDArray[np.float64]
    point_joints: NDArray[np.int64]


class JointArgs(NamedTuple):
    """An arm's joint map and a set of limits for the IK kernels (built by
    ``armangle.arm.kinematics.joint_args``).

    Attributes:
        sign: Joint signs, (7,).
        offset: DH angle at q = 0 [rad], (7,).
        lower: Lower limits [rad], (7,).
        upper: Upper limits [rad], (7,).
        start: Start of each joint's arc of DH angle [rad], (7,).
        width: Its width [rad], (7,).
        identity: The map DH angle -> q needs no 2 pi shift (``SRSArm.joints_are_dh``).
    """

    sign: NDArray[np.float64]
    offset: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    start: NDArray[np.float64]
    width: NDArray[np.float64]
    identity: bool


def pack_args(args: PlaneArgs, ja: JointArgs, d: NDArray[np.float64], dh0: NDArray[np.float64],
              tool: NDArray[np.float64]) -> NDArray[np.float64]:
    """PlaneArgs, JointArgs, the DH offsets d (7,) [m] and the dh0 and tool transforms
    (4, 4) as one float64 array: one argument to unbox per call."""
    return np.concatenate([
        np.ravel(args.dh0_inv), np.ravel(args.tool_inv), [float(args.use_dh0), float(args.use_tool)],
        args.geom, args.cos_alpha, args.sin_alpha, [args.orth_tol, args.reach_tol],
        ja.sign, ja.offset, ja.lower, ja.upper, ja.start, ja.width, [float(ja.identity)],
        d, np.ravel(dh0), np.ravel(tool),
    ]).astype(np.float64)
