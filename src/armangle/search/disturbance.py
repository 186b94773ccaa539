r"""The settings of the Chebyshev search of the "disturbance" objective (:func:`armangle.search.solver.solve`,
:func:`armangle.search.batch.solve_batch`; the search itself is :mod:`armangle.search.native`).

The objective ``|delta_q|^2`` (:class:`~armangle.space.objective.ArmAngleObjective`) costs ~8 us a
column with the full integrator. The search therefore interpolates a model, the same
objective with :data:`~armangle.search.grid.GRID_STEPS` Magnus steps (~1.4 us a column), within
``|f - model| <= MODEL_RTOL f``, and evaluates the full objective only at the candidates;
every solve measures the model's deviation there and, for a task where it exceeds the bound,
searches again on interpolants of the objective itself. Interior candidates are refined as
roots of the derivative (:data:`~armangle.search.grid.REFINE_STEPS` Magnus steps).

The pieces are cut at each GC4's algorithmic singular points and where theta_2 and theta_6
come nearest 0 and pi (:func:`armangle.paths.band.near_singular`), where the joints turn fastest;
the samples are at most ``resolution`` apart in psi and at most ``joint_resolution /
max|dq/dpsi|`` (:func:`armangle.arm.plane.joint_rates`) where the joints turn fast.
"""

from __future__ import annotations

import numpy as np

from armangle._validation import check_positive
from armangle.search.chebyshev import RESOLUTION
from armangle.search.grid import CANDIDATE_RTOL

__all__ = ["MODEL_RTOL", "MODEL_TOL", "RESOLUTIONS", "resolutions"]

#: The model's bound, ``|f - model| <= MODEL_RTOL f``: 4.1e-3 is the largest deviation measured
#: (the paper's task and 50 random ones, 200 points per interval).
MODEL_RTOL = CANDIDATE_RTOL
#: Tolerance of the model's interpolants, relative to the largest model value: far below
#: MODEL_RTOL, so that the bounds are the model's, not the interpolation's.
MODEL_TOL = 1e-7
#: Default (psi, joint) resolutions [rad]. For "disturbance", 10 deg each: ``|delta_q|`` is a
#: function of the joints built from trigonometric terms of degree one or two in each joint,
#: integrated along the straight joint path, with no feature narrower than a fraction of a
#: radian; its sharp features in psi come from joints that turn fast near the singular set,
#: which the joint resolution follows. For a user's objective, 1 deg each.
RESOLUTIONS = {"disturbance": (np.radians(10.0), np.radians(10.0)), "custom": (RESOLUTION, RESOLUTION)}


def resolutions(kind: str, resolution: float | None, joint_resolution: float | None) -> tuple[float, float]:
    """(psi, joint) resolutions [rad] of the search: the given ones, checked positive, else
    the defaults of :data:`RESOLUTIONS` for ``kind`` ("disturbance" or "custom")."""
    d_step, d_joint = RESOLUTIONS[kind]
    step = d_step if resolution is None else float(check_positive(resolution, "resolution"))
    joint = (d_joint if joint_resolution is None
             else float(check_positive(joint_resolution, "joint_resolution")))
    return step, joint
