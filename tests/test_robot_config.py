"""The robot config: every field checked at load time, the URDF read without edits, robot references.

Hostile input (issue 12): wrong types, NaN, names the URDF does not have, binary
and empty files each give one DrakeviaError line naming the field and the value;
random documents (hypothesis) either load or raise drakevia's own error.
"""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drakevia.errors import DrakeviaError, InputError, ModelError
from drakevia.model.config import RobotConfig, default_robot_config_path
from drakevia.model.loading import resolve_robot, robot_reference

ROOT = Path(__file__).resolve().parents[1]
MODEL_DIR = ROOT / "models" / "hoap3_urdf"
HOAP3 = yaml.safe_load(default_robot_config_path().read_text())


def _doc(**changes):
    data = copy.deepcopy(HOAP3)
    for key, value in changes.items():
        if value is _DELETE:
            data.pop(key, None)
        else:
            data[key] = value
    return data


_DELETE = object()


def _load(data) -> RobotConfig:
    return RobotConfig.from_dict(data, base_dir=MODEL_DIR)


def test_the_shipped_config_loads_with_its_defaults():
    cfg = _load(_doc())
    assert cfg.controlled_joints[0] == "right_hip_yaw" and len(cfg.controlled_joints) == 13
    assert cfg.pelvis_upright is False and cfg.pelvis_drop_m == 0.015
    assert cfg.frames == {} and cfg.effort_limits_nm == {} and cfg.srdf is None


# Each case: the change, the error class, a fragment of the one-line message (field and value).
CASES = [
    ({"name": 3}, InputError, "name = 3 is invalid: expected a non-empty string"),
    ({"urdf": ["hoap3.urdf"]}, InputError, "urdf = ['hoap3.urdf'] is invalid"),
    ({"urdf": "nope.urdf"}, ModelError, "nope.urdf"),
    ({"support_sole_frame": 7}, InputError, "support_sole_frame = 7 is invalid"),
    ({"support_sole_frame": "left_heel"}, ModelError, "support_sole_frame = 'left_heel' is neither a link"),
    ({"kicking_toe_frame": "right_nail"}, ModelError, "kicking_toe_frame = 'right_nail'"),
    ({"kicking_sole_frame": "left_sole"}, InputError, "a frame other than support_sole_frame"),
    ({"torso_body": None}, InputError, "torso_body = None is invalid: expected a value"),
    ({"controlled_joints": "right_knee_pitch"}, InputError, "controlled_joints = 'right_knee_pitch'"),
    ({"controlled_joints": []}, InputError, "controlled_joints = [] is invalid"),
    ({"controlled_joints": ["right_knee_pitch", "right_knee_pitch"]}, InputError, "controlled_joints[1]"),
    ({"controlled_joints": ["right_knee_pitch", 4]}, InputError, "controlled_joints[1] = 4"),
    ({"controlled_joints": ["right_knee", "left_knee_pitch"]}, ModelError, "controlled_joints[0] = 'right_knee'"),
    ({"controlled_joints": ["right_sole_fixed"]}, InputError, "a moving joint (it is 'fixed')"),
    ({"held_joint_positions_rad": {"neck_roll": 0.0}}, ModelError, "has no joint 'neck_roll'"),
    ({"held_joint_positions_rad": {"neck_yaw": "zero"}}, InputError, "held_joint_positions_rad['neck_yaw'] = 'zero'"),
    ({"held_joint_positions_rad": {"neck_yaw": float("nan")}}, InputError, "= nan is invalid: expected a finite"),
    ({"held_joint_positions_rad": {"right_knee_pitch": 0.1}}, InputError, "either controlled or held"),
    ({"held_joint_positions_rad": [0.0]}, InputError, "held_joint_positions_rad = [0.0]"),
    ({"sole_rectangles_m": {"left_sole": {"x": [0.1, 0.0], "y": [0, 1]}}}, InputError, "min < max"),
    ({"sole_rectangles_m": {"left_sole": {"x": [0, "a"], "y": [0, 1]}}}, InputError, "sole_rectangles_m.left_sole.x[1]"),
    ({"sole_rectangles_m": {"left_sole": {"x": [-0.04, 0.068], "y": [-0.03, 0.04]}}}, InputError,
     "an entry for kicking_sole_frame 'right_sole'"),
    ({"sole_rectangles_m": {"left_shoe": {"x": [0, 1], "y": [0, 1]}}}, ModelError, "sole_rectangles_m.left_shoe"),
    ({"standing": {"pelvis_drop_m": True}}, InputError, "standing.pelvis_drop_m = True"),
    ({"standing": {"pelvis_drop_m": float("inf")}}, InputError, "standing.pelvis_drop_m = inf"),
    ({"standing": {"kicking_sole_position_m": [0, -0.078]}}, InputError, "standing.kicking_sole_position_m"),
    ({"standing": {"pelvis_upright": "yes"}}, InputError, "standing.pelvis_upright = 'yes'"),
    ({"standing": {"knees": 1}}, InputError, "standing.knees = 1"),
    ({"clearance": [{"name": "k", "kicking": ["right_kneecap", [0, 0, 0]], "support": ["left_shank", [0, 0, 0]],
                     "min_gap_m": 0.01}]}, ModelError, "clearance[0].kicking[0] = 'right_kneecap'"),
    ({"clearance": [{"name": "k", "kicking": ["right_shank", [0, 0]], "support": ["left_shank", [0, 0, 0]],
                     "min_gap_m": 0.01}]}, InputError, "clearance[0].kicking[1] = [0, 0]"),
    ({"clearance": [{"name": "k", "kicking": ["right_shank", [0, 0, 0]], "support": ["left_shank", [0, 0, 0]],
                     "min_gap_m": -1}]}, InputError, "clearance[0].min_gap_m = -1"),
    ({"clearance": {"knees": 1}}, InputError, "clearance = {'knees': 1}"),
    ({"frames": {"right_tip": {"body": "right_paw"}}}, ModelError, "frames.right_tip.body = 'right_paw'"),
    ({"frames": {"right_toe": {"body": "right_foot"}}}, InputError, "already has a link 'right_toe'"),
    ({"frames": {"right_tip": {"body": "right_foot", "xyz": [0, 0, float("nan")]}}}, InputError,
     "frames.right_tip.xyz[2] = nan"),
    ({"frames": {"right_tip": {"body": "right_foot", "pos": [0, 0, 0]}}}, InputError, "frames.right_tip.pos"),
    ({"effort_limits_nm": {"right_knee_pitch": 0}}, InputError, "effort_limits_nm['right_knee_pitch'] = 0"),
    ({"effort_limits_nm": {"neck_yaw": 1.0}}, InputError, "expected a controlled joint"),
    ({"velocity_limits_rad_s": {"right_knee_pitch": "fast"}}, InputError, "velocity_limits_rad_s['right_knee_pitch']"),
    ({"packages": {"robots": "no/such/folder"}}, ModelError, "packages.robots"),
    ({"srdf": "nope.srdf"}, ModelError, "srdf = "),
    ({"urdf": "dist:no-such-distribution-xyz/robot.urdf"}, ModelError, "not installed"),
    ({"colour": "red"}, InputError, "colour = 'red' is invalid: expected a known robot config field"),
    ({"support_sole_frame": _DELETE}, InputError, "support_sole_frame = None is invalid"),
]


