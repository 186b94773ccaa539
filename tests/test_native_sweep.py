"""The native sweep (cpp/sweep.hpp, ``armangle._core``) against a SHA-256 of its outputs
recorded from the numba kernels it replaced, on which it was equal bit for bit: 2 presets x 3
sets of limits x 2,508 poses. The sweep from stored planes, over pose ranges and of one GC4
must give the same sets as the whole sweep.

The poses (by a numpy DH chain, tests/native_cases.py): per preset 2,508, 55 % from uniform
joints within the limits, a third at or within 1e-12..1e-6 of the singular set (theta_2 or
theta_6 at 0 or +-pi, theta_4 at 0, both sides together), with joints on their limits or at
+-pi, a tenth malformed (NaN, inf, not orthonormal, a reflection, a bad last row, out of reach,
overflowing), then 300 with joints within 1e-3 of a limit, 200 more singular ones (the home
pose among them) and 8 malformed copies. Each set of poses is swept under three sets of
limits: the arm's own, narrower ones with a singularity margin, and shifted ones whose arcs
cross +-pi (not plain).
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from armangle import _core, presets
from armangle.arm.configurations import GC_SIGNS
from armangle.arm.feasible import (
    feasible_arm_angles,
    feasible_arm_angles_batch,
    feasible_from_plane,
    limit_args,
)
from armangle.arm.plane import arm_plane, plane_args
from armangle.robots import JointLimits

from .helpers import random_joints
from .native_cases import pose_set, poses_from_joints

#: SHA-256 of the native feasible sets of every case below (see _digest).
DIGEST = "660af36e4ee071addead4e615aff1a5a93e3382dd93f41e4e498785ffd3a2a04"

N_POSES = 2000
PRESETS = ("iiwa14", "zhou2015")
LIMITS = ("own", "narrow", "shifted")
OUT_FIELDS = ("status", "roots", "bits", "singular", "degenerate", "theta4_ok", "order", "starts", "ends",
              "count", "points", "point_joints")


def _dh_to_q(arm, j, theta):
    """The joint coordinate of joint j at DH angle theta."""
    return (theta - arm.joint_offset[j]) / arm.joint_sign[j]


def _special_joints(arm, rng, n):
    """n joint vectors at or near the singular set, on limits and at +-pi."""
    q = rng.uniform(arm.lower, arm.upper, size=(n, 7))
    for i in range(n):
        kind = i % 8
        eps = 10.0 ** rng.uniform(-12, -6) * rng.choice([-1.0, 1.0]) if i % 3 else 0.0
        if kind in (0, 2):  # theta_2 at 0 or pi
            q[i, 1] = _dh_to_q(arm, 1, rng.choice([0.0, np.pi, -np.pi]) + eps)
        if kind in (1, 2):  # theta_6 at 0 or pi
            q[i, 5] = _dh_to_q(arm, 5, rng.choice([0.0, np.pi, -np.pi]) + eps)
        if kind == 3:  # the elbow stretched
            q[i, 3] = _dh_to_q(arm, 3, eps)
        if kind == 4:  # joints on their limits
            js = rng.choice(7, size=rng.integers(1, 4), replace=False)
            q[i, js] = np.where(rng.random(len(js)) < 0.5, arm.lower[js], arm.upper[js])
        if kind == 5:  # a joint at +-pi
            j = rng.choice([0, 2, 4, 6])
            q[i, j] = _dh_to_q(arm, j, rng.choice([np.pi, -np.pi]) + eps)
        if kind == 6:  # the home pose, or near it
            q[i] = _dh_to_q(arm, np.arange(7), eps * rng.random(7))
        if kind == 7:  # both singular with the elbow stretched
            q[i, [1, 3, 5]] = _dh_to_q(arm, np.array([1, 3, 5]), eps * rng.random(3))
    return q


def _bad_poses(good):
    """Malformed or unreachable poses made from good ones."""
    bad = np.repeat(good[:8], 1, axis=0).copy()
    bad[0, 0, 0] = np.nan
    bad[1, 1, 3] = np.inf
    bad[2, :3, :3] *= 1.01  # not orthonormal
    bad[3, :3, :3] = -bad[3, :3, :3]  # a reflection
    bad[4, 3, 0] = 0.5  # the last row
    bad[5, :3, 3] *= 10.0  # out of reach
    bad[6, :3, 3] = 0.0  # the wrist near the shoulder (in reach or not)
    bad[7, :3, :3] += 1e-13  # within the orthonormality tolerance
    return bad


def _poses(arm, seed):
    """native_cases.pose_set (2,000 poses: random, near the singular set, malformed), 500 more
    near limits and the singular set, and malformed copies of a few of those."""
    rng = np.random.default_rng(seed)
    extra = poses_from_joints(arm, np.vstack([random_joints(arm, rng, 300), _special_joints(arm, rng, 200)]))
    return np.ascontiguousarray(np.vstack([pose_set(arm, seed, N_POSES), extra, _bad_poses(extra)]))


def _limits(arm, which):
    if which == "own":
        return limit_args(arm)
    if which == "narrow":
        return limit_args(arm, arm.joint_limits.inward(0.05), singularity_margin=0.05)
    shifted = JointLimits(arm.joint_limits.lower + 1.0, arm.joint_limits.upper + 1.0)
    return limit_args(arm, shifted)


@pytest.fixture(scope="module")
def cases():
    out = {}
    for seed, name in enumerate(PRESETS):
        arm = getattr(presets, name)()
        poses = _poses(arm, 1000 + seed)
        for which in LIMITS:
            out[name, which] = (arm, poses, _limits(arm, which))
    return out


def _native_sets(arm, poses, lim):
    iv, binding, count, raw = _core.feasible_sets(poses, plane_args(arm), lim)
    return iv, binding, count, tuple(raw)


def _assert_same(mine, ref, what):
    mine, ref = np.asarray(mine), np.asarray(ref)
    assert mine.dtype == ref.dtype, f"{what}: {mine.dtype} != {ref.dtype}"
    assert mine.shape == ref.shape, f"{what}: {mine.shape} != {ref.shape}"
    assert np.array_equal(mine, ref, equal_nan=mine.dtype.kind == "f"), what


def _hash_arrays(h, arrays):
    for a in arrays:
        a = np.ascontiguousarray(a)
        if a.dtype.kind == "f":
            a = np.where(np.isnan(a), np.nan, a)  # one NaN pattern (the sign of a NaN is free)
        h.update(a.dtype.str.encode() + str(a.shape).encode() + a.tobytes())


def _digest(cases):
    h = hashlib.sha256()
    for key in sorted(cases):
        arm, poses, lim = cases[key]
        iv, binding, count, raw = _native_sets(arm, poses, lim)
        _hash_arrays(h, (iv, binding, count, *raw))
    return h.hexdigest()


def test_constants_equal_the_python_ones():
    c = _core.sweep_constants()
    from armangle.arm.feasible import MIDPOINT_TOL
    assert c["MIDPOINT_TOL"] == MIDPOINT_TOL == 1e-10
    assert c["TANGENT_TOL"] == 1e-12


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("which", LIMITS)
def test_the_cases_hold_every_kind(cases, name, which):
    """Something of every kind is in the digested sets."""
    arm, poses, lim = cases[name, which]
    mine = _native_sets(arm, poses, lim)
    status = mine[3][0]
    assert (status == 0).sum() > 2000 and set(np.unique(status)) >= {0, 1, 2, 3, 4}
    assert np.isfinite(mine[3][3]).any()  # singular points
    if which == "own":
        assert np.isfinite(mine[3][10]).any()  # isolated points


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("which", ("own", "narrow"))
def test_sweep_from_plane_and_ranges_equal_the_whole_sweep(cases, name, which):
    """sweep_range from stored planes and feasible_range over disjoint parts of one out give
    the whole sweep's arrays (the digested ones), and their intervals its intervals."""
    arm, poses, lim = cases[name, which]
    n = len(poses)
    plane = arm_plane(arm, poses)
    args = (np.ascontiguousarray(plane.coefficients), np.ascontiguousarray(plane.split_coefficients),
            np.ascontiguousarray(plane.singular), np.ascontiguousarray(plane.degenerate),
            np.ascontiguousarray(plane.theta4), np.ascontiguousarray(plane.status))
    *whole_iv, whole = _native_sets(arm, poses, lim)
    mine = _core.feasible_arrays(n)
    for a, b in ((0, 700), (700, 701), (701, n)):
        _core.sweep_range(*args, lim, mine, a, b)
    for field, x, y in zip(OUT_FIELDS, mine, whole, strict=True):
        _assert_same(x, y, field)
    ranged = _core.feasible_arrays(n)
    for a, b in ((0, 1), (1, 999), (999, n)):
        _core.feasible_range(poses, plane_args(arm), lim, ranged, a, b)
    for field, x, y in zip(OUT_FIELDS, ranged, whole, strict=True):
        _assert_same(x, y, field)
    iv, binding, count = _core.feasible_intervals(ranged[1], ranged[6], ranged[7], ranged[8], ranged[9],
                                                  ranged[10], ranged[11])
    for x, y in zip((iv, binding, count), whole_iv, strict=True):
        _assert_same(x, y, "intervals")
    for x, y in zip(_core.sweep_intervals(ranged), whole_iv, strict=True):
        _assert_same(x, y, "sweep_intervals")


