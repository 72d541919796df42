"""Physics of the robot layer: ZMP, inverse dynamics, energy, gradients, standing posture."""

from __future__ import annotations

import numpy as np
import pytest

from drakevia import InputError, PostureError
from drakevia.model.drake_dynamics import DrakeGridDynamics
from drakevia.model.humanoid import GRAVITY_M_S2
from drakevia.model.standing import standing_posture


@pytest.fixture(scope="module")
def stand(model):
    return standing_posture(model)


def _smooth(model, t: np.ndarray, seed: int = 0, amp: float = 0.25):
    """A random smooth joint trajectory around the middle of the joint ranges, with derivatives."""
    rng = np.random.default_rng(seed)
    lo, hi = model.position_limits_rad.T
    mid = np.clip(0.0, lo + 0.3, hi - 0.3)
    a, w, ph = rng.uniform(0.3, 1.0, (3, model.n)) * [[amp], [6.0], [3.0]]
    arg = np.outer(t, w) + ph
    return (mid + a * np.sin(arg), a * w * np.cos(arg), -a * w**2 * np.sin(arg))


def test_static_zmp_is_the_com_projection(model):
    rng = np.random.default_rng(3)
    lo, hi = model.position_limits_rad.T
    q = rng.uniform(lo, hi, size=(20, model.n))
    zero = np.zeros_like(q)
    dyn = model.inverse_dynamics(q, zero, zero)
    com = model.com(q)
    np.testing.assert_allclose(dyn.zmp_m, com[:, :2], atol=1e-9)
    np.testing.assert_allclose(dyn.force_n, np.tile([0, 0, model.total_mass_kg * GRAVITY_M_S2], (20, 1)),
                               atol=1e-9)


def test_torques_equal_mass_matrix_form(model):
    t = np.linspace(0.0, 1.5, 7)
    q, v, vd = _smooth(model, t, seed=1)
    dyn = model.inverse_dynamics(q, v, vd)
    plant, ctx = model.plant, model.plant.CreateDefaultContext()
    for k in range(len(t)):
        qf, vf, af = np.zeros(model.nq), np.zeros(model.nv), np.zeros(model.nv)
        qf[model.position_indices], vf[model.velocity_indices], af[model.velocity_indices] = q[k], v[k], vd[k]
        plant.SetPositions(ctx, qf)
        plant.SetVelocities(ctx, vf)
        full = (plant.CalcMassMatrix(ctx) @ af + plant.CalcBiasTerm(ctx)
                - plant.CalcGravityGeneralizedForces(ctx))
        np.testing.assert_allclose(dyn.tau_nm[k], full[model.velocity_indices], atol=1e-10)
        np.testing.assert_allclose(dyn.wrench[k], full[model.ground_velocity_indices], atol=1e-10)


def _energy(model, q, v) -> np.ndarray:
    plant, ctx = model.plant, model.plant.CreateDefaultContext()
    out = []
    for qk, vk in zip(q, v):
        qf, vf = np.zeros(model.nq), np.zeros(model.nv)
        qf[model.position_indices], vf[model.velocity_indices] = qk, vk
        plant.SetPositions(ctx, qf)
        plant.SetVelocities(ctx, vf)
        out.append(plant.CalcKineticEnergy(ctx) + plant.CalcPotentialEnergy(ctx))
    return np.array(out)


def test_torque_power_is_the_rate_of_change_of_energy(model):
    t = np.linspace(0.1, 1.4, 9)
    h = 1e-4
    q, v, vd = _smooth(model, t, seed=2)
    power = np.sum(model.inverse_dynamics(q, v, vd).tau_nm * v, axis=1)
    # d/dt (KE + PE) by a 4th-order central difference in time along the same trajectory.
    e = [_energy(model, *_smooth(model, t + s * h, seed=2)[:2]) for s in (-2, -1, 1, 2)]
    de_dt = (e[0] - 8 * e[1] + 8 * e[2] - e[3]) / (12 * h)
    np.testing.assert_allclose(power, de_dt, rtol=1e-7, atol=1e-7)
    assert np.max(np.abs(power)) > 0.5  # the test trajectory does real work


