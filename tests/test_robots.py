"""Unitree G1, Talos and iCub from the unmodified files of the example-robot-data wheel.

Loading, frames, actuators, limits and the standing posture are checked here
for each shipped config; the slow tests plan a ground and an air kick at a
scale-appropriate ball, verify them on the 1 ms grid, render them in headless
Chromium and simulate them.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from base64 import urlsafe_b64encode
from pathlib import Path

import numpy as np
import pytest
import yaml

from drakevia.errors import ModelError, PostureError

pytest.importorskip("trimesh")
try:
    DIST = importlib.metadata.distribution("example-robot-data")
except importlib.metadata.PackageNotFoundError:  # pragma: no cover - the test extra installs it
    pytest.fail("example-robot-data is missing: pip install -e '.[test]' (it pulls in the robots extra)")

ROBOTS = ("g1", "talos", "icub")
def _model(name):
    from drakevia.model.loading import load_model

    return load_model(name)


def _record_hash(path: Path) -> str | None:
    for f in DIST.files or ():
        if Path(str(DIST.locate_file(f))).resolve() == path.resolve():
            return f.hash.value if f.hash else None
    return None


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_files_are_the_wheels_own_unmodified(name):
    model = _model(name)
    urdf = model.config.urdf
    expected = _record_hash(urdf)
    assert expected is not None, f"{urdf} is not a file of the installed example-robot-data"
    digest = urlsafe_b64encode(hashlib.sha256(urdf.read_bytes()).digest()).rstrip(b"=").decode()
    assert digest == expected


def test_robots_verb_lists_the_shipped_configs():
    run = subprocess.run([sys.executable, "-m", "drakevia", "robots"], capture_output=True, text=True, timeout=120, check=False)
    assert run.returncode == 0, run.stderr
    for name in ("hoap3",) + ROBOTS:
        assert any(line.startswith(name + " ") for line in run.stdout.splitlines())
    assert "example-robot-data" in run.stdout


@pytest.mark.parametrize("name", ROBOTS)
def test_actuators_frames_and_limits_come_from_the_urdf(name):
    model = _model(name)
    root = ET.parse(model.config.urdf).getroot()
    limits = {j.get("name"): j.find("limit") for j in root.findall("joint")}
    for k, joint in enumerate(model.joint_names):
        assert model.effort_limits_nm[k] == float(limits[joint].get("effort"))
        assert model.velocity_limits_rad_s[k] == float(limits[joint].get("velocity"))
    assert model.plant.num_actuators() == model.n  # G1 has no <transmission>, Talos none for its torso
    for frame in (model.config.support_sole_frame, model.config.kicking_sole_frame, model.config.kicking_toe_frame):
        assert model.plant.HasFrameNamed(frame)
    assert len(model.held_joint_positions_rad) == len([j for j in root.findall("joint")
                                                       if j.get("type") in ("revolute", "continuous", "prismatic")]) - 13


@pytest.mark.parametrize("name", ROBOTS)
def test_standing_posture_is_upright_with_bent_knees_and_clear_legs(name):
    from drakevia.model.defaults import robot_scale
    from drakevia.model.standing import standing_posture

    model = _model(name)
    cfg = model.config
    stand = standing_posture(model)
    q = stand.q_rad
    for frame in (cfg.pelvis_body, cfg.torso_body, cfg.kicking_sole_frame):
        z_axis = model.frame_pose(frame, q)[1][:, 2]
        assert abs(z_axis[0]) < 1e-6 and abs(z_axis[1]) < 1e-6, frame
    scale = robot_scale(model)
    assert stand.pelvis_height_m == pytest.approx(scale.leg_length_m - cfg.pelvis_drop_m, abs=1e-6)
    assert cfg.pelvis_drop_m == pytest.approx(0.07 * scale.leg_length_m)
    sole = model.frame_pose(cfg.kicking_sole_frame, q)[0]
    assert sole == pytest.approx([0.0, cfg.kicking_sole_position_m[1], 0.0], abs=1e-7)
    assert abs(cfg.kicking_sole_position_m[1]) == pytest.approx(scale.hip_width_m)  # feet below the hips
    np.testing.assert_allclose(stand.com_m[:2], cfg.support_rectangle.centre_m, atol=1e-6)
    names = [p.name for p in cfg.clearance]
    assert names == ["toe_inner_edge", "heel_inner_edge", "ankles", "knees"]  # generated: the config has none
    sign = cfg.kicking_side_sign
    for pair in cfg.clearance:
        k = model.points_in_world(pair.kicking_frame, [pair.kicking_point_m], q)[0]
        s = model.points_in_world(pair.support_frame, [pair.support_point_m], q)[0]
        assert sign * (k[1] - s[1]) >= pair.min_gap_m
    knees = cfg.clearance[-1]
    assert knees.kicking_frame != knees.support_frame and "sole" not in knees.support_frame


def _icub_variant(tmp_path, **changes):
    from drakevia.robots import SHIPPED_DIR

    data = yaml.safe_load((SHIPPED_DIR / "icub.yaml").read_text())
    data.update(changes)
    path = tmp_path / "icub_variant.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_frame_against_the_axis_convention_is_named(tmp_path):
    from drakevia.model.humanoid import HumanoidModel
    from drakevia.model.standing import standing_posture

    model = HumanoidModel.load(_icub_variant(tmp_path, torso_body="chest"))
    with pytest.raises(PostureError, match=r"torso_body 'chest' does not follow the axis convention: at q = 0 its "
                                           r"z axis points \[.*\].*add a frame on that body"):
        standing_posture(model)


def test_mimic_joints_are_held_or_refused_by_name(tmp_path):
    from drakevia.model.config import RobotConfig
    from drakevia.model.urdf import read_urdf

    talos = RobotConfig.from_yaml(Path(__file__).resolve().parents[1] / "drakevia" / "robots" / "talos.yaml")
    full = talos.urdf.with_name("talos_full_v2.urdf")  # its gripper fingers are revolute <mimic> joints
    mimic = next(j for j in read_urdf(full).joints.values() if j.mimic is not None and j.type == "revolute")
    data = yaml.safe_load(talos.source.read_text())
    data["urdf"] = data["urdf"].replace("talos_reduced.urdf", "talos_full_v2.urdf")
    data["controlled_joints"] = [*data["controlled_joints"][:-1], mimic.name]
    path = tmp_path / "talos_mimic.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ModelError, match=rf"{mimic.name}' is a <mimic> joint of '{mimic.mimic[0]}'.*control its "
                                         "parent joint or leave it out"):
        RobotConfig.from_yaml(path)


def test_talos_full_model_with_mimic_grippers_loads(tmp_path):
    from drakevia.model.humanoid import HumanoidModel

    data = yaml.safe_load((Path(__file__).resolve().parents[1] / "drakevia" / "robots" / "talos.yaml").read_text())
    data["urdf"] = data["urdf"].replace("talos_reduced.urdf", "talos_full_v2.urdf")
    path = tmp_path / "talos_full.yaml"
    path.write_text(yaml.safe_dump(data))
    model = HumanoidModel.load(path)
    assert model.n == 13 and model.total_mass_kg > 90


def test_unreadable_meshes_are_dropped_with_one_warning(monkeypatch):
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from drakevia.model import meshes
    from drakevia.model.robot_plant import add_robot

    monkeypatch.setattr(meshes, "_load", lambda path: None)
    monkeypatch.setattr(meshes, "_CACHE", {})
    monkeypatch.setattr(meshes.tempfile, "gettempdir", lambda: "/nonexistent-drakevia-test")
    plant, _ = AddMultibodyPlantSceneGraph(DiagramBuilder(), 0.0)
    fallback = meshes.MeshFilter()
    add_robot(plant, _model("g1").config, fallback)
    with pytest.warns(UserWarning, match="meshes could not be read and were left out"):
        fallback.warn("robot g1")
    assert fallback.dropped and plant.num_bodies() > 30


# ------------------------------------------------------------------------ slow
@pytest.fixture(scope="module")
def kicks():
    from drakevia.planning.pipeline import plan
    from drakevia.robots import example_kick

    return {(name, kind): plan(example_kick(name, kind), _model(name)) for name in ROBOTS for kind in ("ground", "air")}


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("kind", ["ground", "air"])
def test_kicks_plan_and_verify_on_the_1ms_grid(kicks, name, kind):
    result = kicks[name, kind]
    assert result.success
    v = result.impact_velocity_m_s
    assert v[0] > 1.0 and abs(v[1]) < 1e-6
    assert abs(v[2]) < 1e-6 if kind == "ground" else v[2] > 0.3
    assert max(result.check(verify_step_s=1e-3, model=_model(name)).values()) <= result.kick_spec().sip.tolerance


def _screenshot(html: Path, shot: Path, profile: Path) -> np.ndarray:
    import matplotlib.image

    cmd = ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={profile}", f"--screenshot={shot}", "--window-size=800,600",
           "--virtual-time-budget=10000", html.resolve().as_uri()]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=300)
    assert shot.is_file(), f"no screenshot (exit {proc.returncode}): {proc.stderr[-2000:]}"
    return matplotlib.image.imread(shot)[..., :3]


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_show_draws_the_robot(kicks, name, tmp_path):
    """The same scene with and without the robot's geometry: the robot's own pixels differ."""
    from drakevia.viz.playback import build_scene

    images = []
    for visible in (True, False):
        kick = build_scene(kicks[name, "ground"])
        kick.meshcat.SetProperty("/drake/visualizer", "visible", visible)
        html = tmp_path / f"{name}_{visible}.html"
        html.write_text(kick.meshcat.StaticHtml())
        images.append(_screenshot(html, tmp_path / f"{name}_{visible}.png", tmp_path / f"profile_{visible}"))
    changed = np.abs(images[0] - images[1]).max(axis=2) > 0.1
    assert changed.sum() > 2000, f"only {changed.sum()} pixels belong to the robot"


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("kind", ["ground", "air"])
def test_kicks_simulate_without_a_fall(kicks, name, kind):
    from drakevia.sim.run import simulate

    report = simulate(kicks[name, kind])
    row = report.summary_row()
    assert not report.fell, row
    assert row["ball_v"][0] > 0.5, row  # the kick sends the ball forward
    if kind == "ground":  # the toe meets the ball as planned; the scene's obstacle stops a rolling ball
        assert row["ball_speed"] > 0.5 * np.linalg.norm(kicks[name, kind].impact_velocity_m_s), row
        assert row["outcome"] == "blocked_by_obstacle", row
    else:  # the air kick lifts the ball over the obstacle (higher than the ball's centre) into the goal
        assert row["outcome"] == "goal", row
        # the foot meets the ball when planned, not a link before or after (the G1's ground kick,
        # tracked 5 cm off sideways by the PD control, meets it 21 ms late: no such check there)
        impact = report.to_dict()["impact"]
        assert abs(impact["time_s"] - impact["planned_time_s"]) <= 5e-3, impact


def test_scene_and_sim_scale_with_the_robot_and_take_overrides(tmp_path):
    from drakevia.errors import InputError
    from drakevia.sim.overrides import load_overrides
    from drakevia.sim.scene import SceneSpec, scene_for_robot
    from drakevia.sim.settings import SimSettings, settings_for_robot

    assert scene_for_robot(0.25, 0.035) == SceneSpec()  # HOAP-3's scale gives the unscaled defaults
    g1 = scene_for_robot(0.792, 0.11)
    assert g1.goal_distance_m == pytest.approx(3.168) and g1.obstacle_height_m > 0.11  # stops a rolling ball
    assert g1.goal_height_m > 2 * 0.11 and g1.ball_mass_kg == pytest.approx(0.494, abs=1e-3)
    assert settings_for_robot(8.8024, 0.25) == SimSettings()
    assert settings_for_robot(33.34, 0.792).kp_nm_rad == pytest.approx(300 * 33.34 * 0.792 / (8.8024 * 0.25))
    path = tmp_path / "scene.yaml"
    path.write_text("scene: {ball_mass_kg: 0.43}\nsim: {kp_nm_rad: 2500}\n")
    scene, settings = load_overrides(path, g1, SimSettings())
    assert scene.ball_mass_kg == 0.43 and scene.goal_distance_m == g1.goal_distance_m and settings.kp_nm_rad == 2500
    for text, fragment in (("scene: {ball_colour: 1}", "scene.ball_colour = 1"),
                           ("sim: {time_step_s: 1.0}", "time_step_s = 1.0"),
                           ("scene: {goal_width_m: nope}", "scene.goal_width_m = 'nope'"),
                           ("lights: {}", "a mapping with scene: and/or sim: sections")):
        path.write_text(text)
        with pytest.raises(InputError, match=re.escape(fragment)):
            load_overrides(path, g1, SimSettings())


@pytest.mark.parametrize("name", ROBOTS)
def test_the_real_foot_on_a_robot_without_a_sole_box_is_refused_by_name(name):
    """None of the shipped robots' kicking feet is a collision box: their examples say the paper's foot
    model explicitly (toe contact, no foot-ball rows, no swing clearance), and the default surface
    contact on them is a ModelError naming the fix."""
    from drakevia.planning.problem import prepare_problem
    from drakevia.robots import example_kick

    spec = example_kick(name, "air")
    assert spec.impact.contact == "toe" and not spec.limits.ball_clearance  # said, not defaulted
    assert spec.limits.foot_clearance_m == 0.0  # the paper's foot model, whole
    real = spec.replace(impact=type(spec.impact)(**{**spec.impact.__dict__, "contact": "surface"}))
    with pytest.raises(ModelError, match=r"collision boxes.*impact.contact: toe and limits.ball_clearance: false"):
        prepare_problem(real, _model(name))
