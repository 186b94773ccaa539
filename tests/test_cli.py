"""The armangle command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from armangle import models
from armangle.cli import main


def test_ik_text(capsys):
    assert main(["ik", "--model", "zhou2015", "--gc", "+++"]) == 0
    out = capsys.readouterr().out
    assert "GC +++: feasible psi (deg) [-159.540" in out and "limit_avoiding" in out


def test_ik_json_schema(capsys):
    assert main(["ik", "--model", "zhou2015", "--psi", "-96.452", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model"] == "zhou2015" and len(data["configurations"]) == 8
    first = data["configurations"][0]
    assert first["gc"] == [1, 1, 1] and first["arm_angle_source"] == "given"
    assert set(first) >= {"feasible", "feasible_deg", "measure", "excluded", "binding", "per_joint",
                          "blocking", "arm_angle", "joints", "joints_deg", "within_limits", "arm_angle_feasible"}
    assert first["within_limits"] and first["arm_angle_feasible"]
    assert abs(first["joints_deg"][0] - 70.389) < 0.25
    assert data["configurations"][2]["feasible"] == [] and data["configurations"][2]["blocking"] == [4]


def test_ik_pose_forms_agree(capsys):
    pose = models.iiwa14().fk(np.array([0.3, 0.5, -0.2, 1.0, 0.1, -0.6, 0.4]))
    main(["ik", "--model", "iiwa14", "--gc", "+++", "--json", "--pose", *map(str, pose.ravel())])
    a = json.loads(capsys.readouterr().out)
    r = pose[:3, :3]
    w = 0.5 * np.sqrt(1 + np.trace(r))
    quat = [w, (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w)]
    main(["ik", "--model", "iiwa14", "--gc", "+++", "--json", "--xyz", *map(str, pose[:3, 3]), "--quat", *map(str, quat)])
    b = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(a["configurations"][0]["feasible"], b["configurations"][0]["feasible"], atol=1e-9)


def test_errors_are_one_line(capsys):
    assert main(["ik", "--model", "iiwa14", "--xyz", "3", "0", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: pose is unreachable") and "Traceback" not in err
    rounded = ["0.105", "0.824", "0.557", "1.5", "0.653", "0.365", "-0.663", "0.35",
               "-0.750", "0.433", "-0.500", "0.224", "0", "0", "0", "1"]
    assert main(["ik", "--pose", *rounded]) == 2
    assert "not orthonormal" in capsys.readouterr().err
    assert main(["ik", "--pose", *rounded, "--project", "--gc", "+++"]) == 0


def test_paper_json(capsys):
    assert main(["paper", "--starts", "0", "--repeats", "1", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["paper"]["psi_opt_deg"] == -96.452
    assert abs(rep["psi0"]["joints_deg"][0] - 15.479) < 0.25
    opt = rep["optimum"]
    assert opt["within_limits"] and opt["delta_q"] <= rep["optimum_gc_ppp"]["delta_q"] + 1e-12
    assert set(rep["ipopt"]) == {"exact", "limited-memory"}
    for r in rep["ipopt"].values():
        # The arm-angle optimum is never worse than what IPOPT found.
        assert r["best_objective"] is None or opt["delta_q"] <= r["best_objective"] + 1e-9


def test_paper_text(capsys):
    assert main(["paper", "--starts", "0", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "psi_opt [deg]" in out and "-96.452" in out and "IPOPT exact" in out


def test_bench_help_is_the_benchmarks(capsys):
    """armangle bench hands every argument, --help too, to armangle.bench.run."""
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--quick" in out and "--out" in out and "--tasks" in out


@pytest.mark.slow
def test_bench_quick_writes_results(tmp_path, capsys):
    """armangle bench passes its options through to armangle.bench.run (smoke mode)."""
    assert main(["bench", "--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "benchmark.json").read_text())
    assert data["summary"]["tasks"] == 4 and data["summary"]["arm_angle_never_worse"]
    assert "| quantity |" in (tmp_path / "benchmark.md").read_text()
