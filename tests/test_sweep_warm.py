"""Warm starts of a sweep: the nearest solved neighbour in the axes' normalised space, the
plan(initial_x=...) hook, and a warm start that fails is re-run cold and reported."""

from __future__ import annotations

import json
import zlib

import numpy as np
import pytest

from drakevia.errors import InputError


def _sweep(axes: dict, **extra):
    from drakevia.sweep import SweepSpec, expand

    spec = SweepSpec.from_dict({"base": "1-a", "axes": axes, **extra})
    return spec, expand(spec)


def _tasks(cases):
    from drakevia.sweep.worker import Task

    return [Task(c, frozenset(c.keys)) for c in cases]


def test_the_nearest_solved_neighbour_in_normalised_space():
    from drakevia.sweep.warm import Frontier

    # d spans 9 cm in 4 steps, y 2 cm in 2 steps: normalised, one d step (1/3) is nearer than one y step (1)
    _, cases = _sweep({"ball.distance_m": [0.03, 0.06, 0.09, 0.12], "ball.lateral_m": [-0.1, -0.08],
                       "impact.kind": {"values": ["ground", "air"], "with": {"impact.foot_angle_deg": [0, 45]}}})
    at = {(c.inputs["ball.distance_m"], c.inputs["ball.lateral_m"], c.inputs["impact.kind"]): c for c in cases}
    frontier = Frontier(cases, _tasks(cases))
    first, second = frontier.next(), frontier.next()  # nothing solved: cold seeds, one per kind
    assert first.warm_x is None and second.warm_x is None
    assert {first.case.inputs["impact.kind"], second.case.inputs["impact.kind"]} == {"ground", "air"}
    assert first.case.index == 0  # d = 3 cm, y = -10 cm, ground
    frontier.solved(first.case, [1.0, 2.0])
    nxt = frontier.next()  # the pending case nearest to the solved one, with its X
    assert nxt.case is at[(0.06, -0.1, "ground")] and nxt.warm_from == first.case.key
    assert nxt.warm_x == (1.0, 2.0)
    # resumed: the far corner is solved in the store (not pending); its nearest pending case goes first
    far = at[(0.12, -0.08, "ground")]
    frontier = Frontier(cases, _tasks([c for c in cases if c is not far]))
    frontier.solved(far, [3.0])
    picked = frontier.next()
    assert picked.case is at[(0.09, -0.08, "ground")] and picked.warm_x == (3.0,)  # 1/3 from it
    left = [frontier.next() for _ in range(len(frontier))]
    assert len(left) == len(cases) - 2 and len(frontier) == 0
    for task in left:  # a ground kick starts from the solved ground kick, an air kick never does
        assert (task.warm_x is None) == (task.case.inputs["impact.kind"] == "air")


@pytest.mark.slow
def test_plan_from_its_own_solution_stays_there_and_a_bad_x_is_named():
    from drakevia import experiment_spec, load_model, plan

    model = load_model()
    spec = experiment_spec("1-a")
    cold = plan(spec, model)
    warm = plan(spec, model, initial_x=cold.x())  # may polish it: the SIP's last grid is not the first
    assert warm.success and warm.iterations < cold.iterations
    assert warm.cost == pytest.approx(cold.cost, rel=1e-3)
    again = plan(spec, model, initial_x=warm.x())  # a solution of the program is a fixed point of it
    assert again.success and np.allclose(again.x(), warm.x(), atol=1e-5)
    assert again.cost == pytest.approx(warm.cost, rel=1e-8)
    for bad in (cold.x()[:-1], np.r_[cold.x()[:-1], np.nan], "abc"):
        with pytest.raises(InputError, match=r"initial_x = .* finite numbers, X in this problem's layout"):
            plan(spec, model, initial_x=bad)


@pytest.mark.slow
def test_a_failed_warm_start_is_rerun_cold_and_reported(tmp_path):
    """A warm start that cannot run (X of another layout) fails; the cold re-run plans the case,
    the row says so, and the summary names the case."""
    from drakevia.sweep import write_maps
    from drakevia.sweep.cases import sweep_id
    from drakevia.sweep.store import Store
    from drakevia.sweep.worker import Task, run_task

    spec, cases = _sweep({"ball.distance_m": [0.06, 0.5]}, keep_samples=False)
    rows = run_task(Task(cases[0], frozenset(cases[0].keys), warm_from="f" * 64, warm_x=(0.0, 1.0)), False)
    (row,) = rows
    rows += run_task(Task(cases[1], frozenset(cases[1].keys)), False)  # out of reach, cold: not a warm row
    assert row["success"] and row["warm"] == "failed" and row["warm_from"] == "f" * 64
    assert "initial_x" in row["warm_reason"] and 0 < row["warm_s"] < row["wall_s"]
    x = row["x"]
    stored = json.loads(zlib.decompress(row["plan"]))
    assert x == [v for q, qd in zip(stored["via_positions_rad"], stored["via_velocities_rad_s"]) for v in (*q, *qd)]
    store = Store.open(tmp_path / "s.sqlite", sweep_id(cases), spec.to_dict(), spec.columns)
    store.add(rows, sweep_id(cases))
    store.close()
    summary = write_maps(tmp_path / "s.sqlite", tmp_path / "map")["summary"].read_text()
    assert "## Warm starts" in summary and "1 of these succeeded cold" in summary
    assert "- case 0 (ball.distance_m = 6 cm): warm start failed (InputError: initial_x" in summary


@pytest.mark.slow
def test_a_warm_started_sweep(tmp_path):
    """Warm starts through a LocalCluster: neighbours start from solved X, an out-of-reach ball still
    fails as unreachable, the rows agree with cold plans, and a rerun computes nothing."""
    import pandas as pd

    from drakevia import KickSpec, load_model, plan
    from drakevia.sweep import RunOptions, load, run_sweep
    from drakevia.sweep.store import Store
    from drakevia.sweep.warm import solved_in_store

    spec, cases = _sweep({"ball.distance_m": [0.05, 0.06, 0.5]}, keep_samples=False, warm_start=True)
    store = tmp_path / "w.sqlite"
    report = run_sweep(spec, store, RunOptions(workers=1, progress=False))
    assert report.written == 3 and report.warm_used + report.warm_failed == 2
    frame = load(store).set_index("case_index")
    assert pd.isna(frame.loc[0, "warm"])  # the first case has no solved neighbour: a cold start
    assert frame.loc[1, "warm"] == "used" and frame.loc[1, "warm_from"] == cases[0].key
    far = frame.loc[2]  # d = 50 cm: the warm guess checks reach, like the automatic one
    assert not far["success"] and far["status"] == "UnreachableError" and far["warm"] == "failed"
    assert "UnreachableError" in far["warm_reason"]
    model = load_model()
    cold = plan(KickSpec.from_dict(cases[1].spec), model, raise_on_failure=False)
    assert cold.success and frame.loc[1, "success"]  # both verified plans
    assert frame.loc[1, "objective"] == pytest.approx(cold.impact_velocity_m_s[0], rel=0.02)
    again = run_sweep(spec, store, RunOptions(workers=1, progress=False, warm_start=True))
    assert again.written == 0 and again.already_done == 3
    opened = Store.open(store, report.sweep, spec.to_dict(), spec.columns)
    try:
        solved = solved_in_store(opened, cases)
    finally:
        opened.close()
    assert [c.index for c, _ in solved] == [0, 1] and all(len(x) == len(cold.x()) for _, x in solved)
