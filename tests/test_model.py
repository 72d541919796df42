"""The HOAP-3 URDF against its data sheet, and the robot config."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from drakevia import InputError, ModelError
from drakevia.model.config import RobotConfig, default_robot_config_path
from drakevia.model.humanoid import HumanoidModel

ROOT = Path(__file__).resolve().parents[1]
MODEL_DIR = ROOT / "models" / "hoap3_urdf"
SHEET = yaml.safe_load((MODEL_DIR / "hoap3_parameters.yaml").read_text())


def _full_plant():
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(MODEL_DIR / "hoap3.urdf"))
    plant.Finalize()
    return plant


def test_sheet_copy_matches_shared():
    shared = ROOT.parent / "shared" / "hoap3" / "hoap3_parameters.yaml"
    if not shared.is_file():
        pytest.skip("shared/ is not beside this checkout")
    assert yaml.safe_load(shared.read_text()) == SHEET


def test_urdf_is_generated_from_the_sheet(tmp_path):
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import make_hoap3_urdf
    finally:
        sys.path.pop(0)
    assert make_hoap3_urdf.build_urdf(SHEET) == (MODEL_DIR / "hoap3.urdf").read_text()


def test_urdf_loads_without_warnings():
    code = ("from pydrake.multibody.parsing import Parser\n"
            "from pydrake.multibody.plant import MultibodyPlant\n"
            f"p = MultibodyPlant(0.0); Parser(p).AddModels({str(MODEL_DIR / 'hoap3.urdf')!r}); p.Finalize()\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "warn" not in (run.stdout + run.stderr).lower(), run.stderr


def test_total_mass_and_zero_posture_com():
    plant = _full_plant()
    ctx = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(ctx) == pytest.approx(8.80, abs=0.01)
    assert plant.CalcTotalMass(ctx) == pytest.approx(sum(link["mass"] for link in SHEET["links"].values()))
    # The URDF root (pelvis) frame sits at the hip centre, 250 mm above the floor.
    from pydrake.math import RigidTransform
    plant.SetFreeBodyPose(ctx, plant.GetBodyByName("pelvis"), RigidTransform([0, 0, 0.25]))
    com = plant.CalcCenterOfMassPositionInWorld(ctx)
    assert com[2] == pytest.approx(0.301, abs=0.002)
    assert -0.004 < com[0] < 0.0  # "about 2 mm behind the ankles"


def test_every_joint_matches_the_sheet():
    plant = _full_plant()
    revolute = {plant.get_joint(i).name(): plant.get_joint(i) for i in plant.GetJointIndices()
                if plant.get_joint(i).num_positions() == 1}
    assert set(revolute) == set(SHEET["joints"])
    assert len(revolute) == 23
    effort = {plant.get_joint_actuator(i).joint().name(): plant.get_joint_actuator(i).effort_limit()
              for i in plant.GetJointActuatorIndices()}
    for name, data in SHEET["joints"].items():
        joint = revolute[name]
        # Link frames have world axes at the zero posture, so the URDF axis is the sheet's.
        np.testing.assert_allclose(joint.revolute_axis(), data["axis"], atol=1e-12, err_msg=name)
        lo, hi = (math.radians(v) for v in data["limit_deg"])
        assert joint.position_lower_limits()[0] == pytest.approx(lo, abs=1e-12), name
        assert joint.position_upper_limits()[0] == pytest.approx(hi, abs=1e-12), name
        assert effort[name] == pytest.approx(data["torque_nm"][1]), name
        assert joint.child_body().name() and joint.parent_body().name() == data["parent"]


def test_link_inertias_match_the_sheet():
    plant = _full_plant()
    for name, data in SHEET["links"].items():
        body = plant.GetBodyByName(name)
        spatial = body.default_spatial_inertia()
        assert spatial.get_mass() == pytest.approx(data["mass"]), name
        np.testing.assert_allclose(spatial.get_com(), np.array(data["com_mm"]) / 1000, atol=1e-12)
        about_com = spatial.Shift(spatial.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        i = {k: v * 1e-6 for k, v in data["inertia_kg_mm2"].items()}
        want = np.array([[i["xx"], i["xy"], i["xz"]], [i["xy"], i["yy"], i["yz"]],
                         [i["xz"], i["yz"], i["zz"]]])
        np.testing.assert_allclose(about_com, want, atol=1e-12, err_msg=name)


def test_joint_positions_match_the_sheet():
    """At the zero posture every joint sits at the sheet's world position."""
    model = HumanoidModel.load()
    q = np.zeros(model.n)
    ankle = np.array(SHEET["joints"]["left_ankle_roll"]["position"]) / 1000
    for name in model.joint_names:
        joint = model.plant.GetJointByName(name)
        p = model.frame_pose(joint.frame_on_child().name(), q)[0]
        want = np.array(SHEET["joints"][name]["position"]) / 1000 - [ankle[0], ankle[1], 0.0]
        np.testing.assert_allclose(p, want, atol=1e-12, err_msg=name)


def test_named_frames():
    model = HumanoidModel.load()
    q = np.zeros(model.n)
    sole = SHEET["foot_sole_mm"]
    np.testing.assert_allclose(model.frame_pose("left_sole", q)[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(model.frame_pose("right_sole", q)[0], [0, -0.078, 0], atol=1e-12)
    right_centre = (sole["right_y"][0] + sole["right_y"][1]) / 2000
    np.testing.assert_allclose(model.frame_pose("right_toe", q)[0],
                               [sole["x"][1] / 1000, -0.078 + right_centre, 0], atol=1e-12)


def test_collision_geometry():
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModels(str(MODEL_DIR / "hoap3.urdf"))
    plant.Finalize()
    with_collision = {plant.get_body(i).name() for i in plant.GetBodyIndices(plant.GetModelInstanceByName("hoap3"))
                      if plant.GetCollisionGeometriesForBody(plant.get_body(i))}
    assert with_collision == {f"{s}_{p}" for s in ("left", "right") for p in ("foot", "thigh", "shank")}


def test_reduced_model_keeps_13_controlled_joints():
    model = HumanoidModel.load()
    assert model.n == 13
    assert model.nv == 13 + 6  # held joints are welded, the ground joint is 6-dof
    assert model.total_mass_kg == pytest.approx(8.8024, abs=1e-9)


def test_missing_files_give_clear_errors(tmp_path):
    with pytest.raises(ModelError, match="does not exist"):
        RobotConfig.from_yaml(tmp_path / "nope.yaml")
    data = yaml.safe_load(default_robot_config_path().read_text())
    data["urdf"] = "missing.urdf"
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ModelError, match="missing.urdf"):
        RobotConfig.from_yaml(tmp_path / "r.yaml")
    data = yaml.safe_load(default_robot_config_path().read_text())
    data["urdf"] = str(MODEL_DIR / "hoap3.urdf")
    data["controlled_joints"] = ["left_knee_pitch", "no_such_joint"]
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ModelError, match="no_such_joint"):
        HumanoidModel.load(tmp_path / "r.yaml")
    del data["support_sole_frame"]
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(InputError, match="support_sole_frame"):
        RobotConfig.from_yaml(tmp_path / "r.yaml")


def test_bad_joint_arrays_are_rejected():
    model = HumanoidModel.load()
    with pytest.raises(InputError, match=r"q_rad.*\(K, n\) with n = 13"):
        model.com(np.zeros(12))
    with pytest.raises(InputError, match="finite"):
        model.com(np.full(13, np.nan))