@pytest.mark.parametrize("name", PRESETS)
def test_one_gc4_equals_the_whole_sweep(cases, name):
    """The sweep of one GC4 (the one-GC fast path's): that GC4's sets as in the whole sweep
    (the digested one), the other GC4's GCs empty."""
    arm, poses, lim = cases[name, "narrow"]
    poses = poses[::10]
    n = len(poses)
    plane = arm_plane(arm, poses)
    coef, split = plane.coefficients, plane.split_coefficients
    whole = _native_sets(arm, poses, lim)[3]
    gc4 = np.where(GC_SIGNS[:, 1] > 0, 0, 1)
    for g_lo, g_hi in ((0, 1), (1, 2)):
        mine = _core.feasible_arrays(n)
        _core.sweep_range(coef, split, plane.singular, plane.degenerate, plane.theta4, plane.status, lim,
                          mine, 0, n, g_lo, g_hi)
        for field in ("status", "singular", "degenerate"):
            k = OUT_FIELDS.index(field)
            _assert_same(mine[k], whole[k], field)
        swept, other = gc4 == g_lo, gc4 != g_lo
        for field in ("theta4_ok", "starts", "ends", "count", "points", "point_joints"):
            k = OUT_FIELDS.index(field)
            _assert_same(mine[k][:, swept], whole[k][:, swept], field)
        # The other GC4's GCs are empty; its roots, bits and order are left unwritten.
        assert not mine[OUT_FIELDS.index("theta4_ok")][:, other].any()
        assert np.isnan(mine[OUT_FIELDS.index("points")][:, other]).all()
        for field in ("starts", "ends", "count"):
            assert not mine[OUT_FIELDS.index(field)][:, other].any(), field
        for field in ("roots", "bits", "order"):
            k = OUT_FIELDS.index(field)
            _assert_same(mine[k][:, g_lo], whole[k][:, g_lo], field)


