"""armangle.viz.plots.animation and ``armangle animate``: the file read back has the frames
asked for, and they differ (the arm and the satellite move)."""

from __future__ import annotations

import sys

import imageio.v2 as imageio
import numpy as np
import pytest

from armangle import InvalidArgumentError, presets
from armangle.cli.commands import main
from armangle.exceptions import MissingDependencyError
from armangle.space.manoeuvre import manoeuvre
from armangle.viz.plots.animation import check_writer, write_animation


@pytest.fixture(scope="module")
def runs():
    robot = presets.zhou2015_space()
    return robot, manoeuvre(robot, presets.zhou2015_target(), presets.zhou2015_q_start(), ipopt=False,
                            comparisons={"psi 0": (0.0, (1, 1, 1))})


def read(path):
    with imageio.get_reader(path) as reader:
        return np.stack([np.asarray(f)[..., :3] for f in reader])


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_animation_has_its_frames_and_they_move(tmp_path, runs, suffix) -> None:
    robot, found = runs
    out = write_animation(tmp_path / f"m{suffix}", robot, found, n_frames=5, dpi=30)
    frames = read(out)
    assert frames.shape[0] == 5 and frames.shape[1] > 100 and frames.shape[2] > 200
    changed = (np.abs(frames[1:].astype(int) - frames[:-1].astype(int)).max(axis=-1) > 40).mean(axis=(1, 2))
    assert (changed > 0.002).all(), changed  # every frame moves more than compression noise


def test_animate_command(tmp_path, capsys) -> None:
    out = tmp_path / "manoeuvre.gif"
    assert main(["animate", "--out", str(out), "--frames", "3", "--dpi", "30", "--no-ipopt"]) == 0
    assert read(out).shape[0] == 3 and "wrote" in capsys.readouterr().out
    assert main(["animate", "--out", str(tmp_path / "m.avi"), "--frames", "3"]) == 2
    assert "a file ending in .gif or .mp4" in capsys.readouterr().err


def test_animation_needs_two_frames(tmp_path, runs) -> None:
    with pytest.raises(InvalidArgumentError):
        write_animation(tmp_path / "m.gif", runs[0], runs[1], n_frames=1)


def test_missing_imageio_names_the_extra(tmp_path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "imageio", None)
    monkeypatch.setitem(sys.modules, "imageio.v2", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'armangle\[viewer\]'"):
        check_writer(tmp_path / "m.gif")
