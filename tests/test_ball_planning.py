"""The ball in planning: the foot-ball rows, the surface contact, the kick direction (issue 15, phase 2)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drakevia.errors import InputError
from drakevia.planning.spec import ImpactSpec, KickSpec, LimitsSpec


def ball_aware(spec: KickSpec) -> KickSpec:
    """The spec with issue 15's foot model: surface contact, and no part of the foot in the ball before t_via."""
    return spec.replace(impact=dataclasses.replace(spec.impact, contact="surface"),
                        limits=dataclasses.replace(spec.limits, ball_clearance=True))


@pytest.fixture(scope="module")
def problem_2a():
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.problem import prepare_problem

    return prepare_problem(ball_aware(experiment_spec("2-a")))


@pytest.fixture(scope="module")
def plan_2a():
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.pipeline import plan

    return plan(ball_aware(experiment_spec("2-a")))


def _ball_col(cons) -> int:
    return cons.row_family.index("ball_distance_m")


def _near_ball_x(problem):
    from drakevia.planning.guess import initial_guess

    return initial_guess(problem)


def test_ball_rows_match_the_per_sample_distance(problem_2a):
    """The grid row equals the box-sphere distance computed pose by pose through Drake (sdf module)."""
    from drakevia.ball.sdf import foot_ball_distance

    cons, task = problem_2a.cons, problem_2a.task
    x = _near_ball_x(problem_2a)
    t = np.array([0.1, 0.6, 0.75, 0.79, 0.7995, 0.8, 0.9])
    values = cons.evaluate(x, t, gradient=False).values[:, _ball_col(cons)]
    q = cons.joint_values(x, t)
    expected, _ = foot_ball_distance(
        cons.model, cons.ball.box, task.ball_centre_m, task.ball_radius_m, q, with_gradient=False
    )
    before = t < 0.8
    np.testing.assert_allclose(values[before], expected[before], atol=1e-12)
    assert np.all(values[~before] == 1.0)  # switched off at and after t_via


def test_ball_rows_jacobian_against_finite_differences(problem_2a, column_fd):
    cons = problem_2a.cons
    rng = np.random.default_rng(3)
    x = _near_ball_x(problem_2a) + 1e-3 * rng.standard_normal(cons.n_x)
    t = np.array([0.5, 0.72, 0.77, 0.795])
    col = _ball_col(cons)
    jac = cons.evaluate(x, t).jacobians[:, col]
    fd = column_fd(cons, x, t, col)
    np.testing.assert_allclose(jac, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))
    assert np.abs(jac).max() > 1e-3  # the rows do depend on X


def test_box_contact_point_touches_without_penetrating():
    """A sphere placed along the normal at the support point touches the box (distance 0), checked
    against sampled box surface points for random normals, faces and edges included."""
    from drakevia.ball.sdf import box_point_distance
    from drakevia.planning.task import box_contact_point

    rng = np.random.default_rng(1)
    centre, half = np.array([0.014, -0.005, 0.006]), np.array([0.054, 0.0365, 0.006])
    normals = [np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), np.array([1.0, 0, 1.0]) / np.sqrt(2)]
    normals += [v / np.linalg.norm(v) for v in rng.standard_normal((20, 3))]
    grid = np.stack(np.meshgrid(*[np.linspace(-1, 1, 21)] * 3), -1).reshape(-1, 3)
    surface = centre + half * grid[np.abs(grid).max(axis=1) == 1]
    for n in normals:
        p = box_contact_point(centre, half, n, np.array([0.068, -0.005, 0.0]))
        for radius in (0.035, 0.2):
            ball = p + radius * n
            dist = box_point_distance(ball[None], centre, half)[0][0] - radius
            assert abs(dist) < 1e-12
            assert np.linalg.norm(surface - ball, axis=1).min() >= radius - 1e-12


def test_air_kick_meets_the_ball_at_t_via_with_the_planned_normal(plan_2a):
    """2-a: no foot point inside the ball before t_via (dense check), first contact at t_via,
    at the planned point, along the planned normal (before this family: 5.4 ms early, front edge)."""
    from drakevia.ball.predict import first_contact
    from drakevia.ball.sdf import foot_ball_distance, kicking_sole_box
    from drakevia.model.loading import load_model

    model = load_model()
    box = kicking_sole_box(model)
    t_via = plan_2a.t_via[0]
    t = np.arange(0.0, t_via, 1e-4)
    q = plan_2a.trajectory().value(t)
    dist, _ = foot_ball_distance(
        model, box, plan_2a.ball["centre_m"], plan_2a.ball["radius_m"], q, with_gradient=False
    )
    assert dist.min() > -1e-6
    contact = first_contact(plan_2a, model, box)
    assert contact is not None and abs(contact.time_s - t_via) < 1e-4
    theta_b = np.radians(45.0)
    np.testing.assert_allclose(contact.normal, [np.cos(theta_b), 0.0, np.sin(theta_b)], atol=1e-4)
    centre = np.asarray(plan_2a.ball["centre_m"])
    np.testing.assert_allclose(contact.point_m, centre - plan_2a.ball["radius_m"] * contact.normal, atol=1e-5)
    assert plan_2a.max_violation["ball_distance_m"] <= 1e-6


