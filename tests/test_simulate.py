"""simulate(): a ground kick (1-a) and an air kick (2-a) played on the floating robot, end to end.

Fresh plans (about 2 s each) and three simulations (about 2 s each); the other
ten cases run in bench/simulate_all.py.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from drakevia import InputError, SchemaError
from drakevia.sim.report import SimulationReport
from drakevia.sim.run import simulate, simulate_file
from drakevia.sim.scene import SceneSpec
from drakevia.sim.settings import SimSettings

TILT_DEG, SLIP_M = 2.0, 0.005


@pytest.fixture(scope="module")
def ground_blocked(ground):
    trace: dict = {}
    return simulate(ground, with_obstacle=True, trace=trace), trace


@pytest.fixture(scope="module")
def air_report(air):
    return simulate(air, with_obstacle=True)


def _stays_up(report: SimulationReport) -> None:
    assert not report.fell, report.fall_time_s
    assert report.support_tilt_deg_max < TILT_DEG
    assert report.support_slip_m_max < SLIP_M
    assert report.cop_inside_sole, report.cop["min_margin_m"]
    assert report.duration_s >= report.plan["tf_s"]


def test_ground_kick_is_stopped_by_the_obstacle(ground, ground_blocked):
    report, trace = ground_blocked
    _stays_up(report)
    assert report.ball_outcome == "blocked_by_obstacle"
    assert report.ball["touched_obstacle"] and report.ball["max_x_m"] < report.ball["obstacle_x_m"][1]
    # The toe meets the ball on time, at the planned velocity (measured from the frame, not the plan).
    assert report.impact["time_s"] == pytest.approx(ground.t_via[0], abs=0.005)
    np.testing.assert_allclose(report.toe_velocity_at_impact_m_s, ground.impact["velocity_m_s"], atol=0.1)
    # The ball leaves forward along the contact normal; the simple impact model agrees within 15 %.
    v_ball, v_model = np.array(report.ball_velocity_after_impact_m_s), np.array(report.ball_velocity_model_m_s)
    assert v_ball[0] > 2.0 and abs(v_ball[2]) < 0.1
    assert np.linalg.norm(v_ball - v_model) < 0.15 * np.linalg.norm(v_model)
    assert 0.1 < report.impact["effective_mass_kg"] < 1.0
    # The trace holds the per-step records behind the report.
    assert len(trace["t"]) == len(trace["ball_p"]) and trace["t"][-1] == pytest.approx(report.duration_s)


def test_ground_kick_scores_without_the_obstacle(ground):
    report = simulate(ground, with_obstacle=False)
    _stays_up(report)
    assert report.ball_outcome == "goal"
    crossing = report.ball["goal_line_crossing"]
    assert abs(crossing["y_m"] - report.ball["goal_y_m"]) < report.scene["goal_width_m"] / 2
    assert report.settings["time_step_s"] == 1e-3 and report.settings["solver"] == "SAP"


def test_air_kick_clears_the_obstacle_and_scores(air_report):
    report = air_report
    _stays_up(report)
    assert report.kick_kind == "air" and report.ball_outcome == "goal"
    scene = SceneSpec()
    assert report.ball["height_at_obstacle_m"] - report.scene["ball_radius_m"] > scene.obstacle_height_m
    assert not report.ball["touched_obstacle"]
    assert report.ball_velocity_after_impact_m_s[2] > 0.5  # launched upwards


def test_report_saves_atomically_and_loads(ground_blocked, tmp_path):
    report, _ = ground_blocked
    path = report.save(tmp_path / "out" / "1-a.sim.json")
    assert [p.name for p in path.parent.iterdir()] == ["1-a.sim.json"]  # no temporary file left
    data = json.loads(path.read_text())
    for key in ("fell", "support_tilt_deg_max", "support_slip_m_max", "cop_inside_sole",
                "toe_velocity_at_impact_m_s", "ball_velocity_after_impact_m_s", "ball_velocity_model_m_s",
                "ball_outcome", "scene", "settings", "pelvis", "torso", "cop"):
        assert key in data
    assert data["settings"]["contact_model"] == "point" and data["impact"]["restitution_model"] == 0.6
    assert SimulationReport.load(path) == report
    data["schema_version"] = 99
    path.write_text(json.dumps(data))
    with pytest.raises(SchemaError, match="schema_version"):
        SimulationReport.load(path)


def test_bad_plan_files_raise_schema_errors(ground, tmp_path):
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text('{"schema_version": 1, "samples": [')
    with pytest.raises(SchemaError, match="valid JSON"):
        simulate_file(corrupt)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({**ground.to_dict(), "schema_version": 0}))
    with pytest.raises(SchemaError, match="schema_version"):
        simulate_file(other)
    with pytest.raises(SchemaError):
        simulate_file(tmp_path / "missing.json")


def test_bad_arguments_raise_input_errors(ground):
    with pytest.raises(InputError, match="KickPlan"):
        simulate(ground.to_dict())
    with pytest.raises(InputError, match="obstacle_distance_m"):
        simulate(ground, scene=SceneSpec(obstacle_distance_m=None), with_obstacle=True)
    with pytest.raises(InputError, match="time_step_s"):
        simulate(ground, time_step_s=0.05)
    with pytest.raises(InputError, match="duration_s"):
        simulate(ground, duration_s=-1.0)
    with pytest.raises(InputError, match="restitution"):
        SimSettings(restitution=1.5)


def test_swing_floor_summary_finds_lift_off_touch_down_and_skims():
    """Synthetic kicking-foot floor forces: standing until 0.05 s, a skim at 0.40-0.41 s, landing at 0.95 s."""
    from drakevia.sim.report_build import swing_floor_summary

    t = np.round(np.arange(0.0, 1.2, 1e-3), 6)
    force = np.where((t < 0.05) | ((t >= 0.4) & (t <= 0.41)) | (t >= 0.95), 5.0, 0.0)
    force[(t >= 0.4) & (t <= 0.41)] = 2.5
    s = swing_floor_summary(t, force, tf=1.0, ramp_s=0.2)
    assert s["lift_off_s"] == pytest.approx(0.05) and s["touch_down_s"] == pytest.approx(0.95)
    assert [(c["start_s"], c["end_s"], c["max_force_n"]) for c in s["swing_contacts"]] == [(0.4, 0.41, 2.5)]
    assert s["contact_away_from_ends"]
    clean = swing_floor_summary(t, np.where((t < 0.05) | (t >= 0.95), 5.0, 0.0), tf=1.0, ramp_s=0.2)
    assert not clean["contact_away_from_ends"] and clean["swing_contacts"] == []
    early = swing_floor_summary(t, np.where((t < 0.05) | (t >= 0.7), 5.0, 0.0), tf=1.0, ramp_s=0.2)
    assert early["contact_away_from_ends"] and early["touch_down_s"] == pytest.approx(0.7)
    late_skim = np.where((t < 0.05) | ((t >= 0.85) & (t <= 0.86)) | (t >= 0.95), 5.0, 0.0)
    ends = swing_floor_summary(t, late_skim, tf=1.0, ramp_s=0.2)  # inside the closing ramp: near the end
    assert len(ends["swing_contacts"]) == 1 and not ends["contact_away_from_ends"]
    airborne = swing_floor_summary(t[:500], force[:500] * (t[:500] < 0.05), tf=1.0, ramp_s=0.2)
    assert airborne["touch_down_s"] is None and not airborne["contact_away_from_ends"]


def test_report_has_the_swing_floor_contacts(ground_blocked):
    report, trace = ground_blocked
    swing = report.swing_floor
    assert swing is not None and swing["lift_off_s"] is not None
    assert swing["lift_off_s"] < swing["touch_down_s"] <= report.duration_s
    touching = trace["kick_floor_fz"] > 0
    k_lift = int(np.searchsorted(trace["t"], swing["lift_off_s"]))
    assert not touching[k_lift] and touching[1:k_lift].all()
    assert report.summary_row()["swing_floor_contact"] == swing["contact_away_from_ends"]