@pytest.mark.parametrize(("change", "error", "fragment"), CASES, ids=[str(i) for i in range(len(CASES))])
def test_every_field_is_checked(change, error, fragment):
    with pytest.raises(error) as info:
        _load(_doc(**change))
    message = str(info.value)
    assert fragment in message and "\n" not in message


def test_files_that_are_not_configs(tmp_path):
    (tmp_path / "empty.yaml").write_text("")
    (tmp_path / "binary.yaml").write_bytes(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR" + bytes(range(256)))
    (tmp_path / "latin1.yaml").write_bytes("name: caf\xe9\n".encode("latin-1"))
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    (tmp_path / "bad.yaml").write_text("name: [unclosed\n")
    (tmp_path / "twice.yaml").write_text("name: a\nname: b\n")  # YAML itself would keep 'b'
    for name, fragment in (("empty", "is empty"), ("binary", "UTF-8 text"), ("latin1", "byte 9 is not text"),
                           ("list", "a mapping of config fields"), ("bad", "valid yaml"),
                           ("twice", "'name' is given twice at line 1, column 1 and line 2")):
        with pytest.raises(DrakeviaError, match=fragment):
            RobotConfig.from_yaml(tmp_path / f"{name}.yaml")


def test_info_refuses_a_missing_clearance_frame_in_one_line(tmp_path):
    data = _doc(urdf=str(MODEL_DIR / "hoap3.urdf"))
    data["clearance"][3]["kicking"][0] = "right_kneecap"
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(data))
    run = subprocess.run([sys.executable, "-m", "drakevia", "info", "--robot", str(tmp_path / "r.yaml")],
                         capture_output=True, text=True, timeout=300, check=False)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.strip().count("\n") == 0 and "clearance[3].kicking[0] = 'right_kneecap'" in run.stderr


