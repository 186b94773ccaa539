"""Compiled per-pose kernels of the arm plane: pose checks, the DH chain and the
arm-angle parameterization (see :mod:`armangle.kernels`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, NamedTuple, TypeVar

import numba
import numpy as np
from numba.core import types
from numba.extending import intrinsic
from numpy.typing import NDArray

from ..dh import dh_rotation
from ..exceptions import IKStatus

__all__ = [
    "FOLD_TOL",
    "STRETCH_TOL",
    "PlaneArgs",
    "coefficients_one",
    "dh_chain",
    "dh_frames",
    "fk",
    "jit",
    "coefficients_range",
    "plane_one",
    "plane_range",
    "plane_work",
    "pose_check",
    "pose_defects",
    "borrow_plane_args",
    "borrow_plane_work",
    "borrowed",
    "carved",
    "inline_jit",
    "wrap_mod",
]

_OK, _UNREACHABLE = int(IKStatus.OK), int(IKStatus.UNREACHABLE)
_NONFINITE, _INVALID_ROTATION = int(IKStatus.NONFINITE), int(IKStatus.INVALID_ROTATION)
_INVALID_LAST_ROW = int(IKStatus.INVALID_LAST_ROW)
_TWO_PI = 2.0 * math.pi
#: Within this of 1 (of -1), cos(theta_4) is 1 (-1), the elbow stretched (folded), where
#: that moves ``|x_sw|`` by at most FOLD_TOL (d_se + d_ew).
STRETCH_TOL = 1e-12
#: A shoulder-wrist distance at most this times d_se + d_ew is the wrist on the shoulder.
FOLD_TOL = 1e-12


class PlaneArgs(NamedTuple):
    """An arm's constants for :func:`arm_plane` (see ``armangle.arm_plane.plane_args``).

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


#: Where each psi-dependent joint's numerator and denominator come from, for
#: GC2 = GC6 = +1 (Eqns. 2.4, 2.5): matrix (0 = R_s, 1 = R_w), row, column, sign.
#: Sign 0 marks the unused denominator of a cos-type joint.
_SRC = np.array([[0, 0], [0, 0], [0, 0], [1, 1], [1, 1], [1, 1]])
_ROW = np.array([[1, 0], [2, 0], [2, 2], [1, 0], [2, 0], [2, 2]])
_COL = np.array([[1, 1], [1, 0], [2, 0], [2, 2], [2, 0], [1, 0]])
_SGN = np.array([[-1.0, -1.0], [-1.0, 0.0], [1.0, -1.0], [1.0, 1.0], [1.0, 0.0], [1.0, -1.0]])

#: error_model="numpy": a float division by zero gives inf/NaN instead of raising (none
#: is expected; the kernels guard their divisions), and the zero checks are not compiled in.
jit = numba.njit(cache=True, nogil=True, error_model="numpy")
#: For small kernels called per pose and GC with arrays (or named tuples of them): inlined
#: into their callers at numba's level, so that a kernel calling them has fewer calls (a
#: compiled function that calls others keeps two atomic reference counts per array argument).
inline_jit = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")


_A = TypeVar("_A")

if TYPE_CHECKING:
    def borrowed(arr: _A) -> _A:
        """Typing stub of the compiled intrinsic below: the type of ``arr`` in and out."""
        return arr

    def carved(buf: NDArray[Any], offset: int, shape: tuple[int, ...]) -> NDArray[Any]:
        """Typing stub of the compiled intrinsic below."""
        return buf[offset:].reshape(shape)
