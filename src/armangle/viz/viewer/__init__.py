"""The interactive 3-D viewer (``armangle view``), on viser (the extra ``armangle[viewer]``).

:func:`launch` serves the page; :mod:`armangle.viz.viewer.nodes` draws the scene and
:mod:`armangle.viz.viewer.app` holds the page's controls. viser is imported only when a viewer
is launched, so importing this package (or armangle) does not need it.
"""

from armangle.viz.viewer.app import ArmViewer, check_port, launch
from armangle.viz.viewer.nodes import ArmNodes, SatelliteNodes

__all__ = ["ArmNodes", "ArmViewer", "SatelliteNodes", "check_port", "launch"]
