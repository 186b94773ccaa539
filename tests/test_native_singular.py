"""The native arm plane and singular-set kernels (cpp/plane.hpp, cpp/singular.hpp through
armangle._core) against SHA-256 digests recorded from the numba kernels they replaced, on
which they were equal bit for bit:

* The arm plane of 2,000 poses per arm (both presets and an equal-link arm with base and
  tool transforms; a third near the singular set, a tenth malformed or unreachable): every
  output (x_sw, distance, theta4, shoulder and wrist matrices, coefficients, split
  coefficients, singular points, degenerate sides, status).
* midpoint_bounds on 3,000 random and special arcs, margins and slacks; midpoint_flags
  and the arc tests (in_arc, in_limits, off_singular, circle_distance) on 20,000 cases each;
  point_ok at 4,000 arm angles (random, at the singular points, and at +-pi) under the arms'
  limits with and without singularity margins.
* isolated_points on 1,500 boundary sets per arm (runs at the singular points) under two
  limit sets.
* The boundary roots (cpp/roots.hpp): trig_roots and joint_roots on 20,000 equations,
  sort8 on 20,000 rows, merge_order and touching on 3,000 boundary sets.
* The interval endpoints (cpp/bounds.hpp): feasible_intervals on 1,500 synthetic poses (on
  the real sweep's arrays: tests/test_native_sweep.py).

Also the bindings' shape errors and strided inputs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from armangle import _core
from armangle.arm.plane import plane_args

from .native_cases import arms, check_digest, digest, pose_set

N = 2000
ARMS = arms()

PLANE_DIGEST = {
    "iiwa14": "14c6a3f0ef17448e1bed96e669822923b361425d02ef3c32374720e4af89dfda",
    "zhou2015": "03b6b26568952b1f7b878c7cc471f6826afafee56bda002994856ddd1bb21195",
    "equal": "94f2bd10d4d68a211b8ea18f93d7ae4b51a31d9a4ac3cd041e627ac1c8caf86e",
}
POINT_DIGEST = {
    "iiwa14": "ec85e8b26e01108cb52de081b5bd3666299b74509ba52a5f93404c3d0f7b99f7",
    "zhou2015": "1233681b1b72ecabc9743fd79351508d1d73b8c98e8188f356f4e814356d121d",
    "equal": "76fe851c2375e015e5c48c4e7fe8dd1786b57eded5bd52f8f69815250cb1b458",
}
HELPERS_DIGEST = {
    "bounds": "2f1331a12ae3d8f0785e33de54f7c42c39d715a5089c73eb80f239025c07dc60",
    "flags": "5590a51cce5a7bebd5853bb1850853aa59e149e6c42ac8d2ad036a81884936e7",
    "arcs": "dbdde58e2d474895832c4795272aa9d2a6b55345a32cf07acd7eff73de8a2123",
}


def _plane(arm, poses):
    return _core.arm_plane(poses, *plane_args(arm))


@pytest.mark.parametrize("name", list(ARMS))
def test_arm_plane(name):
    arm = ARMS[name]
    poses = pose_set(arm, 21, N)
    got = _plane(arm, poses)
    status = got[-1]
    assert len(got) == 10 and status.shape == (N,) and status.dtype == np.int8 and got[-2].dtype == np.int8
    assert set(np.unique(status)) >= {0, 1, 2, 3, 4}
    assert (~np.isnan(got[7])).sum() > 100  # singular points found
    check_digest(digest(*got), PLANE_DIGEST, name, "PLANE")


def _arcs(rng, m):
    """Random and special arcs (start, width (m, 6)), margins (m, 6), plain flags and slacks."""
    start = rng.uniform(-np.pi, np.pi, (m, 6))
    width = rng.uniform(0.0, 2.0 * np.pi, (m, 6))
    specials = np.array([0.0, np.pi, -np.pi, 1e-8, np.pi - 1e-8, 2.0 * np.pi, 1e-12, 0.5 * np.pi])
    pick = rng.random((m, 6)) < 0.3
    start[pick] = rng.choice(specials, pick.sum())
    pick = rng.random((m, 6)) < 0.3
    width[pick] = rng.choice(specials, pick.sum())
    margin = np.where(rng.random((m, 6)) < 0.5, rng.uniform(0.0, 0.5, (m, 6)), 0.0)
    margin[rng.random((m, 6)) < 0.1] = 1e-8
    plain = rng.random(m) < 0.7
    tol = rng.choice([0.0, 1e-12, 1e-9, 1e-6], m)
    return start, width, margin, plain, tol


def test_midpoint_helpers():
    rng = np.random.default_rng(22)
    start, width, margin, plain, tol = _arcs(rng, 3000)
    bounds = np.array([_core.midpoint_bounds(start[i], width[i], margin[i], bool(plain[i]), float(tol[i]))
                       for i in range(len(start))])
    m = 20000
    rows = bounds.reshape(-1, 4)[rng.integers(0, bounds.shape[0] * 6, m)]
    rows[:, :][np.isnan(rows)] = 0.3
    cos_type = rng.random(m) < 0.5
    v_n = np.where(rng.random(m) < 0.2, rng.choice([-1.0, 1.0, 0.0, 1.0 + 1e-15], m),
                   rng.uniform(-1.2, 1.2, m))
    v_d = rng.uniform(-1.0, 1.0, m)
    w = np.where(rng.random(m) < 0.3, rng.choice([np.pi, 2.0 * np.pi, np.pi - 2e-9], m),
                 rng.uniform(0.0, 2.0 * np.pi, m))
    flags = _core.midpoint_flags(rows, cos_type, v_n, v_d, w, 1e-9)
    theta = np.where(rng.random(m) < 0.2, rng.choice([0.0, np.pi, -np.pi, 1e-13, 7.0, -10.0], m),
                     rng.uniform(-4.0, 4.0, m))
    s, wd, mg = (np.resize(a.ravel(), m) for a in (start, width, margin))
    arcs_plain = _core.arc_tests(theta, s, wd, mg, True, 1e-9)
    arcs = _core.arc_tests(theta, s, wd, mg, False, 1e-9)
    check_digest(digest(bounds), HELPERS_DIGEST, "bounds", "HELPERS")
    check_digest(digest(flags), HELPERS_DIGEST, "flags", "HELPERS")
    check_digest(digest(arcs_plain, arcs), HELPERS_DIGEST, "arcs", "HELPERS")


@pytest.mark.parametrize("name", list(ARMS))
def test_point_ok(name):
    from armangle.arm.feasible import limit_args
    arm = ARMS[name]
    poses = pose_set(arm, 23, 1000)
    _, _, _, _, _, coef, split, sing, deg, status = _plane(arm, poses)
    rng = np.random.default_rng(24)
    m = 4000
    i = rng.integers(0, len(poses), m)
    g4 = rng.integers(0, 2, m)
    psi = rng.uniform(-np.pi, np.pi, m)
    at_sing = sing[i, g4, rng.integers(0, 4, m)]
    use = (rng.random(m) < 0.5) & ~np.isnan(at_sing)
    psi[use] = at_sing[use]
    psi[:20] = [-np.pi, np.pi] * 10
    g2 = rng.choice([-1, 1], m).astype(np.int64)
    g6 = rng.choice([-1, 1], m).astype(np.int64)
    out = []
    for margin in (None, 0.05):
        lim = limit_args(arm, singularity_margin=margin)
        args = (lim.start, lim.width, lim.margin, lim.split_start, lim.split_width)
        c, sp, si, de = coef[i, g4], split[i, g4], sing[i, g4], deg[i, g4]
        got = _core.point_ok(c, sp, si, de, g2, g6, psi, *args, 1e-10)
        assert 0 < got.sum() < m
        out.append(got)
    check_digest(digest(*out), POINT_DIGEST, name, "POINT")


def test_constants():
    c = _core.singular_constants()
    expected = {"SINGULAR_TOL": 1e-12, "DEGENERATE_TOL": 2e-12, "SNAP_TOL": 1e-14, "LIMIT_TOL": 1e-10,
                "RUN_TOL": 1e-9, "FLAT": 1e-7}
    for k, v in expected.items():
        assert c[k] == v, k
    from armangle.arm.configurations import COS_TYPE
    assert c["COS_TYPE"] == list(COS_TYPE)


def test_strided_and_errors():
    arm = ARMS["equal"]
    poses = pose_set(arm, 25, 200)
    wide = np.zeros((400, 4, 8))
    wide[::2, :, ::2] = poses
    strided = wide[::2, :, ::2]
    args = plane_args(arm)
    ref = _core.arm_plane(poses, *args)
    fields = [np.asfortranarray(a) if isinstance(a, np.ndarray) and a.ndim == 2 else a for a in args]
    for a, b in zip(_core.arm_plane(strided, *fields), ref, strict=True):
        assert np.array_equal(a, b, equal_nan=True)
    for a, b in zip(_core.arm_plane(np.asfortranarray(poses), *args), ref, strict=True):
        assert np.array_equal(a, b, equal_nan=True)
    bad = list(args)
    with pytest.raises(ValueError, match="pose"):
        _core.arm_plane(np.zeros((2, 4, 3)), *args)
    for k, name in ((0, "dh0_inv"), (1, "tool_inv"), (4, "geom"), (5, "cos_alpha"), (6, "sin_alpha")):
        wrong = list(bad)
        wrong[k] = np.zeros(5) if np.ndim(args[k]) == 1 else np.zeros((3, 4))
        with pytest.raises(ValueError, match=name):
            _core.arm_plane(poses, *wrong)
    with pytest.raises(ValueError, match="start"):
        _core.midpoint_bounds(np.zeros(5), np.zeros(6), np.zeros(6), True, 0.0)
    assert math.isnan(_core.midpoint_bounds(np.zeros(6), np.ones(6), np.zeros(6), False, 0.0)[1, 0])


ROOTS_DIGEST = {
    "trig": "1fdf32f69dbd40c1e130dcb205fd7f31aab2c8d0b904100aac1d159765643502",
    "joint": "f0066d496d14923574ecfb81d96e0858cc6e6409d44bccef60486ca9444cce26",
    "sort8": "ff86e8858381012864dedd312d13cfdfdde4df9a1d22202adcf435f34405a7e1",
    "merge": "e9a5d663f18490c96737a57d7ba50da3d03d25b8c9ae1cb82045985c89012bb6",
    "touching": "aff65188a44c9b25949c10970550c0140a49532b907967970897b68a6868537c",
}


def _boundaries(rng, n):
    """Sorted boundary rows (n, 6, 8) as the sweep makes them: a few roots per joint in
    [-pi, pi), -pi among them, runs closer than RUN_TOL, ties across joints, pi padding."""
    roots = np.full((n, 6, 8), np.pi)
    shared = rng.uniform(-np.pi, np.pi, n)
    for i in range(n):
        for j in range(6):
            c = int(rng.integers(0, 9))
            v = rng.uniform(-np.pi, np.pi, c)
            for q in range(c):
                u = rng.random()
                if u < 0.1:
                    v[q] = -np.pi
                elif u < 0.25:
                    v[q] = shared[i]  # a tie with other joints
                elif u < 0.4 and q > 0:
                    v[q] = v[q - 1] + rng.choice([0.0, 1e-12, 5e-10, 2e-9])
            roots[i, j, :c] = np.sort(np.minimum(v, np.nextafter(np.pi, 0.0)))
    return roots


def test_roots():
    rng = np.random.default_rng(26)
    m = 20000
    scale_ab = rng.choice([1.0, 1e-8, 1e-300, 0.0], m, p=[0.7, 0.1, 0.1, 0.1])
    a, b = rng.normal(size=m) * scale_ab, rng.normal(size=m) * scale_ab
    r = np.hypot(a, b)
    k = r * np.where(rng.random(m) < 0.3, rng.choice([1.0, -1.0, 1.0 + 1e-13, -1.0 - 1e-13, 1.0 + 1e-10], m),
                     rng.uniform(-1.2, 1.2, m))
    scale = rng.choice([0.0, 1.0, 10.0], m)
    trig = _core.trig_roots(a, b, k, 1e-12, scale)
    skip = rng.random(m) < 0.1
    given = rng.random(m) < 0.5
    rr = np.where(given, r, -1.0)
    phi = np.where(given, np.arctan2(a, b), 0.0)
    joint = _core.joint_roots(a, b, -k, 1e-12, skip, scale, rr, phi)
    rows = np.where(rng.random((m, 8)) < 0.4, np.pi, rng.uniform(-np.pi, np.pi, (m, 8)))
    rows[rng.random((m, 8)) < 0.05] = -np.pi
    sorted8 = _core.sort8(rows)
    assert np.array_equal(sorted8, np.sort(rows, axis=1))
    bnd = _boundaries(rng, 3000)
    order, nz, n_real = _core.merge_order(bnd)
    ok = rng.random((3000, 2, 6, 9)) < 0.6
    jj = rng.integers(0, 6, 3000)
    kk = rng.integers(0, 7, 3000)
    touch = _core.touching(ok, bnd, jj, kk)
    assert 0 < touch.sum() < 3000
    check_digest(digest(trig), ROOTS_DIGEST, "trig", "ROOTS")
    check_digest(digest(joint), ROOTS_DIGEST, "joint", "ROOTS")
    check_digest(digest(sorted8), ROOTS_DIGEST, "sort8", "ROOTS")
    check_digest(digest(order, nz, n_real), ROOTS_DIGEST, "merge", "ROOTS")
    check_digest(digest(touch), ROOTS_DIGEST, "touching", "ROOTS")
    with pytest.raises(ValueError, match="roots_g"):
        _core.merge_order(np.zeros((2, 6, 7)))
    with pytest.raises(ValueError, match="k"):
        _core.touching(ok[:2], bnd[:2], jj[:2], np.array([0, 7]))


BOUNDS_DIGEST = {
    "synthetic": "ab4098509606cc9a90f2b869beaad8221fdc715d153b941fa794d556cde1d05c",
}


def _feasible_fields(rng, n):
    """FeasibleArrays fields (roots, order, starts, ends, count, points, point_joints) of n
    poses made up as the sweep leaves them: sorted boundaries and their merged order, the
    runs of a random 49-piece mask as starts and ends, sorted isolated points (NaN-padded),
    gaps of 0 and within GAP_TOL between consecutive intervals."""
    roots = _boundaries(rng, 2 * n).reshape(n, 2, 6, 8)
    order = _core.merge_order(roots.reshape(-1, 6, 8))[0].reshape(n, 2, 48)
    tot = np.zeros((n, 8), dtype=np.int64)
    for i in range(n):
        for g in range(8):
            bits = rng.random(49) < rng.choice([0.0, 0.3, 0.7, 1.0])
            tot[i, g] = sum(1 << p for p in np.flatnonzero(bits))
    starts, ends = tot & ~(tot << 1), tot & ~(tot >> 1)
    points = np.full((n, 8, 4), np.nan)
    joints = np.zeros((n, 8, 4, 2), dtype=np.int64)
    for i in range(n):
        for g in range(8):
            c = int(rng.integers(0, 5)) if rng.random() < 0.3 else 0
            points[i, g, :c] = np.sort(rng.uniform(-np.pi, np.pi, c))
            joints[i, g, :c] = rng.integers(1, 8, (c, 2))
    runs = np.array([[bin(int(s)).count("1") for s in row] for row in starts])
    count = runs + (~np.isnan(points)).sum(axis=2)
    return roots, order, starts, ends, count, points, joints


def test_feasible_intervals():
    rng = np.random.default_rng(27)
    fields = _feasible_fields(rng, 1500)
    got = _core.feasible_intervals(*fields)
    assert got[0].shape[:2] == (1500, 8) and got[1].dtype == np.int64
    check_digest(digest(*got), BOUNDS_DIGEST, "synthetic", "BOUNDS")
    c = _core.bounds_constants()
    from armangle.arm.configurations import GC_SIGNS, PSI_JOINTS
    assert c["GAP_TOL"] == 1e-14 and c["GC_SIGNS"] == [tuple(r) for r in GC_SIGNS.tolist()]
    assert c["PSI_JOINTS"] == list(PSI_JOINTS)
    bad = list(fields)
    bad[4] = np.zeros_like(fields[4])
    with pytest.raises(ValueError, match="count"):
        _core.feasible_intervals(*bad)
    with pytest.raises(ValueError, match="points"):
        _core.feasible_intervals(*fields[:5], fields[5][:, :, :3], fields[6])


ISOLATED_DIGEST = {
    "iiwa14": "d8d6b3b38f43591608aea4cd0e7036a6577577099c49150d304911d0a1d932e8",
    "zhou2015": "382a5465f8a594b8ba342c8b382a2d14606ac8a0d44c070ac99e30668bcc267e",
    "equal": "3f56d41638acf12655aee43eb0dfe2ebfba7b36643c281f4d49733f93f96bf85",
}


@pytest.mark.parametrize("name", list(ARMS))
def test_isolated_points(name):
    from armangle.arm.feasible import limit_args
    arm = ARMS[name]
    rng = np.random.default_rng(29)
    m = 1500
    poses = pose_set(arm, 30, m)
    _, _, _, _, _, coef, split, sing, deg, _ = _plane(arm, poses)
    g4 = rng.integers(0, 2, m)
    c, sp, si, de = (np.ascontiguousarray(a[np.arange(m), g4]) for a in (coef, split, sing, deg))
    roots = _boundaries(rng, m)
    # runs of boundaries at the poses' singular points, where the members are
    for i in range(m):
        pts = si[i][~np.isnan(si[i])]
        if len(pts) and rng.random() < 0.7:
            j = rng.choice(6, 2, replace=False)
            for jj in j:
                row = np.concatenate([roots[i, jj][roots[i, jj] < np.pi][:6], [pts[0], pts[0] + 1e-12]])
                roots[i, jj] = np.pi
                roots[i, jj, :len(row)] = np.sort(np.minimum(row, np.nextafter(np.pi, 0.0)))
    order = _core.merge_order(roots)[0]
    tot = np.array([sum(1 << p for p in np.flatnonzero(rng.random(49) < rng.choice([0.0, 0.2, 0.5])))
                    for _ in range(m)], dtype=np.int64)
    g2 = rng.choice([-1, 1], m).astype(np.int64)
    g6 = rng.choice([-1, 1], m).astype(np.int64)
    outs = []
    for margin in (None, 0.05):
        lim = limit_args(arm, singularity_margin=margin)
        larg = (lim.start, lim.width, lim.margin, lim.split_start, lim.split_width)
        found, points, joints = _core.isolated_points(c, sp, si, de, g2, g6, roots, order, tot, *larg)
        assert found.sum() > 10
        outs += [found, points, joints]
    check_digest(digest(*outs), ISOLATED_DIGEST, name, "ISOLATED")