else:
    @intrinsic
    def borrowed(typingctx, arr):
        """A view of ``arr``'s buffer that takes no reference count (no meminfo, like a
        ``numba.carray``): passed through the hot inner calls of one kernel call, where every
        array argument of a call otherwise costs two atomic operations. Valid only while
        ``arr`` lives in the caller; never returned or stored."""
        if not isinstance(arr, types.Array):
            return None

        def codegen(context, builder, sig, args):
            src = context.make_array(sig.args[0])(context, builder, args[0])
            view = context.make_array(sig.return_type)(context, builder)
            context.populate_array(view, data=src.data, shape=src.shape, strides=src.strides,
                                   itemsize=src.itemsize, meminfo=None)
            return view._getvalue()

        return arr(arr), codegen

    @intrinsic
    def carved(typingctx, buf, offset, shape):
        """A C-contiguous view of ``shape`` (a tuple of ints) of the 1-D C-contiguous ``buf``
        from entry ``offset``, without a reference count (like :func:`borrowed`: valid
        only while ``buf`` lives in the caller). Many small work arrays carved from one
        allocation cost neither a malloc each nor the atomic counts of ordinary views. No
        bounds check: the caller sizes ``buf``."""
        if not (isinstance(buf, types.Array) and buf.ndim == 1 and buf.layout == "C"
                and isinstance(offset, types.Integer) and isinstance(shape, types.UniTuple)
                and isinstance(shape.dtype, types.Integer)):
            return None
        nd = shape.count
        ret = types.Array(buf.dtype, nd, "C")

        def codegen(context, builder, sig, args):
            src = context.make_array(sig.args[0])(context, builder, args[0])
            off = context.cast(builder, args[1], sig.args[1], types.intp)
            dims = [context.cast(builder, builder.extract_value(args[2], k), shape.dtype, types.intp)
                    for k in range(nd)]
            strides = [src.itemsize] * nd
            for k in range(nd - 2, -1, -1):
                strides[k] = builder.mul(strides[k + 1], dims[k + 1])
            view = context.make_array(ret)(context, builder)
            context.populate_array(view, data=builder.gep(src.data, [off]), shape=dims, strides=strides,
                                   itemsize=src.itemsize, meminfo=None)
            return view._getvalue()

        return ret(buf, offset, shape), codegen


@inline_jit
def borrow_plane_args(a):
    """A :class:`PlaneArgs` of :func:`borrowed` views of ``a``'s arrays."""
    return PlaneArgs(borrowed(a.dh0_inv), borrowed(a.tool_inv), a.use_dh0, a.use_tool, borrowed(a.geom),
                     borrowed(a.cos_alpha), borrowed(a.sin_alpha), a.orth_tol, a.reach_tol)


@inline_jit
def borrow_plane_work(w):
    """:func:`plane_work`'s arrays as :func:`borrowed` views."""
    t07, tmp, rs0, r1, r2, m, ux, uu, m2 = w
    return (borrowed(t07), borrowed(tmp), borrowed(rs0), borrowed(r1), borrowed(r2), borrowed(m),
            borrowed(ux), borrowed(uu), borrowed(m2))


@jit
def wrap_mod(x, m):
    """x mod m (m > 0) with numpy's sign convention, in [0, m]."""
    r = x if -m < x < m else np.fmod(x, m)  # fmod is x itself there (and a library call)
    if r < 0.0:
        r += m
    elif r == 0.0:
        r = 0.0
    return r


@jit
def pose_check(p, tol):
    """(status, deviation) of one 4x4 pose: IKStatus OK, NONFINITE, INVALID_ROTATION (not
    proper orthonormal to ``tol``) or INVALID_LAST_ROW (not (0, 0, 0, 1) to ``tol``), and
    max ``|R^T R - I|`` (0 for a non-finite pose); see validation.pose_defects."""
    for i in range(4):
        for j in range(4):
            if not math.isfinite(p[i, j]):
                return _NONFINITE, 0.0
    dev = 0.0
    for i in range(3):
        for j in range(3):
            g = abs(p[0, i] * p[0, j] + p[1, i] * p[1, j] + p[2, i] * p[2, j] - (1.0 if i == j else 0.0))
            if g > dev or math.isnan(g):  # NaN (overflowing entries) sticks, as in numpy's max
                dev = g
    det = (p[0, 0] * (p[1, 1] * p[2, 2] - p[1, 2] * p[2, 1])
           - p[0, 1] * (p[1, 0] * p[2, 2] - p[1, 2] * p[2, 0])
           + p[0, 2] * (p[1, 0] * p[2, 1] - p[1, 1] * p[2, 0]))
    if dev > tol or det <= 0.0 or math.isnan(dev):
        return _INVALID_ROTATION, dev
    bottom = max(abs(p[3, 0]), abs(p[3, 1]), abs(p[3, 2]), abs(p[3, 3] - 1.0))
    if bottom > tol:
        return _INVALID_LAST_ROW, dev
    return _OK, dev


