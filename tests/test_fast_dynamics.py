"""BatchDynamics against DrakeGridDynamics.evaluate (Drake, AutoDiffXd) on random states."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from drakevia import InputError
from drakevia.model import rnea_compiled
from drakevia.model.batch_dynamics import VALUES_PASS_MIN_SAMPLES, BatchDynamics
from drakevia.model.config import RobotConfig
from drakevia.model.drake_dynamics import DrakeGridDynamics
from drakevia.model.humanoid import GRAVITY_M_S2, HumanoidModel
from drakevia.model.passes import numpy_passes

MODEL_DIR = Path(__file__).resolve().parents[1] / "models" / "hoap3_urdf"


@pytest.fixture(scope="module")
def fast(model, passes) -> BatchDynamics:
    return BatchDynamics(model)


def _points(model: HumanoidModel) -> list[tuple[str, np.ndarray]]:
    return [(model.config.kicking_sole_frame, np.array(model.config.kicking_rectangle.corners_m())),
            (model.config.kicking_toe_frame, np.zeros((1, 3))),
            ("left_shank", np.zeros((1, 3))),
            ("right_shank", np.array([[0.01, -0.02, -0.03], [0.0, 0.0, 0.0]])),
            (model.config.support_sole_frame, np.array([[0.02, 0.01, 0.0]]))]


def _states(model: HumanoidModel, k: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random q within the joint limits (rad), v and vd of a few rad/s and rad/s^2."""
    rng = np.random.default_rng(seed)
    lo, hi = model.position_limits_rad.T
    return (rng.uniform(lo, hi, (k, model.n)), rng.uniform(-3.0, 3.0, (k, model.n)),
            rng.uniform(-4.0, 4.0, (k, model.n)))