def test_digest_of_the_native_sets(cases):
    assert _digest(cases) == DIGEST


def test_feasible_module_uses_the_native_sweep(cases):
    """feasible_arm_angles_batch and feasible_from_plane (the switched call sites) give the native sets."""
    arm, poses, lim = cases["iiwa14", "narrow"]
    limits = arm.joint_limits.inward(0.05)
    iv, binding, count, raw = _native_sets(arm, poses, lim)
    for res in (feasible_arm_angles_batch(arm, poses, limits, 0.05),
                feasible_from_plane(arm, arm_plane(arm, poses), limits, 0.05)):
        k = iv.shape[2]
        _assert_same(res.intervals, iv[:, :, :k], "intervals")
        _assert_same(res.binding, binding, "binding")
        _assert_same(res.count, count, "count")
        _assert_same(res.joint_roots, raw[1], "roots")
        _assert_same(res.joint_ok_bits, raw[2], "bits")
    one = feasible_arm_angles(arm, poses[0], (1, 1, 1), limits, 0.05)
    np.testing.assert_array_equal(one.intervals, iv[0, 0, :count[0, 0]])


def test_strided_inputs_give_the_same_sets(cases):
    arm, poses, lim = cases["zhou2015", "own"]
    poses = poses[:50]
    ref = _native_sets(arm, poses, lim)
    wide = np.zeros((50, 4, 8))
    wide[:, :, ::2] = poses
    fortran = np.asfortranarray(poses)
    strided_lim = type(lim)(*[np.repeat(f, 2, axis=-1)[..., ::2] if isinstance(f, np.ndarray) else f
                              for f in lim])
    assert not strided_lim.mid_bounds.flags.c_contiguous
    for p, li in ((wide[:, :, ::2], lim), (fortran, lim), (poses, strided_lim)):
        got = _core.feasible_sets(p, plane_args(arm), li)
        for x, y in zip((*got[:3], *got[3]), (*ref[:3], *ref[3]), strict=True):
            _assert_same(x, y, "strided")