def test_zmp_from_com_acceleration_and_angular_momentum(model):
    """ZMP from the wrench equals the Newton-Euler formula on CoM and centroidal momentum."""
    t0, h = 0.7, 1e-3
    steps = np.arange(-2, 3)
    q, v, vd = _smooth(model, t0 + steps * h, seed=4, amp=0.35)
    plant, ctx = model.plant, model.plant.CreateDefaultContext()
    com, h_g = [], []
    for qk, vk in zip(q, v):
        qf, vf = np.zeros(model.nq), np.zeros(model.nv)
        qf[model.position_indices], vf[model.velocity_indices] = qk, vk
        plant.SetPositions(ctx, qf)
        plant.SetVelocities(ctx, vf)
        c = plant.CalcCenterOfMassPositionInWorld(ctx)
        com.append(c)
        h_g.append(plant.CalcSpatialMomentumInWorldAboutPoint(ctx, c).rotational())
    com, h_g = np.array(com), np.array(h_g)
    w = np.array([1, -8, 0, 8, -1]) / (12 * h)
    w2 = np.array([-1, 16, -30, 16, -1]) / (12 * h * h)
    c, c_dd, dh_g = com[2], w2 @ com, w @ h_g
    mass = model.total_mass_kg
    force = mass * (c_dd + [0, 0, GRAVITY_M_S2])
    moment = mass * np.cross(c, c_dd + [0, 0, GRAVITY_M_S2]) + dh_g
    expected = np.array([-moment[1] / force[2], moment[0] / force[2]])
    dyn = model.inverse_dynamics(q[2], v[2], vd[2])
    np.testing.assert_allclose(dyn.force_n[0], force, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(dyn.zmp_m[0], expected, atol=1e-6)
    assert np.linalg.norm(dyn.zmp_m[0] - c[:2]) > 5e-3  # the motion moves the ZMP off the CoM


def test_grid_jacobians_match_finite_differences(model):
    t = np.array([0.2, 0.9])
    q, v, vd = _smooth(model, t, seed=5)
    pts = [(model.config.kicking_toe_frame, np.zeros((1, 3))),
           (model.config.kicking_sole_frame, np.array(model.config.kicking_rectangle.corners_m()))]
    grid = DrakeGridDynamics(model)
    ev = grid.evaluate(q, v, vd, pts)
    h = 1e-6
    for k in range(len(t)):
        s = np.concatenate([q[k], v[k], vd[k]])
        num = np.zeros_like(ev.jacobians[k])
        for i in range(s.size):
            rows = []
            for sign in (1, -1):
                x = s.copy()
                x[i] += sign * h
                rows.append(grid.evaluate(x[None, :13], x[None, 13:26], x[None, 26:], pts,
                                          gradient=False).values[0])
            num[:, i] = (rows[0] - rows[1]) / (2 * h)
        np.testing.assert_allclose(ev.jacobians[k], num, atol=2e-7 * max(1.0, np.abs(num).max()))
    np.testing.assert_allclose(ev.tau_nm, model.inverse_dynamics(q, v, vd).tau_nm, atol=1e-12)


def test_autodiff_scalars_pass_through(model):
    """Every method accepts AutoDiffXd arrays; toe pose and ZMP gradients match central differences."""
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    q, v, vd = (x[0] for x in _smooth(model, np.array([0.5]), seed=6))
    x = InitializeAutoDiff(np.concatenate([q, v, vd]))
    qa, va, aa = x[:13, 0], x[13:26, 0], x[26:, 0]
    p, rot = model.frame_pose("right_toe", qa)
    zmp = model.zmp(qa, va, aa)[0]
    values = np.concatenate([ExtractValue(p).ravel(), ExtractValue(rot).ravel(), ExtractValue(zmp).ravel()])
    grads = np.vstack([ExtractGradient(p), ExtractGradient(rot.ravel()), ExtractGradient(zmp)])

    def f(s):
        pp, rr = model.frame_pose("right_toe", s[:13])
        return np.concatenate([pp, rr.ravel(), model.zmp(s[:13], s[13:26], s[26:])[0]])

    s0, h = np.concatenate([q, v, vd]), 1e-6
    np.testing.assert_allclose(values, f(s0), atol=1e-12)
    num = np.column_stack([(f(s0 + h * e) - f(s0 - h * e)) / (2 * h) for e in np.eye(39)])
    np.testing.assert_allclose(grads, num, atol=1e-6)


def test_standing_posture(model, stand):
    cfg = model.config
    q = stand.q_rad
    lo, hi = model.position_limits_rad.T
    assert np.all(q >= lo) and np.all(q <= hi)
    np.testing.assert_allclose(model.com(q)[:2], cfg.support_rectangle.centre_m, atol=5e-4)
    for frame, place in ((cfg.support_sole_frame, [0, 0, 0]),
                         (cfg.kicking_sole_frame, cfg.kicking_sole_position_m)):
        p, rot = model.frame_pose(frame, q)
        np.testing.assert_allclose(p, place, atol=1e-9)
        angle = np.arccos(np.clip((np.trace(rot) - 1) / 2, -1, 1))
        assert angle < 1e-6
    straight = model.frame_pose(cfg.pelvis_body, np.zeros(model.n))[0][2]
    assert stand.pelvis_height_m == pytest.approx(straight - 0.015, abs=1e-9)
    torso = model.frame_pose(cfg.torso_body, q)[1]
    assert np.arccos(torso[2, 2]) < 1e-6
    # Standing still, the floor carries the weight at the CoM: ZMP at the support sole centre.
    zmp = model.zmp(q, 0 * q, 0 * q)[0]
    np.testing.assert_allclose(zmp, cfg.support_rectangle.centre_m, atol=5e-4)


def test_standing_posture_depth_is_configurable(model):
    deep = standing_posture(model, pelvis_drop_m=0.03)
    straight = model.frame_pose(model.config.pelvis_body, np.zeros(model.n))[0][2]
    assert deep.pelvis_height_m == pytest.approx(straight - 0.03, abs=1e-9)


def test_standing_posture_errors(model):
    with pytest.raises(InputError, match="pelvis_drop_m = -0.01"):
        standing_posture(model, pelvis_drop_m=-0.01)
    with pytest.raises(PostureError, match="kicking sole position"):
        standing_posture(model, kicking_sole_position_m=[0.0, -0.40, 0.0])
