"""One viewer page's state and controls: the arm, a draggable target solved live, the elbow
circles, the arm angle (a slider, a number field and fine steps) within the feasible set, a GC
selector, read-only joint readouts and, for a space robot, the manoeuvres and planned paths
played with the satellite turning and its roll, pitch and yaw plotted as it plays; with a
collision scene, the arcs in collision and the scene's geometry (:mod:`armangle.viz.viewer.collision`).

An :class:`ArmSession` lives on a *host*: a viser client (each browser tab its own state,
what ``armangle view`` serves) or the server itself (one state every tab shows, for scripts).
Its methods are what the page's controls call: :meth:`ArmSession.select` (arm angle, GC),
:meth:`ArmSession.move_target` (the gizmo), :meth:`ArmSession.show_time` (the time slider)
and :meth:`ArmSession.play` (the play button). Every callback takes the session's lock, so
its controls and a script driving them never interleave.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.arm.configurations import GC, GCS, gc_label, parse_gc
from armangle.arm.feasible import FeasibleArmAngles, feasible_arm_angles_all
from armangle.exceptions import ArmAngleError, EmptyFeasibleSetError
from armangle.paths.plan import PathPlan
from armangle.robots import SpaceRobot, SRSArm
from armangle.space.manoeuvre import ManoeuvreRun, base_poses, manoeuvre, run_frames
from armangle.space.motion import TrapezoidalProfile, matrix_from_quaternion, rpy_from_quaternion
from armangle.viz.scene import ArmPose, arm_pose_at, arm_size, elbow_circles, snap
from armangle.viz.viewer.collision import CollisionLayer
from armangle.viz.viewer.nodes import ArmNodes, SatelliteNodes, draw_circles, wxyz_from_matrix

if TYPE_CHECKING:
    import os

    import viser

    from armangle.collision.scene import CollisionScene

__all__ = ["ARM_ANGLE_STEPS", "PLAY_FPS", "ArmSession", "Setup", "plan_run", "readout_table"]

#: Frames per second of a played run.
PLAY_FPS = 30.0
#: The fine arm-angle steps [deg] of the step buttons (the number field steps by the smallest
#: with the arrow keys).
ARM_ANGLE_STEPS = (-1.0, -0.1, 0.1, 1.0)


class Setup(NamedTuple):
    """What every session of one viewer shares: the model and the manoeuvre's inputs."""

    arm: SRSArm
    robot: SpaceRobot | None
    pose: NDArray[np.float64]
    arm_angle: float
    gc: GC
    q_start: NDArray[np.float64]
    comparisons: Mapping[str, tuple[float, GC]]
    ipopt: bool
    plans: Mapping[str, PathPlan]
    urdf: str | os.PathLike[str] | None
    root_link: str | None
    tip_link: str | None
    collision: CollisionScene | None = None
    clearance: float = 0.0


def plan_run(robot: SpaceRobot, plan: PathPlan, label: str, duration: float) -> ManoeuvreRun:
    """A planned path as a run to play: its whole joint path (start motion included) at equal
    times over ``duration`` [s], the attitude along it by :meth:`armangle.PathPlan.attitude`."""
    path = plan.joint_path
    times = np.linspace(0.0, duration, len(path)) if len(path) > 1 else np.zeros(1)
    hist = plan.attitude(robot, times if len(path) > 1 else None)
    psi = float(plan.arm_angle[-1]) if len(plan.q) else float("nan")
    gc = tuple(int(v) for v in plan.gc[-1]) if len(plan.q) else (1, 1, 1)
    return ManoeuvreRun(label, path[-1], psi, (gc[0], gc[1], gc[2]), hist.times, hist.joints,
                        hist.quaternions, rpy_from_quaternion(hist.quaternions), hist.delta_q_norm)


def readout_table(arm: SRSArm, q: NDArray[np.float64]) -> str:
    """The joints [deg] as a markdown table with two decimals, beside their limits."""
    rows = [f"| q{j + 1} | {np.degrees(v):8.2f} | {np.degrees(lo):7.1f} | {np.degrees(hi):6.1f} |"
            for j, (v, lo, hi) in enumerate(zip(q, arm.lower, arm.upper, strict=True))]
    return "\n".join(["| joint | q [deg] | lower | upper |", "|---|--:|--:|--:|", *rows])


