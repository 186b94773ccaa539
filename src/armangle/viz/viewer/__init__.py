"""The interactive 3-D viewer (``armangle view``), on viser (the extra ``armangle[viewer]``).

:func:`launch` serves the page; :mod:`armangle.viz.viewer.nodes` draws the scene and
:mod:`armangle.viz.viewer.session` holds one page's state and controls, :mod:`armangle.viz.viewer.app`
the server and its sessions (one per browser tab). viser is imported only when a viewer
is launched, so importing this package (or armangle) does not need it.
"""

from armangle.viz.viewer.app import ArmViewer, check_port, launch
from armangle.viz.viewer.nodes import ArmNodes, SatelliteNodes
from armangle.viz.viewer.session import ArmSession

__all__ = ["ArmNodes", "ArmSession", "ArmViewer", "SatelliteNodes", "check_port", "launch"]
