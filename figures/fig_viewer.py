"""The README's pictures of the viewer and the animation: ``python figures/fig_viewer.py
[--out DIR]`` (default docs/figures/). The screenshot is the paper's space robot in
``armangle view`` (armangle.viz.viewer.launch, served on 127.0.0.1 at a free port), after the
minimal-disturbance manoeuvre was played to its end (the satellite turned, its trail
drawn), as headless Chromium renders it in software; the GIF is ``armangle animate``'s
(armangle.viz.plots.animation) at 30 frames. Needs the extra armangle[viewer] and Debian's
chromium. Chromium's notice about software WebGL (top left) is cropped off.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image

from armangle import presets, solve
from armangle.cli.view import PAPER_COMPARISON
from armangle.space.manoeuvre import OPTIMUM, manoeuvre
from armangle.viz.plots.animation import write_animation
from armangle.viz.viewer import launch

#: Page size [px] and the left strip cropped off (viser's notice of software rendering).
WINDOW = (1280, 800)
CROP_LEFT = 330


def screenshot(url: str, out: Path) -> None:
    """Render ``url`` in headless Chromium (software WebGL; no network) to the PNG ``out``."""
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(["chromium", "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                        "--enable-unsafe-swiftshader", "--disable-gpu-sandbox", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={profile}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
                        "--virtual-time-budget=10000", f"--screenshot={out}", url],
                       check=True, capture_output=True, timeout=120)


def main(argv: list[str] | None = None) -> int:
    """Write viewer.png and manoeuvre.gif."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "figures")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    robot, pose, q_start = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    best = solve(robot, pose, q_start)
    viewer = launch(robot, pose, arm_angle=best.arm_angle, gc=best.gc, q_start=q_start,
                    comparisons=PAPER_COMPARISON, port=0)
    try:
        viewer.run.value = OPTIMUM
        viewer.time.value = float(viewer.runs()[0].times[-1])
        png = args.out / "viewer.png"
        screenshot(viewer.url, png)
    finally:
        viewer.stop()
    with Image.open(png) as image:
        image.crop((CROP_LEFT, 0, image.width, image.height)).save(png, optimize=True)
    runs = manoeuvre(robot, pose, q_start, comparisons=PAPER_COMPARISON)
    gif = write_animation(args.out / "manoeuvre.gif", robot, runs, n_frames=30, fps=6.0)
    print(f"wrote {png} and {gif} ({gif.stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
