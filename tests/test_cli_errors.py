"""The armangle command line with bad input: every error one line on stderr and exit status 2
(naming what is wrong), Ctrl-C exit status 130; and every subcommand's help in full sentences
with one example."""

from __future__ import annotations

import argparse
import os
import sys

import pytest

from armangle import presets
from armangle.cli import commands as cli
from armangle.cli import main
from armangle.maps import store as maps


def _subcommands(parser: argparse.ArgumentParser, name: str = "armangle"):
    """(name, parser) of the command and of every subcommand under it."""
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                if sub.add_help:  # bench hands --help to armangle.bench.run, checked below
                    yield from _subcommands(sub, f"{name} {sub_name}")


def _help(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--help"])
    assert exc.value.code == 0
    return capsys.readouterr().out


NAMES = [name for name, _ in _subcommands(cli.build_parser())] + ["armangle bench"]


@pytest.mark.parametrize("name", NAMES)
def test_every_help_has_an_example_in_plain_sentences(name, capsys):
    """Before: `armangle --help` ended mid-sentence ("... ``armangle figures``,") with RST
    backticks, `armangle bench --help` too, and no subcommand had an example."""
    text = _help(name.split()[1:], capsys)
    assert "`" not in text
    example = text.split("example:\n", 1)[1].strip().splitlines()
    assert len(example) == 1 and example[0].startswith(name.split()[0] + " " if name == "armangle" else name)
    description = text.split("\n\n")[1]
    assert description.rstrip().endswith("."), description
    parsers = dict(_subcommands(cli.build_parser()))
    if name in parsers:  # every option's and subcommand's help is a sentence
        for action in parsers[name]._actions:
            if action.help and action.dest not in ("help", "version"):
                assert action.help.rstrip().endswith("."), (name, action.dest, action.help)
        # The example parses.
        cli.build_parser().parse_known_args(example[0].split()[1:])


def test_bench_help_names_the_real_default_directory(tmp_path, monkeypatch, capsys):
    """Before: it said benchmarks/results/ in a checkout, where `armangle bench` writes
    ./armangle-bench/ (only benchmarks/run.py writes benchmarks/results/)."""
    monkeypatch.chdir(tmp_path)
    text = " ".join(_help(["bench"], capsys).split())
    assert "(default armangle-bench/)" in text and "benchmarks/results" not in text


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli-stores")
    maps.capability_map(presets.iiwa14(), d / "cap.zarr", resolution=0.5, n_orientations=2,
                        scheduler="serial")
    maps.disturbance_map(presets.zhou2015_space(), d / "dist.zarr", presets.zhou2015_q_start(),
                         resolution=1.5, n_orientations=1, block=8, scheduler="serial")
    return d


def _run(argv: list[str], capsys) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


def test_plot_of_a_disturbance_map_takes_its_own_default_field(stores, tmp_path, capsys):
    """Before: a raw KeyError 'reachability'."""
    code, err = _run(["map", "plot", str(stores / "dist.zarr"), "--slice", "z=0", "--out",
                      str(tmp_path / "d.png")], capsys)
    assert code == 0, err
    assert (tmp_path / "d.png").stat().st_size > 1000


@pytest.mark.parametrize(("argv", "message"), [
    # Before: a raw FileNotFoundError.
    (["map", "plot", "{d}/none.zarr", "--slice", "z=0", "--out", "{d}/a.png"], "none.zarr"),
    (["map", "plot", "{d}", "--slice", "z=0", "--out", "{d}/a.png"], "expected the path of a map store"),
    # Before: a raw KeyError, although the unknown-field message listed min_delta_q.
    (["map", "plot", "{d}/cap.zarr", "--slice", "z=0", "--field", "min_delta_q", "--out", "{d}/a.png"],
     "a field of this capability map: reachability, mean_measure"),
    (["map", "plot", "{d}/dist.zarr", "--slice", "z=0", "--field", "reachability", "--out", "{d}/a.png"],
     "a field of this disturbance map: min_delta_q, solved_share"),
    (["map", "plot", "{d}/cap.zarr", "--slice", "w=1", "--out", "{d}/a.png"], "slice"),
    (["map", "plot", "{d}/cap.zarr", "--slice", "z=0", "--out", "{d}/no/such/dir/a.png"], "No such file"),
    (["map", "capability", "--out", "{d}/dist.zarr", "--scheduler", "serial", "--resolution", "0.5"],
     "holds a different map"),
    (["map", "capability", "--out", "{d}/x.zarr", "--resolution", "-1"], "above 0"),
    (["map", "capability", "--out", "{d}/x.zarr", "--orientations", "0"], "at least 1"),
    (["map", "disturbance", "--out", "{d}/y.zarr", "--bound", "-1", "--scheduler", "serial"], "bound"),
    (["ik", "--xyz", "9", "9", "9"], "unreachable"),
    (["animate", "--out", "{d}/a.txt"], ".gif or .mp4"),
    (["animate", "--out", "{d}/a.gif", "--frames", "1"], "at least 2"),
    (["view", "--urdf", "{d}/none.urdf", "--no-browser"], "none.urdf"),
    (["paper", "--guesses", "x"], "expected an integer"),
])
def test_every_error_is_one_line_naming_what_is_wrong(argv, message, stores, capsys):
    code, err = _run([a.format(d=stores) for a in argv], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert message in lines[-1], err
    if "usage:" not in err:  # argparse's own errors come after its usage lines
        assert len(lines) == 1, err


def test_a_missing_extra_names_the_pip_command(tmp_path, monkeypatch, capsys):
    """Before: a raw ModuleNotFoundError."""
    for name in ("zarr", "xarray", "dask", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)
    for argv in (["map", "capability", "--out", str(tmp_path / "a.zarr")],
                 ["map", "disturbance", "--out", str(tmp_path / "b.zarr"), "--scheduler", "serial"],
                 ["map", "plot", str(tmp_path / "a.zarr"), "--slice", "z=0", "--out",
                  str(tmp_path / "a.png")]):
        code, err = _run(argv, capsys)
        assert code == 2
        assert err.strip().splitlines() == [f"error: {err.split(': ', 1)[1].strip()}"]
        assert "pip install 'armangle[maps]'" in err


def test_any_other_missing_module_and_ctrl_c_and_a_bug_are_one_line(monkeypatch, capsys):
    from armangle.cli import support as cli_support

    def needs(_):
        import yourdfpy_not_a_module  # noqa: F401

    def gone(_):
        raise ModuleNotFoundError("No module named 'viser'", name="viser")

    def ctrl_c(_):
        raise KeyboardInterrupt

    def bug(_):
        raise ZeroDivisionError("division by zero")

    assert cli_support.run(gone, argparse.Namespace()) == 2
    assert capsys.readouterr().err == "error: viser is not installed; install it with: pip install " \
                                      "'armangle[viewer]'\n"
    assert cli_support.run(needs, argparse.Namespace()) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert cli_support.run(ctrl_c, argparse.Namespace()) == 130
    assert capsys.readouterr().err == "armangle: interrupted\n"
    monkeypatch.delenv("ARMANGLE_TRACEBACK", raising=False)
    assert cli_support.run(bug, argparse.Namespace()) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "ZeroDivisionError" in err
    monkeypatch.setenv("ARMANGLE_TRACEBACK", "1")
    with pytest.raises(ZeroDivisionError):
        cli_support.run(bug, argparse.Namespace())


def test_a_read_only_config_dir_gives_matplotlib_a_temporary_one(monkeypatch, tmp_path):
    """With HOME's config directory not writable, the CLI points MPLCONFIGDIR at a new
    temporary directory (matplotlib would otherwise warn on every run); a writable one or a
    MPLCONFIGDIR set by the user is left alone."""
    from armangle.cli import support

    monkeypatch.delenv("MPLCONFIGDIR", raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    support._matplotlib_config()
    assert "MPLCONFIGDIR" not in os.environ  # tmp_path is writable
    monkeypatch.setattr(support.os, "access", lambda path, mode: False)
    support._matplotlib_config()
    made = os.environ["MPLCONFIGDIR"]
    assert os.path.isdir(made) and not made.startswith(str(tmp_path))
    monkeypatch.setenv("MPLCONFIGDIR", "/somewhere/else")
    support._matplotlib_config()
    assert os.environ["MPLCONFIGDIR"] == "/somewhere/else"
