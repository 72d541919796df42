"""The command line: outputs, exit codes, clear errors without tracebacks or partial files."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drakevia", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


def _clean_failure(proc: subprocess.CompletedProcess, pattern: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("drakevia: error:")
    assert pattern in proc.stderr, proc.stderr


def test_console_script_is_installed():
    exe = shutil.which("drakevia")
    assert exe, "pip install -e . provides the drakevia console script"
    proc = subprocess.run([exe, "info"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "total mass 8.8024 kg, 13 controlled joints" in proc.stdout


def test_plan_check_and_replan(tmp_path):
    proc = run("plan", "1-c", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    plan_file = tmp_path / "1-c.json"
    data = json.loads(plan_file.read_text())
    assert data["experiment"] == "1-c" and data["success"] and data["schema_version"] == 1
    assert "1-c: V = (" in proc.stdout
    check = run("check", str(plan_file), "--step", "0.0002")
    assert check.returncode == 0 and "within tolerance" in check.stdout, check.stdout
    re = run("replan", "1-c", "--from", str(plan_file), "--scale", "0.5", "--out", str(tmp_path))
    assert re.returncode == 0, re.stderr
    half = json.loads((tmp_path / "1-c'.json").read_text())
    figs = run("plot", str(tmp_path / "1-c'.json"), "--out", str(tmp_path / "figs"))
    assert figs.returncode == 0, figs.stderr
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["joints.png", "toe_path.png", "torques.png", "zmp.png"]
    show = run("show", str(plan_file), "--html", str(tmp_path / "kick.html"))
    assert show.returncode == 0, show.stderr
    assert (tmp_path / "kick.html").stat().st_size > 1e6 and "self-contained" in show.stdout
    assert oct(plan_file.stat().st_mode & 0o777) == "0o644"
    sim = run("simulate", str(plan_file), "--out", str(tmp_path), "--html", str(tmp_path / "sim.html"))
    assert sim.returncode == 0, sim.stderr
    report = json.loads((tmp_path / "1-c.sim.json").read_text())
    assert report["fell"] is False and report["ball_outcome"] == "blocked_by_obstacle"
    assert (tmp_path / "sim.html").stat().st_size > 1e6
    assert half["replan"]["scale"] == 0.5
    assert abs(half["impact"]["velocity_m_s"][0] - 0.5 * data["impact"]["velocity_m_s"][0]) < 1e-6


def test_unknown_experiment():
    _clean_failure(run("plan", "3-z"), "experiment = '3-z' is invalid: expected one of 1-a")


@pytest.mark.parametrize("text, pattern", [
    ("via_times_s: [1.7]\n", "via_times_s[0] = 1.7 is invalid"),
    ("ball: {distance_m: .nan}\n", "ball.distance_m = nan is invalid"),
    ("bogus: 1\n", "bogus = 1 is invalid: expected a known field"),
    ("solver: {name: fmincon}\n", "solver.name = 'fmincon' is invalid: expected one of 'snopt', 'sqp', 'ipopt'"),
    ("ball: {distance_m: 0.6}\n", "ball at d = 60.0 cm is out of reach of the kicking toe (reach about"),
    ("{not: [yaml\n", "is invalid: expected valid yaml"),
])
def test_bad_configs_fail_cleanly_and_write_nothing(tmp_path, text, pattern):
    config = tmp_path / "kick.yaml"
    config.write_text(text)
    out = tmp_path / "out"
    _clean_failure(run("plan", "--config", str(config), "--out", str(out)), pattern)
    assert not out.exists() or not any(out.iterdir())


def test_failed_solve_names_constraints_and_times(tmp_path):
    config = tmp_path / "weak.yaml"
    config.write_text("limits: {torque_fraction: 0.85}\nsip: {max_rounds: 2}\n")  # standing needs 0.84
    out = tmp_path / "out"
    proc = run("plan", "--config", str(config), "--out", str(out))
    _clean_failure(proc, "failed")
    assert "torque" in proc.stderr and "exceeded by" in proc.stderr and "at t = " in proc.stderr
    assert not out.exists()


def test_check_of_a_plan_recording_a_failed_solve_exits_1(tmp_path, ground):
    """Its constraints hold (it is 1-a's plan), but a plan whose solve failed is never passed as good."""
    path = tmp_path / "failed.json"
    ground.save(path)
    data = json.loads(path.read_text())
    data["success"] = False
    path.write_text(json.dumps(data))
    proc = run("check", str(path), "--step", "0.001")
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    assert "within tolerance" in proc.stdout and "records a failed solve" in proc.stdout


def test_check_recomputes_the_recorded_impact_from_x(tmp_path, ground):
    """A plan as saved records its impact exactly; one whose toe velocity was edited fails check."""
    assert max(ground.check(verify_step_s=1e-3)[k] for k in ("impact_record_m", "impact_record_m_s")) < 1e-12
    path = tmp_path / "edited.json"
    ground.save(path)
    data = json.loads(path.read_text())
    data["impact"]["velocity_m_s"][0] += 0.5  # the record claims a faster kick than X makes
    path.write_text(json.dumps(data))
    proc = run("check", str(path), "--step", "0.001")
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    assert "impact_record_m_s 5.000e-01" in proc.stdout and "OUTSIDE" in proc.stdout


def test_bad_plan_file(tmp_path):
    bad = tmp_path / "plan.json"
    bad.write_text(json.dumps({"schema_version": 0}))
    _clean_failure(run("check", str(bad)), "schema_version = 0 is invalid")
    _clean_failure(run("check", str(tmp_path / "missing.json")), "an existing KickPlan JSON file")