@jit
def pose_defects(pose, tol):
    """Per-pose (status, deviation) of poses (n, 4, 4), as :func:`pose_check`."""
    n = pose.shape[0]
    status = np.zeros(n, dtype=np.int8)
    dev = np.zeros(n)
    for i in range(n):
        status[i], dev[i] = pose_check(pose[i], tol)
    return status, dev


@jit
def _mm3(a, b, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


_dh_rotation = jit(dh_rotation)


@jit
def _dh_rot(theta, ca, sa, out):
    """Rz(theta) Rx(alpha) from cos/sin of alpha into out (3, 3): :func:`armangle.dh.dh_rotation`."""
    r = _dh_rotation(math.cos(theta), math.sin(theta), ca, sa)
    for i in range(3):
        for j in range(3):
            out[i, j] = r[i][j]


@jit
def dh_chain(theta, d, ca, sa, frames):
    """Poses of DH frames 0..7 in frame 0 for one theta (7,) into frames (8, 4, 4)."""
    rot = np.empty((3, 3))
    frames[0, :, :] = 0.0
    for i in range(4):
        frames[0, i, i] = 1.0
    for k in range(7):
        _dh_rot(theta[k], ca[k], sa[k], rot)
        prev, new = frames[k], frames[k + 1]
        for i in range(3):
            for j in range(3):
                new[i, j] = prev[i, 0] * rot[0, j] + prev[i, 1] * rot[1, j] + prev[i, 2] * rot[2, j]
            new[i, 3] = prev[i, 3] + d[k] * prev[i, 2]
            new[3, i] = 0.0
        new[3, 3] = 1.0


@jit
def dh_frames(theta, d, ca, sa):
    """Poses of DH frames 0..7 in DH frame 0 for DH angles theta (n, 7) [rad] and DH
    offsets d (7,) [m]: (n, 8, 4, 4) (translations [m])."""
    n = theta.shape[0]
    out = np.empty((n, 8, 4, 4))
    for i in range(n):
        dh_chain(theta[i], d, ca, sa, out[i])
    return out


@jit
def fk(theta, d, ca, sa, dh0, tool, use_dh0, use_tool):
    """Tool poses ``dh0 @ T_07(theta) @ tool`` for DH angles theta (n, 7) [rad] and DH
    offsets d (7,) [m]: (n, 4, 4) (translations [m])."""
    n = theta.shape[0]
    out = np.empty((n, 4, 4))
    frames = np.empty((8, 4, 4))
    tmp = np.empty((4, 4))
    for i in range(n):
        dh_chain(theta[i], d, ca, sa, frames)
        o = out[i]
        o[:, :] = frames[7]
        if use_tool:
            _mm4(o, tool, tmp)
            o[:, :] = tmp
        if use_dh0:
            _mm4(dh0, o, tmp)
            o[:, :] = tmp
    return out


@jit
def _mm4(a, b, out):
    for i in range(4):
        for j in range(4):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j] + a[i, 3] * b[3, j]


@jit
def _dh_pose(p, args, out, tmp):
    """DH frame 7 in DH frame 0: dh0^-1 @ p @ tool^-1 (either factor skipped)."""
    out[:, :] = p
    if args.use_dh0:
        _mm4(args.dh0_inv, out, tmp)
        out[:, :] = tmp
    if args.use_tool:
        _mm4(out, args.tool_inv, tmp)
        out[:, :] = tmp