# ------------------------------------------------------------------ hypothesis
JUNK = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=8)
FIELDS = sorted(HOAP3)
NAMES = st.sampled_from(["right_knee_pitch", "left_sole", "right_foot", "neck_yaw", "nope", "", "pelvis"])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(field=st.sampled_from(FIELDS + ["frames", "effort_limits_nm", "velocity_limits_rad_s", "packages"]),
       value=JUNK | NAMES | st.lists(NAMES, max_size=3) | st.dictionaries(NAMES, JUNK, max_size=3))
def test_random_field_values_load_or_raise_drakevia_errors(field, value):
    try:
        cfg = _load(_doc(**{field: value}))
    except DrakeviaError as exc:
        assert "\n" not in str(exc)
        return
    assert isinstance(cfg, RobotConfig)
    assert all(math.isfinite(v) for v in cfg.held_joint_positions_rad.values())
    assert set(cfg.controlled_joints).isdisjoint(cfg.held_joint_positions_rad)


@settings(max_examples=100, deadline=None)
@given(doc=JUNK)
def test_random_documents_raise_drakevia_errors(doc):
    with pytest.raises(DrakeviaError):
        _load(doc)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(raw=st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
def test_random_files_load_or_raise_drakevia_errors(tmp_path, raw):
    path = tmp_path / "r.yaml"
    path.write_bytes(raw)
    try:
        RobotConfig.from_yaml(path)
    except DrakeviaError as exc:
        assert "\n" not in str(exc).strip() or "YAML" in str(exc)


# -------------------------------------------------------------- URDF and names
def test_hoap3_sole_and_toe_frames_are_plain_urdf_for_a_second_parser():
    """MuJoCo (another URDF reader) finds the same sole and toe frames where Drake puts them."""
    mujoco = pytest.importorskip("mujoco")
    from drakevia.model.humanoid import HumanoidModel

    text = (MODEL_DIR / "hoap3.urdf").read_text()
    assert "<frame " not in text
    spec = mujoco.MjSpec.from_file(str(MODEL_DIR / "hoap3.urdf"))
    spec.compiler.fusestatic = False  # keep the massless marker links as bodies
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    drake = HumanoidModel.load()
    zero = np.zeros(drake.n)
    ref = data.xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "left_sole")]
    for name in ("right_sole", "right_toe", "left_toe", "right_foot"):
        pos = data.xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)] - ref
        np.testing.assert_allclose(pos, drake.frame_pose(name, zero)[0], atol=1e-12)


def test_limits_come_from_the_urdf_unless_overridden():
    from drakevia.model.humanoid import HumanoidModel

    data = _doc(urdf=str(MODEL_DIR / "hoap3.urdf"), effort_limits_nm={"waist_pitch": 2.0},
                velocity_limits_rad_s={"right_knee_pitch": 5.0})
    model = HumanoidModel(RobotConfig.from_dict(data, base_dir=MODEL_DIR))
    base = HumanoidModel.load()
    k = model.joint_names.index("waist_pitch")
    assert model.effort_limits_nm[k] == 2.0 and base.effort_limits_nm[k] == 4.5
    knee = model.joint_names.index("right_knee_pitch")
    assert model.velocity_limits_rad_s[knee] == 5.0 and base.velocity_limits_rad_s[knee] == 10.0
    actuator = next(model.plant.get_joint_actuator(i) for i in model.plant.GetJointActuatorIndices()
                    if model.plant.get_joint_actuator(i).joint().name() == "waist_pitch")
    assert actuator.effort_limit() == 2.0


def test_robot_references_resolve_against_the_naming_file(tmp_path, monkeypatch):
    assert resolve_robot(None) == default_robot_config_path()
    assert robot_reference(resolve_robot("hoap3")) == "hoap3"
    (tmp_path / "specs").mkdir()
    copy_path = tmp_path / "specs" / "mine.yaml"
    copy_path.write_text(yaml.safe_dump(_doc(urdf=str(MODEL_DIR / "hoap3.urdf"))))
    monkeypatch.chdir(ROOT)
    assert resolve_robot("mine.yaml", tmp_path / "specs") == copy_path.resolve()
    assert robot_reference(copy_path) == str(copy_path.resolve())
    with pytest.raises(InputError, match="robot = 'mine.yaml' is invalid: expected a shipped robot name"):
        resolve_robot("mine.yaml")
