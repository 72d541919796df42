"""Capability sweeps on Dask: same rows as planning one by one, a real scheduler and worker,
SIGKILL and resume, clear errors that leave the store alone, and the maps."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SMALL = {  # 6 plans: 4 that plan, 2 out of reach (a failed case is a row), and a re-plan stage
    "base": {"experiment": "1-a"},
    "axes": {"ball.distance_m": [0.05, 0.08, 0.5],
             "impact.kind": {"values": ["ground", "air"],
                             "with": {"impact.foot_angle_deg": [0, 45], "impact.contact_angle_deg": [0, 45]}}},
    "replan": {"scale": [0.5]},
}
COMPARED = ("key", "stage", "scale", "kind", "success", "vx", "vy", "vz", "objective", "cost", "sip_rounds",
            "status", "reason", "ball.distance_m", "impact.kind")


def cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drakevia", *args], capture_output=True, text=True,
                          timeout=timeout, check=False)


def write(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def rows(store: Path) -> dict[str, dict]:
    from drakevia.sweep import load

    frame = load(store)
    return {r["key"]: r for r in frame.to_dict("records")}


def same_rows(a: dict[str, dict], b: dict[str, dict]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        for col in COMPARED:
            x, y = a[key][col], b[key][col]
            if isinstance(x, float) and not (np.isnan(x) and np.isnan(y)):
                assert x == pytest.approx(y, rel=1e-7, abs=1e-9), (key, col)
            elif not (isinstance(x, float) and np.isnan(x)):
                assert x == y, (key, col)


def fingerprint(path: Path) -> str | None:
    """The database file and its write-ahead log (a reader may create the empty -wal and the -shm index)."""
    if not path.exists():
        return None
    wal = path.with_name(path.name + "-wal")
    return hashlib.sha256(path.read_bytes() + (wal.read_bytes() if wal.exists() else b"")).hexdigest()


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The small sweep through an embedded LocalCluster of 2 single-threaded worker processes."""
    tmp = tmp_path_factory.mktemp("sweep")
    sweep = write(tmp / "small.yaml", SMALL)
    store = tmp / "local.sqlite"
    proc = cli("sweep", str(sweep), "--store", str(store), "--workers", "2", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    return sweep, store, proc


# --------------------------------------------------------------- the engine's results
@pytest.mark.slow
def test_local_cluster_rows_equal_planning_one_by_one(local_run):
    from drakevia import KickSpec, load_model, plan, replan
    from drakevia.errors import UnreachableError
    from drakevia.sweep import SweepSpec, expand, load_plan

    sweep, store, proc = local_run
    got = rows(store)
    cases = expand(SweepSpec.load(sweep))
    assert len(got) == 12 and len(cases) == 6 and "12 computed" in proc.stdout
    model = load_model()
    for case in cases:
        row = got[case.key]
        assert row["ball.distance_m"] == case.inputs["ball.distance_m"] and row["kind"] == case.inputs["impact.kind"]
        if case.inputs["ball.distance_m"] == 0.5:  # out of reach: a row with the reason, and the re-plan skipped
            with pytest.raises(UnreachableError):
                plan(KickSpec.from_dict(case.spec), model, raise_on_failure=False)
            assert not row["success"] and row["status"] == "UnreachableError" and "out of reach" in row["reason"]
            assert got[case.replans[0].key]["status"] == "skipped"
            continue
        alone = plan(KickSpec.from_dict(case.spec), model, raise_on_failure=False)
        assert row["success"] == alone.success and row["sip_rounds"] == alone.sip_rounds
        assert [row["vx"], row["vy"], row["vz"]] == pytest.approx(alone.impact_velocity_m_s.tolist(), abs=1e-9)
        stored = load_plan(store, case.key)
        assert np.allclose(stored.x(), alone.x(), atol=1e-9)
        v = alone.impact_velocity_m_s
        expected = v[0] if row["kind"] == "ground" else 2 * v[0] * v[2] / 9.81  # Eq. 23 / 24
        assert row["objective"] == pytest.approx(expected, rel=1e-12)
        if alone.success:
            half = replan(alone, scale=0.5, model=model, raise_on_failure=False)
            rp = got[case.replans[0].key]
            assert rp["success"] == half.success and rp["parent"] == case.key and rp["scale"] == 0.5
            assert rp["vx"] == pytest.approx(half.impact_velocity_m_s[0], abs=1e-9)
            if half.success:  # Eq. 10: half the impact velocity, the via-point angles kept
                assert rp["vx"] == pytest.approx(0.5 * v[0], abs=1e-6)
                assert np.allclose(load_plan(store, rp["key"]).via_positions_rad, alone.via_positions_rad)


@pytest.mark.slow
def test_rerun_computes_nothing_and_maps(local_run, tmp_path):
    sweep, store, _ = local_run
    before = rows(store)
    again = cli("sweep", str(sweep), "--store", str(store), "--no-progress")
    assert again.returncode == 0 and "nothing to compute" in again.stdout, again.stdout + again.stderr
    same_rows(before, rows(store))
    out = tmp_path / "map"
    proc = cli("map", str(store), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["capability.png", "plan_time.png", "summary.md"]
    summary = (out / "summary.md").read_text()
    assert "6 plans and 6 re-plans" in summary and "UnreachableError" in summary
    # the boundary: d = 50 cm is out of reach for both kinds
    feasible = {r["kind"]: r["ball.distance_m"] for r in before.values() if r["stage"] == "plan" and r["success"]}
    assert all(d < 0.5 for d in feasible.values())
    assert "feasible for ball.distance_m in 5 cm" in summary


# ----------------------------------------------------------- a real Dask cluster
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=20)


@pytest.mark.slow
def test_the_cluster_path_for_real(local_run, tmp_path):
    """`dask scheduler` and `dask worker` processes on 127.0.0.1, the sweep through --scheduler.

    ``--wait-workers 2``: on a loaded machine the second worker process may join seconds after
    the first; the sweep waits for both (up to --connect-timeout) before it submits."""
    sweep, local_store, _ = local_run
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "dask"]  # the `dask` command of this interpreter
    log = (tmp_path / "dask.log").open("w")
    scheduler = subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                                 stdout=log, stderr=subprocess.STDOUT)
    worker = None
    try:
        worker = subprocess.Popen([*dask, "worker", address, "--nthreads", "1",
                                   "--nworkers", "2", "--no-dashboard", "--host", "127.0.0.1"],
                                  stdout=log, stderr=subprocess.STDOUT, env=os.environ.copy())
        store = tmp_path / "cluster.sqlite"
        proc = cli("sweep", str(sweep), "--store", str(store), "--scheduler", address, "--no-progress",
                   "--wait-workers", "2", "--connect-timeout", "300", timeout=720)
        assert proc.returncode == 0, proc.stderr + (tmp_path / "dask.log").read_text()[-3000:]
        assert "on 2 worker threads (2 worker processes ran cases)" in proc.stdout, proc.stdout
        same_rows(rows(local_store), rows(store))
        workers = {r["worker"] for r in rows(store).values() if r["status"] != "skipped"}
        assert len(workers) == 2 and all(w.split(":")[1] != str(os.getpid()) for w in workers)
    finally:
        for p in (worker, scheduler):
            if p is not None:
                _stop(p)
        log.close()
    assert scheduler.returncode is not None and worker.returncode is not None


