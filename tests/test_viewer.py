"""The viewer (armangle.viz.viewer): the page's controls, driven through viser's own server-side
API (slider, GC dropdown, target gizmo, time slider, play button), move the scene's DH
frames exactly as armangle.ik says; a real browser (headless Chromium) renders the arm;
a taken port, a non-SRS URDF and a target without feasible arm angles are handled.

Each viewer is served on 127.0.0.1 at a free port (port 0) and stopped afterwards.
"""

from __future__ import annotations

import re
import shutil
import socket
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

import armangle
from armangle import presets
from armangle.arm.configurations import GCS, gc_label
from armangle.cli.commands import main
from armangle.cli.view import PAPER_COMPARISON, home_joints
from armangle.exceptions import MissingDependencyError, PortInUseError
from armangle.space.manoeuvre import IPOPT, OPTIMUM, base_poses
from armangle.space.motion import matrix_from_quaternion
from armangle.viz.scene import frames_in_world
from armangle.viz.viewer import launch
from armangle.viz.viewer.nodes import ARM_COLOR
from armangle.viz.viewer.session import readout_table

IIWA_URDF = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
#: Scene poses against FK of the IK joints. The scene holds float64 positions and unit
#: quaternions (viser's ``SO3.from_matrix``); converting a rotation to a quaternion and back
#: costs a few 1e-16, so 1e-9 leaves room for round-off and nothing else. (viser skips a
#: pose update np.allclose to the pose held, rtol 1e-5: the moves below shift every frame
#: that moves at all by millimetres, far above that.)
POSE_TOL = 1e-9
#: Joint readouts [deg]: float64 degrees of the IK joints.
READOUT_TOL = 1e-9


def scene_pose(node) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = matrix_from_quaternion(np.asarray(node.wxyz))
    out[:3, 3] = node.position
    return out


def scene_frames(viewer) -> np.ndarray:
    return np.stack([scene_pose(node) for node in viewer.nodes.frames])


def assert_scene_is_ik(viewer, arm, pose, arm_angle, gc, base=None) -> None:
    """The scene's DH frames, link cylinders and readouts are those of ik at (arm_angle, gc)."""
    q = armangle.ik(arm, pose, arm_angle, gc).q
    expected = frames_in_world(arm, q, base)
    assert np.abs(scene_frames(viewer) - expected).max() < POSE_TOL
    lead = np.eye(4) if base is None else base
    assert np.abs(expected[7] @ arm.tool_transform - lead @ pose).max() < 1e-9  # the tool is on the target
    for link in viewer.nodes.links[:4]:  # the cylinders: from frame i-1's origin to frame i's
        parent = int(link.name.split("/")[2].split("_")[1])
        end = scene_pose(viewer.nodes.frames[parent]) @ np.array([0.0, 0.0, 2 * link.position[2], 1.0])
        assert np.abs(end[:3] - expected[parent + 1, :3, 3]).max() < POSE_TOL
    assert np.abs(np.degrees(viewer.q_shown) - np.degrees(q)).max() < READOUT_TOL
    assert viewer.readouts.content == readout_table(arm, q)  # what the page shows: two decimals


def iiwa_start():
    arm = presets.iiwa14()
    q = home_joints(arm)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    return arm, armangle.fk(arm, q), float(psi), tuple(int(g) for g in gc)


@pytest.fixture(scope="module")
def iiwa_viewer():
    arm, pose, psi, gc = iiwa_start()
    viewer = launch(arm, pose, arm_angle=psi, gc=gc, port=0, clients="shared")
    yield viewer
    viewer.stop()


def space_launch(ipopt: bool, plans=None):
    robot = presets.zhou2015_space()
    return launch(robot, presets.zhou2015_target(), arm_angle=0.0, gc=(1, 1, 1),
                  q_start=presets.zhou2015_q_start(), comparisons=PAPER_COMPARISON, ipopt=ipopt, port=0,
                  clients="shared", plans=plans)


@pytest.fixture(scope="module")
def space_viewer():
    viewer = space_launch(ipopt=False)
    yield viewer
    viewer.stop()


def test_server_listens_on_localhost_only(iiwa_viewer) -> None:
    assert iiwa_viewer.url.startswith("http://127.0.0.1:")
    assert iiwa_viewer.server.get_host() == "127.0.0.1"


