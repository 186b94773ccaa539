"""The figures of the documentation, installed with the package: the paper's Fig. 3 and
Fig. 5a-c, the satellite's attitude during the motion, the arm in 3-D, and the benchmark.

:func:`armangle.viz.plots.regenerate.regenerate` (``armangle figures``) makes them all;
each figure module (``joint_curves``, ``feasible_sets``, ``disturbance``,
``profile_types``, ``attitude``, ``arm_3d``, ``benchmark``) has a ``make()`` that
returns the matplotlib figure and a ``main(argv)`` that saves it alone
(``python -m armangle.viz.plots.feasible_sets --out DIR``). :mod:`armangle.viz.plots.data`
and :mod:`armangle.viz.plots.profile_search` gather what they plot from armangle's
public functions; :mod:`armangle.viz.plots.style` holds the shared look, the headless
backend and the default output directory. The scripts in the checkout's figures/
call these.
"""

from armangle.viz.plots import (
    style,  # first: selects the headless backend before any figure module imports pyplot
)

__all__ = ["style"]