# ------------------------------------------------------------------ crash and resume
def _count(store: Path) -> int:
    try:
        con = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
        try:
            return con.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def _children(pid: int) -> list[int]:
    import psutil

    return [c.pid for c in psutil.Process(pid).children(recursive=True)]


@pytest.mark.slow
def test_sigkill_part_way_then_resume(tmp_path):
    import psutil

    from drakevia.sweep import SweepSpec, expand

    sweep = write(tmp_path / "crash.yaml", {"base": {"experiment": "1-c"},
                                            "axes": {"ball.distance_m": [0.04, 0.05, 0.06, 0.07, 0.08, 0.09]},
                                            "keep_samples": False})
    store = tmp_path / "crash.sqlite"
    proc = subprocess.Popen([sys.executable, "-m", "drakevia", "sweep", str(sweep), "--store", str(store),
                             "--workers", "1", "--chunk", "1", "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 300
    while _count(store) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    children = _children(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    # the LocalCluster's nanny and worker notice their parent is gone and exit
    _, alive = psutil.wait_procs([psutil.Process(p) for p in children if psutil.pid_exists(p)], timeout=60)
    for p in alive:
        p.kill()
    assert not alive, f"worker processes outlived the killed client: {alive}"
    first = rows(store)
    assert 2 <= len(first) < 6
    with sqlite3.connect(store) as con:  # the killed run left a valid database
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    # the rerun: SIGKILL its worker process part-way too; Dask reruns the lost task on the restarted worker
    again = subprocess.Popen([sys.executable, "-m", "drakevia", "sweep", str(sweep), "--store", str(store),
                              "--workers", "1", "--chunk", "1", "--no-progress"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while _count(store) < len(first) + 1 and again.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert again.poll() is None, "the rerun ended before its worker could be killed"
    new = [r for k, r in rows(store).items() if k not in first]
    victim = int(new[0]["worker"].split(":")[1])
    assert victim in _children(again.pid)
    os.kill(victim, signal.SIGKILL)
    out, err = again.communicate(timeout=400)
    assert again.returncode == 0, err
    assert f"{len(first)} already stored, {6 - len(first)} computed" in out
    final = rows(store)
    keys = [c.key for c in expand(SweepSpec.load(sweep))]
    assert sorted(final) == sorted(keys)
    with sqlite3.connect(store) as con:
        assert con.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM results").fetchone() == (6, 6)
    for key, row in first.items():  # finished rows unchanged by the rerun
        assert final[key]["finished_at"] == row["finished_at"] and final[key]["vx"] == row["vx"]
    resumed = {r["worker"] for k, r in final.items() if k not in first}
    assert len(resumed) == 2 and f"{socket.gethostname()}:{victim}" in resumed  # the killed worker, restarted


# ------------------------------------------------------------------ bad input
def _clean_failure(proc: subprocess.CompletedProcess, *patterns: str) -> None:
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.startswith("drakevia: error:"), proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    for pattern in patterns:
        assert pattern in proc.stderr, proc.stderr


def _other_store(path: Path) -> None:
    """A store holding another sweep's (made-up) row, made without planning."""
    from drakevia.sweep.store import Store

    store = Store.open(path, "0123456789abcdef", {"base": {}}, ["ball.distance_m"])
    store.add([{"key": "k" * 64, "case_index": 0, "stage": "plan", "inputs": {"ball.distance_m": 0.05},
                "success": False, "status": "test", "reason": "made up", "wall_s": 0.0}], "0123456789abcdef")
    store.close()


@pytest.mark.parametrize("name, sweep, patterns", [
    ("unknown_axis", {"base": "1-a", "axes": {"ball.distanc_m": [0.05]}}, ["axes.ball.distanc_m", "ball.distance_m"]),
    ("rejected_value", {"base": "1-a", "axes": {"ball.distance_m": [0.05, -0.01]}},
     ["case 1 (ball.distance_m=-0.01)", "ball.distance_m = -0.01", "[0, 2]"]),
    ("rejected_kind", {"base": "1-a", "axes": {"impact.kind": ["ground", "lob"]}},
     ["case 1 (impact.kind='lob')", "'ground', 'air'"]),
    ("empty_axis", {"base": "1-a", "axes": {"ball.distance_m": []}}, ["axes", "at least one case"]),
    ("empty_range", {"base": "1-a", "axes": {"ball.distance_m": {"from": 0.03, "to": 0.1, "num": 0}}},
     ["at least one case"]),
    ("no_axes", {"base": "1-a"}, ["axes = None"]),
    ("empty_cases", {"base": "1-a", "cases": []}, ["cases", "at least one case"]),
    ("bad_scale", {"base": "1-a", "axes": {"ball.distance_m": [0.05]}, "replan": {"scale": [0.5, 3]}},
     ["replan.scale[1] = 3"]),
    ("unknown_key", {"base": "1-a", "axis": {}}, ["axis", "a sweep key"]),
])
@pytest.mark.parametrize("store_kind", ["none", "other"])
def test_bad_input_is_one_clear_line_and_no_store_change(tmp_path, name, sweep, patterns, store_kind):
    store = tmp_path / "s.sqlite"
    if store_kind == "other":
        _other_store(store)
    before = fingerprint(store)
    proc = cli("sweep", str(write(tmp_path / f"{name}.yaml", sweep)), "--store", str(store), timeout=120)
    _clean_failure(proc, *patterns)
    assert fingerprint(store) == before


def test_a_store_of_another_sweep_is_refused_unless_appending(tmp_path):
    store = tmp_path / "s.sqlite"
    _other_store(store)
    before = fingerprint(store)
    sweep = write(tmp_path / "ok.yaml", {"base": "1-a", "axes": {"ball.distance_m": [0.5]}})
    _clean_failure(cli("sweep", str(sweep), "--store", str(store)), "--store", "sweep 0123456789abcdef",
                   "--append")
    assert fingerprint(store) == before
    not_a_store = tmp_path / "notes.sqlite"
    not_a_store.write_text("hello")
    _clean_failure(cli("sweep", str(sweep), "--store", str(not_a_store)), "a drakevia sweep store")
    assert not_a_store.read_text() == "hello"
    # --append adds this sweep's case (out of reach: planned in a fraction of a second) beside the other row
    proc = cli("sweep", str(sweep), "--store", str(store), "--append", "--workers", "1", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    got = rows(store)
    assert len(got) == 2 and {r["status"] for r in got.values()} == {"test", "UnreachableError"}


def test_sweep_file_forms(tmp_path):
    from drakevia.sweep import SweepSpec, expand

    spec = SweepSpec.from_dict({"base": {"experiment": "2-a"},
                                "axes": {"ball.distance_m": {"from": 0.03, "to": 0.12, "num": 10},
                                         "ball.lateral_m": [-0.1, -0.083]},
                                "replan.scale": [0.3, 0.7]})
    cases = expand(spec)
    assert len(cases) == 20 and spec.replan_scales == (0.3, 0.7)
    assert [c.inputs["ball.distance_m"] for c in cases[::2]] == pytest.approx(np.linspace(0.03, 0.12, 10))
    assert cases[0].spec["ball"]["distance_m"] == 0.03 and cases[0].spec["impact"]["kind"] == "air"
    assert cases[0].spec["experiment"] is None  # a case is not experiment 2-a
    assert len({k for c in cases for k in c.keys}) == 60  # every plan and re-plan its own key
    tuned = SweepSpec.from_dict({"base": {"experiment": "2-a", "solver": {"time_limit_s": 8}},
                                 "axes": {"ball.distance_m": [0.03]}})
    assert tuned.base["impact"]["kind"] == "air" and tuned.base["solver"]["time_limit_s"] == 8
    assert tuned.base["solver"]["name"] == "snopt"  # an override changes only the fields it names
    listed = expand(SweepSpec.from_dict({"base": "2-a", "cases": [{"ball.distance_m": 0.03, "ball.lateral_m": -0.1}]}))
    assert listed[0].key == cases[0].key  # the key is the spec's (and the version's), not the file's
    import drakevia

    old = drakevia.__version__
    try:
        drakevia.__version__ = "0.0.0-test"
        assert expand(SweepSpec.from_dict({"base": "2-a", "cases": [{"ball.distance_m": 0.03,
                                                                      "ball.lateral_m": -0.1}]}))[0].key != cases[0].key
    finally:
        drakevia.__version__ = old


def test_importing_the_sweep_package_is_cheap():
    code = ("import sys, drakevia.sweep, drakevia.cli\n"
            "print([m for m in ('pydrake', 'dask', 'distributed', 'pandas', 'matplotlib') if m in sys.modules])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_stored_plan_round_trips(tmp_path):
    """A row's plan blob is the KickPlan JSON, compressed; keep_samples=False drops only the samples."""
    from drakevia.sweep.worker import _pack

    plan_dict = {"a": 1, "samples": {"t_s": [0.0, 1.0]}}
    assert json.loads(zlib.decompress(_pack(plan_dict, True))) == plan_dict
    assert json.loads(zlib.decompress(_pack(plan_dict, False))) == {"a": 1, "samples": {}}


def test_map_of_a_missing_or_foreign_store_is_a_clear_error(tmp_path):
    _clean_failure(cli("map", str(tmp_path / "none.sqlite"), "--out", str(tmp_path / "m")), "an existing")
    (tmp_path / "x.sqlite").write_text("not sqlite")
    _clean_failure(cli("map", str(tmp_path / "x.sqlite"), "--out", str(tmp_path / "m")), "a drakevia sweep store")
    assert not (tmp_path / "m").exists()


@pytest.mark.slow
def test_ctrl_c_exits_130_and_keeps_the_finished_rows(tmp_path):
    sweep = write(tmp_path / "c.yaml", {"base": "1-c", "axes": {"ball.distance_m": [0.04, 0.05, 0.06, 0.07]},
                                         "keep_samples": False})
    store = tmp_path / "c.sqlite"
    proc = subprocess.Popen([sys.executable, "-m", "drakevia", "sweep", str(sweep), "--store", str(store),
                             "--workers", "1", "--chunk", "1", "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while _count(store) < 1 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "drakevia: interrupted" in err and "Traceback" not in err, err
    assert 1 <= _count(store) < 4


@pytest.mark.slow
def test_a_scheduler_without_enough_workers_is_a_clear_error_and_no_store(tmp_path):
    """--wait-workers 1 on a scheduler with no worker: one clear line once --connect-timeout is up."""
    sweep = write(tmp_path / "one.yaml", {"base": "1-a", "axes": {"ball.distance_m": [0.5]}})
    port = _free_port()
    log = (tmp_path / "dask.log").open("w")
    scheduler = subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port",
                                  str(port), "--no-dashboard"], stdout=log, stderr=subprocess.STDOUT)
    try:
        proc = cli("sweep", str(sweep), "--store", str(tmp_path / "s.sqlite"), "--scheduler",
                   f"tcp://127.0.0.1:{port}", "--connect-timeout", "15", timeout=300)
        _clean_failure(proc, "--wait-workers = 1", "the 0 worker(s) that joined")
    finally:
        _stop(scheduler)
        log.close()
    assert not (tmp_path / "s.sqlite").exists()


def test_an_unreachable_scheduler_is_a_clear_error_and_no_store(tmp_path):
    from drakevia.errors import InputError
    from drakevia.sweep import RunOptions, SweepSpec, run_sweep

    sweep = SweepSpec.from_dict({"base": "1-a", "axes": {"ball.distance_m": [0.5]}})
    address = f"tcp://127.0.0.1:{_free_port()}"
    with pytest.raises(InputError, match="a reachable Dask scheduler"):
        run_sweep(sweep, tmp_path / "s.sqlite", RunOptions(scheduler=address, connect_timeout_s=3))
    with pytest.raises(InputError, match="no --workers with --scheduler"):
        run_sweep(sweep, tmp_path / "s.sqlite", RunOptions(scheduler=address, workers=2))
    with pytest.raises(InputError, match="--chunk = 4 is invalid: expected 1 or none with warm starts"):
        run_sweep(sweep, tmp_path / "s.sqlite", RunOptions(chunk_size=4, warm_start=True))
    assert not (tmp_path / "s.sqlite").exists()