def test_arm_angle_slider_moves_the_arm_as_ik_says(iiwa_viewer) -> None:
    v = iiwa_viewer
    gc = v.state.gc
    grid = v.sets[gc].grid(np.radians(7.0))
    assert grid.size > 10
    for psi in grid[:: max(1, grid.size // 6)]:
        v.arm_angle.value = float(np.degrees(psi))
        assert v.state.arm_angle == pytest.approx(psi, abs=1e-12)
        assert_scene_is_ik(v, v.arm, v.pose, v.state.arm_angle, gc)
        assert v.arm_angle.value == round(np.degrees(psi), 2) == v.arm_angle_field.value  # two decimals


def test_arm_angle_slider_stays_in_the_feasible_set(iiwa_viewer) -> None:
    v = iiwa_viewer
    fs = v.sets[v.state.gc]
    gaps = fs.complement().grid(np.radians(1.0))
    assert gaps.size, "the test needs a GC whose set is not the full circle"
    v.arm_angle.value = float(np.degrees(gaps[gaps.size // 2]))
    assert v.state.arm_angle in fs
    assert v.state.arm_angle == pytest.approx(fs.nearest(gaps[gaps.size // 2]), abs=1e-12)
    assert v.arm_angle.value == round(np.degrees(v.state.arm_angle), 2)
    assert_scene_is_ik(v, v.arm, v.pose, v.state.arm_angle, v.state.gc)


def test_gc_dropdown_switches_configuration(iiwa_viewer) -> None:
    v = iiwa_viewer
    seen = 0
    for gc in GCS:
        before = v.state.arm_angle
        v.gc.value = gc_label(gc)
        if v.sets[gc].is_empty:
            assert v.state.gc != gc and "no feasible arm angle" in v.status.content
            continue
        seen += 1
        assert v.state.gc == gc
        assert v.state.arm_angle == pytest.approx(v.sets[gc].nearest(before), abs=1e-12)
        assert_scene_is_ik(v, v.arm, v.pose, v.state.arm_angle, gc)
    assert seen >= 2


def test_dragged_target_is_solved(iiwa_viewer) -> None:
    v = iiwa_viewer
    rng = np.random.default_rng(7)
    moved = 0
    for _ in range(20):
        q = home_joints(v.arm) + rng.uniform(-0.25, 0.25, 7)
        pose = armangle.fk(v.arm, q)
        # What a drag does: the client sets the gizmo's pose, the viewer solves it.
        v.target.position = pose[:3, 3]
        v.target.wxyz = armangle.viz.viewer.nodes.wxyz_from_matrix(pose[:3, :3])
        if v.move_target():
            moved += 1
            assert np.abs(v.pose - pose).max() < 1e-12
            assert_scene_is_ik(v, v.arm, pose, v.state.arm_angle, v.state.gc)
    assert moved >= 10


def test_target_without_feasible_arm_angle_keeps_the_last_arm(iiwa_viewer) -> None:
    v = iiwa_viewer
    rng = np.random.default_rng(3)
    for _ in range(200):  # about half of the uniformly random joints give such a pose (iiwa14)
        pose = armangle.fk(v.arm, rng.uniform(-np.pi, np.pi, 7))
        sets = armangle.feasible_arm_angles_all(v.arm, pose)
        if all(fs.is_empty for fs in sets.values()):
            break
    else:
        pytest.fail("no pose without feasible arm angles among 200 random joints")
    frames, state = scene_frames(v), v.state
    assert not v.move_target(pose)
    assert "No feasible arm angle at this target" in v.status.content
    assert np.array_equal(scene_frames(v), frames) and v.state is state
    far = np.eye(4)
    far[:3, 3] = (3.0, 0.0, 0.5)  # beyond reach
    assert not v.move_target(far)
    assert "No solution at this target" in v.status.content
    assert np.array_equal(scene_frames(v), frames)
    assert v.move_target(armangle.fk(v.arm, home_joints(v.arm)))  # and it recovers
    assert "No" not in v.status.content


def test_show_arm_checkbox_hides_the_arm(iiwa_viewer) -> None:
    v = iiwa_viewer
    v.show_arm.value = False
    assert not v.nodes.root.visible
    v.show_arm.value = True
    assert v.nodes.root.visible


@pytest.fixture
def space_viewer_ipopt():
    viewer = space_launch(ipopt=True)
    yield viewer
    viewer.stop()


@pytest.mark.slow
def test_time_slider_turns_the_satellite_and_moves_the_arm(space_viewer_ipopt) -> None:
    v = space_viewer_ipopt
    runs = v.runs()
    assert [r.label for r in runs] == [OPTIMUM, *PAPER_COMPARISON, IPOPT]
    best = armangle.solve(v.robot, v.pose, v.q_start)
    assert np.abs(runs[0].q_end - best.q).max() < 1e-12
    for run in runs:
        v.run.value = run.label
        for k in (run.times.size // 2, run.times.size - 1, 0):  # a slider set to its value does nothing
            v.time.value = float(run.times[k])
            base = base_poses(run.quaternions[k])
            assert np.abs(scene_pose(v.satellite.root) - base).max() < POSE_TOL
            expected = frames_in_world(v.arm, run.joints[k], base @ v.robot.mount)
            assert np.abs(scene_frames(v) - expected).max() < POSE_TOL
            trail = v.server.scene.get_handle_by_name("/trail/axis_x")  # one segment per step so far
            assert (trail is None) if k == 0 else (np.asarray(trail.points).shape[0] == k)
        # The run ends at its final joints, on the target in the turned satellite.
        assert np.abs(run.joints[-1] - run.q_end).max() < 1e-12
        final = base_poses(run.quaternions[-1]) @ v.robot.mount
        end = frames_in_world(v.arm, run.joints[-1], final)[7] @ v.arm.tool_transform
        assert np.abs(end - final @ v.pose).max() < 1e-6  # IPOPT's pose constraint holds to 1e-8


def test_play_button_runs_the_manoeuvre(space_viewer) -> None:
    v = space_viewer
    v.arm_angle.value = float(np.degrees(v.state.arm_angle) + 1.0)  # back to the target, time 0
    assert v.time.value == 0.0
    v.run.value = OPTIMUM
    v.speed.value = 10.0
    v.play_button.value = True  # a click
    v.player.join(timeout=10.0)
    run = v.runs()[0]
    assert v.time.value == pytest.approx(run.times[-1])
    assert np.abs(scene_pose(v.satellite.root) - base_poses(run.quaternions[-1])).max() < POSE_TOL


def test_moving_the_arm_angle_stops_playing(space_viewer) -> None:
    v = space_viewer
    v.run.value = OPTIMUM
    thread = v.play(speed=0.5)  # 40 s to the end
    while v.time.value == 0.0 and thread.is_alive():
        time.sleep(0.01)
    v.arm_angle.value = float(np.degrees(v.state.arm_angle) + 1.0)
    thread.join(timeout=2.0)
    assert not thread.is_alive()
    assert v.time.value == 0.0  # the arm-angle change reset the time, and playing did not go on
    assert_scene_is_ik(v, v.arm, v.pose, v.state.arm_angle, v.state.gc, base=v.robot.mount)


def _urdf_viewer(path):
    """The viewer of a URDF arm at its home joints, with those joints, their arm angle and GC."""
    arm = armangle.arm_from_urdf(path)
    q = home_joints(arm)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    psi, gc = float(psi), tuple(int(g) for g in gc)
    viewer = launch(arm, armangle.fk(arm, q), arm_angle=psi, gc=gc, port=0, urdf=path, clients="shared")
    return viewer, arm, q, psi, gc


def test_urdf_meshes_are_drawn_and_posed() -> None:
    viewer, arm, q, psi, gc = _urdf_viewer(IIWA_URDF)
    try:
        assert viewer.nodes.urdf is not None and not any(link.visible for link in viewer.nodes.links)
        assert_scene_is_ik(viewer, arm, viewer.pose, psi, gc)
        assert np.abs(viewer.state.q - q).max() < 1e-9
    finally:
        viewer.stop()


def test_urdf_without_meshes_gets_the_simple_links(tmp_path) -> None:
    bare = tmp_path / "bare.urdf"
    bare.write_text(re.sub(r"<visual>.*?</visual>", "", IIWA_URDF.read_text(), flags=re.S))
    viewer = _urdf_viewer(bare)[0]
    try:
        assert viewer.nodes.urdf is None and all(link.visible for link in viewer.nodes.links)
    finally:
        viewer.stop()


# -- errors --------------------------------------------------------------------------------


def test_taken_port_is_a_clear_error(capsys) -> None:
    arm, pose, psi, gc = iiwa_start()
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(PortInUseError, match=f"port {port} is already in use") as info:
            launch(arm, pose, arm_angle=psi, gc=gc, port=port)
        assert info.value.port == port and isinstance(info.value, OSError)
        assert main(["view", "--model", "iiwa14", "--port", str(port), "--no-browser"]) == 2
    assert f"port {port} is already in use" in capsys.readouterr().err


def test_non_srs_urdf_is_refused(tmp_path, capsys) -> None:
    text = IIWA_URDF.read_text()
    start = text.index('<joint name="lbr_iiwa_joint_2"')
    block = text[start:text.index("</joint>", start)]
    bad = tmp_path / "offset.urdf"
    bad.write_text(text.replace(block, block.replace('xyz="0 0 0.2025"', 'xyz="0.05 0 0.2025"')))
    assert main(["view", "--urdf", str(bad), "--port", "0", "--no-browser"]) == 2
    assert "not an SRS arm" in capsys.readouterr().err


def test_missing_viser_names_the_extra(monkeypatch) -> None:
    monkeypatch.setitem(__import__("sys").modules, "viser", None)
    arm, pose, psi, gc = iiwa_start()
    with pytest.raises(MissingDependencyError, match=r"pip install 'armangle\[viewer\]'"):
        launch(arm, pose, arm_angle=psi, gc=gc, port=0)


# -- a real browser -------------------------------------------------------------------------

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
#: The part of a 1024 x 768 page where the scene shows: right of viser's software-rendering
#: notice (top left) and left of the control panel (right).
SCENE = (slice(160, 768), slice(0, 680))
#: The arm's orange covers 6,000-8,600 pixels of the 1024 x 768 page at the start view
#: (measured; its shading varies from run to run); 2,000 is far above anything else orange in
#: the scene (6 pixels with the arm hidden).
ARM_PIXELS = 2000
#: The circle's green arcs and the gizmo's green handles cover about 1,500 pixels (measured),
#: none before the page has the scene.
SCENE_PIXELS = 300


#: Attempts of one screenshot: a headless Chromium started while the machine is saturated (a CI
#: run installing another venv beside it) once hung past its 120 s; a fresh browser is started.
SCREENSHOT_ATTEMPTS = 3


def screenshot(url: str, out: Path, budget_ms: int = 8000) -> np.ndarray:
    from PIL import Image

    for attempt in range(SCREENSHOT_ATTEMPTS):
        with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
            try:
                subprocess.run([CHROMIUM, "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                                "--enable-unsafe-swiftshader", "--disable-gpu-sandbox", "--no-first-run",
                                "--disable-background-networking", "--disable-component-update",
                                "--disable-sync", f"--user-data-dir={profile}", "--window-size=1024,768",
                                f"--virtual-time-budget={budget_ms}", f"--screenshot={out}", url],
                               check=True, capture_output=True, timeout=120)
                break
            except subprocess.TimeoutExpired:
                if attempt == SCREENSHOT_ATTEMPTS - 1:
                    raise
                print(f"chromium timed out on {url} (attempt {attempt + 1}); starting a fresh one")
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


def arm_pixels(image: np.ndarray) -> int:
    """Pixels of the arm's orange, lit or shaded: red well above green, green well above blue."""
    r, g, b = (image[SCENE][..., k] for k in range(3))
    red, green, blue = ARM_COLOR
    return int(((r - g > 0.5 * (red - green)) & (g - b > 0.4 * (green - blue)) & (r > 120)).sum())


def green_pixels(image: np.ndarray) -> int:
    """Pixels of the elbow circle's feasible arcs and the gizmo's green handles."""
    r, g, b = (image[SCENE][..., k] for k in range(3))
    return int(((g - r > 60) & (g - b > 40)).sum())


def test_browser_shows_the_arm(tmp_path) -> None:
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (apt-get install chromium); .ci/run installs it")
    arm, pose, psi, gc = iiwa_start()
    shown = launch(arm, pose, arm_angle=psi, gc=gc, port=0, clients="shared")
    hidden = launch(arm, pose, arm_angle=psi, gc=gc, port=0, clients="shared")
    try:
        hidden.show_arm.value = False
        with ThreadPoolExecutor(2) as pool:  # two browsers at once
            shots = pool.map(screenshot, (shown.url, hidden.url),
                             (tmp_path / "arm.png", tmp_path / "no_arm.png"))
            with_arm, without = list(shots)
        if arm_pixels(with_arm) < ARM_PIXELS or green_pixels(without) < SCENE_PIXELS:
            # a loaded machine: give the pages longer to receive the scene
            with_arm = screenshot(shown.url, tmp_path / "arm.png", 30000)
            without = screenshot(hidden.url, tmp_path / "no_arm.png", 30000)
    finally:
        shown.stop()
        hidden.stop()
    n_with, n_without = arm_pixels(with_arm), arm_pixels(without)
    assert green_pixels(without) > SCENE_PIXELS  # the page without the arm did get the scene
    assert n_with > ARM_PIXELS, n_with
    assert n_without < 0.05 * n_with, (n_with, n_without)


# -- collisions (armangle view --collision) --------------------------------------------------

#: The collision page's pose: the iiwa14 at these joints [deg] with a wall 0.25 m beside
#: its elbow (the collision docs' example); in GC (+,-,+) its arm angles 24-136 deg are in
#: the limits but put the upper arm, elbow and forearm through the wall (measured).
WALL_Q_DEG = (10, 50, 0, -80, 0, 40, 0)
WALL_GC = (1, -1, 1)
COLLIDING_DEG, FREE_DEG = 80.0, -60.0
#: Drawn line points and mesh vertices are float32: 1e-6 m is a few float32 steps of a metre.
F32_TOL = 1e-6


def wall_scene(arm=None):
    """An iiwa14, the wall pose and the scene of its capsules and the wall."""
    from armangle.arm.kinematics import dh_frames
    from armangle.collision import obstacle_box, scene_for

    arm = presets.iiwa14() if arm is None else arm
    q = np.radians(WALL_Q_DEG)
    wall = np.eye(4)
    wall[:3, 3] = dh_frames(arm, q)[3][:3, 3] + [0.0, 0.25, 0.0]
    return arm, armangle.fk(arm, q), scene_for(arm).add(obstacle_box("wall", [0.6, 0.02, 0.6], wall))


#: The browser's and the figure's scene: a post (a box 0.1 x 0.1 x 0.5 m) where the elbow of
#: the wall pose's GC (+,-,+) is at POST_DEG, its point nearest the start camera: the arm
#: angles -110 to -21 deg put the elbow (and the arm) through it (measured).
POST_DEG, POST_COLLIDING_DEG, POST_FREE_DEG = -67.0, -32.0, 60.0


def post_scene():
    """An iiwa14, the wall pose and the scene of its capsules and the post."""
    from armangle.collision import obstacle_box, scene_for
    from armangle.viz.scene import arm_pose_at

    arm = presets.iiwa14()
    pose = armangle.fk(arm, np.radians(WALL_Q_DEG))
    at = np.eye(4)
    at[:3, 3] = arm_pose_at(arm, pose, np.radians(POST_DEG), WALL_GC, np.eye(4)).frames[3, :3, 3]
    return arm, pose, scene_for(arm).add(obstacle_box("post", [0.05, 0.05, 0.25], at))


@pytest.fixture(scope="module")
def wall_viewer():
    arm, pose, scene = wall_scene()
    viewer = launch(arm, pose, arm_angle=np.radians(COLLIDING_DEG), gc=WALL_GC, port=0, clients="shared",
                    collision=scene)
    yield viewer
    viewer.stop()


def _coal_shape(shape):
    """coal's geometry of a Capsule, Sphere or Box and its pose in the body's frame (made here,
    apart from armangle.collision's own distances)."""
    import coal

    from armangle.collision import Box

    pose = np.eye(4)
    if isinstance(shape, Box):
        return coal.Box(*(2.0 * shape.half)), shape.pose
    axis = shape.b - shape.a
    length = float(np.linalg.norm(axis))
    pose[:3, 3] = 0.5 * (shape.a + shape.b)
    if length == 0.0:
        return coal.Sphere(shape.radius), pose
    z = axis / length
    x = np.cross(z, [0.0, 0.0, 1.0] if abs(z[2]) < 0.9 else [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    return coal.Capsule(shape.radius, length), pose


def coal_hits(scene, q, clearance=0.0) -> set:
    """The scene's checked pairs (by name) that coal finds at most ``clearance`` apart at q."""
    import coal

    from armangle.arm.kinematics import dh_frames

    frames = scene.arm.dh0_transform @ dh_frames(scene.arm, q)
    hits = set()
    for i, j in scene.pairs:
        placed = []
        for body in (scene.bodies[i], scene.bodies[j]):
            geometry, pose = _coal_shape(body.shape)
            m = (np.eye(4) if body.frame == -1 else frames[body.frame]) @ pose
            placed += [geometry, coal.Transform3s(m[:3, :3], m[:3, 3])]
        d = coal.distance(*placed, coal.DistanceRequest(), coal.DistanceResult())
        if d <= clearance:
            hits.add((scene.bodies[i].name, scene.bodies[j].name))
    return hits


def drawn(viewer, name):
    """The line segments (k, 2, 3) and colour of a circle node, or none when it is not drawn."""
    try:
        node = viewer.server.scene.get_handle_by_name(f"{viewer.parent}/circle/{name}")
    except (KeyError, AttributeError):
        node = None
    if node is None:
        return np.zeros((0, 2, 3)), None
    colour = np.asarray(node.colors).reshape(-1, 3)[0]
    return np.asarray(node.points, dtype=float), tuple(int(c) for c in colour)


def test_colliding_arcs_are_the_feasible_sets_less_the_free_sets(wall_viewer) -> None:
    """For every GC with arm angles: the red arcs drawn are the samples of the feasible set
    outside collision_free_arm_angles_all's set (computed here again), the green ones those in
    it, the grey ones those outside the limits; coal finds a collision at every red sample
    farther than the tolerance and the sample step from a free one, and none at a green one."""
    from armangle.collision import collision_free_arm_angles_all
    from armangle.viz.scene import elbow_circles
    from armangle.viz.viewer.collision import arc_sets
    from armangle.viz.viewer.nodes import COLLIDING_COLOR, FEASIBLE_COLOR, LIMIT_COLOR, _segments

    v = wall_viewer
    free = collision_free_arm_angles_all(v.arm, v.pose, v.collision.scene)
    red_samples = 0
    for gc in GCS:
        if v.sets[gc].is_empty:
            continue
        v.select(free[gc].feasible.nearest(0.0), gc)
        circle = elbow_circles(v.arm, v.pose, v.sets)[gc]
        psi = circle.arm_angles
        in_free = free[gc].contains(psi)
        ok_set, red_set = arc_sets(v.sets[gc], free[gc])
        colliding = circle.feasible & ~in_free
        np.testing.assert_array_equal(red_set.contains(psi) & circle.feasible, colliding)
        np.testing.assert_array_equal(ok_set.contains(psi), in_free)
        for name, mask, colour in (("colliding", colliding, COLLIDING_COLOR),
                                   ("feasible", circle.feasible & in_free, FEASIBLE_COLOR),
                                   ("infeasible", ~circle.feasible, LIMIT_COLOR)):
            segments, seen = drawn(v, name)
            expected = _segments(circle.points, mask)
            assert segments.shape == expected.shape, (gc, name)
            assert np.abs(segments - expected).max(initial=0.0) < F32_TOL
            assert seen in (None, colour) and (seen is None) == (len(expected) == 0)
        step = psi[1] - psi[0]
        edges = np.concatenate([free[gc].intervals.ravel(), v.sets[gc].intervals.ravel()])
        far = np.abs(psi[:, None] - edges[None, :]).min(axis=1) > step + free[gc].tol
        q = armangle.ik(v.arm, v.pose, psi, gc).q
        for k in np.flatnonzero(far & (colliding | in_free)):
            assert bool(coal_hits(v.collision.scene, q[k])) == bool(colliding[k]), (gc, np.degrees(psi[k]))
        red_samples += int((far & colliding).sum())
    assert red_samples > 50  # the wall puts 112 deg of GC (+,-,+) alone in collision


def _world_vertices(viewer, node):
    """A body's mesh vertices in the scene's world frame (its parent frame's pose, or the world)."""
    parent = node.name.rsplit("/collision/", 1)[0]
    frame = scene_pose(viewer.server.scene.get_handle_by_name(parent)) if parent else np.eye(4)
    v = np.asarray(node.vertices, dtype=float)
    return v @ frame[:3, :3].T + frame[:3, 3]


def test_collision_geometry_moves_with_the_arm(wall_viewer) -> None:
    """Each body is drawn on its frame's node; at two arm angles every capsule's vertices lie on
    its surface (radius from its segment, the segment placed by forward kinematics here) and
    the wall's on its box."""
    from armangle.arm.kinematics import dh_frames
    from armangle.collision import Box
    from armangle.collision.distance import segment_distance

    v = wall_viewer
    for deg in (COLLIDING_DEG, FREE_DEG):
        v.select(np.radians(deg), WALL_GC)
        frames = v.arm.dh0_transform @ dh_frames(v.arm, v.q_shown)
        for body, node in zip(v.collision.scene.bodies, v.collision.nodes, strict=True):
            parent = "/collision" if body.frame == -1 else f"/arm/frame_{body.frame}/collision"
            assert node.name == f"{parent}/{body.name}"
            world = _world_vertices(v, node)
            if isinstance(body.shape, Box):
                local = (world - body.shape.pose[:3, 3]) @ body.shape.pose[:3, :3]
                np.testing.assert_allclose(np.abs(local).max(axis=0), body.shape.half, atol=F32_TOL)
                continue
            f = frames[body.frame]
            a, b = f[:3, :3] @ body.shape.a + f[:3, 3], f[:3, :3] @ body.shape.b + f[:3, 3]
            ends = np.broadcast_to(a, world.shape), np.broadcast_to(b, world.shape)
            d = segment_distance(*ends, world, world)
            assert np.abs(d - body.shape.radius).max() < F32_TOL, body.name


def test_bodies_in_collision_are_tinted(wall_viewer) -> None:
    """At an arm angle in the red arc the bodies of the pairs coal finds touching are red and the
    status names them; at a free one none is; the checkbox hides and shows the geometry."""
    from armangle.viz.viewer.collision import GEOMETRY_COLOR, HIT_COLOR

    v = wall_viewer
    for deg in (COLLIDING_DEG, FREE_DEG):
        v.select(np.radians(deg), WALL_GC)
        hits = coal_hits(v.collision.scene, v.q_shown)
        assert bool(hits) == (deg == COLLIDING_DEG)
        assert set(v.collision.hits) == hits
        names = {n for pair in hits for n in pair}
        for body, node in zip(v.collision.scene.bodies, v.collision.nodes, strict=True):
            assert tuple(node.color) == (HIT_COLOR if body.name in names else GEOMETRY_COLOR), body.name
        assert ("in collision here: none" in v.status.content) == (not hits)
        assert all(f"{a} - {b}" in v.status.content for a, b in hits)
    assert "wall" in {n for pair in coal_hits(v.collision.scene, armangle.ik(
        v.arm, v.pose, np.radians(COLLIDING_DEG), WALL_GC).q) for n in pair}
    v.show_geometry.value = False
    assert not any(node.visible for node in v.collision.nodes)
    v.show_geometry.value = True
    assert all(node.visible for node in v.collision.nodes)


def test_colliding_arcs_follow_the_target(wall_viewer) -> None:
    """Moving the target recomputes the free sets and redraws the red arcs for the new pose."""
    from armangle.collision import collision_free_arm_angles_all
    from armangle.viz.scene import elbow_circles
    from armangle.viz.viewer.nodes import _segments

    v = wall_viewer
    v.select(np.radians(COLLIDING_DEG), WALL_GC)
    before, _ = drawn(v, "colliding")
    start = v.pose.copy()
    moved = start.copy()
    moved[:3, 3] += [0.0, -0.06, 0.0]  # 6 cm away from the wall
    try:
        assert v.move_target(moved)
        free = collision_free_arm_angles_all(v.arm, moved, v.collision.scene)[v.state.gc]
        circle = elbow_circles(v.arm, moved, v.sets)[v.state.gc]
        expected = _segments(circle.points, circle.feasible & ~free.contains(circle.arm_angles))
        after, _ = drawn(v, "colliding")
        assert after.shape == expected.shape and np.abs(after - expected).max(initial=0.0) < F32_TOL
        assert after.shape != before.shape  # the red arc changed with the pose
    finally:
        v.move_target(start)


def test_clearance_shrinks_the_free_sets() -> None:
    from armangle.collision import collision_free_arm_angles_all

    arm, pose, scene = wall_scene()
    viewer = launch(arm, pose, arm_angle=np.radians(FREE_DEG), gc=WALL_GC, port=0, clients="shared",
                    collision=scene, clearance=0.05)
    try:
        free = viewer.collision.free
        at_zero = collision_free_arm_angles_all(arm, pose, scene)
        for gc in GCS:
            assert free[gc].isclose(collision_free_arm_angles_all(arm, pose, scene, clearance=0.05)[gc])
            assert free[gc].intersection(at_zero[gc].complement()).measure == pytest.approx(0.0, abs=1e-9)
        assert free[WALL_GC].measure < at_zero[WALL_GC].measure - np.radians(5.0)
    finally:
        viewer.stop()


def test_space_robot_collision_geometry_turns_with_the_satellite() -> None:
    """zhou2015 with collision=True: its arm's capsules and the satellite's body (under the
    satellite's node, placed by the mount); the paper's target has arcs through the body;
    playing the manoeuvre tints the bodies that coal finds touching at each shown sample."""
    from armangle.collision import satellite_body

    robot = presets.zhou2015_space()
    viewer = launch(robot, presets.zhou2015_target(), arm_angle=np.radians(140.0), gc=(1, 1, 1),
                    q_start=presets.zhou2015_q_start(), ipopt=False, port=0, clients="shared", collision=True)
    try:
        names = [b.name for b in viewer.collision.scene.bodies]
        assert names[-1] == "satellite" and len(names) == 8
        node = viewer.collision.nodes[-1]
        assert node.name == "/satellite/collision/satellite"
        box = satellite_body(robot).shape
        mount = robot.mount
        in_arm = (np.asarray(node.vertices, dtype=float) - mount[:3, 3]) @ mount[:3, :3]
        local = (in_arm - box.pose[:3, 3]) @ box.pose[:3, :3]
        np.testing.assert_allclose(np.abs(local).max(axis=0), box.half, atol=F32_TOL)
        assert len(drawn(viewer, "colliding")[0]) > 10
        assert ("upper_arm", "satellite") in viewer.collision.hits
        run = viewer.runs()[0]
        for t in (0.0, 10.0, 1e9):
            viewer.show_time(t)
            assert set(viewer.collision.hits) == coal_hits(viewer.collision.scene, viewer.q_shown)
    finally:
        viewer.stop()
    assert run.joints.shape[1] == 7


def test_urdf_collision_meshes_are_drawn() -> None:
    """--urdf with --collision: the URDF's convex meshes, each drawn by its hull's points."""
    from armangle.cli.commands import build_parser
    from armangle.cli.view import start_view

    args = build_parser().parse_args(["view", "--urdf", str(IIWA_URDF), "--collision", "--port", "0",
                                      "--shared"])
    viewer = start_view(args)
    try:
        scene = viewer.collision.scene
        assert len(viewer.collision.nodes) == len(scene.bodies) == 8
        for body, node in zip(scene.bodies, viewer.collision.nodes, strict=True):
            points = np.asarray(body.shape.geometry.points(), dtype=float)
            expected = points @ body.shape.pose[:3, :3].T + body.shape.pose[:3, 3]
            vertices = np.asarray(node.vertices, dtype=float)
            assert vertices.shape == expected.shape and np.abs(vertices - expected).max() < F32_TOL
    finally:
        viewer.stop()


def test_bad_collision_input_is_a_clear_error(capsys) -> None:
    from armangle.exceptions import InvalidArgumentError

    arm, pose, psi, gc = iiwa_start()
    _, _, other = wall_scene(presets.iiwa14())  # a scene of another iiwa14 instance
    for kwargs, match in (({"collision": other}, "a scene built for this arm"),
                          ({"collision": "yes"}, "True, False, None or a CollisionScene"),
                          ({"collision": True, "clearance": -0.1}, "clearance"),
                          ({"clearance": 0.1}, "without a collision scene")):
        with pytest.raises(InvalidArgumentError, match=match):
            launch(arm, pose, arm_angle=psi, gc=gc, port=0, **kwargs)
    assert main(["view", "--model", "iiwa14", "--clearance", "0.1", "--port", "0", "--no-browser"]) == 2
    assert "given with --collision only" in capsys.readouterr().err
    assert main(["view", "--collision", "--clearance", "-1", "--port", "0", "--no-browser"]) == 2
    assert "clearance" in capsys.readouterr().err
