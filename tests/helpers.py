"""Shared test helpers: random joint and pose generators, named tolerances."""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import NDArray

import armangle
import armangle.paths.tracking
from armangle import SRSArm

#: The hypothesis profile of this run (tests/conftest.py): "ci" unless ARMANGLE_HYPOTHESIS
#: names another.
HYPOTHESIS_PROFILE = os.environ.get("ARMANGLE_HYPOTHESIS", "ci")
if HYPOTHESIS_PROFILE not in ("ci", "explore"):
    raise ValueError(f"ARMANGLE_HYPOTHESIS={HYPOTHESIS_PROFILE!r}: expected 'ci' or 'explore'")


def examples(n: int) -> int:
    """A property's number of examples: ``n`` under the deterministic "ci" profile, and
    ``ARMANGLE_HYPOTHESIS_EXAMPLES`` (default 100,000) under "explore"."""
    if HYPOTHESIS_PROFILE == "explore":
        return int(os.environ.get("ARMANGLE_HYPOTHESIS_EXAMPLES", "100000"))
    return n


#: FK(IK(T)) agreement on pose entries [m or 1]: closed-form IK is exact up to
#: round-off, which for lengths of a few metres is ~1e-15 per operation; 1e-10 leaves
#: room for the ~1e5 amplification of a near-singular shoulder or wrist.
POSE_TOL = 1e-10
#: Joint-limit check of joints computed at an interval endpoint [rad].
LIMIT_TOL = 1e-9


def random_joints(arm: SRSArm, rng: np.random.Generator, n: int,
                  near_limit_fraction: float = 0.3) -> NDArray[np.float64]:
    """Uniform joints within the limits; a fraction has one to three joints put
    within 1e-3 rad of a limit (inside), so that the feasible sets have endpoints
    near the sampled psi."""
    q = rng.uniform(arm.lower, arm.upper, size=(n, 7))
    m = int(n * near_limit_fraction)
    for i in range(m):
        joints = rng.choice([0, 1, 2, 4, 5, 6], size=rng.integers(1, 4), replace=False)
        at_upper = rng.random(len(joints)) < 0.5
        eps = rng.uniform(0.0, 1e-3, len(joints))
        q[i, joints] = np.where(at_upper, arm.upper[joints] - eps, arm.lower[joints] + eps)
    return q


def assert_poses_close(a: NDArray[np.float64], b: NDArray[np.float64], tol: float = POSE_TOL) -> None:
    """Max-norm agreement of (batches of) 4x4 poses."""
    err = np.abs(np.asarray(a) - np.asarray(b)).max()
    assert err <= tol, f"poses differ by {err:.3g} > {tol:.0e}"


def line_path(arm, q, delta, n):
    """n poses on the straight line from FK(q) moved by ``delta`` [m] (orientation kept)."""
    t0 = armangle.fk(arm, q)
    t1 = t0.copy()
    t1[:3, 3] += delta
    return armangle.paths.tracking.interpolate_poses(t0, t1, n)


def check_joint_path(arm, q0, q, poses, step, tol=POSE_TOL):
    """A returned joint path: every step within the bound joint by joint with no tolerance
    (the planners verify on the computed joints), FK reaching each pose, joints within the
    limits (to the IK's limit tolerance, 1e-10)."""
    n = q.shape[0]
    steps = np.abs(np.diff(np.vstack([q0, q]), axis=0))
    assert (steps <= step).all()
    assert np.abs(armangle.fk(arm, q) - poses[:n]).max() < tol
    assert arm.within_limits(q, tol=1e-10).all()
    return steps