@jit
def _wrist(t07, d_bs, d_wt, x_sw):
    """Shoulder-to-wrist vector (into x_sw) and its length."""
    for i in range(3):
        x_sw[i] = t07[i, 3] - d_wt * t07[i, 2]
    x_sw[2] -= d_bs
    return math.sqrt((x_sw[0] * x_sw[0] + x_sw[1] * x_sw[1]) + x_sw[2] * x_sw[2])


@jit
def plane_work():
    """Work arrays of _plane: two 4x4, seven 3x3."""
    return (np.empty((4, 4)), np.empty((4, 4)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)),
            np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)))


@jit
def plane_one(p, args, x_sw, theta4, shoulder, wrist, work):
    """:func:`plane_range` for both GC4."""
    return plane_range(p, args, x_sw, theta4, shoulder, wrist, work, 0, 2)


@jit
def plane_range(p, args, x_sw, theta4, shoulder, wrist, work, g_lo, g_hi):
    """The arm plane of one pose into x_sw (3), theta4 (2), shoulder and wrist
    (2, 3, 3, 3); returns the status and the pose's shoulder-to-wrist distance (NaN for
    a malformed pose; the plane itself is then a finite placeholder).
    See armangle.arm_plane.arm_plane."""
    t07, tmp, rs0, r1, r2, m, ux, uu, m2 = work
    geom, ca, sa = args.geom, args.cos_alpha, args.sin_alpha
    d_bs, d_se, d_ew, d_wt, lo_reach, hi_reach = geom[0], geom[1], geom[2], geom[3], geom[4], geom[5]
    status, _ = pose_check(p, args.orth_tol)
    if status == _OK:
        _dh_pose(p, args, t07, tmp)
    else:  # a finite placeholder: the identity pose
        t07[:, :] = 0.0
        for i in range(4):
            t07[i, i] = 1.0
        _dh_pose(t07, args, t07, tmp)
    dist = _wrist(t07, d_bs, d_wt, x_sw)
    measured = dist if status == _OK else math.nan
    cos4 = (dist * dist - d_se * d_se - d_ew * d_ew) / (2.0 * d_se * d_ew)  # Eqn. 2.3 (acos of this).
    # The wrist on the shoulder (only with d_se = d_ew, folded): u is taken as the
    # joint-1 axis, the limit of the wrist approaching the shoulder from above.
    on_shoulder = dist <= FOLD_TOL * (d_se + d_ew)
    slack = FOLD_TOL * (d_se + d_ew)  # absolute round-off of |x_sw| near the fold
    too_near = dist < lo_reach * (1 - args.reach_tol) - slack or (on_shoulder and lo_reach > slack)
    if status == _OK and (dist > hi_reach * (1 + args.reach_tol) or too_near):
        status = _UNREACHABLE
    if status == _OK:
        # Within STRETCH_TOL of full stretch (fold), where the distance moves by at most
        # FOLD_TOL (d_se + d_ew) on the way, the elbow is exactly stretched (folded): the
        # pose does not resolve theta_4 there (it comes from |x_sw| like a square root).
        # Elsewhere theta_4 = pi - C with C the triangle's angle at the elbow by Kahan's
        # formula from the three sides, full precision also where acos(cos) loses half.
        a, b = max(d_se, d_ew), min(d_se, d_ew)
        if cos4 >= 1.0 - STRETCH_TOL and abs(dist - (a + b)) <= slack:
            t4 = 0.0
        elif on_shoulder or (cos4 <= -1.0 + STRETCH_TOL and abs(dist - (a - b)) <= slack):
            t4 = math.pi
        else:
            c = min(max(dist, a - b), a + b)
            mu = c - (a - b) if b >= c else b - (a - c)
            den = (a + (b + c)) * ((a - c) + b)
            half = math.atan(math.sqrt(max(((a - b) + c) * mu, 0.0) / den)) if den > 0.0 else 0.5 * math.pi
            t4 = math.pi - 2.0 * half
    else:
        x_sw[0], x_sw[1], x_sw[2] = 0.0, 0.0, 1.0
        dist = 1.0
        on_shoulder = False
        t4 = 0.5 * math.pi
    theta4[0], theta4[1] = t4, -t4

    if on_shoulder:
        u0, u1, u2 = 0.0, 0.0, 1.0
        x_sw[0], x_sw[1], x_sw[2] = 0.0, 0.0, 0.0
        measured = 0.0
    else:
        u0, u1, u2 = x_sw[0] / dist, x_sw[1] / dist, x_sw[2] / dist
    rho = math.hypot(u0, u1)
    theta1 = math.atan2(u1, u0)
    elev = math.atan2(-u2, rho)
    ux[:, :] = 0.0
    ux[0, 1], ux[0, 2], ux[1, 0], ux[1, 2], ux[2, 0], ux[2, 1] = -u2, u1, u2, -u0, -u1, u0
    uu[0, 0], uu[0, 1], uu[0, 2] = u0 * u0, u0 * u1, u0 * u2
    uu[1, 0], uu[1, 1], uu[1, 2] = u1 * u0, u1 * u1, u1 * u2
    uu[2, 0], uu[2, 1], uu[2, 2] = u2 * u0, u2 * u1, u2 * u2
    _mm3(ux, ux, m2)
    for g in range(g_lo, g_hi):
        th4 = theta4[g]
        # Reference plane: theta_3 = 0, theta_1 = atan2(y_sw, x_sw); in frame 1 the
        # wrist is at (rho, -z, 0) and the elbow chain puts it at Rz(theta2) v.
        vx = d_ew * math.sin(th4)
        vy = -d_se - d_ew * math.cos(th4)
        # On the shoulder: the limit of the triangle, the upper arm square to u.
        ang = (0.0 if g == 0 else math.pi) if on_shoulder else math.atan2(vy, vx)
        theta2 = wrap_mod(elev - ang + math.pi, _TWO_PI) - math.pi
        _dh_rot(theta1, ca[0], sa[0], r1)
        _dh_rot(theta2, ca[1], sa[1], r2)
        _mm3(r1, r2, m)
        _dh_rot(0.0, ca[2], sa[2], r1)
        _mm3(m, r1, rs0)
        sh = shoulder[g]
        _mm3(ux, rs0, sh[0])
        _mm3(m2, rs0, sh[1])
        _mm3(uu, rs0, sh[2])
        for i in range(3):
            for j in range(3):
                sh[1, i, j] = -sh[1, i, j]
        _dh_rot(th4, ca[3], sa[3], r2)  # R34; R_w = R34^T R_s^T R_tip
        for k in range(3):
            for i in range(3):
                for j in range(3):
                    m[i, j] = r2[0, i] * sh[k, j, 0] + r2[1, i] * sh[k, j, 1] + r2[2, i] * sh[k, j, 2]
            for i in range(3):
                for j in range(3):
                    wrist[g, k, i, j] = m[i, 0] * t07[0, j] + m[i, 1] * t07[1, j] + m[i, 2] * t07[2, j]
    return status, measured


@jit
def coefficients_one(shoulder, wrist, out):
    """Joint coefficients of one pose: (2, 6, 2, 3) from shoulder/wrist (2, 3, 3, 3)."""
    coefficients_range(shoulder, wrist, out, 0, 2)


@jit
def coefficients_range(shoulder, wrist, out, g_lo, g_hi):
    """:func:`coefficients_one` for GC4 indices g_lo..g_hi-1."""
    for g in range(g_lo, g_hi):
        for j in range(6):
            for e in range(2):
                mat = shoulder[g] if _SRC[j, e] == 0 else wrist[g]
                r, c, sg = _ROW[j, e], _COL[j, e], _SGN[j, e]
                for k in range(3):
                    out[g, j, e, k] = mat[k, r, c] * sg


