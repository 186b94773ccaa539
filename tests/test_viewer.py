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


def screenshot(url: str, out: Path, budget_ms: int = 8000) -> np.ndarray:
    from PIL import Image

    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        subprocess.run([CHROMIUM, "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                        "--enable-unsafe-swiftshader", "--disable-gpu-sandbox", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={profile}", "--window-size=1024,768",
                        f"--virtual-time-budget={budget_ms}", f"--screenshot={out}", url],
                       check=True, capture_output=True, timeout=120)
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