class ArmSession:
    """One page's state and controls (module docstring). Attributes: ``host`` (the viser
    server or client it draws on), ``arm``, ``robot`` (None for an arm alone), ``pose`` (the
    target in the arm's world frame), ``sets`` (its feasible sets), ``state`` (the
    :class:`~armangle.viz.scene.ArmPose` shown), ``q_shown`` (the joints shown [rad]),
    ``notice`` (the last message of the status, "" when none), and the page's handles:
    ``target`` (gizmo), ``arm_angle`` (slider [deg]), ``arm_angle_field`` (number [deg]),
    ``arm_angle_steps`` (buttons), ``gc`` (dropdown), ``readouts`` (markdown), ``status``
    (markdown), ``show_arm`` (checkbox), ``nodes``, ``labels`` (the GC labels' positions); for
    a space robot also ``run``, ``time``, ``speed``, ``play_button``, ``rpy_plot`` and
    ``satellite``; with a collision scene ``collision`` (the
    :class:`~armangle.viz.viewer.collision.CollisionLayer`, else None) and ``show_geometry``
    (checkbox)."""

    def __init__(self, host: viser.ViserServer | viser.ClientHandle, setup: Setup) -> None:
        self.host, self.setup, self.arm, self.robot = host, setup, setup.arm, setup.robot
        self.base = np.eye(4) if self.robot is None else self.robot.mount
        self.q_start = setup.q_start
        self.lock = threading.RLock()
        self.notice = ""
        self._runs: tuple[ManoeuvreRun, ...] | None = None
        self._run_frames: dict[int, NDArray[np.float64]] = {}
        self._stop, self._halt = threading.Event(), threading.Event()
        self._player: threading.Thread | None = None
        self._busy = False
        self.pose = np.asarray(setup.pose, dtype=float)
        self.sets: Mapping[GC, FeasibleArmAngles] = feasible_arm_angles_all(self.arm, self.pose)
        first = self.check(setup, self.sets)
        self.size = arm_size(self.arm)
        host.scene.set_up_direction("+z")
        self.nodes = ArmNodes(host, self.arm, setup.urdf, setup.root_link, setup.tip_link)
        self.satellite = SatelliteNodes(host, self.robot) if self.robot is not None else None
        self.parent = "" if self.robot is None else "/satellite"
        self.collision = (None if setup.collision is None else
                          CollisionLayer(host, setup.collision, setup.clearance, self.parent, self.base))
        if self.collision is not None:
            self.collision.solve(self.pose)
        target = self.base @ self.pose
        self.target = host.scene.add_transform_controls(
            f"{self.parent}/target", scale=0.25 * self.size, wxyz=wxyz_from_matrix(target[:3, :3]),
            position=target[:3, 3])
        self._build_gui(first)
        self.state = arm_pose_at(self.arm, self.pose, first[0], first[1], self.base)
        self.q_shown = self.state.q
        self.labels: dict[GC, NDArray[np.float64]] = {}
        self._redraw(first[1], circles=True)

    @staticmethod
    def check(setup: Setup, sets: Mapping[GC, FeasibleArmAngles] | None = None) -> tuple[float, GC]:
        """The (arm angle, GC) a session of ``setup`` shows first, or raise
        :class:`~armangle.exceptions.EmptyFeasibleSetError` when its target has none."""
        sets = feasible_arm_angles_all(setup.arm, setup.pose) if sets is None else sets
        first = snap(sets, setup.arm_angle, setup.gc)
        if first is None:
            raise EmptyFeasibleSetError(list(sets), [fs.blocking_joints() for fs in sets.values()],
                                        "the viewer's start target")
        return first

    # -- the page -------------------------------------------------------------------------

    def _build_gui(self, first: tuple[float, GC]) -> None:
        gui = self.host.gui
        gui.configure_theme(control_width="large", show_share_button=False)
        gui.main_panel.dock_right()  # the whole height of the page: no panel cut off
        gui.add_markdown(f"**armangle** - {self.arm.name}")
        self.status = gui.add_markdown("")
        self.gc = gui.add_dropdown("GC", [gc_label(g) for g in GCS], initial_value=gc_label(first[1]))
        psi = round(float(np.degrees(first[0])), 2)
        self.arm_angle = gui.add_slider("arm angle [deg]", -180.0, 180.0, 0.1, psi)
        self.arm_angle_field = gui.add_number("arm angle, typed [deg]", psi, min=-180.0, max=180.0, step=0.01)
        self.arm_angle_steps = gui.add_button_group("step [deg]", [f"{s:+g}" for s in ARM_ANGLE_STEPS])
        self.show_arm = gui.add_checkbox("show arm", True)
        if self.collision is not None:
            self.show_geometry = gui.add_checkbox("show collision geometry", True)
            self.show_geometry.on_update(lambda _: setattr(self.collision, "visible",
                                                           self.show_geometry.value))
        with gui.add_folder("joints [deg] within their limits"):
            self.readouts = gui.add_markdown("")
        self.gc.on_update(self._on_choice)
        self.arm_angle.on_update(self._on_slider)
        self.arm_angle_field.on_update(self._on_field)
        self.arm_angle_steps.on_click(self._on_step)
        self.show_arm.on_update(lambda _: setattr(self.nodes, "visible", self.show_arm.value))
        self.target.on_update(lambda _: self.move_target())
        if self.robot is None:
            return
        import viser.uplot as uplot

        with gui.add_folder("manoeuvre from q_start"):
            self.run = gui.add_dropdown("run", self.run_labels())
            self.time = gui.add_slider("time [s]", 0.0, TrapezoidalProfile().duration, 0.05, 0.0)
            self.speed = gui.add_slider("speed [x]", 0.5, 10.0, 0.5, 2.0)
            self.play_button = gui.add_button("play")
            colours = ("#d62728", "#2ca02c", "#1f77b4")
            series = [uplot.Series(label=f"{n} [deg]", stroke=c, width=2)
                      for n, c in zip(("roll", "pitch", "yaw"), colours, strict=True)]
            self.rpy_plot = gui.add_uplot(
                (np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)), (uplot.Series(label="t [s]"), *series),
                title="satellite attitude while playing [deg]", aspect=1.5)  # (options break viser's plot)
            self.manoeuvre_text = gui.add_markdown("")
        self.time.on_update(lambda _: self.show_time(self.time.value))
        self.run.on_update(lambda _: self.show_time(self.time.value))
        self.play_button.on_click(lambda _: self.play())

    def run_labels(self) -> list[str]:
        """The runs the page offers: the optimum, the comparisons, IPOPT's, the plans."""
        from armangle.space.manoeuvre import IPOPT, OPTIMUM

        return [OPTIMUM, *self.setup.comparisons, *([IPOPT] if self.setup.ipopt else []), *self.setup.plans]

    def _on_choice(self, _: object) -> None:
        self.select(self.state.arm_angle, parse_gc(self.gc.value))

    def _on_slider(self, _: object) -> None:
        self.select(np.radians(self.arm_angle.value), parse_gc(self.gc.value))

    def _on_field(self, _: object) -> None:
        self.select(np.radians(float(self.arm_angle_field.value)), parse_gc(self.gc.value))

    def _on_step(self, _: object) -> None:
        self.step_arm_angle(float(self.arm_angle_steps.value))

    @staticmethod
    def aim_camera(setup: Setup, camera: viser.InitialCameraConfig) -> None:
        """Point ``camera`` at the arm (at the start target's first arm angle) and its target."""
        psi, gc = ArmSession.check(setup)
        base = np.eye(4) if setup.robot is None else setup.robot.mount
        frames = arm_pose_at(setup.arm, setup.pose, psi, gc, base).frames
        points = np.vstack([frames[:, :3, 3], (base @ setup.pose)[None, :3, 3]])
        centre = 0.5 * (points.max(0) + points.min(0))
        reach = arm_size(setup.arm)
        if setup.robot is not None:
            reach = max(reach, 2.5 * SatelliteNodes.reach_of(setup.robot))
        direction = np.array([1.0, -1.3, 0.7]) / np.linalg.norm([1.0, -1.3, 0.7])
        camera.look_at = centre
        camera.position = centre + 1.4 * reach * direction

    def _say(self, text: str) -> None:
        self.notice = text
        self._status_text()

    def _status_text(self, playing: str = "") -> None:
        s = self.state
        sets = " U ".join(f"[{lo:.1f}, {hi:.1f}]" for lo, hi in self.sets[s.gc].degrees()) or "empty"
        text = playing or (f"psi = {np.degrees(s.arm_angle):.2f} deg, GC {gc_label(s.gc)}  \n"
                           f"feasible psi of this GC [deg]: {sets}")
        if self.collision is not None and not playing:
            text += "  \n" + self.collision.status(s.gc)
        self.status.content = text + (f"\n\n**{self.notice}**" if self.notice else "")

    def _show_joints(self, q: NDArray[np.float64]) -> None:
        self.q_shown = np.asarray(q, dtype=float).copy()
        self.readouts.content = readout_table(self.arm, self.q_shown)
        if self.collision is not None:
            self.collision.update(self.q_shown)

    def _redraw(self, gc: GC, circles: bool) -> None:
        """Show ``self.state``: arm, circles (when the target or the GC changed), controls; a
        run being played stops."""
        self._halt.set()
        self._busy = True
        try:
            self.nodes.update(self.state.frames, self.state.q)
            if circles:
                rings = elbow_circles(self.arm, self.pose, self.sets, self.base)
                free = None if self.collision is None else self.collision.masks(rings)
                self.labels = draw_circles(self.host, rings, gc, self.size, self.parent, free)
            self.gc.value = gc_label(gc)
            psi = round(float(np.degrees(self.state.arm_angle)), 2)  # shown with two decimals
            self.arm_angle.value = psi
            self.arm_angle_field.value = psi
            self._show_joints(self.state.q)
            if self.satellite is not None:
                self.satellite.update(np.eye(4))
                self.satellite.clear_trail()
                self.time.value = 0.0
                self.rpy_plot.data = (np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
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

    def step_arm_angle(self, degrees: float) -> ArmPose:
        """Move the arm angle by ``degrees`` (one of the step buttons), within the feasible set."""
        with self.lock:
            return self.select(self.state.arm_angle + np.radians(degrees), self.state.gc)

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
            if self.collision is not None:
                self.collision.solve(target)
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
        """The runs to the current target (:func:`armangle.space.manoeuvre.manoeuvre`), then the
        planned paths (:func:`plan_run`, over the profile's duration), computed on first use
        per target."""
        if self.robot is None:
            raise ArmAngleError("the manoeuvre needs a space robot (e.g. --model zhou2015)")
        with self.lock:
            if self._runs is None:
                runs = manoeuvre(self.robot, self.pose, self.q_start, comparisons=self.setup.comparisons,
                                 ipopt=self.setup.ipopt)
                duration = TrapezoidalProfile().duration
                self._runs = runs + tuple(plan_run(self.robot, plan, label, duration)
                                          for label, plan in self.setup.plans.items())
                lines = [f"{r.label}: psi {np.degrees(r.arm_angle):.2f} deg, GC {gc_label(r.gc)}, "
                         f"|delta_q| = {r.delta_q_norm:.4f}" for r in self._runs]
                self.manoeuvre_text.content = "  \n".join(lines)
            return self._runs

    def show_time(self, t: float) -> ManoeuvreRun | None:
        """Show the selected run at time ``t`` [s] (the sample nearest it): arm, satellite
        attitude, the trail and the roll/pitch/yaw plot up to then, and the header: the time,
        the attitude, and the run's final arm angle and GC. Returns the run, or None when it is
        not available (IPOPT did not succeed)."""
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
            self._show_joints(run.joints[i])
            self.satellite.update(bases[-1])
            tool = (frames[: i + 1, 7] @ self.arm.tool_transform)[:, :3, 3]
            self.satellite.draw_trail(bases, tool)
            rpy = np.degrees(run.rpy[: i + 1])
            self.rpy_plot.data = (run.times[: i + 1], rpy[:, 0], rpy[:, 1], rpy[:, 2])
            end = i == run.times.size - 1
            where = "at the end of" if end else f"t = {run.times[i]:.2f} s of {run.times[-1]:.2f} s,"
            r, p, y = rpy[-1]
            self._status_text(f"{where} **{run.label}**: psi = {np.degrees(run.arm_angle):.2f} deg, GC "
                              f"{gc_label(run.gc)} at its end  \nsatellite roll {r:.2f}, pitch {p:.2f}, "
                              f"yaw {y:.2f} deg")
            return run

    def play(self, speed: float | None = None) -> threading.Thread:
        """Play the selected run from t = 0 to its end in a thread of its own, at ``speed``
        times real time (default the page's speed slider), and return the thread. Moving the
        target, the arm angle or the GC stops it."""
        if self.robot is None:
            raise ArmAngleError("the manoeuvre needs a space robot (e.g. --model zhou2015)")
        rate = float(self.speed.value if speed is None else speed)

        def run() -> None:
            chosen = [r for r in self.runs() if r.label == self.run.value]
            end = float(chosen[0].times[-1]) if chosen else 0.0
            start = time.perf_counter()
            self.play_button.disabled = True
            try:
                while not self._stop.is_set():
                    t = min(end, (time.perf_counter() - start) * rate)
                    with self.lock:  # halted under the lock: no frame is shown after the control moved
                        if self._halt.is_set():
                            break
                        self.time.value = round(t, 2)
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

    def close(self) -> None:
        """Stop playing (the page is gone or the server stops)."""
        self._stop.set()
        if self._player is not None:
            self._player.join(timeout=5.0)
