"""The planner is robot-agnostic: a second, differently built humanoid plans a kick too."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from drakevia.model.loading import load_model
from drakevia.planning.pipeline import plan
from drakevia.planning.spec import BallSpec, ImpactSpec, KickSpec, LimitsSpec

ROOT = Path(__file__).resolve().parents[1]
MINIBOT = ROOT / "tests" / "models" / "minibot_robot.yaml"


def test_minibot_urdf_is_up_to_date():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_minibot", ROOT / "tests" / "models" / "make_minibot.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.build() == (ROOT / "tests" / "models" / "minibot.urdf").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["ground", "air"])
def test_minibot_kicks_with_its_left_foot(kind):
    model = load_model(MINIBOT)
    # The minibot's feet have no collision geometry: the paper's toe contact, said explicitly
    # (the default surface contact needs the foot's collision box).
    impact = ImpactSpec(kind=kind, foot_angle_deg=0 if kind == "ground" else 30,
                        contact_angle_deg=0 if kind == "ground" else 30, contact="toe")
    spec = KickSpec(robot=str(MINIBOT), ball=BallSpec(distance_m=0.08, height_m=0.04), impact=impact,
                    limits=LimitsSpec(ball_clearance=False))
    result = plan(spec, model)
    assert result.success
    assert result.joint_names[0].startswith("l_") and result.toe_frame == "l_tip"
    v = result.impact_velocity_m_s
    assert v[0] > 0.5 and abs(v[1]) < 1e-6
    assert (abs(v[2]) < 1e-6) if kind == "ground" else (v[2] > 0.05)
    assert result.impact["position_m"][1] > 0.05  # the left foot, on the +y side
    assert max(result.check(verify_step_s=2e-4, model=model).values()) <= 1e-6


def test_package_holds_no_hoap3_names():
    """No HOAP-3 joint, link or frame name appears in the library code."""
    urdf = (ROOT / "models" / "hoap3_urdf" / "hoap3.urdf").read_text()
    # Compound names only: single words such as "pelvis" or "body" are generic roles.
    names = {n for n in re.findall(r'<(?:joint|link|frame) name="([^"]+)"', urdf) if "_" in n}
    assert len(names) > 40
    for path in (ROOT / "drakevia").glob("*.py"):
        text = path.read_text()
        found = sorted(n for n in names if re.search(rf"\b{re.escape(n)}\b", text))
        assert not found, f"{path.name} names HOAP-3 parts {found}"
