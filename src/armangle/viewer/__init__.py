"""The interactive 3-D viewer (``armangle view``), on viser (the extra ``armangle[viewer]``).

:func:`launch` serves the page; :mod:`armangle.viewer.nodes` draws the scene and
:mod:`armangle.viewer.session` holds one page's state and controls, :mod:`armangle.viewer.app`
the server and its sessions (one per browser tab). viser is imported only when a viewer
is launched, so importing this package (or armangle) does not need it.
"""

from .app import ArmViewer, check_port, launch
from .nodes import ArmNodes, SatelliteNodes
from .session import ArmSession

__all__ = ["ArmNodes", "ArmSession", "ArmViewer", "SatelliteNodes", "check_port", "launch"]
