"""The viewer's page (armangle.viz.viewer.session): GC labels apart, the header following playback,
read-only readouts with fixed decimals, the fine arm-angle control, a planned path played with
its attitude, one state per browser tab; the last three checked in headless Chromium too
(screenshots and the rendered DOM), for the iiwa and for the space robot.

Every viewer is served on 127.0.0.1 at a free port (port 0) and stopped afterwards."""

from __future__ import annotations

import base64
import json
import re
import subprocess
import tempfile
import time
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.arm.configurations import gc_label
from armangle.cli.view import PAPER_COMPARISON
from armangle.paths.tracking import interpolate_poses
from armangle.space.disturbance import attitude_history
from armangle.space.manoeuvre import OPTIMUM, base_poses
from armangle.viz.scene import elbow_circles, frames_in_world
from armangle.viz.viewer import launch
from armangle.viz.viewer.nodes import label_points

from .test_viewer import (
    ARM_PIXELS,
    CHROMIUM,
    POSE_TOL,
    SCENE,
    SCENE_PIXELS,
    arm_pixels,
    green_pixels,
    iiwa_start,
    scene_frames,
    scene_pose,
)

#: Least arm-angle gap between two GC labels [deg]: 45 (iiwa) and 90 (zhou2015) measured;
#: the labels all sat at the first feasible sample before, a gap of 0 for most pairs.
LABEL_GAP = 30.0
PLAN_LABEL = "planned line (disturbance)"
#: The space robot's arm in its tab (see test_space_robot_in_a_browser).
SPACE_ARM_PIXELS = 800


def _gaps(labels):
    ang = list(labels)
    return [abs((a - b + np.pi) % (2 * np.pi) - np.pi) for i, a in enumerate(ang) for b in ang[i + 1:]]


@pytest.fixture(scope="module")
def iiwa():
    arm, pose, psi, gc = iiwa_start()
    viewer = launch(arm, pose, arm_angle=psi, gc=gc, port=0, clients="shared")
    yield viewer
    viewer.stop()


@pytest.fixture(scope="module")
def paper_plan():
    robot, q0 = presets.zhou2015_space(), presets.zhou2015_q_start()
    poses = interpolate_poses(armangle.fk(robot.arm, q0), presets.zhou2015_target(), 12)
    plan = armangle.plan_path(robot, poses, q0, max_step=0.2, cost="disturbance", refine=0)
    assert plan.complete, plan.stop
    return plan


@pytest.fixture(scope="module")
def space(paper_plan):
    robot = presets.zhou2015_space()
    viewer = launch(robot, presets.zhou2015_target(), arm_angle=0.0, gc=(1, 1, 1),
                    q_start=presets.zhou2015_q_start(), comparisons=PAPER_COMPARISON, ipopt=False,
                    plans={PLAN_LABEL: paper_plan}, port=0, clients="shared")
    yield viewer
    viewer.stop()


@pytest.mark.parametrize("case", ["iiwa", "zhou2015", "urdf"])
def test_gc_labels_are_apart(case, iiwa, space):
    if case == "urdf":
        from .test_viewer import IIWA_URDF, _urdf_viewer

        viewer = _urdf_viewer(IIWA_URDF)[0]
    else:
        viewer = iiwa if case == "iiwa" else space
    try:
        circles = elbow_circles(viewer.arm, viewer.pose, viewer.sets, viewer.base)
        at = label_points(circles, viewer.state.gc)
        assert len(at) >= 3
        assert np.degrees(min(_gaps(circles[g].arm_angles[i] for g, i in at.items()))) >= LABEL_GAP
        for gc in at:  # the drawn labels are there, each on its own ring's feasible arc
            assert circles[gc].feasible[at[gc]]
            name = f"{viewer.parent}/circle/gc_{gc_label(gc, compact=True)}/label"
            node = viewer.server.scene.get_handle_by_name(name)
            np.testing.assert_allclose(node.position, viewer.labels[gc], atol=1e-12)
    finally:
        if case == "urdf":
            viewer.stop()


