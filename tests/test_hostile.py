"""Hostile input through the CLI (issue 12): one case per class of defect, each in a subprocess.

Every refusal must exit 2 (130 for Ctrl-C) with one line naming the field, the value and
what was expected, no traceback, and no output file changed or half-written.
"""

from __future__ import annotations

import json
import math
import os
import pty
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str, cwd: Path | None = None, env: dict | None = None, **popen) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drakevia", *args], capture_output=True, text=True, check=False,
                          cwd=cwd, timeout=600, env=env, **popen)


def refused(proc: subprocess.CompletedProcess, *words: str, code: int = 2) -> str:
    """The process failed cleanly: exit ``code``, one stderr line naming ``words``, no traceback."""
    assert proc.returncode == code, (proc.returncode, proc.stdout, proc.stderr)
    err = proc.stderr
    assert "Traceback" not in err and "Error:" not in err.replace("drakevia: error:", ""), err
    first = err.strip().splitlines()[0]
    assert first.startswith("drakevia:"), err
    for word in words:
        assert word in first, (word, first)
    return first


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def spec_file(folder: Path, text: str, name: str = "spec.yaml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("plan")
    proc = run("plan", "1-a", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return out / "1-a.json"


@pytest.fixture(scope="module")
def joined_file(plan_file, tmp_path_factory) -> Path:
    """1-a re-planned at 0.4 s toward the ball 5 mm further: a schema 2 plan (two pieces)."""
    out = tmp_path_factory.mktemp("joined")
    proc = run("replan", "1-a", "--from", str(plan_file), "--at", "0.4", "--ball-dx", "0.005", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return out / "1-a@0.4.json"


# ------------------------------------------------------------------ class 1
def test_positive_foot_clearance_plans(tmp_path):
    proc = run("plan", "--config", str(spec_file(tmp_path, "limits: {foot_clearance_m: 0.001}\n")),
               "--out", str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    plan = json.loads((tmp_path / "o" / "spec.json").read_text())
    assert plan["success"]
    # away from lift-off and touch-down (the ramps) the toe keeps the clearance; at the ends it stands
    t, toe_z = np.array(plan["samples"]["t_s"]), np.array(plan["samples"]["toe_position_m"])[:, 2]
    ramp = plan["spec"]["limits"]["clearance_ramp_s"]
    inside = (t >= ramp) & (t <= t[-1] - ramp)
    assert toe_z[inside].min() >= 0.001 - 1e-6
    assert abs(toe_z[0]) < 1e-9 and abs(toe_z[-1]) < 1e-9


# ------------------------------------------------------------------ class 2
def test_numeric_strings_are_numbers(tmp_path):
    text = ("tf_s: '1.5'\nvia_times_s: '0.8'\nsip: {verify_step_s: 1e-3, max_rounds: '12'}\n"
            "limits: {torque_fraction: '1', leg_clearance: 'true'}\nexperiment: numeric\n")
    proc = run("plan", "--config", str(spec_file(tmp_path, text)), "--out", str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    data = json.loads((tmp_path / "o" / "numeric.json").read_text())
    assert data["success"] and data["spec"]["sip"]["verify_step_s"] == 0.001
    assert data["spec"]["via_times_s"] == [0.8] and data["tf"] == 1.5


@pytest.mark.parametrize("text, words", [
    ("via_times_s: [abc]\n", ["via_times_s[0]", "'abc'", "a number"]),
    ("solver: {options: 5}\n", ["solver.options", "5", "mapping"]),
    ("robot: 5\n", ["robot", "5"]),
    ("limits: {leg_clearance: 1}\n", ["limits.leg_clearance", "1", "true or false"]),
    ("sip: {max_rounds: 2.5}\n", ["sip.max_rounds", "2.5", "whole number"]),
    ("ball: {distance_m: [1]}\n", ["ball.distance_m", "[1]", "a number"]),
    ("tf_s: true\n", ["tf_s", "True", "a number"]),
    ("ball: {radius_m: 1.0e-320}\n", ["ball.radius_m", "1e-320", "subnormal"]),
    ("solver: {options: {'Bogus option': 3}}\n", ["solver.options['Bogus option']", "3", "accepts"]),
    ("solver: {name: sqp, options: {'Bogus option': 3}}\n", ["solver.options['Bogus option']", "3", "SQP"]),
    ("- 1\n- 2\n", ["kick spec", "a list", "mapping"]),
])
def test_wrong_types_are_named(tmp_path, text, words):
    out = tmp_path / "o"
    refused(run("plan", "--config", str(spec_file(tmp_path, text)), "--out", str(out)), *words)
    assert not out.exists()


def _alias_bomb(levels: int = 9) -> str:
    """A YAML list of ``levels`` anchors, each 9 aliases of the one before: 9^levels strings in ~400 bytes."""
    items = ["&a0 [" + ", ".join(["x"] * 9) + "]"]
    items += [f"&a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]" for k in range(1, levels)]
    return "[" + ", ".join(items) + "]"


def test_a_huge_value_is_named_without_expanding_it(tmp_path):
    """The refusal shows the value's head only: the full repr of 9^9 aliased strings needs gigabytes, so
    under a 1.5 GB address-space limit it is a MemoryError, not the one-line error."""
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, 1_500_000_000))

    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    proc = run("plan", "--config", str(spec_file(tmp_path, f"robot: {_alias_bomb()}\n")), env=env,
               preexec_fn=limit)
    first = refused(proc, "robot", "[['x', 'x'", "a non-empty text")
    assert len(first) < 300


@pytest.mark.parametrize("text, words", [
    ("limits: {foot_clearence_m: 0.01}\n", ["limits.foot_clearence_m", "did you mean 'foot_clearance_m'?"]),
    ("ball: {target: {x: 0.5}}\n", ["ball.target.x", "did you mean 'x_m'?"]),
    ("tf: 1.5\n", ["tf = 1.5", "did you mean 'tf_s'?"]),
])
def test_an_unknown_key_says_the_known_one_it_is_nearest(tmp_path, text, words):
    refused(run("plan", "--config", str(spec_file(tmp_path, text))), *words)
    sweep = spec_file(tmp_path, "base: 1-a\naxis: {ball.distance_m: [0.05]}\n", "sweep.yaml")
    refused(run("sweep", str(sweep), "--store", str(tmp_path / "s.sqlite")), "axis", "did you mean 'axes'?")


def test_binary_file(tmp_path):
    path = tmp_path / "spec.yaml"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00\x00binary")
    refused(run("plan", "--config", str(path)), "config", "UTF-8")
    refused(run("check", str(path)), "plan file", "UTF-8")


# ------------------------------------------------------------------ class 3
def test_settings_that_would_hang_are_refused(tmp_path, plan_file):
    refused(run("plan", "--config", str(spec_file(tmp_path, "sip: {coarse_step_s: 5}\n"))),
            "sip.coarse_step_s", "5", "tf_s / 2")
    refused(run("plan", "--config", str(spec_file(tmp_path, "sip: {verify_step_s: 1e-5}\ntf_s: 100\n"
                                                                "via_times_s: [50]\n"))),
            "sip.verify_step_s", "grid points")
    for step in ("0", "-1", "nan", "10"):
        refused(run("check", str(plan_file), "--step", step), "--step", step)


# ------------------------------------------------------------------ class 4
def test_no_success_over_a_failed_solve(tmp_path):
    out = tmp_path / "o"
    first = refused(run("plan", "--config", str(spec_file(tmp_path, "solver: {max_iterations: 1}\n")),
                        "--out", str(out)), "failed")
    assert "iteration limit" in first
    assert not out.exists() or not list(out.iterdir())


def test_a_trusted_solver_failure_is_explained(tmp_path):
    proc = run("plan", "--config", str(spec_file(tmp_path, "via_times_s: [0.6]\n")), "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    data = json.loads((tmp_path / "spec.json").read_text())
    if not data["status"].startswith(("kSolutionFound (info 1)", "kSolutionFound (SQP: optimal)")):
        assert data["success"] and any("trusted because every constraint verifies" in n for n in data["notes"])
    assert max(data["max_violation"].values()) <= 1e-6


# ------------------------------------------------------------------ class 5
def _tampered(plan_file: Path, folder: Path, edit) -> Path:
    data = json.loads(plan_file.read_text())
    edit(data)
    path = folder / "1-a.json"
    path.write_text(json.dumps(data))
    return path


TAMPERS = {
    "nan via angle": (lambda d: d["via_positions_rad"][0].__setitem__(2, math.nan), "via_positions_rad[0][2]"),
    "short via array": (lambda d: d["via_velocities_rad_s"][0].pop(), "via_velocities_rad_s"),
    "tf text": (lambda d: d.__setitem__("tf", "abc"), "tf"),
    "edited sample": (lambda d: d["samples"]["q_rad"][700].__setitem__(3, 0.5), "samples.q_rad[700][3]"),
    "samples short": (lambda d: d["samples"]["tau_nm"].pop(), "samples.tau_nm"),
    "renamed joint": (lambda d: d["joint_names"].__setitem__(0, "tail"), "joint_names"),
    "success text": (lambda d: d.__setitem__("success", "yes"), "success"),
    "impact velocity": (lambda d: d["impact"].__setitem__("velocity_m_s", [1, 2]), "impact.velocity_m_s"),
    "spec field": (lambda d: d["spec"]["sip"].__setitem__("tolerance", -1), "spec.sip.tolerance"),
    "not an object": (lambda d: d.clear(), "schema_version"),
    "held arm moved": (lambda d: d["held_joint_positions_rad"].__setitem__("left_elbow_pitch", 1.4),
                       "held_joint_positions_rad.left_elbow_pitch = 1.4"),
    "held joint added": (lambda d: d["held_joint_positions_rad"].__setitem__("tail", 0.1),
                         "held_joint_positions_rad.tail"),
}


@pytest.mark.parametrize("kind", sorted(TAMPERS))
def test_tampered_plan_refused_by_check(tmp_path, plan_file, kind):
    edit, field = TAMPERS[kind]
    refused(run("check", str(_tampered(plan_file, tmp_path, edit))), field)


def test_a_plan_without_its_optional_fields_loads(tmp_path, plan_file):
    """notes, replan, certificate and robot_sha256 have defaults: a plan without notes was a KeyError."""
    path = _tampered(plan_file, tmp_path, lambda d: [d.pop(k) for k in ("notes", "replan", "certificate")])
    proc = run("check", str(path), "--step", "0.01")
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.parametrize("verb", ["plot", "show", "simulate", "replan"])
def test_tampered_plan_refused_by_every_verb(tmp_path, plan_file, verb):
    path = _tampered(plan_file, tmp_path, TAMPERS["short via array"][0])
    out = tmp_path / "out"
    args = {"plot": ["plot", str(path), "--out", str(out)],
            "show": ["show", str(path), "--html", str(out / "x.html")],
            "simulate": ["simulate", str(path), "--out", str(out)],
            "replan": ["replan", "1-a", "--from", str(path), "--out", str(out)]}[verb]
    refused(run(*args), "via_velocities_rad_s")
    assert not out.exists()


# ------------------------------------------------------------------ class 6
def test_experiment_name_cannot_escape_out(tmp_path):
    out = tmp_path / "a" / "out"
    proc = run("plan", "--config", str(spec_file(tmp_path, "experiment: ../../escaped\n")), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    written = [p for p in tmp_path.rglob("*.json")]
    assert written and all(out in p.parents for p in written), written


def test_unwritable_outputs_refused_before_solving(tmp_path, plan_file):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    refused(run("plan", "1-a", "--out", str(blocker / "out")), "--out", "is a file")
    out = tmp_path / "out"
    refused(run("plan", "1-a", "--out", str(out), "--html", str(blocker / "x.html")), "--html")
    assert not out.exists()  # the JSON is not written before the HTML path is known to work
    refused(run("plan", "1-a", "--out", str(out), "--html", str(tmp_path)), "--html", "folder")
    refused(run("simulate", str(plan_file), "--out", str(blocker)), "--out")
    refused(run("plot", str(plan_file), "--out", str(blocker)), "--out")


# ------------------------------------------------------------------ class 7
def _interrupt_after(args: list[str], ready, env: dict | None = None) -> subprocess.CompletedProcess:
    """Run the CLI and press Ctrl-C once ``ready()`` (an event the test can see) holds."""
    proc = subprocess.Popen([sys.executable, "-m", "drakevia", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 300
    while not ready() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, ("it ended before Ctrl-C", proc.returncode, proc.communicate())
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(args, proc.returncode, out, err)


@pytest.mark.slow
def test_ctrl_c_during_a_solve(tmp_path):
    """Ctrl-C is pressed while the planner's solver runs: seen by the solver's print file, which the
    planner makes in TMPDIR just before each solve and removes after it (a fixed 8 s delay fell before
    the solve on a loaded machine, in the imports or the standing posture)."""
    out = tmp_path / "o"
    out.mkdir()
    (out / "slow.json").write_text("old")
    spec = spec_file(tmp_path, "solver: {name: ipopt}\nexperiment: slow\n")  # Ipopt: 10 s and more
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = _interrupt_after(["plan", "--config", str(spec), "--out", str(out)],
                            lambda: any(tmp.glob("drakevia_solver_*")), env={**os.environ, "TMPDIR": str(tmp)})
    refused(proc, "interrupted", code=130)
    assert len(proc.stderr.strip().splitlines()) == 1
    assert snapshot(out) == {"slow.json": b"old"}  # unchanged, and no temporary file left


@pytest.mark.slow
def test_ctrl_c_during_table1(tmp_path):
    out = tmp_path / "t"
    out.mkdir()
    (out / "table1.md").write_text("an old table")
    proc = _interrupt_after(["table1", "--out", str(out)], lambda: (out / "1-b.json").exists())
    refused(proc, "interrupted", code=130)
    table = (out / "table1.md").read_text()
    assert "INCOMPLETE" in table and "| 1-a | ground" in table and "not run (interrupted)" in table
    for path in out.glob("*.json"):
        assert run("check", str(path), "--step", "0.01").returncode in (0, 1)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


# ------------------------------------------------------------------ class 8
def _copy_checkout(dest: Path) -> Path:
    for part in ("drakevia", "models"):
        shutil.copytree(ROOT / part, dest / part, ignore=shutil.ignore_patterns("__pycache__"))
    return dest


@pytest.mark.slow
def test_plans_are_portable(tmp_path):
    a = _copy_checkout(tmp_path / "a" / "checkout")
    work = tmp_path / "a" / "work"
    robot = work / "robot"
    robot.mkdir(parents=True)
    for name in ("minibot_robot.yaml", "minibot.urdf"):
        shutil.copy(ROOT / "tests" / "models" / name, robot / name)
    # A relative robot path is read from the spec's folder, not the working directory.
    spec_file(work, "robot: robot/minibot_robot.yaml\nball: {distance_m: 0.08, height_m: 0.04}\n"
                    "impact: {contact: toe}\nlimits: {ball_clearance: false}\n"  # minibot has no sole box
                    "experiment: mini\n")
    env = {**os.environ, "PYTHONPATH": str(a)}
    assert run("plan", "1-a", "--out", str(work), env=env, cwd=tmp_path).returncode == 0
    assert run("plan", "--config", str(work / "spec.yaml"), "--out", str(work), env=env,
               cwd=tmp_path).returncode == 0
    # Move the checkout and the plans (with the robot beside them) elsewhere.
    b = tmp_path / "b"
    b.mkdir()
    shutil.move(str(tmp_path / "a" / "checkout"), str(b / "checkout"))
    shutil.move(str(work), str(b / "plans"))
    shutil.rmtree(tmp_path / "a")
    env = {**os.environ, "PYTHONPATH": str(b / "checkout")}
    plans = b / "plans"
    for name in ("1-a", "mini"):
        path = str(plans / f"{name}.json")
        assert run("check", path, "--step", "0.001", env=env, cwd=b).returncode == 0
        assert run("show", path, "--html", str(b / f"{name}.html"), env=env, cwd=b).returncode == 0
    sim = run("simulate", str(plans / "1-a.json"), "--out", str(b), env=env, cwd=b)
    assert sim.returncode == 0, sim.stderr
    re = run("replan", "1-a", "--from", str(plans / "1-a.json"), "--out", str(b), env=env, cwd=b)
    assert re.returncode == 0, re.stderr
    # An edited robot config is no longer the robot the plan was made for.
    (plans / "robot" / "minibot_robot.yaml").write_text((plans / "robot" / "minibot_robot.yaml").read_text()
                                                         + "\n# edited\n")
    refused(run("check", str(plans / "mini.json"), env=env, cwd=b), "robot_config", "SHA-256")


# ------------------------------------------------------------------ class 9
def test_failure_message_leads_with_the_cause(ground, model):
    """A kick whose toe misses its pose fails for that reason first, before any row's excess (the rows
    within tolerance are not listed)."""
    import dataclasses

    from drakevia import prepare_problem

    cons = prepare_problem(ground.kick_spec(), model).cons
    viol = cons.verify(ground.x(), np.asarray(ground.samples["t_s"])).grid_violation
    viol[700, cons.row_names.index("torque left_ankle_pitch")] = 0.02  # a row beyond tolerance, too
    missed = dataclasses.replace(ground, success=False, impact={**ground.impact, "position_error_m": 2e-3})
    text = str(missed.failure_error(cons, viol))
    first = text.splitlines()[0]
    assert first.startswith("planning 1-a failed: toe position at impact off target by 0.002 m"), text
    assert "left_ankle_pitch exceeded by 0.02 N m" in text
    for line in text.splitlines()[1:]:  # nothing within tolerance is listed
        assert "e-07" not in line and "e-1" not in line, line


def test_limits_broken_at_rest_are_refused_before_solving(tmp_path):
    """From rest to rest, the rows at t = 0 and tf are the same for every X: a torque fraction below
    what standing needs (0.84 of left_hip_roll's limit on HOAP-3) searched for minutes and failed."""
    out = tmp_path / "o"
    proc = run("plan", "--config", str(spec_file(tmp_path, "limits: {torque_fraction: 0.2}\n")), "--out", str(out))
    first = refused(proc, "limits.torque_fraction = 0.2", "at least 0.837", "left_hip_roll")
    assert len(proc.stderr.strip().splitlines()) == 1, first
    assert not out.exists()


def test_a_failure_at_the_loops_budget_says_so_first(tmp_path):
    """Stopped by sip.max_rounds (or solver.time_limit_s), the failure led with a torque row as if the
    limits could not be met."""
    out = tmp_path / "o"
    first = refused(run("plan", "--config", str(spec_file(tmp_path, "sip: {max_rounds: 1}\n")), "--out", str(out)),
                    "failed")
    assert "failed: the SIP loop stopped at sip.max_rounds = 1 round, with " in first, first
    assert not out.exists() or not list(out.iterdir())


def test_progress_on_a_terminal_only(tmp_path):
    main, secondary = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "drakevia", "plan", "1-c", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=secondary, text=True)
    os.close(secondary)
    chunks = []
    while True:
        try:
            data = os.read(main, 4096)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    proc.communicate(timeout=300)
    os.close(main)
    assert proc.returncode == 0
    assert "SIP round 1" in b"".join(chunks).decode()
    quiet = run("plan", "1-c", "--out", str(tmp_path))
    assert quiet.returncode == 0 and "SIP round 1:" not in quiet.stderr + quiet.stdout


# ------------------------------------------------------------------ class 10
def test_empty_spec_is_refused(tmp_path):
    refused(run("plan", "--config", str(spec_file(tmp_path, "# nothing here\n"))), "config", "empty")


def test_replan_case_must_match_the_plan(tmp_path, plan_file):
    out = tmp_path / "o"
    refused(run("replan", "2-b'", "--from", str(plan_file), "--out", str(out)), "experiment", "2-b'", "1-a")
    assert not out.exists()


@pytest.mark.parametrize("edit, word", [
    (lambda t: t.replace("held_joint_positions_rad:", "held_joint_positions_rad:\n  no_such_joint: 0.1"),
     "no_such_joint"),
    (lambda t: t.replace("kicking_toe_frame: ", "kicking_toe_frame: nowhere_frame #"), "nowhere_frame"),
])
def test_wrong_robot_config_refused(tmp_path, edit, word):
    src = ROOT / "models" / "hoap3_urdf"
    text = (src / "hoap3_robot.yaml").read_text()
    cfg = tmp_path / "robot.yaml"
    cfg.write_text(edit(text).replace("urdf: ", f"urdf: {src}/"))
    refused(run("info", "--robot", str(cfg)), word)


# ------------------------------------------------------------------ class 11
def test_a_key_given_twice_is_refused(tmp_path, plan_file):
    """YAML and JSON parsers keep the last of two equal keys: 'limits' twice planned the second's
    clearance; a plan's 'success' twice read the later value."""
    text = "limits: {foot_clearance_m: 0.004}\nlimits: {foot_clearance_m: 0.002}\n"
    out = tmp_path / "o"
    refused(run("plan", "--config", str(spec_file(tmp_path, text)), "--out", str(out)),
            "config", "'limits' is given twice", "line 1", "line 2")
    assert not out.exists()
    raw = plan_file.read_text()
    assert raw.endswith("}")
    twice = tmp_path / "twice.json"
    twice.write_text(raw[:-1] + ',"success":false}')
    refused(run("check", str(twice)), "plan file", "'success' is given twice")


def test_a_sweep_file_is_read_like_a_spec_file(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_bytes(b"\xff\xfe\x00binary")
    store = tmp_path / "s.sqlite"
    refused(run("sweep", str(sweep), "--store", str(store)), "sweep file", "UTF-8")
    assert not store.exists()


def test_a_sweep_too_large_to_expand_is_refused(tmp_path):
    """Every case is expanded and validated before anything runs: num 10^9 (or a product of 8 10^9)
    ran out of memory doing it (here: a MemoryError under a 1.5 GB address-space limit)."""
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, 1_500_000_000))

    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    store = tmp_path / "s.sqlite"
    for axes, words in (("{ball.distance_m: {from: 0.03, to: 0.12, num: 1000000000}}", ["num", "1000000000"]),
                        ("{ball.distance_m: {from: 0.03, to: 0.12, num: 3000}, ball.lateral_m: {from: -0.1, "
                         "to: -0.05, num: 3000}}", ["axes", "3000 x 3000", "at most"])):
        sweep = spec_file(tmp_path, f"base: 1-a\naxes: {axes}\n", "sweep.yaml")
        refused(run("sweep", str(sweep), "--store", str(store), env=env, preexec_fn=limit), *words)
    assert not store.exists()


def test_a_sweep_cluster_or_store_that_cannot_work_is_refused_first(tmp_path):
    sweep = spec_file(tmp_path, "base: 1-a\naxes: {ball.distance_m: [0.05]}\n", "sweep.yaml")
    refused(run("sweep", str(sweep), "--store", str(tmp_path / "s.sqlite"), "--scheduler", "garbage",
                "--connect-timeout", "2"), "--scheduler", "'garbage'", "missing port")
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    refused(run("sweep", str(sweep), "--store", str(blocker / "s.sqlite")), "--store", "is a file")
    refused(run("sweep", str(sweep), "--store", str(tmp_path / "new") + os.sep), "--store", "a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "sweep.yaml"]


# ------------------------------------------------------------------ class 12
@pytest.mark.parametrize("text, words", [
    ("limits: {impact_clearance_m: 0.01}\n", ["limits.impact_clearance_m", "0.01", "limits.foot_clearance_m = 0.005"]),
    ("limits: {clearance_ramp_s: 50}\n", ["limits.clearance_ramp_s", "50", "at most", "0.65 s"]),
    ("limits: {clearance_rest_s: 0.3, clearance_ramp_s: 0.5}\n", ["limits.clearance_ramp_s", "0.45 s"]),
    ("via_times_s: [0.35]\n", ["limits.impact_clearance_s", "0.1", "at most 0.05 s", "t_via = 0.35 s"]),
    ("limits: {follow_through_s: 0.9}\n", ["limits.follow_through_s", "0.9", "tf_s - t_via = 0.7 s"]),
])
def test_clearance_times_that_do_not_fit_the_motion_are_refused(tmp_path, text, words):
    """They were shortened to fit without a word (a 50 s ramp planned with 0.65 s ramps, a 10 mm impact
    clearance with 5 mm, a 0.9 s follow-through cut at tf), so the plan's spec said what was not enforced."""
    out = tmp_path / "o"
    refused(run("plan", "--config", str(spec_file(tmp_path, text)), "--out", str(out)), *words)
    assert not out.exists()
    sweep = spec_file(tmp_path, "base: {limits: {clearance_ramp_s: 0.2}}\naxes: {limits.clearance_ramp_s: [0.2, 5]}\n",
                      "sweep.yaml")
    refused(run("sweep", str(sweep), "--store", str(tmp_path / "s.sqlite")), "case 1", "limits.clearance_ramp_s")
    assert not (tmp_path / "s.sqlite").exists()


# ------------------------------------------------------------------ class 13
def test_an_empty_value_is_not_the_option_left_out(tmp_path, plan_file):
    """``--robot ""`` planned HOAP-3, ``--from ""`` planned the source anew, ``--ball-shift ""`` ran a
    plain simulation: each empty value was read as no value."""
    out = tmp_path / "o"
    refused(run("plan", "1-a", "--robot", "", "--out", str(out)), "argument --robot", "an empty value")
    refused(run("replan", "1-a", "--from", "", "--out", str(out)), "argument --from", "an empty value")
    refused(run("simulate", str(plan_file), "--ball-shift", " ", "--out", str(out)), "argument --ball-shift")
    assert not out.exists()


def test_an_option_that_would_be_ignored_is_refused(tmp_path, plan_file):
    out = tmp_path / "o"
    refused(run("replan", "1-a", "--from", str(plan_file), "--robot", "g1", "--out", str(out)),
            "--robot", "'g1'", "no --robot with --from")
    refused(run("simulate", str(plan_file), "--ball-shift", "0.01,0@0.3", "--ball-shift", "0.02,0@0.5",
                "--out", str(out)), "--ball-shift", "one shift")
    refused(run("plan", "1-a", "--param", "bspline", "--html", str(tmp_path / "x.html"), "--out", str(out)),
            "--html", "no --html with --param bspline")
    refused(run("plan", "1-a", "--control-points", "8", "--out", str(out)), "--control-points", "bspline")
    assert not out.exists()


def test_a_ball_shift_outside_the_motion_is_refused(tmp_path, plan_file):
    """After tf the run may end before the shift: no event, and a report of a re-plan that never was."""
    out = tmp_path / "o"
    for text in ("0.01,0@5", "0.01,0@0", "nan,0@0.5"):
        refused(run("simulate", str(plan_file), "--ball-shift", text, "--out", str(out)), "--ball-shift", text)
    assert not out.exists()


def test_a_warning_does_not_come_before_the_error(tmp_path):
    """A ball 2 m high: the scale warning went first, then the refusal (two lines). The ball of 2 m
    radius overlaps the standing foot, which no X can change (planning.rest_ends)."""
    proc = run("plan", "--config", str(spec_file(tmp_path, "ball: {height_m: 2.0}\n")), "--out", str(tmp_path / "o"))
    first = refused(proc, "infeasible for every X", "foot-ball is 0.0109 m beyond its limit",
                    "warning: ball radius 2.000 m is out of scale")
    assert first.startswith("drakevia: error:") and len(proc.stderr.strip().splitlines()) == 1


def test_an_output_file_that_is_a_folder_is_refused_before_any_work(tmp_path, plan_file):
    """It was found when the finished plan (or simulation) was renamed into place, and the error
    named the temporary file."""
    out = tmp_path / "o"
    (out / "1-a.json").mkdir(parents=True)
    (out / "1-a.sim.json").mkdir()
    refused(run("plan", "1-a", "--out", str(out)), "--out", "1-a.json", "a file path (this is a folder)")
    refused(run("simulate", str(plan_file), "--out", str(out)), "--out", "1-a.sim.json", "this is a folder")
    refused(run("table1", "--out", str(out)), "--out", "1-a.json")
    assert sorted(p.name for p in out.iterdir()) == ["1-a.json", "1-a.sim.json"]  # no temporary left


def test_a_plans_source_name_is_not_a_path(tmp_path, plan_file):
    """A re-plan's source is looked up beside it by its saved name: replan.of 'a/b' was a ValueError."""
    path = _tampered(plan_file, tmp_path, lambda d: d.__setitem__(
        "replan", {"of": "../a/b", "scale": 0.5, "original_velocity_m_s": [2.0, 0.0, 0.0]}))
    proc = run("plot", str(path), "--out", str(tmp_path / "fig"))
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert (tmp_path / "fig" / "joints.png").is_file()


# ------------------------------------------------------------------ class 14
@pytest.mark.parametrize("edit, field", [
    (lambda d: d["executed"].__setitem__("impact_index", math.nan), "executed.impact_index"),
    (lambda d: d["executed"]["start_positions_rad"].pop(), "executed.start_positions_rad"),
    (lambda d: d.__setitem__("t0_s", 1.4), "t_via[0]"),
    (lambda d: d.pop("executed"), "missing fields ['executed']"),
])
def test_a_tampered_two_piece_plan_is_refused_by_its_own_fields(tmp_path, joined_file, edit, field):
    """A schema 2 plan's executed piece and switch were checked only as far as building the trajectory
    went: a NaN impact_index was a ValueError traceback, a short array was named 'end_pos.shape'."""
    data = json.loads(joined_file.read_text())
    edit(data)
    path = tmp_path / joined_file.name
    path.write_text(json.dumps(data))
    refused(run("check", str(path)), field)
    refused(run("certify", str(path)), field)


# ------------------------------------------------------------------ class 15
def test_a_goal_setting_that_would_be_ignored_is_refused(tmp_path):
    """A sweep plans each case's strongest kick, so a ball.target in it was planned without a word; with
    a launch (or target) the aim sets the direction, so impact.direction_deg was overridden unsaid."""
    sweep = spec_file(tmp_path, "base: {ball: {target: {x_m: 1.0}}}\naxes: {ball.distance_m: [0.05]}\n",
                      "sweep.yaml")
    refused(run("sweep", str(sweep), "--store", str(tmp_path / "s.sqlite")), "ball.target", "none in a sweep")
    spec = spec_file(tmp_path, "impact: {direction_deg: 30}\nball: {launch: {speed_m_s: 1.0}}\n")
    refused(run("plan", "--config", str(spec), "--out", str(tmp_path / "o")),
            "impact.direction_deg", "30", "the goal sets the kick direction")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.yaml", "sweep.yaml"]


# ------------------------------------------------------------------ class 16
@pytest.mark.parametrize("option, words", [
    ("{'Max iterations': 100}", ["solver.options['Max iterations']", "did you mean 'Major iterations limit'?"]),
    ("{'Major iterations limit': abc}", ["solver.options['Major iterations limit']", "'abc'", "a whole number"]),
    ("{Maximize: 1}", ["solver.options['Maximize']", "changes the problem"]),
])
def test_a_snopt_option_it_would_misread_is_refused(tmp_path, option, words):
    """SNOPT matches an option line loosely and Drake passes it on: 'Max iterations' read as 'Maximize'
    (the cost maximised), 'abc' as an iteration limit of 0 (a failed plan blamed on a torque row)."""
    refused(run("plan", "--config", str(spec_file(tmp_path, f"solver: {{name: snopt, options: {option}}}\n")),
                "--out", str(tmp_path / "o")), *words)
    assert not (tmp_path / "o").exists()


def test_a_replan_shift_is_refused_by_the_flag_that_gave_it(tmp_path, plan_file):
    """--ball-dx -0.9 was refused as 'ball.distance_m = -0.835', a field the user never wrote."""
    out = tmp_path / "o"
    refused(run("replan", "1-a", "--from", str(plan_file), "--at", "0.3", "--ball-dx", "-0.9", "--out", str(out)),
            "--ball-dx = -0.9", "ball.distance_m would be -0.835")
    refused(run("replan", "1-a", "--from", str(plan_file), "--at", "5", "--out", str(out)), "--at = 5.0", "(0, 1.5)")
    assert not out.exists() or not list(out.iterdir())


# ------------------------------------------------------------------ round 2: class 17
def test_an_output_that_is_a_device_or_fifo_is_refused(tmp_path, plan_file):
    """The rename into place replaced whatever was at the path: ``--html /dev/full`` (as root) put a
    regular file where the device was and reported success; a FIFO became a file."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    refused(run("show", str(plan_file), "--html", str(fifo)), "--html", "a regular file path", "a FIFO")
    refused(run("plan", "1-a", "--out", str(tmp_path / "o"), "--html", str(fifo)), "--html", "a FIFO")
    assert fifo.is_fifo() and not (tmp_path / "o").exists()


# ------------------------------------------------------------------ class 18
def test_an_output_path_with_a_control_character_is_refused(tmp_path, plan_file):
    """``--out $'a\\nb'`` made a folder with a newline in its name, and 'wrote PATH' took two lines."""
    refused(run("plan", "1-a", "--out", str(tmp_path / "new\nline")), "--out", "'", "control characters")
    refused(run("show", str(plan_file), "--html", str(tmp_path / "a\tb.html")), "--html", "control characters")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ class 19
def test_an_output_over_an_input_file_is_refused(tmp_path, plan_file):
    """``show plan.json --html plan.json`` replaced the plan by its HTML; ``plan --config o/spec.json
    --out o`` would replace the spec by the plan."""
    plan = tmp_path / "1-a.json"
    shutil.copy(plan_file, plan)
    spec = tmp_path / "spec.json"
    spec.write_text('{"limits": {"torque_fraction": 1.0}}')
    before = snapshot(tmp_path)
    refused(run("show", str(plan), "--html", str(tmp_path / "." / "1-a.json")), "--html", "the command's input")
    refused(run("plan", "--config", str(spec), "--out", str(tmp_path)), "--out", "spec.json", "the command's input")
    refused(run("simulate", str(plan), "--html", str(plan), "--out", str(tmp_path / "s")), "--html", "input")
    assert snapshot(tmp_path) == before


# ------------------------------------------------------------------ class 20
def test_an_option_given_twice_is_refused(tmp_path, plan_file):
    """argparse keeps the last of two values: ``--step 0.01 --step 0.02`` checked on 0.02 and
    ``--out a --out b`` wrote to b, the first of each ignored without a word."""
    refused(run("check", str(plan_file), "--step", "0.01", "--st", "0.02"), "argument --step", "given twice",
            "0.01", "0.02")
    refused(run("plan", "1-a", "--out", str(tmp_path / "a"), "--out", str(tmp_path / "b")), "--out", "given twice")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ class 21
def test_a_robot_config_name_with_a_control_character_is_refused(tmp_path):
    """A robot or frame name is printed in messages and output lines: ``name: "a\\nb"`` split
    ``drakevia info``'s first line in two (and an escape sequence reached the terminal)."""
    src = ROOT / "models" / "hoap3_urdf"
    text = (src / "hoap3_robot.yaml").read_text().replace("urdf: ", f"urdf: {src}/")
    cfg = tmp_path / "robot.yaml"
    cfg.write_text(text.replace("name: hoap3", 'name: "a\\nb"'))
    refused(run("info", "--robot", str(cfg)), "name", "'a\\nb'", "without control characters")
    cfg.write_text(text.replace("kicking_toe_frame: right_toe", 'kicking_toe_frame: "right_toe\\e[2J"'))
    refused(run("info", "--robot", str(cfg)), "kicking_toe_frame", "control characters")


# ------------------------------------------------------------------ class 22
def test_a_robot_config_that_is_not_a_mapping_is_not_echoed(tmp_path, plan_file):
    """A plan's robot_config may name any file: a text file (a YAML scalar) was refused with its
    content as the value, so 'drakevia check' printed the head of /etc/passwd."""
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:secret-token-1234\n")
    refused(run("info", "--robot", str(secret)), "robot config secret.txt", "a string", "a mapping")
    path = _tampered(plan_file, tmp_path, lambda d: d.__setitem__("robot_config", str(secret)))
    proc = run("check", str(path))
    refused(proc, "robot config")
    assert "secret-token" not in proc.stderr + proc.stdout


# ------------------------------------------------------------------ class 23
def test_a_command_line_error_points_at_the_verbs_help(tmp_path):
    """An extra argument was reported by the top-level parser: 'see drakevia drakevia --help'."""
    first = refused(run("plan", "1-a", "1-b", "--out", str(tmp_path / "o")), "unrecognized arguments: 1-b")
    assert first.endswith("(see drakevia plan --help)"), first
    assert refused(run("nosuch")).endswith("(see drakevia --help)")


# ------------------------------------------------------------------ class 24
def test_a_mistyped_name_on_the_command_line_says_the_nearest(tmp_path):
    """Verbs, choices and case names were listed without the one meant, unlike a spec's keys."""
    refused(run("plna", "1-a"), "invalid choice: 'plna'", "did you mean 'plan'?")
    refused(run("plan", "1-a", "--solver", "snpot"), "--solver", "did you mean 'snopt'?")
    refused(run("plan", "2-aa", "--out", str(tmp_path / "o")), "experiment", "'2-aa'", "did you mean '2-a'?")
    refused(run("compare", "--cases", "1-a,1-bb", "--out", str(tmp_path / "o")), "--cases", "did you mean '1-b'?")
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------ class 25
def test_a_refused_path_in_a_deep_folder_shows_its_file_name(tmp_path, plan_file):
    """The value shown was cut at its end: in a deep folder (a 150-character temporary directory) the
    message said ``--out = '/tmp/.../dddd...`` and the file it was about was cut away."""
    deep = tmp_path / ("d" * 150)
    (deep / "1-a.json").mkdir(parents=True)
    first = refused(run("plan", "1-a", "--out", str(deep)), "--out", "1-a.json' is invalid", "this is a folder")
    assert len(first) < 200, first
    refused(run("plan", "--config", str(deep / "my_kick.yaml")), "config", "my_kick.yaml' is invalid", "an existing")
    refused(run("show", str(plan_file), "--html", str(deep / "1-a.json")), "--html", "1-a.json' is invalid")
    assert sorted(p.name for p in deep.iterdir()) == ["1-a.json"]


# ------------------------------------------------------------------ class 24
def test_a_plan_pointed_at_another_robot_is_refused_in_one_short_line(tmp_path, plan_file):
    """A HOAP-3 plan whose robot_config names G1's was refused with all of G1's joints in the line."""
    import drakevia.robots

    g1 = Path(drakevia.robots.__file__).parent / "g1.yaml"
    path = _tampered(plan_file, tmp_path, lambda d: d.__setitem__("robot_config", str(g1)))
    line = refused(run("check", str(path)), "joint_names", "differ first at [0]")
    assert len(line) < 400, line
