"""The armangle command line: what it prints is the library's output, read back and
compared with fresh library calls made here."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
import scipy.linalg

import armangle
import armangle.arm.configurations
from armangle import presets
from armangle.cli.commands import main

#: Printed numbers against the library's: a number printed with d decimals is within
#: half a unit of its last place.
HALF_3 = 5e-4 + 1e-9
HALF_4 = 5e-5 + 1e-9
#: JSON carries float64 by repr; degrees conversion is the only round-off.
JSON_TOL = 1e-10


def _parse_set(text: str) -> list[tuple[float, float]]:
    """'[a, b] U [c, d]' -> [(a, b), (c, d)]; 'empty' -> []."""
    return [(float(a), float(b)) for a, b in re.findall(r"\[(-?\d+\.\d+), (-?\d+\.\d+)\]", text)]


def test_ik_text(capsys):
    assert main(["ik", "--model", "zhou2015", "--gc", "+++"]) == 0
    out = capsys.readouterr().out
    arm, pose = presets.zhou2015(), presets.zhou2015_target("arm")
    line = re.search(r"^GC \+\+\+: feasible psi \(deg\) (.*)$", out, re.M)
    assert line is not None, out
    expected = armangle.feasible_arm_angles(arm, pose, (1, 1, 1)).degrees()
    printed = _parse_set(line.group(1))
    assert len(printed) == len(expected) > 0
    np.testing.assert_allclose(printed, expected, atol=HALF_3)
    psi = re.search(r"^  psi = (-?\d+\.\d+) deg \(limit_avoiding\)", out, re.M)
    assert psi is not None, out
    _, psi_feasible = armangle.limit_avoiding_arm_angle_batch(arm, pose)
    np.testing.assert_allclose(float(psi.group(1)), np.degrees(psi_feasible[0]), atol=HALF_4)


def test_ik_json_schema(capsys):
    assert main(["ik", "--model", "zhou2015", "--psi", "-96.452", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model"] == "zhou2015" and len(data["configurations"]) == 8
    first = data["configurations"][0]
    assert first["gc"] == [1, 1, 1] and first["arm_angle_source"] == "given"
    assert set(first) >= {"feasible", "feasible_deg", "measure", "excluded", "binding", "per_joint",
                          "blocking", "arm_angle", "joints", "joints_deg", "within_limits",
                          "arm_angle_feasible"}
    arm, pose = presets.zhou2015(), presets.zhou2015_target("arm")
    sol = armangle.ik(arm, pose, np.radians(-96.452), (1, 1, 1))
    np.testing.assert_allclose(first["joints_deg"], np.degrees(sol.q), atol=JSON_TOL)
    assert first["within_limits"] == bool(sol.within_limits) and first["within_limits"]
    fs = armangle.feasible_arm_angles(arm, pose, (1, 1, 1))
    assert first["feasible"] == [list(p) for p in fs]
    assert first["arm_angle_feasible"] and np.radians(-96.452) in fs
    # GC (+,-,+): theta_4 < 0 is outside joint 4's limits [30, 150] deg for every psi.
    assert data["configurations"][2]["feasible"] == [] and data["configurations"][2]["blocking"] == [4]


def test_ik_pose_forms_agree(capsys):
    arm = presets.iiwa14()
    pose = armangle.fk(arm, np.array([0.3, 0.5, -0.2, 1.0, 0.1, -0.6, 0.4]))
    assert main(["ik", "--model", "iiwa14", "--gc", "+++", "--json", "--pose", *map(str, pose.ravel())]) == 0
    a = json.loads(capsys.readouterr().out)
    r = pose[:3, :3]
    w = 0.5 * np.sqrt(1 + np.trace(r))
    quat = [w, (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w)]
    assert main(["ik", "--model", "iiwa14", "--gc", "+++", "--json", "--xyz", *map(str, pose[:3, 3]),
                 "--quat", *map(str, quat)]) == 0
    b = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(a["configurations"][0]["feasible"], b["configurations"][0]["feasible"],
                               atol=1e-9)
    for out in (a, b):
        joints = out["configurations"][0]["joints"]
        assert joints is not None
        np.testing.assert_allclose(armangle.fk(arm, np.array(joints)), pose, atol=1e-10)


def test_errors_are_one_line(capsys):
    assert main(["ik", "--model", "iiwa14", "--xyz", "3", "0", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: pose is unreachable") and "Traceback" not in err
    rounded = ["0.105", "0.824", "0.557", "1.5", "0.653", "0.365", "-0.663", "0.35",
               "-0.750", "0.433", "-0.500", "0.224", "0", "0", "0", "1"]
    assert main(["ik", "--pose", *rounded]) == 2
    err = capsys.readouterr().err
    assert "not orthonormal" in err and len(err.strip().splitlines()) == 1
    assert main(["ik", "--pose", *rounded, "--project", "--gc", "+++", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = np.array(rounded, dtype=float).reshape(4, 4)
    got = np.array(out["pose"])
    np.testing.assert_allclose(got[:3, :3], scipy.linalg.polar(m[:3, :3])[0], atol=1e-12)
    np.testing.assert_array_equal(got[:3, 3], m[:3, 3])


@pytest.fixture(scope="module")
def paper_optima():
    """The library's optima of the paper's example, all GCs and GC (+,+,+)."""
    robot, pose, q_start = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    return robot, pose, q_start, armangle.solve(robot, pose, q_start), armangle.solve(robot, pose, q_start,
                                                                                   gcs=[(1, 1, 1)])


def test_paper_json(capsys, paper_optima):
    robot, pose, q_start, best, best_ppp = paper_optima
    assert main(["paper", "--guesses", "0", "--repeats", "1", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["paper"]["psi_opt_deg"] == -96.452
    np.testing.assert_allclose(rep["q_start_deg"], np.degrees(q_start), atol=JSON_TOL)
    q_psi0 = armangle.ik(robot.arm, pose, 0.0, (1, 1, 1)).q
    np.testing.assert_allclose(rep["psi0"]["joints_deg"], np.degrees(q_psi0), atol=JSON_TOL)
    for key, sol in (("optimum", best), ("optimum_gc_ppp", best_ppp)):
        opt = rep[key]
        assert tuple(opt["gc"]) == sol.gc
        np.testing.assert_allclose(opt["arm_angle_deg"], np.degrees(sol.arm_angle), atol=1e-9)
        np.testing.assert_allclose(opt["objective"], sol.objective, atol=1e-12)
        np.testing.assert_allclose(opt["joints_deg"], np.degrees(sol.q), atol=JSON_TOL)
        # The time-integrated attitude agrees with the path-integrated objective.
        np.testing.assert_allclose(opt["delta_q"], sol.objective, atol=1e-8)
        assert opt["within_limits"]
    assert best_ppp.gc == (1, 1, 1) and best.objective <= best_ppp.objective
    assert set(rep["ipopt"]) == {"exact", "limited-memory"}
    for mode, r in rep["ipopt"].items():
        first = r["from_q_start"]
        assert first["status"] == "Solve_Succeeded" and first["violation"] <= 1e-8, (mode, first)
        assert r["initial_guesses"] == 1 and r["successes"] == 1
        # The arm-angle optimum is never worse than what IPOPT found (same objective).
        assert r["best_objective"] == first["objective"]
        assert best.objective <= r["best_objective"] + 1e-9


def test_paper_text(capsys, paper_optima):
    *_, best, best_ppp = paper_optima
    assert main(["paper", "--guesses", "0", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    row = re.search(r"^psi_opt \[deg\]\s+(-?\d+\.\d+) \(GC ([+-]{3}), all 8 GCs searched\)"
                    r"\s+-96\.452 \(GC \+\+\+\)$", out, re.M)
    assert row is not None, out
    np.testing.assert_allclose(float(row.group(1)), np.degrees(best.arm_angle), atol=HALF_3)
    assert armangle.arm.configurations.parse_gc(row.group(2)) == best.gc
    row3 = re.search(r"^psi_opt, GC \+\+\+ \[deg\]\s+(-?\d+\.\d+)\s+-96\.452$", out, re.M)
    assert row3 is not None, out
    np.testing.assert_allclose(float(row3.group(1)), np.degrees(best_ppp.arm_angle), atol=HALF_3)
    assert "IPOPT exact" in out and "IPOPT limited-memory" in out


def test_bench_help_is_the_benchmarks(capsys):
    """armangle bench hands every argument, --help too, to armangle.bench.run."""
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--quick" in out and "--out" in out and "--tasks" in out and "--guesses" in out


def test_bench_default_output_is_never_the_checkouts(tmp_path, monkeypatch):
    """Without --out, armangle bench writes ./armangle-bench/ where it runs, never the
    committed benchmarks/results/ of a checkout (only benchmarks/run.py writes there)."""
    import armangle.bench.run as bench_run

    seen = {}

    def fake_main(argv, default_out=None):
        seen.update(argv=argv, default_out=default_out)
        return 0

    monkeypatch.setattr(bench_run, "main", fake_main)
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "--tasks", "3"]) == 0
    assert seen == {"argv": ["--tasks", "3"], "default_out": tmp_path / "armangle-bench"}


@pytest.mark.slow
def test_bench_quick_writes_results(tmp_path, capsys):
    """armangle bench passes its options through to armangle.bench.run (smoke mode)."""
    assert main(["bench", "--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "benchmark.json").read_text())
    assert data["summary"]["tasks"] == 4 and len(data["tasks"]) == 4
    robot = presets.zhou2015_space()
    for task in data["tasks"]:
        ours = task["arm_angle"]
        assert ours["pose_error"] < 1e-12
        # IPOPT succeeds on every task in some mode, and on the paper's in both. (With the
        # smoke run's 5 initial guesses, limited-memory IPOPT reports all 5 infeasible
        # on random-2.)
        modes = [m for m in ("exact", "limited-memory") if task[m]["successes"] >= 1]
        assert modes == ["exact", "limited-memory"] if task["task"] == "paper" else modes, task["task"]
        for mode in ("exact", "limited-memory"):
            r = task[mode]
            assert 1 <= r["starts_used"] <= 5
            if mode not in modes:
                assert r["best_objective"] is None and not r["reached"] and not r["single_success"]
                continue
            # The arm-angle objective is never worse than IPOPT's best (same objective, same integrator).
            assert ours["objective"] <= r["best_objective"] + 1e-9, (task["task"], mode)
    paper = data["tasks"][0]["arm_angle"]
    sol = armangle.solve(robot, presets.zhou2015_target(), presets.zhou2015_q_start())
    np.testing.assert_allclose(paper["objective"], sol.objective, atol=1e-12)
    assert "| quantity |" in (tmp_path / "benchmark.md").read_text()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["paper", "--guesses", "-1"], "at least 0"),
        (["paper", "--repeats", "0"], "at least 1"),
        (["ik", "--xyz", "0.5", "0", "0.5", "--quat", "0", "0", "0", "0"], "non-zero quaternion"),
        (["ik", "--model", "iiwa14"], "without a default pose"),
        (["figures", "--out", "/proc/armangle-cannot-write-here"], "cannot write the figures"),
    ],
)
def test_bad_arguments_exit_with_status_2(argv, message, capsys):
    """Every bad argument is one line on stderr and exit status 2 (argparse's and ours)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse exits itself
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1]


def test_ik_singularity_margin_matches_the_library():
    """``ik --singularity-margin-deg`` prints the library's sets with that margin."""
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        assert main(["ik", "--gc", "+++", "--singularity-margin-deg", "30", "--json"]) == 0
    entry = json.loads(buf.getvalue())["configurations"][0]
    arm, pose = presets.zhou2015(), presets.zhou2015_target()
    fs = armangle.feasible_arm_angles(arm, pose, (1, 1, 1), singularity_margin=np.radians(30))
    assert entry["feasible"] == [list(p) for p in fs]
    assert fs.measure < armangle.feasible_arm_angles(arm, pose, (1, 1, 1)).measure
