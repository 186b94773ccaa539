"""The README's pictures of the viewer and the animation: ``python figures/fig_viewer.py
[--out DIR]`` (default docs/figures/). The screenshot is the paper's space robot in
``armangle view`` (armangle.viz.viewer.launch, served on 127.0.0.1 at a free port, one shared
state that the script sets), after plan_path's least-disturbance path from the paper's
q_start along the straight line to T_d was played to its end (the satellite turned, its trail
drawn, its roll, pitch and yaw plotted), as headless Chromium renders it in software; the GIF
is ``armangle animate``'s (armangle.viz.plots.animation) at 30 frames. viewer_collision.png is
``launch(..., collision=scene)`` (armangle view --collision's drawing): the iiwa14 with its
capsules and a post in its elbow's way, the elbow circle's arcs free (green), in collision
(red) and outside the limits (grey), at an arm angle where the elbow touches the post (both
tinted red). Needs the extra armangle[viewer] and Debian's chromium. Chromium's notice about
software WebGL (top left) is cropped off.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from armangle import fk, presets, solve
from armangle.cli.view import PAPER_COMPARISON, line_plans
from armangle.collision import obstacle_box, scene_for
from armangle.space.manoeuvre import manoeuvre
from armangle.viz.plots.animation import write_animation
from armangle.viz.scene import arm_pose_at
from armangle.viz.viewer import launch

#: Page size [px] and the left strip cropped off (viser's notice of software rendering).
WINDOW = (1400, 1150)
CROP_LEFT = 330


def screenshot(url: str, out: Path, window: tuple[int, int] = WINDOW) -> None:
    """Render ``url`` in headless Chromium (software WebGL; no network) to the PNG ``out``."""
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(["chromium", "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                        "--enable-unsafe-swiftshader", "--disable-gpu-sandbox", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={profile}", f"--window-size={window[0]},{window[1]}",
                        "--virtual-time-budget=10000", f"--screenshot={out}", url],
                       check=True, capture_output=True, timeout=120)


def collision_screenshot(png: Path) -> None:
    """viewer_collision.png: the iiwa14 at (10, 50, 0, -80, 0, 40, 0) deg, GC (+,-,+), with a
    post (a box 0.1 x 0.1 x 0.5 m) where its elbow is at psi = -67 deg (the elbow's point
    nearest the start camera), shown at psi = -32 deg, in the post's red arc."""
    arm = presets.iiwa14()
    pose = fk(arm, np.radians([10, 50, 0, -80, 0, 40, 0]))
    gc = (1, -1, 1)
    post = np.eye(4)
    post[:3, 3] = arm_pose_at(arm, pose, np.radians(-67.0), gc, np.eye(4)).frames[3, :3, 3]
    scene = scene_for(arm).add(obstacle_box("post", [0.05, 0.05, 0.25], post))
    viewer = launch(arm, pose, arm_angle=np.radians(-32.0), gc=gc, port=0, clients="shared", collision=scene)
    camera = viewer.server.initial_camera  # closer than the start view, right of the notice, lower
    look, position = np.asarray(camera.look_at), np.asarray(camera.position)
    ahead = look - position
    right = np.cross(ahead, (0.0, 0.0, 1.0))
    shift = np.linalg.norm(ahead) * (-0.12 * right / np.linalg.norm(right) + (0.0, 0.0, 0.08))
    camera.look_at, camera.position = look + shift, look + shift - 0.75 * ahead
    try:
        screenshot(viewer.url, png, (1400, 800))
    finally:
        viewer.stop()
    with Image.open(png) as image:
        image.crop((CROP_LEFT, 0, image.width, image.height)).save(png, optimize=True)


def main(argv: list[str] | None = None) -> int:
    """Write viewer.png, viewer_collision.png and manoeuvre.gif."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "figures")
    parser.add_argument("--viewer-only", action="store_true", help="write viewer.png only")
    parser.add_argument("--collision-only", action="store_true", help="write viewer_collision.png only")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    collision_png = args.out / "viewer_collision.png"
    if args.collision_only:
        collision_screenshot(collision_png)
        print(f"wrote {collision_png}")
        return 0
    robot, pose, q_start = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    best = solve(robot, pose, q_start)
    plans = line_plans(robot, 40)
    viewer = launch(robot, pose, arm_angle=best.arm_angle, gc=best.gc, q_start=q_start,
                    comparisons=PAPER_COMPARISON, plans=plans, port=0, clients="shared")
    camera = viewer.server.initial_camera  # the arm right of the cropped notice, left of the panel
    ahead = np.asarray(camera.look_at) - np.asarray(camera.position)
    right = np.cross(ahead, (0.0, 0.0, 1.0))
    shift = -0.22 * np.linalg.norm(ahead) * right / np.linalg.norm(right)
    camera.look_at, camera.position = np.asarray(camera.look_at) + shift, np.asarray(camera.position) + shift
    try:
        viewer.run.value = next(iter(plans))
        viewer.time.value = float(viewer.runs()[-1].times[-1])
        png = args.out / "viewer.png"
        screenshot(viewer.url, png)
    finally:
        viewer.stop()
    with Image.open(png) as image:
        image.crop((CROP_LEFT, 0, image.width, image.height)).save(png, optimize=True)
    if args.viewer_only:
        print(f"wrote {png}")
        return 0
    collision_screenshot(collision_png)
    runs = manoeuvre(robot, pose, q_start, comparisons=PAPER_COMPARISON)
    gif = write_animation(args.out / "manoeuvre.gif", robot, runs, n_frames=30, fps=6.0)
    print(f"wrote {png}, {collision_png} and {gif} ({gif.stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
