"""The interactive viewer: a viser page with the arm, a draggable target solved live, the
elbow circles, an arm-angle slider within the feasible set, a GC selector, joint readouts
and, for a space robot, the manoeuvre played with the satellite turning.

:func:`launch` starts the server and returns the :class:`ArmViewer`, whose methods are
what the page's controls call: :meth:`ArmViewer.select` (slider, GC selector),
:meth:`ArmViewer.move_target` (the gizmo), :meth:`ArmViewer.show_time` (the time slider)
and :meth:`ArmViewer.play` (the play button). Every callback takes one lock, so the page's
controls and a script driving them never interleave.
"""

from __future__ import annotations

import os
import socket
import threading
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.arm.configurations import GC, GCS, gc_label, parse_gc
from armangle.arm.feasible import FeasibleArmAngles, feasible_arm_angles_all
from armangle.exceptions import ArmAngleError, EmptyFeasibleSetError, MissingDependencyError, PortInUseError
from armangle.robots import SpaceRobot, SRSArm
from armangle.space.manoeuvre import IPOPT, OPTIMUM, ManoeuvreRun, base_poses, manoeuvre, run_frames
from armangle.space.motion import TrapezoidalProfile, matrix_from_quaternion
from armangle.viz.scene import ArmPose, arm_pose_at, arm_size, elbow_circles, snap
from armangle.viz.viewer.nodes import ArmNodes, SatelliteNodes, draw_circles, wxyz_from_matrix

if TYPE_CHECKING:
    import viser

__all__ = ["ArmViewer", "check_port", "launch"]