def test_kick_direction_turns_the_impact_velocity():
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.pipeline import plan

    base = ball_aware(experiment_spec("1-a"))
    spec = base.replace(impact=ImpactSpec(kind="ground", direction_deg=15.0, contact="surface"))
    result = plan(spec)
    v = np.asarray(result.impact["velocity_m_s"])
    assert np.degrees(np.arctan2(v[1], v[0])) == pytest.approx(15.0, abs=1e-3)
    assert abs(v[2]) < 1e-6 and v[0] > 0.5
    normal = np.asarray(result.ball["contact_normal"])
    assert np.degrees(np.arctan2(normal[1], normal[0])) == pytest.approx(15.0, abs=1e-9)


def test_rolling_resistance_moment():
    """Opposes the horizontal spin with c_rr N R, never more than stops the rolling in one step."""
    from drakevia.sim.rolling import rolling_resistance_moment

    m, r, k, dt = 0.05, 0.035, 2 / 3, 1e-3
    w = np.array([3.0, -4.0, 7.0])
    tau = rolling_resistance_moment(w, m * 9.81, 0.05, r, m, k, dt)
    np.testing.assert_allclose(tau, -0.05 * m * 9.81 * r * np.array([0.6, -0.8, 0.0]))
    slow = rolling_resistance_moment(np.array([1e-3, 0, 0]), m * 9.81, 0.05, r, m, k, dt)
    assert slow[0] == pytest.approx(-(1 + k) * m * r**2 * 1e-3 / dt)
    assert not rolling_resistance_moment(w, 0.0, 0.05, r, m, k, dt).any()


def test_spec_fields_are_validated():
    with pytest.raises(InputError, match="impact.direction_deg"):
        ImpactSpec(direction_deg=90.0)
    with pytest.raises(InputError, match="impact.contact"):
        ImpactSpec(contact="heel")
    with pytest.raises(InputError, match="limits.ball_clearance"):
        LimitsSpec(ball_clearance=3)  # type: ignore[arg-type]
    spec = KickSpec.from_dict({"impact": {"direction_deg": -20, "contact": "toe"}})
    assert spec.impact.direction_deg == -20 and KickSpec.from_dict(spec.to_dict()) == spec


@pytest.fixture(scope="module")
def plan_2a_clear():
    """2-a with the real foot, the defaults of a KickSpec (``foot="real"``): the foot's box against the
    ball, 5 mm of swing clearance after its 0.1 s rests and 0.2 s ramps, down to 1 mm at the impact
    (its pose puts the sole's front corners 1.8 mm above the floor)."""
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.pipeline import plan

    return plan(experiment_spec("2-a", foot="real"))


def _first_touch(plan, **patches):
    """(simulated first touch - t_via in s, the kicking foot's floor contacts before t_via as (t, N))."""
    import contextlib
    from unittest import mock

    import drakevia.sim.diagram as diagram
    from drakevia.ball.measure import simulated_first_touch
    from drakevia.model.loading import load_model
    from drakevia.sim.run import simulate
    from drakevia.sim.settings import SimSettings

    settings = SimSettings()
    trace: dict = {}
    with mock.patch.multiple(diagram, **patches) if patches else contextlib.nullcontext():
        simulate(plan, with_obstacle=False, settings=settings, duration_s=plan.t_via[0] + 0.02, trace=trace)
        touch = simulated_first_touch(plan, trace, settings, load_model())
    assert touch is not None
    t, f = trace["t"], trace["kick_floor_fz"]
    swing = [(float(tk), float(fk)) for tk, fk in zip(t, f) if 0.3 < tk < plan.t_via[0] and fk > 0]
    return touch - plan.t_via[0], swing


@pytest.mark.slow
def test_simulated_air_kick_first_touch_within_1ms_of_t_via(plan_2a_clear):
    """Issue 15's acceptance on 2-a: in Drake the foot first touches the ball within 1 ms of t_via (the
    box-sphere distance on the simulated states; measured -0.02 ms), the swing sole clear of the floor
    before it (bench/bench_contact.py: every case within 0.4 ms)."""
    delay, swing = _first_touch(plan_2a_clear)
    assert abs(delay) <= 1e-3 and not swing


@pytest.mark.slow
def test_late_first_touch_was_the_swing_sole_striking_the_floor(plan_2a):
    """The cause of the 1.25 ms late touch of the plan without swing clearance (it was put down to servo
    lag): its sole corners graze the floor at 0.785 s (planned height 0.00 mm, the clearance limit 0
    active), the simulated foot strikes it (about 78 N for 4 ms) and arrives late; with the kicking sole's
    floor contact removed, the same plan touches on time. (Neither the effort limits, 1.14 ms without
    them, nor the references' step timing, 1.15 ms, are the cause: bench_contact.py --diagnose 2-a.)"""
    import drakevia.sim.diagram as diagram

    delay, swing = _first_touch(plan_2a)
    assert delay > 1e-3 and swing and max(fz for _, fz in swing) > 10.0
    assert all(abs(tk - 0.786) < 0.01 for tk, _ in swing)
    real = diagram._filter_collisions

    def no_swing_floor(plant, scene_graph, robot, plan_, config, geometry):
        from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

        real(plant, scene_graph, robot, plan_, config, geometry)
        kicking = list(geometry["sole_points"] & geometry["kicking_foot"])
        scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeBetween(
            GeometrySet(kicking), GeometrySet(list(geometry["floor"]))))

    delay, swing = _first_touch(plan_2a, _filter_collisions=no_swing_floor)
    assert abs(delay) <= 2e-4 and not swing
