"""The poses of the paper's Fig. 3: for each profile type of a joint's theta(psi)
(monotonic, tan singular, cyclic, cos singular), a constructed pose of the zhou2015 arm
that shows it, found by a seeded search over random joint vectors. The one piece of
logic of its own is :func:`profile_type`, which names the shape of a joint's theta(psi)
from the library's own coefficients (``armangle.arm.plane.joint_coefficients``); the
curves are ``armangle.ik`` as it is.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle import arm_angles_from_joints, fk, ik, presets
from armangle.arm.configurations import COS_TYPE, PSI_JOINTS, gc_index
from armangle.arm.plane import arm_plane, joint_coefficients
from armangle.viz.plots.data import CURVE_STEP_DEG, psi_grid

#: Seed of the Fig. 3 pose search.
PROFILE_SEED = 3

#: Names of the profile types (paper, Fig. 3).
MONOTONIC, CYCLIC, TAN_SINGULAR, COS_SINGULAR = "monotonic", "cyclic", "tan singular", "cos singular"
#: A profile counts as singular when its defining quantity comes this close to the
#: singular value (relative): exactly constructed poses reach ~1e-16.
SINGULAR_RTOL = 1e-9


def profile_type(coef: NDArray[np.float64], cos_type: bool) -> tuple[str, float]:
    """The type of one joint's theta(psi), from its coefficients (one GC, shape (2, 3)).

    Tan type, theta = atan2(N, D): (N, D)(psi) traces an ellipse; theta is monotonic
    (covers the circle once) when the origin lies inside it, cyclic when outside, and
    singular (a jump by pi where N = D = 0) when on it. Cos type, theta = g acos(f):
    singular when the range of f touches +-1 (|theta| touches 0 or pi, a corner),
    cyclic otherwise. Returns the type and a clearance in [0, 1] (how far from the
    boundary between types, relative), which the search uses to pick clear examples.
    """
    if cos_type:
        a, b, c = coef[0]
        r = np.hypot(a, b)
        gap = min(1.0 - (c + r), (c - r) + 1.0)
        return (COS_SINGULAR if gap < SINGULAR_RTOL else CYCLIC), float(gap)
    # N = D = 0 somewhere: at one of the (closed-form) roots of N = a s + b c + c0 = 0.
    (an, bn, cn), (ad, bd, cd) = coef
    rn, scale = np.hypot(an, bn), np.abs(coef).sum()
    if rn > 0 and abs(cn) <= rn * (1 + SINGULAR_RTOL):
        roots = np.arctan2(an, bn) + np.array([1.0, -1.0]) * np.arccos(np.clip(-cn / rn, -1.0, 1.0))
        if np.abs(ad * np.sin(roots) + bd * np.cos(roots) + cd).min() < SINGULAR_RTOL * scale:
            return TAN_SINGULAR, 0.0
    psi = psi_grid(0.5)
    sc1 = np.stack([np.sin(psi), np.cos(psi), np.ones_like(psi)], -1)
    n, d = sc1 @ coef[0], sc1 @ coef[1]
    radius = np.hypot(n, d)
    clear = float(radius.min() / radius.max())
    turn = np.unwrap(np.arctan2(n, d))
    winding = (turn[-1] - turn[0]) / (2 * np.pi)  # the grid's ends are the same psi
    return (MONOTONIC if abs(round(winding)) == 1 else CYCLIC), clear


class ProfilePanel(NamedTuple):
    """One panel of Fig. 3: a pose, a GC and a joint whose theta(psi) has the named type.

    Attributes:
        letter: Panel letter of the paper's Fig. 3; name: its caption there.
        kind: The type (:func:`profile_type`); joint: 0-based joint index.
        q_source: The joint vector whose FK is the pose [rad], shape (7,).
        pose: The pose, shape (4, 4); gc: the GC of q_source.
        singular_psi: psi of q_source [rad] (the singular point for the singular types).
        arm_angle, theta: The curve, psi [rad] and theta_joint [rad], shape (n,).
    """

    letter: str
    name: str
    kind: str
    joint: int
    q_source: NDArray[np.float64]
    pose: NDArray[np.float64]
    gc: tuple[int, int, int]
    singular_psi: float
    arm_angle: NDArray[np.float64]
    theta: NDArray[np.float64]


#: The panels of the paper's Fig. 3: letter, caption, type, joints (0-based) to take
#: it from, and which joint to set to 0 (making theta_2 or theta_6 touch 0) or None.
PROFILE_SPECS = (
    ("a", "monotonic-1", MONOTONIC, (4, 6), None),
    ("b", "monotonic-2", MONOTONIC, (0, 2), None),
    ("c", "tan singular-1", TAN_SINGULAR, (0, 2), 1),
    ("d", "tan singular-2", TAN_SINGULAR, (4, 6), 5),
    ("e", "tan cyclic-1", CYCLIC, (0, 2, 4, 6), None),
    ("f", "cos cyclic-1", CYCLIC, (1, 5), None),
    ("g", "cos singular-1", COS_SINGULAR, (1,), 1),
    ("h", "cos singular-2", COS_SINGULAR, (5,), 5),
)


@lru_cache(maxsize=1)
def profile_panels(seed: int = PROFILE_SEED, candidates: int = 200) -> tuple[ProfilePanel, ...]:
    """Find, for each panel of the paper's Fig. 3, a pose of the zhou2015 arm that shows it.

    Seeded random joint vectors within the limits; the singular panels set theta_2
    (theta_6) of the joint vector to 0 first, so that at its own arm angle N = D = 0
    for theta_1, theta_3 (theta_5, theta_7). Each candidate's pose is FK(q); the
    coefficients of q's GC (``arm_plane``, ``joint_coefficients``) classify every joint,
    and the candidate with the clearest example (largest clearance, or for singular
    types the largest clearance of the joint away from its singular point: the curve
    stays readable) is kept.
    """
    arm = presets.zhou2015()
    rng = np.random.default_rng(seed)
    qs = rng.uniform(arm.lower, arm.upper, size=(candidates, 7))
    psi = psi_grid(CURVE_STEP_DEG)
    panels = []
    for letter, name, kind, joints, zero in PROFILE_SPECS:
        q = qs.copy()
        if zero is not None:
            q[:, zero] = 0.0
        poses = fk(arm, q)
        psi0, gcs = arm_angles_from_joints(arm, q)
        coef = joint_coefficients(arm_plane(arm, poses))  # (n, 8, 6, 2, 3)
        best, best_score = None, -np.inf
        for i in range(candidates):
            gc = (int(gcs[i, 0]), int(gcs[i, 1]), int(gcs[i, 2]))
            k = gc_index(gc)
            for j in joints:
                col = PSI_JOINTS.index(j)
                got, clear = profile_type(coef[i, k, col], bool(COS_TYPE[col]))
                if got != kind:
                    continue
                # Singular types all have clearance ~0: prefer the joint that moves most.
                score = clear if zero is None else _spread(coef[i, k, col])
                if score > best_score:
                    best, best_score = (i, j, gc), score
        if best is None:
            raise RuntimeError(f"no pose of {candidates} shows {kind} for joints {joints}; raise candidates")
        i, j, gc = best
        theta = ik(arm, poses[i], psi, gc).q[:, j]
        panels.append(ProfilePanel(letter, name, kind, j, q[i], poses[i], gc, float(psi0[i]), psi, theta))
    return tuple(panels)


def singular_value(panel: ProfilePanel) -> float:
    """ik's value of the panel's joint at its singular arm angle [rad]: there only theta_1 +
    theta_3 (theta_5 + theta_7) is fixed, and ik takes the split continuous with the lower
    arm angles (:func:`armangle.ik`), so the value is the curve's limit from below, the same
    on every run and build (not the atan2 of round-off)."""
    arm = presets.zhou2015()
    return float(ik(arm, panel.pose, panel.singular_psi, panel.gc).q[panel.joint])


def _spread(coef: NDArray[np.float64]) -> float:
    """How much a joint varies with psi (sqrt(a^2 + b^2) of its first row, normalized)."""
    a, b, c = coef[0]
    return float(np.hypot(a, b) / (np.abs(coef).sum() + 1e-12))