#: Frames per second of the played manoeuvre.
PLAY_FPS = 30.0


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
    """A running viewer: the server, the page's controls and the state they show.

    Made by :func:`launch`. Attributes: ``server`` (the viser server), ``arm``, ``robot``
    (None for an arm alone), ``pose`` (the target in the arm's world frame), ``sets`` (its
    feasible sets), ``state`` (the :class:`~armangle.viz.scene.ArmPose` shown), ``notice``
    (the last message of the page's status text, "" when none), and the handles of the
    page: ``target`` (gizmo), ``arm_angle`` (slider [deg]), ``gc`` (dropdown), ``joints``
    (readouts [deg]), ``status`` (markdown), ``show_arm`` (checkbox), ``nodes``; for a space
    robot also ``run``, ``time``, ``speed``, ``play_button`` and ``satellite``.
    """

    def __init__(self, server: viser.ViserServer, arm: SRSArm, pose: NDArray[np.float64], arm_angle: float,
                 gc: GC, *, robot: SpaceRobot | None = None, q_start: ArrayLike | None = None,
                 comparisons: Mapping[str, tuple[float, GC]] | None = None, ipopt: bool = True,
                 urdf: str | os.PathLike[str] | None = None, root_link: str | None = None,
                 tip_link: str | None = None) -> None:
        self.server, self.arm, self.robot = server, arm, robot
        self.base = np.eye(4) if robot is None else robot.mount
        self.q_start = arm.mid_range if q_start is None else np.asarray(q_start, dtype=float)
        self.comparisons = dict(comparisons or {})
        self.ipopt = ipopt
        self.lock = threading.RLock()
        self.notice = ""
        self._runs: tuple[ManoeuvreRun, ...] | None = None
        self._run_frames: dict[int, NDArray[np.float64]] = {}
        self._stop = threading.Event()
        self._halt = threading.Event()
        self._player: threading.Thread | None = None
        self._busy = False
        self.pose = np.asarray(pose, dtype=float)
        self.sets: Mapping[GC, FeasibleArmAngles] = feasible_arm_angles_all(arm, self.pose)
        first = snap(self.sets, arm_angle, gc)
        if first is None:
            raise EmptyFeasibleSetError(list(self.sets), [fs.blocking_joints() for fs in self.sets.values()],
                                        "the viewer's start target")
        self.size = arm_size(arm)
        server.scene.set_up_direction("+z")
        self.nodes = ArmNodes(server, arm, urdf, root_link, tip_link)
        self.satellite = SatelliteNodes(server, robot) if robot is not None else None
        self.parent = "" if robot is None else "/satellite"
        target = self.base @ self.pose
        self.target = server.scene.add_transform_controls(
            f"{self.parent}/target", scale=0.25 * self.size, wxyz=wxyz_from_matrix(target[:3, :3]),
            position=target[:3, 3])
        self._build_gui(first)
        self.state = arm_pose_at(arm, self.pose, first[0], first[1], self.base)
        self._redraw(first[1], circles=True)
        self._aim_camera()

    # -- the page -------------------------------------------------------------------------

    def _build_gui(self, first: tuple[float, GC]) -> None:
        gui = self.server.gui
        gui.add_markdown(f"**armangle** - {self.arm.name}")
        self.status = gui.add_markdown("")
        self.gc = gui.add_dropdown("GC", [gc_label(g) for g in GCS], initial_value=gc_label(first[1]))
        self.arm_angle = gui.add_slider("arm angle [deg]", -180.0, 180.0, 0.1, float(np.degrees(first[0])))
        self.show_arm = gui.add_checkbox("show arm", True)
        with gui.add_folder("joints [deg] within their limits"):
            self.joints = [gui.add_slider(f"q{j + 1}", float(np.degrees(lo)), float(np.degrees(hi)), 0.01,
                                          float(np.degrees(np.clip(0.0, lo, hi))), disabled=True)
                           for j, (lo, hi) in enumerate(zip(self.arm.lower, self.arm.upper, strict=True))]
        self.gc.on_update(self._on_choice)
        self.arm_angle.on_update(self._on_choice)
        self.show_arm.on_update(self._on_show_arm)
        self.target.on_update(self._on_target)
        if self.robot is None:
            return
        names = [OPTIMUM, *self.comparisons, *([IPOPT] if self.ipopt else [])]
        with gui.add_folder("manoeuvre from q_start"):
            self.run = gui.add_dropdown("final joints", names)
            self.time = gui.add_slider("time [s]", 0.0, TrapezoidalProfile().duration, 0.05, 0.0)
            self.speed = gui.add_slider("speed [x]", 0.5, 10.0, 0.5, 2.0)
            self.play_button = gui.add_button("play")
            self.manoeuvre_text = gui.add_markdown("")
        self.time.on_update(self._on_time)
        self.run.on_update(self._on_time)
        self.play_button.on_click(self._on_play)

    # viser's callbacks: each takes the event and returns None.

    def _on_choice(self, _: object) -> None:
        self.select(np.radians(self.arm_angle.value), parse_gc(self.gc.value))

    def _on_show_arm(self, _: object) -> None:
        self.nodes.visible = self.show_arm.value

    def _on_target(self, _: object) -> None:
        self.move_target()

    def _on_time(self, _: object) -> None:
        self.show_time(self.time.value)

    def _on_play(self, _: object) -> None:
        self.play()

    def _aim_camera(self) -> None:
        points = np.vstack([self.state.frames[:, :3, 3], (self.base @ self.pose)[None, :3, 3]])
        centre = 0.5 * (points.max(0) + points.min(0))
        reach = max(self.size, self.satellite.reach * 2.5 if self.satellite is not None else 0.0)
        direction = np.array([1.0, -1.3, 0.7]) / np.linalg.norm([1.0, -1.3, 0.7])
        self.server.initial_camera.look_at = centre
        self.server.initial_camera.position = centre + 1.4 * reach * direction

    def _say(self, text: str) -> None:
        self.notice = text
        self._status_text()

    def _status_text(self) -> None:
        s = self.state
        sets = " U ".join(f"[{lo:.1f}, {hi:.1f}]" for lo, hi in self.sets[s.gc].degrees()) or "empty"
        text = (f"psi = {np.degrees(s.arm_angle):.2f} deg, GC {gc_label(s.gc)}  \n"
                f"feasible psi of this GC [deg]: {sets}")
        self.status.content = text + (f"\n\n**{self.notice}**" if self.notice else "")

    def _redraw(self, gc: GC, circles: bool) -> None:
        """Show ``self.state``: arm, circles (when the target or the GC changed), controls; a
        manoeuvre being played stops."""
        self._halt.set()
        self._busy = True
        try:
            self.nodes.update(self.state.frames, self.state.q)
            if circles:
                draw_circles(self.server, elbow_circles(self.arm, self.pose, self.sets, self.base), gc,
                             self.size, self.parent)
            self.gc.value = gc_label(gc)
            self.arm_angle.value = float(np.degrees(self.state.arm_angle))
            for handle, value in zip(self.joints, np.degrees(self.state.q), strict=True):
                handle.value = float(value)
            if self.satellite is not None:
                self.satellite.update(np.eye(4))
                self.satellite.clear_trail()
                self.time.value = 0.0
            self._status_text()
        finally:
            self._busy = False

    # -- what the controls call -----------------------------------------------------------

    def select(self, arm_angle: float, gc: GC) -> ArmPose:
        """Show the target at the feasible (arm angle [rad], GC) nearest the one asked for
        (:func:`armangle.viz.scene.snap`), and return what is shown."""
        with self.lock:
            if self._busy:
                return self.state
            choice = snap(self.sets, float(arm_angle), gc)
            if choice is None:  # every set empty: keep the arm shown
                return self.state
            changed = choice[1] != self.state.gc
            self.state = arm_pose_at(self.arm, self.pose, choice[0], choice[1], self.base)
            self.notice = "" if choice[1] == gc else f"GC {gc_label(gc)} has no feasible arm angle here"
            self._redraw(choice[1], circles=changed)
            return self.state

    def move_target(self, pose: ArrayLike | None = None) -> bool:
        """Solve a new target: ``pose`` (4, 4) in the scene's world frame (a space robot's: in its
        satellite's frame, where the gizmo is), default the gizmo's pose.

        On success the arm moves to the feasible (arm angle, GC) nearest the one shown. When
        the target has no feasible arm angle in any GC (or is out of reach) the page says
        so and keeps the last arm; the gizmo stays where it was put.

        Returns:
            Whether the target was solved.
        """
        with self.lock:
            if pose is None:
                world = np.eye(4)
                wxyz = np.asarray(self.target.wxyz, dtype=float)
                world[:3, :3] = matrix_from_quaternion(wxyz / np.linalg.norm(wxyz))
                world[:3, 3] = self.target.position
            else:
                world = np.asarray(pose, dtype=float)
                self.target.wxyz = wxyz_from_matrix(world[:3, :3])
                self.target.position = world[:3, 3]
            target = np.linalg.inv(self.base) @ world
            target[3] = (0.0, 0.0, 0.0, 1.0)
            try:
                sets = feasible_arm_angles_all(self.arm, target)
            except ArmAngleError as err:
                self._say(f"No solution at this target ({err}); showing the last one")
                return False
            if all(fs.is_empty for fs in sets.values()):
                blocking = sorted({j for fs in sets.values() for j in fs.blocking_joints()})
                joints = f"joint{'s' if len(blocking) > 1 else ''} {', '.join(map(str, blocking))}"
                self._say(f"No feasible arm angle at this target in any GC (the limits of {joints}); "
                          "showing the last one")
                return False
            self.pose, self.sets, self._runs = target, sets, None
            self._run_frames.clear()
            choice = snap(sets, self.state.arm_angle, self.state.gc)
            if choice is None:  # not reached: some set is non-empty
                return False
            self.state = arm_pose_at(self.arm, self.pose, choice[0], choice[1], self.base)
            self.notice = ""
            self._redraw(choice[1], circles=True)
            return True

    def runs(self) -> tuple[ManoeuvreRun, ...]:
        """The manoeuvre's runs to the current target (:func:`armangle.space.manoeuvre.manoeuvre`),
        computed on first use per target."""
        if self.robot is None:
            raise ArmAngleError("the manoeuvre needs a space robot (e.g. --model zhou2015)")
        with self.lock:
            if self._runs is None:
                self._runs = manoeuvre(self.robot, self.pose, self.q_start, comparisons=self.comparisons,
                                       ipopt=self.ipopt)
                lines = [f"{r.label}: psi {np.degrees(r.arm_angle):.1f} deg, GC {gc_label(r.gc)}, "
                         f"|delta_q| = {r.delta_q_norm:.4f}" for r in self._runs]
                self.manoeuvre_text.content = "  \n".join(lines)
            return self._runs

    def show_time(self, t: float) -> ManoeuvreRun | None:
        """Show the selected run at time ``t`` [s] (the sample nearest it): arm, satellite
        attitude and the trail up to then. Returns the run, or None when it is not available
        (IPOPT did not succeed)."""
        with self.lock:
            if self._busy or self.robot is None or self.satellite is None:
                return None
            runs = self.runs()
            match = [k for k, r in enumerate(runs) if r.label == self.run.value]
            if not match:
                self._say(f"{self.run.value}: no solution (IPOPT did not succeed)")
                return None
            k = match[0]
            run = runs[k]
            if k not in self._run_frames:
                self._run_frames[k] = run_frames(self.robot, run)
            frames = self._run_frames[k]
            i = int(np.argmin(np.abs(run.times - t)))
            bases = base_poses(run.quaternions[: i + 1])
            self.nodes.update(frames[i], run.joints[i])
            for handle, value in zip(self.joints, np.degrees(run.joints[i]), strict=True):
                handle.value = float(value)
            self.satellite.update(bases[-1])
            tool = (frames[: i + 1, 7] @ self.arm.tool_transform)[:, :3, 3]
            self.satellite.draw_trail(bases, tool)
            return run

    def play(self, speed: float | None = None) -> threading.Thread:
        """Play the selected run from t = 0 to its end in a thread of its own, at ``speed``
        times real time (default the page's speed slider), and return the thread. Moving the
        target, the arm angle or the GC stops it."""
        if self.robot is None:
            raise ArmAngleError("the manoeuvre needs a space robot (e.g. --model zhou2015)")
        rate = float(self.speed.value if speed is None else speed)

        def run() -> None:
            runs = self.runs()
            chosen = [r for r in runs if r.label == self.run.value]
            end = float(chosen[0].times[-1]) if chosen else 0.0
            start = time.perf_counter()
            self.play_button.disabled = True
            try:
                while not self._stop.is_set():
                    t = min(end, (time.perf_counter() - start) * rate)
                    with self.lock:  # halted under the lock: no frame is shown after the control moved
                        if self._halt.is_set():
                            break
                        self.time.value = t
                    if t >= end:
                        break
                    time.sleep(1.0 / PLAY_FPS)
            finally:
                self.play_button.disabled = False

        with self.lock:
            if self._player is not None and self._player.is_alive():
                return self._player
            self._halt.clear()
            self._player = threading.Thread(target=run, name="armangle-play", daemon=True)
            self._player.start()
            return self._player

    @property
    def player(self) -> threading.Thread | None:
        """The thread of the last :meth:`play` (None before the first)."""
        return self._player

    @property
    def url(self) -> str:
        """The page's address."""
        host = self.server.get_host()
        return f"http://{'[' + host + ']' if ':' in host else host}:{self.server.get_port()}"

    def stop(self) -> None:
        """Stop playing and stop the server."""
        self._stop.set()
        if self._player is not None:
            self._player.join(timeout=5.0)
        self.server.stop()


