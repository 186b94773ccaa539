"""The viewer's server: :func:`launch` starts it and returns the :class:`ArmViewer`.

With ``clients="each"`` (what ``armangle view`` serves) every browser tab that connects gets
an :class:`~armangle.viz.viewer.session.ArmSession` of its own, on its own scene and controls,
made when it connects and closed when it leaves; :attr:`ArmViewer.sessions` holds them. With
``clients="shared"`` (scripts, figures, tests) one session lives on the server itself, every
tab shows it, and the viewer forwards its attributes and methods (``viewer.select(...)``,
``viewer.arm_angle``) to it.
"""

from __future__ import annotations

import os
import socket
import threading
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armangle.arm.configurations import GC
from armangle.collision.scene import CollisionScene
from armangle.collision.shapes import check_clearance
from armangle.exceptions import InvalidArgumentError, MissingDependencyError, PortInUseError
from armangle.paths.plan import PathPlan
from armangle.robots import SpaceRobot, SRSArm
from armangle.viz.viewer.collision import resolve_scene
from armangle.viz.viewer.session import ArmSession, Setup

if TYPE_CHECKING:
    import viser

__all__ = ["CLIENTS", "ArmViewer", "check_port", "launch"]

#: The session modes of :func:`launch`.
CLIENTS = ("each", "shared")


def _import_viser() -> None:
    try:
        import viser  # noqa: F401
    except ImportError:
        raise MissingDependencyError("viser", "viewer") from None


def check_port(host: str, port: int) -> None:
    """Raise :class:`~armangle.exceptions.PortInUseError` unless ``host:port`` can be listened on
    (port 0, any free port, always can). The probe sets ``SO_REUSEADDR`` as the server does, so
    a port left in TIME_WAIT by a server just stopped counts as free."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as err:
            reason = "already in use" if err.errno == 98 else f"not available ({err.strerror})"
            raise PortInUseError(host, port, reason) from None


class ArmViewer:
    """A running viewer: the server and its sessions (module docstring).

    Attributes: ``server`` (the viser server), ``setup`` (what every session shares),
    ``sessions`` (client id -> :class:`~armangle.viz.viewer.session.ArmSession`; the shared one
    under -1), ``main`` (the shared session, None with ``clients="each"``), ``on_session``
    (called with each new client session, for scripts and tests).
    """

    def __init__(self, server: viser.ViserServer, setup: Setup, clients: str) -> None:
        self.server, self.setup = server, setup
        self.sessions: dict[int, ArmSession] = {}
        self.on_session: Callable[[ArmSession], object] | None = None
        self._lock = threading.Lock()
        self.main: ArmSession | None = None
        ArmSession.aim_camera(setup, server.initial_camera)
        if clients == "shared":
            self.main = self.sessions[-1] = ArmSession(server, setup)
        else:
            server.on_client_connect(self._connect)
            server.on_client_disconnect(self._disconnect)

    def _connect(self, client: viser.ClientHandle) -> None:
        with client.atomic():  # the page receives the session whole
            session = ArmSession(client, self.setup)
        with self._lock:
            self.sessions[client.client_id] = session
        if self.on_session is not None:
            self.on_session(session)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def __getattr__(self, name: str) -> Any:
        """The shared session's attribute (``clients="shared"``)."""
        main = self.__dict__.get("main")
        if main is None:
            raise AttributeError(f"ArmViewer has no {name!r}: with clients='each' every page has its own "
                                 "session, in viewer.sessions")
        return getattr(main, name)

    @property
    def url(self) -> str:
        """The page's address."""
        host = self.server.get_host()
        return f"http://{'[' + host + ']' if ':' in host else host}:{self.server.get_port()}"

    def stop(self) -> None:
        """Stop every session and the server."""
        with self._lock:
            sessions = list(self.sessions.values())
        for session in sessions:
            session.close()
        self.server.stop()


def launch(model: SRSArm | SpaceRobot, pose: ArrayLike, *, arm_angle: float = 0.0, gc: GC = (1, 1, 1),
           q_start: ArrayLike | None = None, comparisons: Mapping[str, tuple[float, GC]] | None = None,
           ipopt: bool = True, plans: Mapping[str, PathPlan] | None = None,
           urdf: str | os.PathLike[str] | None = None, root_link: str | None = None,
           tip_link: str | None = None, host: str = "127.0.0.1", port: int = 8080,
           clients: str = "each", collision: CollisionScene | bool | None = None,
           clearance: float = 0.0) -> ArmViewer:
    """Start the viewer's server and build its page.

    Args:
        model: An arm, or a space robot (the satellite is drawn and the manoeuvre played).
        pose: The start target: tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        arm_angle: The arm angle to show first [rad] (moved into the feasible set).
        gc: The GC to show first (another one when its set is empty).
        q_start: Start joints of the manoeuvre [rad], shape (7,) (default mid-range).
        comparisons: Further final joints of the manoeuvre, see :func:`armangle.space.manoeuvre.manoeuvre`.
        ipopt: Whether the manoeuvre offers IPOPT's solution.
        plans: Planned paths (:func:`armangle.plan_path` from ``q_start``) to play by name, with
            the satellite's attitude along them (a space robot only).
        urdf: The URDF the arm came from, to draw its meshes (with its ``root_link``, ``tip_link``).
        root_link: The URDF chain's first link.
        tip_link: The URDF chain's last link.
        host: Interface to listen on (default the local machine only).
        port: Port to listen on (0: any free port).
        clients: "each" (every browser tab its own state) or "shared" (one state, on the
            server, that scripts drive and every tab shows).
        collision: A collision scene built for the model's arm, or True: the URDF's collision
            geometry (with ``urdf``), else the preset's capsules and a space robot's satellite
            body (:func:`armangle.collision.scene_for`). The elbow circle then shows the arcs
            in collision in red and the page draws the scene's geometry
            (:mod:`armangle.viz.viewer.collision`). None or False: no collisions.
        clearance: The least distance every checked pair keeps [m] (>= 0; with ``collision``).

    Raises:
        PortInUseError: ``port`` is taken.
        MissingDependencyError: viser (the extra ``armangle[viewer]``) is not installed.
        InvalidArgumentError: ``clients`` is neither, ``collision`` is not a scene of this
            arm, or ``clearance`` is negative, not finite or given without ``collision``.
    """
    if clients not in CLIENTS:
        raise InvalidArgumentError("clients", clients, "'each' or 'shared'")
    scene = resolve_scene(model, collision, urdf, root_link, tip_link)
    gap = check_clearance(clearance)
    if scene is None and gap != 0.0:
        raise InvalidArgumentError("clearance", clearance, "0 without a collision scene (collision=...)")
    _import_viser()
    import viser

    robot = model if isinstance(model, SpaceRobot) else None
    arm = model.arm if isinstance(model, SpaceRobot) else model
    if plans and robot is None:
        raise InvalidArgumentError("plans", list(plans), "None for an arm alone (they play on a space robot)")
    check_port(host, port)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    if port != 0 and server.get_port() != port:  # viser moves on to the next free port
        server.stop()
        raise PortInUseError(host, port)
    setup = Setup(arm, robot, np.asarray(pose, dtype=float), float(arm_angle), gc,
                  arm.mid_range if q_start is None else np.asarray(q_start, dtype=float),
                  dict(comparisons or {}), bool(ipopt), dict(plans or {}), urdf, root_link, tip_link,
                  scene, gap)
    try:
        return ArmViewer(server, setup, clients)  # a bad target fails here, not in a client's callback
    except BaseException:
        server.stop()
        raise
