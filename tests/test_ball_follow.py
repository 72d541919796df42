"""The follow-through rows (issue 15): after t_via the kicking foot keeps out of the ball's predicted flight.

The row (``planning.ball_rows.FollowThrough``) is checked against an independent computation of the
predicted ball (the impulse model's classic reduction from the robot's mobility and the plan's contact
point velocity, flight by ``ball.flight.ballistic_position``), its Jacobian against finite differences,
the plan against a dense sampling, and the simulated kick against a second touch.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drakevia.errors import InputError
from drakevia.planning.spec import LimitsSpec

WINDOW_S = 0.1


def follow_spec(name: str = "2-a"):
    """Issue 15's foot (surface contact, foot-ball rows) with the follow-through. No swing clearance: 2-a's
    impact pose puts the sole's front corners 1.8 mm above the floor, and 1 mm with the follow-through did
    not plan on main (the helper ``foot`` owns the clearance)."""
    from drakevia.planning.experiments import experiment_spec

    spec = experiment_spec(name)
    return spec.replace(impact=dataclasses.replace(spec.impact, contact="surface"),
                        limits=dataclasses.replace(spec.limits, ball_clearance=True, foot_clearance_m=0.0,
                                                   follow_through_s=WINDOW_S))


@pytest.fixture(scope="module")
def plan_2a():
    from drakevia.planning.pipeline import plan

    return plan(follow_spec("2-a"))


def _fresh(plan):
    """A new problem whose follow-through mobility is held where the planner held it: at the initial guess's
    impact posture (the first X the pipeline evaluates)."""
    from drakevia.planning.guess import initial_guess
    from drakevia.planning.problem import prepare_problem

    problem = prepare_problem(plan.kick_spec())
    problem.cons.evaluate(initial_guess(problem), np.array([plan.t_via[0] + 0.01]), gradient=False)
    return problem


def _col(cons) -> int:
    return cons.row_family.index("follow_through_m")


def test_spec_needs_the_foot_ball_rows():
    with pytest.raises(InputError, match="limits.follow_through_s"):
        LimitsSpec(ball_clearance=False, follow_through_s=0.1)
    with pytest.raises(InputError, match="limits.follow_through_margin_m"):
        LimitsSpec(ball_clearance=True, follow_through_s=0.1, follow_through_margin_m=-1.0)
    assert LimitsSpec().follow_through_s == 0.0  # off by default


def test_law_is_the_impulse_model_with_its_exact_derivative():
    """``FollowThrough.law`` against ``ball.impulse.impulse`` (values) and central differences of it
    (derivative), in stick and in slip, for random mobilities and foot velocities."""
    from drakevia.ball.calibrate import simulated_ball_model
    from drakevia.ball.impulse import impulse
    from drakevia.planning.ball_rows import FollowThrough

    ball = simulated_ball_model()
    rng = np.random.default_rng(2)
    regimes = set()
    for _ in range(40):
        n = rng.standard_normal(3)
        n /= np.linalg.norm(n)
        g = rng.standard_normal((3, 3))
        w_r = g @ g.T / 3 + 0.5 * np.eye(3)  # 1/kg: effective masses around 0.3-2 kg
        v_c = (rng.uniform(0.5, 2.0) * n + rng.uniform(0.0, 2.0) * rng.standard_normal(3))
        if n @ v_c < 0.2:
            continue
        follow = FollowThrough(0.1, 0.003, tuple(n), (0, 0, 0), (0, 0, 0), (0, 0, -9.81), ball.mass_kg,
                               ball.radius_m, "toe")
        v_l, a = follow.law(w_r, ball, v_c)
        ref = impulse(w_r, n, v_c, ball)
        regimes.add(ref.sticks)
        np.testing.assert_allclose(v_l, ref.velocity_m_s, rtol=1e-10, atol=1e-12)
        h = 1e-7
        fd = np.stack([(impulse(w_r, n, v_c + h * e, ball).velocity_m_s
                        - impulse(w_r, n, v_c - h * e, ball).velocity_m_s) / (2 * h) for e in np.eye(3)], 1)
        np.testing.assert_allclose(a, fd, atol=1e-5 * max(1.0, np.abs(fd).max()))
    assert regimes == {True, False}  # both laws were exercised


def test_row_is_the_distance_to_the_predicted_ball(plan_2a):
    """Rows on (t_via, t_via + window] = box-sphere distance (Drake poses, ``ball.sdf``) to the ball launched
    at SPEED_SHARE x the impulse model's velocity for the contact point's velocity (its Jacobian times
    qdot) and the servo mobility, flying ballistically (``ball.flight``), minus the ramped margin."""
    from drakevia.ball.calibrate import simulated_ball_model
    from drakevia.ball.flight import ballistic_position
    from drakevia.ball.impulse import impulse
    from drakevia.ball.mobility import ServoGains, point_jacobian, servo_mobility
    from drakevia.ball.predict import kicking_joints
    from drakevia.ball.sdf import foot_ball_distance
    from drakevia.planning.ball_rows import FOLLOW_RAMP_S, SPEED_SHARE
    from drakevia.planning.guess import initial_guess
    from drakevia.sim.settings import SimSettings

    problem = _fresh(plan_2a)
    cons, task, model, x = problem.cons, problem.task, problem.model, plan_2a.x()
    t_via = plan_2a.t_via[0]
    q_via, v_via = problem.param.impact_state(x)
    q_held = problem.param.impact_state(initial_guess(problem))[0]
    p_toe, r_toe = model.frame_pose(task.toe_frame, q_via)
    local = r_toe.T @ (task.contact_point_m - p_toe)
    n = task.contact_normal
    v_c = point_jacobian(model, task.toe_frame, local, q_via) @ v_via
    sim, kick = SimSettings(), kicking_joints(model)
    gains = ServoGains(tuple(sim.kick_kp_nm_rad if j in kick else sim.kp_nm_rad for j in range(model.n)),
                       tuple(sim.kick_kd_nm_s_rad if j in kick else sim.kd_nm_s_rad for j in range(model.n)))
    ball = simulated_ball_model()
    w, _ = servo_mobility(model, q_held, task.toe_frame, local, n, gains, ball)
    launch = SPEED_SHARE * impulse(w, n, v_c, ball).velocity_m_s
    elevation = np.degrees(np.arctan2(launch[2], launch[0]))
    assert np.linalg.norm(launch) > 1.0 and 20.0 < elevation < 42.0  # friction turns it below the 45 deg normal
    tau = np.array([0.002, 0.01, 0.03, 0.06, 0.1])
    t = np.r_[t_via - 0.01, t_via + tau, t_via + 0.15]
    values = cons.evaluate(x, t, gradient=False).values[:, _col(cons)]
    centres = ballistic_position(task.ball_centre_m, launch, tau)
    q = cons.joint_values(x, t_via + tau)
    expected = np.array([foot_ball_distance(model, cons.ball.box, c, task.ball_radius_m, qk,
                                            with_gradient=False)[0][0] for c, qk in zip(centres, q)])
    expected -= 0.003 * np.minimum(tau / FOLLOW_RAMP_S, 1.0)
    np.testing.assert_allclose(values[1:-1], expected, atol=1e-7)
    assert values[0] == 1.0 and values[-1] == 1.0  # off before t_via and after the window


def test_row_jacobian_against_finite_differences(plan_2a, column_fd):
    problem = _fresh(plan_2a)
    cons = problem.cons
    rng = np.random.default_rng(5)
    x = plan_2a.x() + 1e-4 * rng.standard_normal(cons.n_x)
    t = plan_2a.t_via[0] + np.array([0.004, 0.02, 0.05, 0.09])
    col = _col(cons)
    jac = cons.evaluate(x, t).jacobians[:, col]
    fd = column_fd(cons, x, t, col)
    np.testing.assert_allclose(jac, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))
    speed_part = cons.ball.follow.launch(problem.model, problem.param, x, True)[1]
    assert np.abs(speed_part).max() > 1e-3  # the launch's own dependence on X is in it


def test_plan_keeps_out_of_the_predicted_ball_on_a_dense_grid(plan_2a):
    """The planned foot stays at least the ramped margin from the predicted ball (0.1 ms sampling), and
    the plan reports the family."""
    assert plan_2a.success
    problem = _fresh(plan_2a)
    t = plan_2a.t_via[0] + np.arange(1e-4, WINDOW_S, 1e-4)
    values = problem.cons.evaluate(plan_2a.x(), t, gradient=False).values[:, _col(problem.cons)]
    assert values.min() >= -plan_2a.kick_spec().sip.tolerance
    assert plan_2a.max_violation["follow_through_m"] <= plan_2a.kick_spec().sip.tolerance


@pytest.mark.slow
def test_simulated_foot_touches_the_ball_once(plan_2a):
    """In Drake the 2-a kick with the follow-through rows touches the ball in one episode (without them,
    the foot caught it again 55-83 ms later)."""
    from drakevia.sim.run import simulate
    from drakevia.sim.scene import SceneSpec

    trace: dict = {}
    simulate(plan_2a, SceneSpec(goal_distance_m=8.0, obstacle_distance_m=None), with_obstacle=False,
             trace=trace, duration_s=plan_2a.t_via[0] + 0.25)
    touching = np.linalg.norm(trace["ball_robot_f"], axis=1) > 0
    starts = np.flatnonzero(touching[1:] & ~touching[:-1]) + 1
    assert len(starts) == 1, trace["t"][starts]
    # The first contact-force step: a step or two after the surfaces meet, and late by the swing sole's
    # floor strike at 0.785 s of this plan without swing clearance (test_ball_planning).
    assert abs(trace["t"][starts[0]] - plan_2a.t_via[0]) <= 4e-3