def _assert_same(model: HumanoidModel, fast: BatchDynamics, q, v, vd, points) -> None:
    ref = DrakeGridDynamics(model).evaluate(q, v, vd, points)
    got = fast.evaluate(q, v, vd, points)
    assert got.values.shape == ref.values.shape and got.jacobians.shape == ref.jacobians.shape
    assert (got.n, got.n_points) == (ref.n, ref.n_points)
    np.testing.assert_allclose(got.values, ref.values, rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(got.jacobians, ref.jacobians, rtol=1e-9,
                               atol=1e-9 * np.abs(ref.jacobians).max())


@pytest.mark.parametrize("k", [20, VALUES_PASS_MIN_SAMPLES + 72])
def test_values_equal_drake(model, fast, k):
    """Both values-only passes (the tangents' layout below VALUES_PASS_MIN_SAMPLES, rnea_values' from it on)."""
    q, v, vd = _states(model, k, seed=0)
    ref = DrakeGridDynamics(model).evaluate(q, v, vd, _points(model), gradient=False)
    got = fast.evaluate(q, v, vd, _points(model), gradient=False)
    assert got.jacobians is None
    np.testing.assert_allclose(got.values, ref.values, rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(got.points_m[:, 0], model.points_in_world(
        model.config.kicking_sole_frame, model.config.kicking_rectangle.corners_m(), q)[:, 0], atol=1e-12)


def test_jacobians_equal_drake(model, fast):
    q, v, vd = _states(model, 20, seed=1)
    _assert_same(model, fast, q, v, vd, _points(model))
    # values with and without the gradient pass agree to rounding
    np.testing.assert_allclose(fast.evaluate(q, v, vd, _points(model)).values,
                               fast.evaluate(q, v, vd, _points(model), gradient=False).values, atol=1e-12)


def test_no_points_and_single_sample(model, fast):
    q, v, vd = _states(model, 1, seed=2)
    _assert_same(model, fast, q, v, vd, [])
    single = fast.evaluate(q[0], v[0], vd[0], _points(model))
    assert single.values.shape == (1, model.n + 6 + 3 * 9)
    np.testing.assert_allclose(single.values, fast.evaluate(q, v, vd, _points(model)).values, atol=1e-14)


def test_static_wrench_is_weight_through_the_com(model, fast):
    q, _, _ = _states(model, 20, seed=3)
    zero = np.zeros_like(q)
    wrench = fast.evaluate(q, zero, zero, gradient=False).values[:, model.n:model.n + 6]
    moment, force = wrench[:, :3], wrench[:, 3:]
    np.testing.assert_allclose(force, np.tile([0.0, 0.0, model.total_mass_kg * GRAVITY_M_S2], (20, 1)),
                               atol=1e-9)
    zmp = np.stack([-moment[:, 1] / force[:, 2], moment[:, 0] / force[:, 2]], axis=1)
    np.testing.assert_allclose(zmp, model.com(q)[:, :2], atol=1e-9)


def test_support_leg_is_traversed_in_reverse(model, fast):
    # The URDF runs pelvis -> feet; rooted at the left foot, the left leg is walked backwards.
    for j, name in enumerate(model.joint_names):
        assert fast.sign[j] == (-1.0 if name.startswith("left_") else 1.0), name
    assert fast.parent[model.joint_names.index("left_ankle_roll")] == -1


@pytest.mark.parametrize("bad", [np.zeros(12), np.zeros((3, 12)), np.zeros((2, 3, 13)), np.zeros((0, 13)),
                                 np.full((2, 13), np.nan), [["a"] * 13]])
def test_bad_shapes_raise(fast, bad):
    good = np.zeros((2, 13))
    with pytest.raises(InputError):
        fast.evaluate(bad, good, good)
    with pytest.raises(InputError):
        fast.evaluate(good, good, bad)


def test_bad_sample_counts_and_points_raise(fast):
    with pytest.raises(InputError):
        fast.evaluate(np.zeros((2, 13)), np.zeros((3, 13)), np.zeros((2, 13)))
    zero = np.zeros((2, 13))
    for points in ([("no_such_frame", np.zeros((1, 3)))], [("right_toe", np.zeros((1, 2)))],
                   [("right_toe",)], [("right_toe", [[np.inf, 0.0, 0.0]])], [("world", np.zeros((1, 3)))]):
        with pytest.raises(InputError):
            fast.evaluate(zero, zero, zero, points)


def _variant(tmp_path: Path) -> HumanoidModel:
    """HOAP-3 with another controlled subset (held legs joints, arms and neck controlled), tilted
    joint frames, a skew axis, joint damping and rotor inertia."""
    urdf = (MODEL_DIR / "hoap3.urdf").read_text()
    urdf = urdf.replace('<robot name="', '<robot xmlns:drake="http://drake.mit.edu" name="', 1)
    urdf = re.sub(r'(<joint name="\w+" type="revolute">)', r'\1\n    <dynamics damping="0.03"/>', urdf)
    urdf = re.sub(r'<actuator name="(\w+)"/>', r'<actuator name="\1"><drake:rotor_inertia value="2e-5"/>'
                  r'<drake:gear_ratio value="10"/></actuator>', urdf)
    for joint, rpy in (("left_knee_pitch", "0.1 -0.2 0.3"), ("right_hip_pitch", "-0.3 0.1 0.2"),
                       ("right_shoulder_pitch", "0.2 0.3 -0.1")):
        urdf = re.sub(rf'(<joint name="{joint}".*?<origin xyz="[^"]*") rpy="[^"]*"', rf'\1 rpy="{rpy}"',
                      urdf, count=1, flags=re.S)
    urdf = re.sub(r'(<joint name="left_hip_pitch".*?<axis) xyz="[^"]*"', r'\1 xyz="0 0.6 0.8"', urdf,
                  count=1, flags=re.S)
    (tmp_path / "hoap3.urdf").write_text(urdf)
    data = yaml.safe_load((MODEL_DIR / "hoap3_robot.yaml").read_text())
    data["controlled_joints"] = ["right_hip_roll", "right_hip_pitch", "right_knee_pitch", "left_ankle_roll",
                                 "left_knee_pitch", "left_hip_pitch", "right_shoulder_pitch",
                                 "left_elbow_pitch", "neck_yaw"]
    data["held_joint_positions_rad"] = {"left_hip_yaw": 0.2, "left_ankle_pitch": -0.3, "waist_pitch": 0.4,
                                        "right_elbow_pitch": 0.5, "right_ankle_roll": 0.1}
    return HumanoidModel(RobotConfig.from_dict(data, base_dir=tmp_path))


def test_differently_shaped_model(tmp_path, passes):
    model = _variant(tmp_path)
    fast = BatchDynamics(model)
    assert model.n == 9 and np.all(fast._damping == 0.03) and np.allclose(fast._reflected, 2e-5 * 10**2)
    q, v, vd = _states(model, 12, seed=4)
    points = [("right_toe", np.zeros((1, 3))), ("head", np.full((2, 3), 0.01)),
              ("left_forearm", np.array([[0.0, 0.0, -0.05]])), ("left_sole", np.zeros((1, 3)))]
    _assert_same(model, fast, q, v, vd, points)


def test_calls_of_other_sizes_leave_no_trace(model, fast):
    q, v, vd = _states(model, 7, seed=5)
    first = fast.evaluate(q, v, vd, _points(model))
    for k, gradient in ((3, True), (25, True), (2, False), (7, False)):
        fast.evaluate(*_states(model, k, seed=6 + k), _points(model)[:2], gradient=gradient)
    again = fast.evaluate(q, v, vd, _points(model))
    fresh = BatchDynamics(model).evaluate(q, v, vd, _points(model))
    for other in (again, fresh):
        np.testing.assert_array_equal(other.values, first.values)
        np.testing.assert_array_equal(other.jacobians, first.jacobians)


def _both_passes(model: HumanoidModel, q, v, vd, points, seeds):
    fast = BatchDynamics(model)
    got = fast.evaluate(q, v, vd, points, seeds=seeds)
    with numpy_passes():
        ref = fast.evaluate(q, v, vd, points, seeds=seeds)
    return got, ref


@pytest.mark.parametrize("k, width", [(1, 1), (9, 2), (31, 4), (1100, 3)])
def test_compiled_kernel_equals_numpy_along_directions(model, tmp_path, k, width):
    """The C kernel (ancestor and subtree slots only, transforms made inside) against the numpy pass
    (every preorder slot) along random directions, on HOAP-3 and on a model with damping, rotor inertia,
    tilted frames and a skew axis."""
    assert rnea_compiled.available()
    rng = np.random.default_rng(k)
    for robot, points in ((model, _points(model)), (_variant(tmp_path), [("head", np.full((2, 3), 0.01))])):
        q, v, vd = _states(robot, k, seed=k)
        seeds = [rng.normal(size=(k, width)) for _ in range(3)]
        got, ref = _both_passes(robot, q, v, vd, points, seeds)
        assert got.jacobians.shape == ref.jacobians.shape == (k, robot.n + 6 + 3 * got.n_points, width * robot.n)
        np.testing.assert_allclose(got.values, ref.values, rtol=0.0, atol=1e-12 * np.abs(ref.values).max())
        np.testing.assert_allclose(got.jacobians, ref.jacobians, rtol=0.0,
                                   atol=1e-12 * np.abs(ref.jacobians).max())


def test_compiled_kernel_checks_its_buffers(model):
    """The raw kernel refuses buffers of the wrong size with a ValueError that names them (no crash)."""
    kernel = rnea_compiled._kernel()
    assert kernel is not None
    fast, n = BatchDynamics(model), model.n
    arrays = rnea_compiled._tree_arrays(fast)
    good = [np.zeros((2, n))] * 3 + [np.zeros((2, 1))] * 3
    with pytest.raises(ValueError, match="tau"):
        kernel.newton_euler(n, 2, 1, *arrays, *good, np.zeros((2, n, 1 + n - 1)), np.zeros((2, 6, 1 + n)))
    with pytest.raises(ValueError, match="q"):
        kernel.newton_euler(n, 2, 1, *arrays, np.zeros((3, n)), *good[1:], np.zeros((2, n, 1 + n)),
                            np.zeros((2, 6, 1 + n)))
    with pytest.raises(ValueError, match="K = 0"):
        kernel.newton_euler(n, 0, 1, *arrays, *good, np.zeros(0), np.zeros(0))


def test_com_of_the_tree_equals_drake(model, passes):
    """BatchDynamics.com (the composite bodies' centres, placed by the point pass) against Drake's."""
    q, _, _ = _states(model, 40, seed=9)
    np.testing.assert_allclose(BatchDynamics(model).com(q), model.com(q), rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(BatchDynamics(model).com(q[0]), model.com(q[:1]), rtol=0.0, atol=1e-12)
