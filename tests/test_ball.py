"""drakevia.ball against independent computations: finite-impulse simulation, sampled points, integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from drakevia.ball.flight import (
    ballistic_landing,
    launch_speed_for_clearance,
    launch_speed_for_landing,
    launch_speed_for_roll,
    roll,
)
from drakevia.ball.impulse import (
    BallModel,
    ball_mobility,
    hunt_crossley_restitution,
    impulse,
)
from drakevia.ball.mobility import (
    ServoGains,
    _pulse_response,
    mass_matrix,
    point_jacobian,
    robot_mobility,
    servo_mobility,
)
from drakevia.ball.sdf import (
    SoleBox,
    box_point_distance,
    foot_ball_distance,
    kicking_sole_box,
)
from drakevia.model.humanoid import GRAVITY_M_S2

G = GRAVITY_M_S2


@pytest.fixture(scope="module")
def model():
    from drakevia.model.loading import load_model

    return load_model()


@pytest.fixture(scope="module")
def kick_posture(model):
    rng = np.random.default_rng(3)
    return 0.3 * rng.uniform(-1, 1, model.n)


# ----------------------------------------------------------------- effective mass
def test_effective_mass_matches_finite_impulse_simulation(model, kick_posture):
    """A short large force at the toe point of a plant welded at the support sole (Drake's own forward
    dynamics, integrated by its Simulator) changes the point's velocity by W_r P."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.math import SpatialForce
    from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
    from pydrake.systems.analysis import Simulator

    from drakevia.model.robot_plant import add_robot

    cfg = model.config
    plant = MultibodyPlant(0.0)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    add_robot(plant, cfg, None)  # the config's frames, held joints welded at their angles
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(cfg.support_sole_frame), RigidTransform())
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    q = np.zeros(plant.num_positions())
    for name, value in zip(model.joint_names, kick_posture):
        q[plant.GetJointByName(name).position_start()] = value
    plant.SetPositions(ctx, q)
    frame = plant.GetFrameByName(cfg.kicking_toe_frame)
    body = frame.body()
    p_body = frame.GetFixedPoseInBodyFrame().translation()
    normal = np.array([0.8, 0.1, 0.59])
    normal /= np.linalg.norm(normal)
    impulse_n_s, duration = 1e-3, 1e-5
    force = ExternallyAppliedSpatialForce()
    force.body_index = body.index()
    force.p_BoBq_B = p_body
    force.F_Bq_W = SpatialForce(np.zeros(3), normal * impulse_n_s / duration)
    plant.get_applied_spatial_force_input_port().FixValue(ctx, [force])
    simulator = Simulator(plant, ctx)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    simulator.AdvanceTo(duration)
    v_point = frame.CalcSpatialVelocityInWorld(ctx).translational()
    w = robot_mobility(model, kick_posture, cfg.kicking_toe_frame, np.zeros(3))
    np.testing.assert_allclose(v_point, w @ normal * impulse_n_s, rtol=2e-3, atol=1e-6)
    m_eff = 1 / (normal @ w @ normal)
    assert m_eff == pytest.approx(impulse_n_s / (normal @ v_point), rel=2e-3)


