"""The native Chebyshev disturbance search (``_core.chebyshev_search``, through
armangle.search.native) and the path planner's relaxation (``_core.relax``) against SHA-256
digests recorded from the numba kernels they replaced, on which they were equal bit for bit
(the same arithmetic in the same order, -ffp-contract=off, the same C objective functions),
and which the native loop that serves every objective (its batched evaluations, refinement and
polish) still gives bit for bit.

The search: 61 tasks of the benchmark robot (the paper's, the benchmark's 50 seeded random
ones and 10 with theta_2 or theta_6 at or within 1e-12..1e-3 of 0), and 6 tasks of one batch
objective (a start per task); every output digested (arm angle, GC, value, piece, degree,
error, pieces, evaluations, unresolved pieces, every candidate, excluded pieces, model
deviation) and the objective's column count grown by as much. The relaxation: 200 random
layers. Arms whose joints are not their DH angles (offsets, signs), which the native search
handles and the numba one did not: 24 tasks against the numpy search (its decisions, the
optimum to 1e-12) and a digest of the native outputs."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

import armangle
from armangle import _core, presets
from armangle._native import compiling_enabled
from armangle.search import native as compiled_search
from armangle.search import solver
from armangle.search.chebyshev import tables
from armangle.search.disturbance import MODEL_RTOL, MODEL_TOL, RESOLUTIONS
from armangle.search.grid import SINGULAR_GAP
from armangle.search.native import disturbance_minimum as compiled_disturbance_search

pytestmark = pytest.mark.skipif(not compiling_enabled(), reason="ARMANGLE_COMPILE is off: nothing compiled")

RES = RESOLUTIONS["disturbance"]

# SHA-256 of the native outputs (see _digest) on the 61 tasks, the batch's 6, the offset arms' 24
# and the 200 layers.
SEARCH_DIGEST = "49efffc611e75abd2e745fdadb755391bcde3b8cd23a89d1df8a07dfdca982fa"
BATCH_DIGEST = "95e898b4eb9111d112b1454dcadee94a6a795be141f217d87ad1be5fee04ce33"
OFFSET_DIGEST = "3535b609eeafe125cff3febc11f43d42e79572fb6074c78e9ea4aa664b0cb7e3"
RELAX_DIGEST = "29cceef8e0fa217cf0b7c161591d051ff257cbdc331518109741cf4672253c53"


@pytest.fixture(scope="module")
def robot():
    return presets.zhou2015_space()


def benchmark_tasks(robot):
    """The poses of armangle.bench.run (the paper's, then 50 seeded random ones) and 10 with
    theta_2 or theta_6 at or near 0."""
    rng = np.random.default_rng(2015)  # (the benchmark's default seed)
    poses = [presets.zhou2015_target()] + list(
        armangle.fk(robot.arm, rng.uniform(robot.arm.lower, robot.arm.upper, size=(50, 7))))
    rng = np.random.default_rng(62)
    for theta in (0.0, 1e-12, 1e-9, 1e-6, 1e-3):
        for joint in (1, 5):
            q = rng.uniform(robot.arm.lower, robot.arm.upper)
            q[joint] = theta
            poses.append(armangle.fk(robot.arm, q))
    return poses


def _fields(res, count):
    """The result's fields as a flat tuple of scalars and arrays (and the count grown)."""
    return (res.arm_angle, res.gc_index, res.value, *res.piece, res.degree, res.error, res.pieces,
            res.evaluations, res.unresolved, *res.candidates, res.excluded, res.model_deviation, count)


def _digest(rows) -> str:
    h = hashlib.sha256()
    for row in rows:
        for v in row:
            h.update(np.ascontiguousarray(np.asarray(v, dtype=np.float64 if np.ndim(v) or isinstance(v, float)
                                                     else np.int64)).tobytes())
    return h.hexdigest()


def _search(search, ev, plane, live, task=0):
    """One task's search: its fields and the objective's column count grown."""
    before = ev.count
    res = search(ev, plane, live, RES, 12, 1e-8, task)
    assert res is not None
    return _fields(res, ev.count - before)


def test_the_native_search_gives_the_recorded_digest(robot):
    """61 tasks: every output as recorded (the digest)."""
    q0 = presets.zhou2015_q_start()
    rows = []
    for pose in benchmark_tasks(robot):
        prob = solver._Problem(robot, pose, q0, None, 0.0, None)
        live = {g: s for g, s in prob.feasible.items() if not s.is_empty}
        got = _search(compiled_disturbance_search, prob.objective, prob.plane, live)
        rows.append(got)
    assert len(rows) == 61
    assert _digest(rows) == SEARCH_DIGEST


class _Batch:
    """A batch objective, plane and feasible sets (solve_batch's)."""

    def __init__(self, robot, poses, starts):
        from armangle.arm.feasible import feasible_from_plane
        from armangle.arm.plane import arm_plane
        from armangle.space.objective import ArmAngleObjective

        self.plane = arm_plane(robot.arm, poses)
        self.sets = feasible_from_plane(robot.arm, self.plane, robot.arm.joint_limits, None)
        self.objective = ArmAngleObjective(robot, self.plane, starts, robot.arm.joint_limits)


def test_tasks_of_a_batch_objective(robot):
    """Tasks 0..5 of one objective over 6 poses with a start each (solve_batch's search): the
    recorded digest."""
    rng = np.random.default_rng(7)
    poses = armangle.fk(robot.arm, rng.uniform(robot.arm.lower, robot.arm.upper, size=(6, 7)))
    starts = rng.uniform(robot.arm.lower, robot.arm.upper, size=(6, 7))
    batch = _Batch(robot, poses, starts)
    rows = []
    for t in range(6):
        live = {g: s for g in armangle.GCS if not (s := batch.sets.select(t, g)).is_empty}
        got = _search(compiled_disturbance_search, batch.objective, batch.plane, live, t)
        rows.append(got)
    assert _digest(rows) == BATCH_DIGEST


def _call_args(robot):
    prob = solver._Problem(robot, presets.zhou2015_target(), presets.zhou2015_q_start(), None, 0.0, None)
    live = {g: s for g, s in prob.feasible.items() if not s.is_empty}
    iv, col, excl = compiled_search._intervals(live)
    ev = prob.objective
    generated = (ev.coef_flat, ev.cos_sign_26, ev.theta4, ev.q_start_flat, ev.params, np.zeros((0, 7)),
                 np.zeros((0, 6, 2, 3)), (2, 6, 12))
    return [iv, col, np.zeros((len(col), 0)), excl, prob.plane.singular, prob.plane.coefficients, True, True,
            (None, None, None), generated, RES[0], RES[1], MODEL_TOL, MODEL_RTOL, 1e-8, SINGULAR_GAP, True, 1,
            False, *tables()]


def _same_out(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True)


def test_any_strides_give_the_same_result(robot):
    """Fortran-ordered and strided inputs: the result of contiguous ones."""
    args = _call_args(robot)
    ref = _core.chebyshev_search(*args)
    assert ref[0] == 0
    odd = list(args)
    odd[0] = np.asfortranarray(args[0])
    gen = list(args[9])
    gen[0], gen[1] = np.asfortranarray(gen[0]), np.asfortranarray(gen[1])
    for k in (2, 3, 4):  # theta4, q_start, params strided
        wide = np.zeros(2 * gen[k].size)
        wide[::2] = gen[k]
        gen[k] = wide[::2]
    odd[9] = tuple(gen)
    col = np.zeros(2 * args[1].size, np.int64)
    col[::2] = args[1]
    odd[1] = col[::2]
    _same_out(_core.chebyshev_search(*odd), ref)


def test_wrong_shapes_raise_value_error(robot):
    args = _call_args(robot)
    for k, bad, name in [(0, np.zeros((3, 3)), "intervals"), (1, np.zeros(1, np.int64), "columns"),
                         (4, np.zeros((2, 3)), "singular"), (20, np.zeros((3, 64, 64)), "cmap")]:
        wrong = list(args)
        wrong[k] = bad
        with pytest.raises(ValueError, match=name):
            _core.chebyshev_search(*wrong)
    for k, bad, name in [(0, np.zeros((8, 35)), "coef"), (3, np.zeros(6), "q_start")]:
        wrong = list(args)
        gen = list(args[9])
        gen[k] = bad
        wrong[9] = tuple(gen)
        with pytest.raises(ValueError, match=name):
            _core.chebyshev_search(*wrong)
    wrong = list(args)
    wrong[1] = np.full_like(args[1], 8)
    with pytest.raises(ValueError, match="columns"):
        _core.chebyshev_search(*wrong)


def test_statuses_where_the_search_does_not_apply(robot):
    """A bad resolution, an objective not compiled in, no interval."""
    args = _call_args(robot)
    for k, v, status in [(10, 0.0, 5), (11, np.nan, 5)]:
        a = list(args)
        a[k] = v
        out = _core.chebyshev_search(*a)
        assert out[0] == status and out[11].size == 0
    a = list(args)
    a[9] = (*args[9][:7], (2, 6, 7))
    assert _core.chebyshev_search(*a)[0] == 6
    a = list(args)
    a[0], a[1], a[2] = np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros((0, 0))
    assert _core.chebyshev_search(*a)[:2] == (3, (0, 0, 0))


def test_the_constants_are_the_searches():
    """The Python side reads the loop's constants from the core (one source)."""
    from armangle.search import chebyshev
    from armangle.search import grid as search

    from .oracles import chebyshev as oracle

    levels, start, depth, top, secant, rounds, polish = _core.search_constants()
    assert (levels, start, depth, top, polish) == (chebyshev.LEVELS, chebyshev.START_DEGREE,
                                                   chebyshev.MAX_DEPTH, chebyshev.MAX_DEGREE,
                                                   chebyshev.POLISH_STEPS)
    assert (start, depth, top, polish) == (oracle.START_DEGREE, oracle.MAX_DEPTH, oracle.MAX_DEGREE,
                                           oracle.POLISH_STEPS)
    assert (secant, rounds) == (search.SECANT_STEPS, search._MAX_ITER)


def _layers(n_layers=200):
    """Random layers of the planner's programme: sources (some unreached), targets, bounds;
    the key the joint of the widest spread per bound, as armangle.paths.plan picks it."""
    rng = np.random.default_rng(11)
    for i in range(n_layers):
        n_from, n_to = int(rng.integers(0, 60)), int(rng.integers(0, 60))
        q_from = rng.uniform(-3, 3, size=(n_from, 7))
        q_to = rng.uniform(-3, 3, size=(n_to, 7))
        if n_from and n_to and i % 3 == 0:  # some targets exactly a source, or at a bound's edge
            q_to[: min(n_from, n_to) // 2] = q_from[: min(n_from, n_to) // 2]
        cost = rng.uniform(0, 10, n_from)
        cost[rng.random(n_from) < 0.2] = np.inf
        step = rng.uniform(0.5, 4.0, 7)
        key = int(np.argmax(np.ptp(q_from, axis=0) / step)) if n_from else 0
        order = np.argsort(q_from[:, key], kind="stable")
        node = rng.uniform(0, 1, n_to) if i % 2 else np.zeros(n_to)
        weight = (0.0, 1.0, 0.37)[i % 3]
        yield q_from, cost, order, np.ascontiguousarray(q_from[order, key]), key, q_to, node, step, weight


def test_relax_gives_the_recorded_digest():
    """200 random layers: the best costs and back pointers as recorded (the digest)."""
    rows = []
    for args in _layers():
        best, back = _core.relax(*args)
        rows.append((best, back))
    assert sum(int((r[1] >= 0).sum()) for r in rows) > 1000  # (most layers reach something)
    assert _digest(rows) == RELAX_DIGEST


def test_relax_shapes_and_strides():
    args = list(next(iter(_layers(1))))
    best, back = _core.relax(*args)
    odd = list(args)
    odd[0], odd[5] = np.asfortranarray(args[0]), np.asfortranarray(args[5])
    _same_out(_core.relax(*odd), (best, back))
    for k, bad, name in [(0, np.zeros((3, 6)), "q_from"), (1, np.zeros(1), "c_from"),
                         (7, np.zeros(6), "step")]:
        wrong = list(args)
        wrong[k] = bad
        with pytest.raises(ValueError, match=name):
            _core.relax(*wrong)
    wrong = list(args)
    wrong[4] = 7
    with pytest.raises(ValueError, match="key"):
        _core.relax(*wrong)


def _offset_robots():
    """Arms whose joints are not their DH angles: the twisted robot of the dynamics tests (mixed
    joint signs, offsets, base and tool transforms) and the benchmark robot with joint offsets."""
    import dataclasses

    from .helpers_dynamics import twisted_space_robot

    z = presets.zhou2015_space()
    shifted = z.arm.replace(joint_offset=np.array([0.3, -0.2, 0.1, 0.0, 0.25, -0.4, 0.5]))
    return [twisted_space_robot(np.random.default_rng(11)), dataclasses.replace(z, arm=shifted)]


def test_offset_arms_follow_the_numpy_search():
    """12 random tasks of each offset arm: the native search (its joint offsets per column)
    makes the numpy search's decisions (evaluations, pieces, dropped and unresolved pieces,
    candidates, GC, degree), its optimum to 1e-12 relative and its arm angle to xtol (numpy's
    own sin, cos and atan2 may round differently from the C library's by an ulp, so not bit
    for bit; the native outputs' digest is recorded)."""
    from .oracles.disturbance_search import disturbance_search

    rows = []
    for seed, robot in enumerate(_offset_robots(), start=1):
        rng = np.random.default_rng(seed)
        for q in rng.uniform(robot.arm.lower, robot.arm.upper, size=(12, 7)):
            prob = solver._Problem(robot, armangle.fk(robot.arm, q), robot.arm.mid_range, None, 0.0, None)
            assert not prob.objective.plain
            live = {g: s for g, s in prob.feasible.items() if not s.is_empty}
            ref = disturbance_search(prob.objective, prob.plane, [live], RES, 12, 1e-8)[0]
            got = compiled_disturbance_search(prob.objective, prob.plane, live, RES, 12, 1e-8)
            assert got is not None
            assert (got.evaluations, got.pieces, got.excluded, got.unresolved, got.gc_index, got.degree,
                    got.candidates[0].size) == (ref.evaluations, ref.pieces, ref.excluded, ref.unresolved,
                                                ref.gc_index, ref.degree, ref.candidates[0].size)
            assert abs(got.value - ref.value) <= 1e-12 * ref.value
            assert abs(got.arm_angle - ref.arm_angle) <= 1e-8
            rows.append(_fields(got, 0))
    assert len(rows) == 24
    assert _digest(rows) == OFFSET_DIGEST