def test_header_and_plot_follow_playback(space):
    v = space
    v.run.value = OPTIMUM
    v.speed.value = 10.0
    v.play().join(timeout=20.0)
    run = v.runs()[0]
    assert v.time.value == pytest.approx(run.times[-1])
    # The header: the run's end (psi 20.61 deg, GC (-,+,-)), not the target's state (0 deg, +++).
    assert f"psi = {np.degrees(run.arm_angle):.2f} deg, GC {gc_label(run.gc)}" in v.status.content
    assert "at the end of" in v.status.content and gc_label(run.gc) != gc_label(v.state.gc)
    data = [np.asarray(d) for d in v.rpy_plot.data]
    np.testing.assert_array_equal(data[0], run.times)
    np.testing.assert_allclose(np.stack(data[1:], axis=1), np.degrees(run.rpy), atol=1e-12)
    v.time.value = float(run.times[run.times.size // 2])
    assert f"t = {run.times[run.times.size // 2]:.2f} s" in v.status.content
    assert len(v.rpy_plot.data[0]) == run.times.size // 2 + 1


def test_readouts_are_text_with_two_decimals(iiwa):
    rows = re.findall(r"\| q(\d) \|\s+(-?\d+\.\d+) \|", iiwa.readouts.content)
    assert [int(j) for j, _ in rows] == list(range(1, 8))
    assert all(len(value.split(".")[1]) == 2 for _, value in rows)
    np.testing.assert_allclose([float(v) for _, v in rows], np.degrees(iiwa.state.q), atol=0.005)
    assert not hasattr(iiwa, "joints")  # no joint sliders (their number boxes took typing)


def test_fine_arm_angle_control(iiwa):
    v = iiwa
    fs = v.sets[v.state.gc]
    lo, hi = max(fs.intervals, key=lambda iv: iv[1] - iv[0])
    middle = 0.5 * (lo + hi)
    v.arm_angle_field.value = round(float(np.degrees(middle)), 2)  # typed
    assert v.state.arm_angle == pytest.approx(np.radians(round(float(np.degrees(middle)), 2)), abs=1e-12)
    for label, step in (("+0.1", 0.1), ("-1", -1.0), ("+1", 1.0), ("-0.1", -0.1)):
        before = v.state.arm_angle
        v.arm_angle_steps.value = label  # a click
        assert v.state.arm_angle - before == pytest.approx(np.radians(step), abs=1e-12)
        assert v.arm_angle_field.value == round(float(np.degrees(v.state.arm_angle)), 2)


def test_planned_path_plays_with_its_attitude(space, paper_plan):
    v = space
    v.run.value = PLAN_LABEL
    run = v.show_time(1e9)  # its end
    path = paper_plan.joint_path
    times = np.linspace(0.0, 20.0, len(path))
    hist = attitude_history(v.robot, path, times)
    np.testing.assert_array_equal(run.joints, path)
    np.testing.assert_array_equal(run.quaternions, hist.quaternions)
    base = base_poses(hist.quaternions[-1])
    assert np.abs(scene_pose(v.satellite.root) - base).max() < POSE_TOL
    assert np.abs(scene_frames(v) - frames_in_world(v.arm, path[-1], base @ v.robot.mount)).max() < POSE_TOL
    # The plan ends on T_d, which turns with the satellite.
    end = frames_in_world(v.arm, path[-1], base @ v.robot.mount)[7] @ v.arm.tool_transform
    assert np.abs(end - base @ v.robot.mount @ presets.zhou2015_target()).max() < 1e-9
    assert PLAN_LABEL in v.status.content and f"{hist.delta_q_norm:.4f}" in v.manoeuvre_text.content


# -- in a real browser ----------------------------------------------------------------------

needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install "
                                    "chromium); .ci/run installs it")


def dump_dom(url: str, budget_ms: int = 10000) -> str:
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        flags = ["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-gpu-sandbox", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
                 "--window-size=1280,900", f"--virtual-time-budget={budget_ms}", "--dump-dom", url]
        done = subprocess.run([CHROMIUM, *flags], check=True, capture_output=True, text=True, timeout=300)
    return done.stdout


class LivePage:
    """A page open in headless Chromium (its own profile) that takes screenshots through the
    DevTools protocol whenever asked; stopped on exit."""

    def __init__(self, url: str, out: Path) -> None:
        self.url, self.out = url, out

    def __enter__(self) -> LivePage:
        from websockets.sync.client import connect

        self._profile = tempfile.TemporaryDirectory(ignore_cleanup_errors=True)
        flags = ["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-gpu-sandbox", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", f"--user-data-dir={self._profile.name}",
                 "--window-size=1024,768", "--remote-debugging-port=0", self.url]
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        self._proc = subprocess.Popen([CHROMIUM, *flags], **quiet)
        port_file = Path(self._profile.name) / "DevToolsActivePort"
        start = time.monotonic()
        while not (port_file.exists() and port_file.read_text().strip()):
            assert time.monotonic() - start < 60.0, "chromium did not start within 60 s"
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        address = None
        while address is None:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json") as answer:
                pages = [p for p in json.loads(answer.read()) if p.get("type") == "page"]
            address = pages[0]["webSocketDebuggerUrl"] if pages else None
            time.sleep(0.1)
        self._sock = connect(address, max_size=None)
        self._id = 0
        return self

    def shot(self) -> np.ndarray:
        from PIL import Image

        self._id += 1
        self._sock.send(json.dumps({"id": self._id, "method": "Page.captureScreenshot",
                                    "params": {"format": "png"}}))
        reply = json.loads(self._sock.recv(timeout=60))
        while reply.get("id") != self._id:
            reply = json.loads(self._sock.recv(timeout=60))
        self.out.write_bytes(base64.b64decode(reply["result"]["data"]))
        return np.asarray(Image.open(self.out).convert("RGB")).astype(int)

    def ready(self, give_up_s: float = 90.0) -> np.ndarray:
        """A screenshot once the scene has arrived (the green of the elbow circle and the
        gizmo, there whether the arm is shown or not), polled every 2 s, or after ``give_up_s``."""
        start = time.monotonic()
        image = self.shot()
        while green_pixels(image) <= SCENE_PIXELS and time.monotonic() - start < give_up_s:
            time.sleep(2.0)
            image = self.shot()
        return image

    def __exit__(self, *exc: object) -> None:
        self._sock.close()
        self._proc.terminate()
        self._proc.wait(timeout=30)
        self._profile.cleanup()


def number_inputs(dom: str) -> list[str]:
    """The values of the page's number boxes (viser's NumberInput)."""
    return re.findall(r'<input[^>]*mantine-NumberInput-input[^>]*value="([^"]*)"', dom)


def page_text(dom: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", dom))


@needs_chromium
def test_pages_in_a_browser(iiwa, space):
    """The rendered pages: readouts as text with two decimals and no joint number boxes; every
    number box with at most two decimals (20.6079 and 121.295 before); the space robot after
    playing: the run's end in the header and the attitude plot."""
    space.run.value = OPTIMUM
    run = space.show_time(1e9)
    def settled(url: str) -> str:
        # the GUI arrives over the page's websocket after load; on a loaded machine it may miss
        # the virtual-time budget, so the page is dumped again with a longer one (3 tries)
        for budget in (10000, 30000, 60000):
            dom = dump_dom(url, budget)
            if number_inputs(dom):
                break
        return dom

    with ThreadPoolExecutor(2) as pool:
        dom_iiwa, dom_space = pool.map(settled, (iiwa.url, space.url))
    for dom, viewer, boxes in ((dom_iiwa, iiwa, 2), (dom_space, space, 4)):
        text = page_text(dom)
        values = number_inputs(dom)
        assert len(values) == boxes, values  # arm angle (slider, typed), and time and speed; no joints
        assert all(re.fullmatch(r"-?\d+(\.\d{1,2})?", v) for v in values), values
        for q in np.degrees(viewer.q_shown):
            assert f"{q:.2f}" in text
        for label in ("+0.1", "-0.1", "+1", "-1"):
            assert f">{label}<" in dom.replace(" ", "")
    text = page_text(dom_space)
    assert "at the end of" in text and f"psi = {np.degrees(run.arm_angle):.2f} deg" in text
    assert "satellite attitude while playing" in text and "<canvas" in dom


@needs_chromium
def test_each_tab_has_its_own_state(tmp_path):
    """Two tabs at once: hiding the arm in the second one's session leaves the first one's arm
    shown (with one state for every tab, both lost it)."""
    arm, pose, psi, gc = iiwa_start()
    viewer = launch(arm, pose, arm_angle=psi, gc=gc, port=0)  # clients="each", as armangle view
    seen = []

    def second_hides(session):  # a tab's session is built when it connects, after the page loaded,
        seen.append(session)     # which a screenshot on the page's virtual clock does not wait for
        if len(seen) == 2:
            session.show_arm.value = False

    viewer.on_session = second_hides
    try:  # the second tab opens once the first one shows its scene, and both stay open
        with LivePage(viewer.url, tmp_path / "a.png") as first:
            first.ready()
            with LivePage(viewer.url, tmp_path / "b.png") as second:
                shots = [second.ready(), first.shot()]
        deadline = time.monotonic() + 10.0
        while viewer.sessions and time.monotonic() < deadline:  # closed when the tabs went
            time.sleep(0.1)
        assert not viewer.sessions
    finally:
        viewer.stop()
    assert len(seen) == 2 and seen[0] is not seen[1]
    assert seen[0].show_arm.value and not seen[1].show_arm.value
    hidden, shown = (arm_pixels(s) for s in shots)
    assert shown > ARM_PIXELS and hidden < 0.05 * shown, (shown, hidden)


@needs_chromium
def test_space_robot_in_a_browser(tmp_path):
    """The space robot's scene renders in a tab of its own: the arm's orange (against the same
    tab with the arm hidden) and the satellite's grey box, at the optimum's arm angle."""
    robot = presets.zhou2015_space()
    best = armangle.solve(robot, presets.zhou2015_target(), presets.zhou2015_q_start())
    viewer = launch(robot, presets.zhou2015_target(), arm_angle=best.arm_angle, gc=best.gc,
                    q_start=presets.zhou2015_q_start(), ipopt=False, port=0)
    try:
        with LivePage(viewer.url, tmp_path / "space.png") as page:
            # ready() waits for the scene's grid; the arm's meshes may follow a little later on a
            # loaded machine, so the shot is retaken until they show (or 60 s pass: then the
            # assertion below fails), and the hidden arm's shot until it is gone (or 30 s)
            shot = page.ready()
            deadline = time.monotonic() + 60.0
            while arm_pixels(shot) <= SPACE_ARM_PIXELS and time.monotonic() < deadline:
                time.sleep(1.0)
                shot = page.shot()
            (session,) = viewer.sessions.values()
            session.show_arm.value = False
            time.sleep(3.0)
            without = page.shot()
            deadline = time.monotonic() + 30.0
            while arm_pixels(without) >= 0.05 * arm_pixels(shot) and time.monotonic() < deadline:
                time.sleep(1.0)
                without = page.shot()
    finally:
        viewer.stop()
    grey = ((np.abs(shot[..., 0] - shot[..., 2]) < 12) & (shot[..., 0] > 150) & (shot[..., 0] < 215)).sum()
    # Measured: the arm 1,546 pixels of the 1024 x 625 viewport (it is drawn smaller than the
    # iiwa's, the satellite in view), 6 with it hidden; the box 12,000.
    assert arm_pixels(shot) > SPACE_ARM_PIXELS and arm_pixels(without) < 0.05 * arm_pixels(shot)
    assert grey > 5000, grey


def _view(image: np.ndarray) -> np.ndarray:
    """The scene's part of a page without viser's axes widget (bottom left, its x axis red)."""
    view = image[SCENE].copy()
    view[-90:, :90] = 255
    return view


def _arc_red(image: np.ndarray) -> int:
    """Pixels of the colliding arcs' flat red (lines are drawn unlit), within 30 per channel:
    the gizmo's red (255, 32, 96) and the DH frames' x axes (255, 0, 0) are farther."""
    from armangle.viz.viewer.nodes import COLLIDING_COLOR

    return int((np.abs(_view(image) - np.array(COLLIDING_COLOR)).max(axis=-1) <= 30).sum())


def _tinted(image: np.ndarray) -> int:
    """Pixels of a body tinted red (translucent, lit): red well above green and blue, which are
    close to each other (the arm, whose orange seen through the blue bodies would count, is
    hidden in these views)."""
    r, g, b = (_view(image)[..., k] for k in range(3))
    return int(((r > 170) & (r - g > 50) & (np.abs(g - b) < 30) & (g > 60)).sum())


def _geometry_blue(image: np.ndarray) -> int:
    """Pixels of the untinted collision geometry's translucent blue."""
    r, g, b = (_view(image)[..., k] for k in range(3))
    return int(((b - r > 40) & (b - g > 20)).sum())


@needs_chromium
def test_collision_arcs_and_geometry_in_a_browser(tmp_path):
    """The iiwa14 with a post in its elbow's way (armangle view --collision's drawing): the
    red arc shows on the circle (none in the same view without the post), the bodies in
    collision are tinted red at an arm angle in the red arc and not at a free one, and the
    checkbox hides the geometry. The arm's own links are hidden (their orange through the
    translucent bodies would look tinted); its collision bodies show where it is."""
    from armangle.collision import scene_for

    from .test_viewer import POST_COLLIDING_DEG, POST_FREE_DEG, WALL_GC, post_scene

    arm, pose, scene = post_scene()
    viewer = launch(arm, pose, arm_angle=np.radians(POST_COLLIDING_DEG), gc=WALL_GC, port=0,
                    clients="shared", collision=scene)
    control = launch(arm, pose, arm_angle=np.radians(POST_COLLIDING_DEG), gc=WALL_GC, port=0,
                     clients="shared", collision=scene_for(arm))
    assert viewer.collision.hits and not control.collision.hits
    for link in (*viewer.nodes.links, *control.nodes.links):
        link.visible = False

    def retake(page, image, wanted, give_up_s=60.0):
        # the scene's updates may arrive late on a loaded machine: retaken until they show
        deadline = time.monotonic() + give_up_s
        while not wanted(image) and time.monotonic() < deadline:
            time.sleep(1.0)
            image = page.shot()
        return image

    try:
        with LivePage(viewer.url, tmp_path / "collision.png") as page:
            hit = retake(page, page.ready(), lambda im: _tinted(im) > 2 * TINTED_PIXELS)
            viewer.select(np.radians(POST_FREE_DEG), WALL_GC)
            free = retake(page, page.shot(), lambda im: _tinted(im) < _tinted(hit) - TINTED_PIXELS)
            viewer.show_geometry.value = False
            hidden = retake(page, page.shot(),
                            lambda im: _geometry_blue(im) < _geometry_blue(free) - GEOMETRY_PIXELS)
        with LivePage(control.url, tmp_path / "control.png") as page:
            plain = retake(page, page.ready(), lambda im: _geometry_blue(im) > GEOMETRY_PIXELS)
    finally:
        viewer.stop()
        control.stop()
    measured = {name: (_arc_red(im), _tinted(im), _geometry_blue(im))
                for name, im in (("hit", hit), ("free", free), ("hidden", hidden), ("plain", plain))}
    # (the red arc's antialiased edges count as tinted, the gizmo's blue handles as blue: the
    # tint and the geometry are measured as differences between the views)
    assert _arc_red(hidden) > ARC_PIXELS and _arc_red(plain) < 0.1 * _arc_red(hidden), measured
    assert _tinted(hit) - _tinted(free) > TINTED_PIXELS, measured
    assert _tinted(hit) - _tinted(plain) > TINTED_PIXELS, measured
    assert _geometry_blue(free) - _geometry_blue(hidden) > GEOMETRY_PIXELS, measured
    assert _geometry_blue(plain) - _geometry_blue(hidden) > GEOMETRY_PIXELS, measured


#: The views of test_collision_arcs_and_geometry_in_a_browser (1024 x 625 page, measured):
#: the red arc 390-410 pixels with the post, 0-8 without it; the tinted post and bodies
#: 4,000-4,400 more at an arm angle in the red arc than at a free one; the blue bodies
#: 8,500-9,900 more than with the geometry hidden. The bounds are about a third of those.
ARC_PIXELS, TINTED_PIXELS, GEOMETRY_PIXELS = 120, 1300, 3000
