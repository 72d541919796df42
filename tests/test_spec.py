"""Problem specs: YAML/JSON format, validation, and the paper's experiments as data."""

from __future__ import annotations

import json
import math

import pytest
import yaml

from drakevia import InputError
from drakevia.planning.experiments import (
    experiment_names,
    experiment_spec,
    paper_row,
    replan_case,
)
from drakevia.planning.spec import KickSpec


def test_yaml_and_json_round_trip(tmp_path):
    spec = experiment_spec("2-b")
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(spec.to_dict()))
    (tmp_path / "a.json").write_text(json.dumps(spec.to_dict()))
    assert KickSpec.load(tmp_path / "a.yaml") == spec
    assert KickSpec.load(tmp_path / "a.json") == spec
    assert KickSpec.from_dict({}) == KickSpec()


def test_the_papers_experiments():
    assert experiment_names() == ["1-a", "1-b", "1-c", "2-a", "2-b", "2-c",
                                  "1-a'", "1-b'", "1-c'", "2-a'", "2-b'", "2-c'"]
    spec = experiment_spec("2-c")
    assert (spec.tf_s, spec.via_times_s) == (1.5, (0.8,))
    assert spec.ball.distance_m == pytest.approx(0.045) and spec.ball.height_m == pytest.approx(0.035)
    assert spec.ball.radius == pytest.approx(0.035)
    assert (spec.impact.kind, spec.impact.foot_angle_deg, spec.impact.contact_angle_deg) == ("air", 45, 45)
    case = replan_case("1-a'")
    assert case.source == "1-a" and case.scale == pytest.approx(1.13 / 2.09)
    assert paper_row("1-c")["reported_V"] == [2.29, 0, 0]


@pytest.mark.parametrize("data, field", [
    ({"via_times_s": [0.0]}, "via_times_s[0]"),
    ({"via_times_s": [0.9, 0.5]}, "via_times_s[1]"),
    ({"via_times_s": [0.5, 0.5]}, "via_times_s[1]"),
    ({"tf_s": -1}, "tf_s"),
    ({"ball": {"height_m": math.nan}}, "ball.height_m"),
    ({"ball": {"radius_m": 0.05}}, "ball.radius_m"),
    ({"impact": {"kind": "volley"}}, "impact.kind"),
    ({"limits": {"zmp_margin_m": -0.01}}, "limits.zmp_margin_m"),
    ({"sip": {"mode": "dense"}}, "sip.mode"),
    ({"sip": {"max_rounds": 0}}, "sip.max_rounds"),
    ({"ball": {"colour": "red"}}, "ball.colour"),
    ({"impact_index": 3}, "impact_index"),
    ({"start_q_rad": [0.0, math.inf]}, "start_q_rad[1]"),
    ({"limits": {"impact_clearance_s": -0.1}}, "limits.impact_clearance_s"),
    ({"limits": {"foot_clearance_m": "high"}}, "limits.foot_clearance_m"),
    ({"impact": {"contact": "heel"}}, "impact.contact"),
])
def test_bad_fields_are_named(data, field):
    with pytest.raises(InputError) as info:
        KickSpec.from_dict(data)
    assert info.value.field == field
    assert str(info.value).startswith(f"{field} = ")


def test_wrong_joint_count_is_named():
    from drakevia.planning.pipeline import plan

    with pytest.raises(InputError, match=r"start_q_rad .* 13 joint angles"):
        plan(KickSpec(start_q_rad=(0.0,) * 5, end_q_rad=(0.0,) * 5))


def test_the_real_foot_is_the_default_and_the_papers_is_one_switch_away():
    """Issue 15: a KickSpec's foot meets the ball with its collision box's surface normal, keeps out of
    the ball before t_via, and the swing sole keeps 5 mm off the floor; the paper's experiments keep
    the paper's toe point by default (``foot="paper"``, what Tables 1-2 reproduce) and take the real
    foot with ``foot="real"``."""
    from drakevia.planning.spec import FOOT_MODELS, with_foot

    for spec in (KickSpec(), experiment_spec("2-a", foot="real")):
        assert spec.impact.contact == "surface" and spec.limits.ball_clearance
        assert spec.limits.foot_clearance_m == pytest.approx(0.005)
        assert spec.limits.impact_clearance_s > 0 and spec.limits.clearance_ramp_s == pytest.approx(0.2)
    paper = experiment_spec("2-a")
    assert paper == experiment_spec("2-a", foot="paper")
    assert paper.impact.contact == "toe" and not paper.limits.ball_clearance
    assert paper.limits.foot_clearance_m == 0.0
    real = experiment_spec("2-a", foot="real")
    # only the foot model changes: the ball, the posture, the other limits are the experiment's
    assert paper.replace(impact=real.impact, limits=real.limits) == real
    assert with_foot(paper, "real") == real and with_foot(real, "paper") == paper
    assert FOOT_MODELS == ("real", "paper")
    with pytest.raises(InputError) as info:
        experiment_spec("1-a", foot="toe")
    assert info.value.field == "foot" and "'real', 'paper'" in str(info.value)


def test_foot_switch_is_validated_on_the_command_line(tmp_path):
    import subprocess
    import sys

    config = tmp_path / "kick.yaml"
    config.write_text("{}\n")
    proc = subprocess.run([sys.executable, "-m", "drakevia", "plan", "--config", str(config), "--foot", "paper",
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, check=False,
                          timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines()[0].startswith("drakevia: error: --foot = 'paper'")
    assert "Traceback" not in proc.stderr and not (tmp_path / "out").exists()