def test_bad_arguments_raise_value_errors(cases):
    arm, poses, lim = cases["iiwa14", "own"]
    pargs = plane_args(arm)
    with pytest.raises(ValueError, match="pose"):
        _core.feasible_sets(np.zeros((3, 4, 3)), pargs, lim)
    with pytest.raises((ValueError, TypeError), match="pose"):
        _core.feasible_sets(np.zeros((3, 16)), pargs, lim)
    bad_lim = lim._replace(start=np.zeros(5))
    with pytest.raises(ValueError, match="start"):
        _core.feasible_sets(poses[:3], pargs, bad_lim)
    bad_lim = lim._replace(mid_bounds=np.zeros((6, 3)))
    with pytest.raises(ValueError, match="mid_bounds"):
        _core.feasible_sets(poses[:3], pargs, bad_lim)
    with pytest.raises((ValueError, TypeError), match="lim"):
        _core.feasible_sets(poses[:3], pargs, lim[:5])
    out = _core.feasible_arrays(3)
    with pytest.raises(ValueError, match="stop"):
        _core.feasible_range(poses[:3], pargs, lim, out, 0, 4)
    with pytest.raises(ValueError, match="first"):
        _core.feasible_range(poses[:3], pargs, lim, out, -1, 2)
    with pytest.raises(ValueError, match="roots"):
        _core.feasible_range(poses[:3], pargs, lim, (out[0], np.zeros((3, 2, 6, 7)), *out[2:]), 0, 3)
    with pytest.raises(ValueError, match="theta4_ok"):
        _core.feasible_range(poses[:3], pargs, lim, (*out[:5], np.zeros((3, 8)), *out[6:]), 0, 3)
    with pytest.raises(ValueError, match="out"):
        _core.feasible_range(poses[:3], pargs, lim, out[:11], 0, 3)
    plane = arm_plane(arm, poses[:3])
    with pytest.raises(ValueError, match="split"):
        _core.sweep_range(plane.coefficients, plane.split_coefficients[:2], plane.singular, plane.degenerate,
                          plane.theta4, plane.status, lim, out, 0, 3)
    with pytest.raises(ValueError, match="g_lo"):
        _core.sweep_range(plane.coefficients, plane.split_coefficients, plane.singular, plane.degenerate,
                          plane.theta4, plane.status, lim, out, 0, 3, 1, 1)