def test_servo_pulse_response_matches_integration(model, kick_posture):
    """H(T) from the matrix exponential equals a numerical integration of the linear servo model,
    and without gains it is M^-1 (the rigid mobility)."""
    mass = mass_matrix(model, kick_posture)
    n = model.n
    kp, kd = np.full(n, 300.0), np.full(n, 6.0)
    duration = 4.8e-3
    g = np.random.default_rng(1).normal(size=n)

    def rhs(t, y):
        phi = math.pi / (2 * duration) * math.sin(math.pi * t / duration)
        return np.r_[y[n:], np.linalg.solve(mass, g * phi - kd * y[n:] - kp * y[:n])]

    sol = solve_ivp(rhs, (0, duration), np.zeros(2 * n), method="Radau", rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(
        _pulse_response(mass, kp, kd, duration) @ g, sol.y[n:, -1], rtol=1e-5, atol=1e-8
    )
    np.testing.assert_allclose(
        _pulse_response(mass, 0 * kp, 0 * kd, duration), np.linalg.inv(mass), rtol=1e-8, atol=1e-8
    )


def test_servo_mobility_is_stiffer_than_free_joints(model, kick_posture):
    ball = BallModel()
    u = np.array([1.0, 0.0, 0.0])
    free = robot_mobility(model, kick_posture, "right_toe", np.zeros(3))
    servo, duration = servo_mobility(
        model, kick_posture, "right_toe", np.zeros(3), u, ServoGains.uniform(model.n, 300, 6), ball
    )
    assert u @ servo @ u < u @ free @ u
    assert 3e-3 < duration < 6e-3
    zero, _ = servo_mobility(
        model, kick_posture, "right_toe", np.zeros(3), u, ServoGains.uniform(model.n, 0, 0), ball
    )
    np.testing.assert_allclose(zero, free, rtol=1e-7, atol=1e-9)


# ----------------------------------------------------------------- the impulse
def test_frictionless_impulse_is_the_classic_formula():
    ball = BallModel(restitution=0.6, friction=0.0)
    m_eff = 0.4
    n = np.array([0.8, 0.0, 0.6])
    v_foot = np.array([2.0, 0.1, 0.3])
    out = impulse(np.eye(3) / m_eff, n, v_foot, ball)
    classic = 1.6 * m_eff / (m_eff + ball.mass_kg) * (n @ v_foot) * n
    np.testing.assert_allclose(out.velocity_m_s, classic, rtol=1e-12)


@pytest.mark.parametrize("mu", [0.05, 2.0])
def test_impulse_matches_a_compliant_contact_integration(mu):
    """A point-mass foot hits a hollow ball through a Walton-Braun spring (unloading stiffer by 1/e^2,
    so the restitution is exactly e) with a regularised Coulomb friction: slip (small mu) and stick
    (large mu) outcomes equal the rigid impulse model's."""
    ball = BallModel(restitution=0.5, friction=mu)
    m_f, e, k1 = 0.3, 0.5, 2e5
    k2 = k1 / e**2
    n = np.array([1.0, 0.0, 0.0])
    v_foot = np.array([2.0, 0.0, -0.8])
    I_b = ball.inertia_ratio * ball.mass_kg * ball.radius_m**2
    state = {"dmax": 0.0}

    def rhs(t, y):
        xf, vf, xb, vb, wb = y[:3], y[3:6], y[6:9], y[9:12], y[12:15]
        delta = n @ (xf - xb)
        if delta <= 0:
            fn = 0.0
        else:
            state["dmax"] = max(state["dmax"], delta) if n @ (vf - vb) > 0 else state["dmax"]
            loading = n @ (vf - vb) > 0
            fn = k1 * delta if loading else max(k2 * (delta - state["dmax"] * (1 - k1 / k2)), 0.0)
        slip = vb + np.cross(wb, -ball.radius_m * n) - vf
        slip_t = slip - (slip @ n) * n
        speed = np.linalg.norm(slip_t)
        ft = -mu * fn * np.tanh(speed / 1e-4) * (slip_t / speed if speed > 0 else 0 * slip_t)
        f_ball = fn * n + ft
        return np.r_[vf, -f_ball / m_f, vb, f_ball / ball.mass_kg, np.cross(-ball.radius_m * n, f_ball) / I_b]

    y0 = np.r_[np.zeros(3), v_foot, np.zeros(3), np.zeros(3), np.zeros(3)]
    y0[0] = 1e-9
    sol = solve_ivp(rhs, (0, 4e-3), y0, method="LSODA", rtol=1e-9, atol=1e-12, max_step=2e-6)
    out = impulse(np.eye(3) / m_f, n, v_foot, ball)
    assert out.sticks == (mu > 1)
    np.testing.assert_allclose(sol.y[9:12, -1], out.velocity_m_s, rtol=0.02, atol=0.01)
    np.testing.assert_allclose(sol.y[12:15, -1], out.spin_rad_s, rtol=0.03, atol=0.3)


def test_stick_and_slip_laws_hold():
    w_r = np.array([[3.0, 0.5, 0.2], [0.5, 2.0, 0.1], [0.2, 0.1, 4.0]])
    n = np.array([0.8, 0.0, 0.6])
    v_foot = np.array([1.5, 0.4, -0.5])
    for mu in (0.01, 10.0):
        ball = BallModel(restitution=0.4, friction=mu)
        out = impulse(w_r, n, v_foot, ball)
        u1 = -v_foot + (w_r + ball_mobility(ball, n)) @ out.impulse_n_s
        assert n @ u1 == pytest.approx(0.4 * (n @ v_foot), rel=1e-9)
        p_t = out.impulse_n_s - out.normal_impulse_n_s * n
        if out.sticks:
            np.testing.assert_allclose(u1 - (u1 @ n) * n, 0, atol=1e-12)
        else:
            assert np.linalg.norm(p_t) == pytest.approx(mu * out.normal_impulse_n_s, rel=1e-9)


def test_hunt_crossley_restitution_matches_integration():
    m, k, d, v0 = 0.05, 2e4, 0.3, 2.0

    def rhs(t, y):
        return [y[1], -k * y[0] * max(1 + d * y[1], 0.0) / m]

    def ends(t, y):
        return y[0] if t > 1e-6 else 1.0

    ends.terminal, ends.direction = True, -1
    sol = solve_ivp(rhs, (0, 0.05), [0.0, v0], events=ends, rtol=1e-10, atol=1e-13)
    assert hunt_crossley_restitution(d * v0) == pytest.approx(-sol.y[1, -1] / v0, abs=2e-3)


@pytest.mark.slow
def test_throw_test_approaches_the_continuous_law_as_the_step_shrinks():
    from drakevia.ball.calibrate import contact_restitution, simulated_ball_model
    from drakevia.sim.settings import SimSettings

    fine = SimSettings(time_step_s=2e-5)
    model_fine = simulated_ball_model(fine)
    e_fine = contact_restitution(fine, speed_m_s=2.0)
    assert e_fine == pytest.approx(hunt_crossley_restitution(model_fine.dissipation_s_m * 2.0), abs=0.03)
    assert contact_restitution(SimSettings(), speed_m_s=2.0) < e_fine - 0.15  # the 1 ms step dissipates


def test_throw_test_restitution_depends_on_the_step_phase_and_less_on_a_finer_step():
    """The 1 ms step's contact (five steps long) loses more energy the later in a step the surfaces
    meet: e falls by more than 0.1 across the step (measured 0.46 -> 0.33 at 2 m/s); at a 0.25 ms step
    the same phases differ by less than 0.03, the discretisation effect that is the scatter of the 1 ms
    launch speeds (docs/table1_foot.md). The default throw (phase None) sits inside the 1 ms range."""
    from drakevia.ball.calibrate import contact_restitution
    from drakevia.errors import InputError
    from drakevia.sim.settings import SimSettings

    coarse, fine = SimSettings(), SimSettings(time_step_s=2.5e-4)
    phases = (0.05, 0.35, 0.65, 0.95)
    e_coarse = [contact_restitution(coarse, speed_m_s=2.0, phase=ph) for ph in phases]
    e_fine = [contact_restitution(fine, speed_m_s=2.0, phase=ph) for ph in phases]
    assert all(a > b for a, b in zip(e_coarse, e_coarse[1:]))
    assert e_coarse[0] - e_coarse[-1] > 0.1
    assert max(e_fine) - min(e_fine) < 0.03
    assert e_coarse[-1] < contact_restitution(coarse, speed_m_s=2.0) < e_coarse[0]
    with pytest.raises(InputError, match="^phase = 1.0"):
        contact_restitution(coarse, phase=1.0)


# ----------------------------------------------------------------- signed distance
BOX = SoleBox("right_sole", (0.014, -0.005, 0.006), (0.054, 0.0365, 0.006))


def _surface_samples(box: SoleBox, step: float = 5e-4) -> np.ndarray:
    c, h = np.asarray(box.centre_m), np.asarray(box.half_extents_m)
    axes = [np.arange(-hi, hi + step / 2, step) for hi in h]
    pts = []
    for ax in range(3):
        others = [i for i in range(3) if i != ax]
        a, b = np.meshgrid(axes[others[0]], axes[others[1]], indexing="ij")
        for s in (-1, 1):
            p = np.zeros((a.size, 3))
            p[:, others[0]], p[:, others[1]], p[:, ax] = a.ravel(), b.ravel(), s * h[ax]
            pts.append(p)
    return np.concatenate(pts) + c


def test_box_distance_matches_sampled_surface():
    rng = np.random.default_rng(0)
    surface = _surface_samples(BOX)
    c, h = np.asarray(BOX.centre_m), np.asarray(BOX.half_extents_m)
    points = c + rng.uniform(-1.6, 1.6, (300, 3)) * h
    dist, grad, feature = box_point_distance(points, BOX.centre_m, BOX.half_extents_m)
    nearest = np.min(np.linalg.norm(points[:, None] - surface[None], axis=2), axis=1)
    inside = np.all(np.abs(points - c) <= h, axis=1)
    np.testing.assert_allclose(np.abs(dist), nearest, atol=4e-4)
    assert np.all((dist < 0) == inside) and np.all((feature == 0) == inside)
    assert {1, 2, 3} <= set(feature[~inside].tolist())  # faces, edges and corners all sampled
    eps = 1e-7
    for i in range(3):
        shift = np.zeros(3)
        shift[i] = eps
        fd = (
            box_point_distance(points + shift, BOX.centre_m, BOX.half_extents_m)[0]
            - box_point_distance(points - shift, BOX.centre_m, BOX.half_extents_m)[0]
        ) / (2 * eps)
        np.testing.assert_allclose(grad[:, i], fd, atol=1e-5)


def test_urdf_sole_box_and_foot_ball_gradient(model, kick_posture):
    box = kicking_sole_box(model)
    rect = model.config.kicking_rectangle
    lo = np.asarray(box.centre_m) - box.half_extents_m
    hi = np.asarray(box.centre_m) + box.half_extents_m
    assert (lo[0], hi[0]) == pytest.approx(rect.x_m) and (lo[1], hi[1]) == pytest.approx(rect.y_m)
    assert lo[2] == pytest.approx(0.0, abs=1e-12)
    p, rot = model.frame_pose(box.frame, kick_posture)
    rng = np.random.default_rng(5)
    for offset in ([0.09, 0.0, 0.02], [0.07, 0.05, -0.01], [0.0, 0.0, 0.01]):  # face, edge/corner, inside
        centre = p + rot @ (np.asarray(box.centre_m) + np.asarray(offset))
        _dist, grad = foot_ball_distance(model, box, centre, 0.01, kick_posture)
        dq = rng.normal(size=model.n) * 1e-6
        hi_d = foot_ball_distance(model, box, centre, 0.01, kick_posture + dq, with_gradient=False)[0]
        lo_d = foot_ball_distance(model, box, centre, 0.01, kick_posture - dq, with_gradient=False)[0]
        assert grad[0] @ dq == pytest.approx((hi_d[0] - lo_d[0]) / 2, rel=1e-4, abs=1e-12)
    jac = point_jacobian(model, box.frame, np.zeros(3), kick_posture)
    assert jac.shape == (3, model.n)


# ----------------------------------------------------------------- flight
def test_ballistic_landing_and_inverse_match_integration():
    p0, v0, r = np.array([0.1, -0.08, 0.035]), np.array([2.4, 0.3, 1.4]), 0.035

    def ground(t, y):
        return y[2] - r

    ground.terminal, ground.direction = True, -1
    sol = solve_ivp(
        lambda t, y: np.r_[y[3:], 0, 0, -G], (0, 5), np.r_[p0, v0], events=ground, rtol=1e-11, atol=1e-12
    )
    t, land = ballistic_landing(p0, v0, r)
    assert t == pytest.approx(sol.t_events[0][0], rel=1e-8)
    np.testing.assert_allclose(land, sol.y_events[0][0][:3], atol=1e-8)
    elevation = math.radians(30)
    speed = launch_speed_for_landing(0.05, 0.5, elevation, r)
    _, land = ballistic_landing(
        [0, 0, 0.05], speed * np.array([math.cos(elevation), 0, math.sin(elevation)]), r
    )
    assert land[0] == pytest.approx(0.5, rel=1e-10)


def test_clearance_speed_is_the_least_that_clears():
    r, top, margin, span, z0, el = 0.035, 0.04, 0.01, (0.3, 0.32), 0.035, math.radians(35)
    speed = launch_speed_for_clearance(z0, span, top, margin, el, r)
    xs = np.linspace(*span, 201)
    for s, ok in ((speed * 1.0001, True), (speed * 0.99, False)):
        vx, vz = s * math.cos(el), s * math.sin(el)
        t = xs / vx
        lowest = z0 + vz * t - 0.5 * G * t**2 - r
        assert bool(np.all(lowest >= top + margin - 1e-12)) == ok


def test_roll_matches_integration_with_regularised_friction():
    ball = BallModel(friction=0.4, rolling_resistance=0.05)
    k, r, m = ball.inertia_ratio, ball.radius_m, ball.mass_kg
    I_b = k * m * r**2
    v0, w0 = np.array([2.0, 0.3, 0.0]), np.array([5.0, -20.0, 3.0])
    z = np.array([0.0, 0.0, 1.0])

    def rhs(t, y):
        v, w = np.r_[y[2:4], 0.0], y[4:7]
        vc = v - r * np.cross(w, z)
        s = np.linalg.norm(vc)
        f = -ball.friction * m * G * np.tanh(s / 1e-5) * (vc / s if s > 0 else 0 * vc)
        speed = np.linalg.norm(v)
        rolling = 1.0 / (1.0 + (s / 1e-4) ** 2)  # the model's resistance acts once the ball rolls
        torque_rr = (
            rolling * ball.rolling_resistance * m * G * r * np.cross(v / speed, z) * np.tanh(speed / 1e-4)
        )
        dw = (np.cross(-r * z, f) + torque_rr) / I_b
        dw[2] = 0.0  # no torsional moment: the spin about the vertical stays
        return np.r_[y[2:4], f[:2] / m, dw]

    def stopped(t, y):
        return np.linalg.norm(y[2:4]) - 1e-4

    stopped.terminal = True
    sol = solve_ivp(
        rhs,
        (0, 30),
        np.r_[0.0, 0.0, v0[:2], w0],
        events=stopped,
        method="LSODA",
        rtol=1e-9,
        atol=1e-11,
        max_step=1e-2,
    )
    out = roll(np.zeros(3), v0, w0, ball)
    np.testing.assert_allclose(out.stop_m[:2], sol.y[:2, -1], atol=2e-3)
    assert out.stop_time_s == pytest.approx(sol.t[-1], rel=2e-3)
    direction = np.array([math.cos(0.3), math.sin(0.3), 0.0])
    speed = launch_speed_for_roll(0.8, direction, np.zeros(3), ball)
    assert np.linalg.norm(
        roll(np.zeros(3), speed * direction, np.zeros(3), ball).stop_m[:2]
    ) == pytest.approx(0.8)