def launch(model: SRSArm | SpaceRobot, pose: ArrayLike, *, arm_angle: float = 0.0, gc: GC = (1, 1, 1),
           q_start: ArrayLike | None = None, comparisons: Mapping[str, tuple[float, GC]] | None = None,
           ipopt: bool = True, urdf: str | os.PathLike[str] | None = None, root_link: str | None = None,
           tip_link: str | None = None, host: str = "127.0.0.1", port: int = 8080) -> ArmViewer:
    """Start the viewer's server and build its page.

    Args:
        model: An arm, or a space robot (the satellite is drawn and the manoeuvre played).
        pose: The start target: tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        arm_angle: The arm angle to show first [rad] (moved into the feasible set).
        gc: The GC to show first (another one when its set is empty).
        q_start: Start joints of the manoeuvre [rad], shape (7,) (default mid-range).
        comparisons: Further final joints of the manoeuvre, see :func:`armangle.space.manoeuvre.manoeuvre`.
        ipopt: Whether the manoeuvre offers IPOPT's solution.
        urdf: The URDF the arm came from, to draw its meshes (with its ``root_link``, ``tip_link``).
        root_link: The URDF chain's first link.
        tip_link: The URDF chain's last link.
        host: Interface to listen on (default the local machine only).
        port: Port to listen on (0: any free port).

    Raises:
        PortInUseError: ``port`` is taken.
        MissingDependencyError: viser (the extra ``armangle[viewer]``) is not installed.
    """
    _import_viser()
    import viser

    check_port(host, port)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    if port != 0 and server.get_port() != port:  # viser moves on to the next free port
        server.stop()
        raise PortInUseError(host, port)
    robot = model if isinstance(model, SpaceRobot) else None
    arm = model.arm if isinstance(model, SpaceRobot) else model
    try:
        return ArmViewer(server, arm, np.asarray(pose, dtype=float), arm_angle, gc, robot=robot,
                         q_start=q_start, comparisons=comparisons, ipopt=ipopt, urdf=urdf,
                         root_link=root_link, tip_link=tip_link)
    except BaseException:
        server.stop()
        raise
