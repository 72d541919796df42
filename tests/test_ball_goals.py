"""Ball goals (issue 15): the ball model's friction against Drake, the goal specs, and targets, launch
speeds and obstacles planned and then simulated in Drake."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from drakevia.errors import InputError
from drakevia.planning.spec import BallLaunch, BallObstacle, KickSpec


def _drake_slide(v0: float, settings, duration_s: float = 0.3):
    """A ball (the scene's materials) launched along x without spin on Drake's floor: (t, v, w, p)."""
    from pydrake.geometry import HalfSpace, Sphere
    from pydrake.math import RigidTransform
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, DiscreteContactApproximation
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drakevia.ball.calibrate import _props

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, settings.time_step_s)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kLagged)
    radius = 0.035
    ball = plant.AddRigidBody("ball", SpatialInertia.HollowSphereWithMass(0.05, radius))
    plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(radius), "ball",
                                    _props(settings.ball_stiffness_n_m, settings.ball_dissipation_s_m,
                                           settings.ball_friction))
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(), HalfSpace(), "floor",
                                    _props(settings.floor_stiffness_n_m, settings.robot_dissipation_s_m,
                                           settings.floor_friction))
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(context)
    sag = 0.05 * 9.81 / settings.ball_stiffness_n_m  # resting on the floor's spring
    plant.SetFreeBodyPose(pctx, ball, RigidTransform([0.0, 0.0, radius - sag]))
    plant.SetFreeBodySpatialVelocity(pctx, ball, SpatialVelocity(np.zeros(3), np.array([v0, 0.0, 0.0])))
    simulator = Simulator(diagram, context)
    out = []
    for t in np.arange(0.0, duration_s, settings.time_step_s):
        simulator.AdvanceTo(t)
        vel = plant.EvalBodySpatialVelocityInWorld(pctx, ball)
        out.append((t, vel.translational()[0], vel.rotational()[1],
                    plant.EvalBodyPoseInWorld(pctx, ball).translation()[0]))
    return np.array(out)


def test_slide_matches_drake_with_the_combined_friction():
    """The ball model's floor friction is Drake's combination of the ball's and the floor's: a ball
    launched without spin stops slipping when and where ``flight.roll`` says (the ball's own 0.4 would
    put the end of the slide 40% later)."""
    from drakevia.ball.calibrate import combined_friction, simulated_ball_model
    from drakevia.ball.flight import roll
    from drakevia.ball.impulse import BallModel
    from drakevia.sim.settings import SimSettings

    settings = SimSettings()
    ball = simulated_ball_model(settings)
    assert ball.friction == pytest.approx(combined_friction(settings.ball_friction, settings.floor_friction))
    v0 = 1.0
    run = _drake_slide(v0, settings)
    slip = run[:, 1] - ball.radius_m * run[:, 2]
    k = int(np.argmax(slip < 1e-3))
    model = roll(np.zeros(3), [v0, 0.0, 0.0], np.zeros(3), ball)
    assert run[k, 0] == pytest.approx(model.slip_time_s, abs=3e-3)
    assert run[k, 1] == pytest.approx(model.rolling_velocity_m_s[0], rel=0.01)
    assert run[k, 3] == pytest.approx(model.slip_end_m[0], rel=0.03)
    own = roll(np.zeros(3), [v0, 0.0, 0.0], np.zeros(3), BallModel(friction=settings.ball_friction))
    assert own.slip_time_s > 1.3 * run[k, 0]


def test_launch_and_obstacle_specs_are_validated():
    spec = KickSpec.from_dict({"impact": {"kind": "air"},
                               "ball": {"launch": {"speed_m_s": 1.2, "direction_deg": -10},
                                        "obstacle": {"distance_m": 0.2, "height_m": 0.05}}})
    assert spec.ball.launch == BallLaunch(1.2, -10.0)
    assert spec.ball.obstacle == BallObstacle(0.2, 0.05, 0.01)
    assert KickSpec.from_dict(spec.to_dict()) == spec
    bad = [
        ({"launch": {"speed_m_s": -1}}, "ball.launch.speed_m_s"),
        ({"launch": {"speed_m_s": 1, "direction_deg": 60}}, "ball.launch.direction_deg"),
        ({"launch": {"speed": 1}}, "ball.launch.speed"),
        ({"launch": 3}, "ball.launch"),
        ({"obstacle": {"distance_m": 0.2}}, "ball.obstacle"),
        ({"obstacle": {"distance_m": 0.2, "height_m": -0.1}}, "ball.obstacle.height_m"),
        ({"launch": {"speed_m_s": 1}, "target": {"x_m": 1.0}}, "ball.launch"),
    ]
    for ball, field in bad:
        with pytest.raises(InputError) as info:
            KickSpec.from_dict({"ball": ball})
        assert str(info.value).startswith(field + " = ")


def test_objective_is_validated_and_defaults_to_the_toe():
    from drakevia.planning.spec import ImpactSpec

    assert ImpactSpec().objective == "toe"
    with pytest.raises(InputError, match="impact.objective"):
        KickSpec.from_dict({"impact": {"objective": "ball"}})
    spec = KickSpec.from_dict({"impact": {"objective": "ball_speed"}})
    assert KickSpec.from_dict(spec.to_dict()) == spec


def test_goal_beyond_the_direction_range_is_refused_by_name():
    from drakevia.ball.aim import plan_to_goal
    from drakevia.ball.target import Goal

    with pytest.raises(InputError, match=r"^ball.target = 'direction \+60.0 deg' is invalid"):
        plan_to_goal(KickSpec(), Goal("end", 60.0, target_m=np.array([0.1, 0.3, 0.0])))


def test_obstacle_needs_an_air_kick():
    from drakevia.ball.target import goal_of_spec

    spec = KickSpec.from_dict({"ball": {"obstacle": {"distance_m": 0.2, "height_m": 0.05}}})
    with pytest.raises(InputError, match="ball.obstacle"):
        goal_of_spec(spec, np.zeros(3))
    air = spec.replace(impact=spec.impact.__class__(kind="air", direction_deg=5.0))
    goal = goal_of_spec(air, np.zeros(3))
    assert goal is not None and goal.kind == "clear" and goal.direction_deg == 5.0


def test_clearance_measure_and_height_on_an_exact_parabola():
    """A ballistic path launched at exactly the clearance speed measures that speed (the goal is met) and
    passes the obstacle at its height plus the margin; a faster one measures more, linearly."""
    from drakevia.ball.flight import ballistic_landing, ballistic_position, launch_speed_for_clearance
    from drakevia.ball.target import CLEARANCE_SLACK, BallPath, Goal

    radius, z0, elev = 0.035, 0.04, math.radians(30.0)
    obstacle = BallObstacle(distance_m=0.2, height_m=0.05, margin_m=0.01)
    need = launch_speed_for_clearance(z0, (0.2, 0.2), 0.05, 0.01, elev, radius)
    goal = Goal("clear", 0.0, obstacle=obstacle)
    centre = np.array([0.0, 0.0, z0])
    for speed in (need, 1.2 * need):
        v = speed * np.array([math.cos(elev), 0.0, math.sin(elev)])
        t_land, end = ballistic_landing(centre, v, radius)
        path = BallPath(None, end, ballistic_position(centre, v, np.linspace(0, t_land, 4001)),  # type: ignore[arg-type]
                        "air", centre, v, np.zeros(3))
        slack = 1.0 + CLEARANCE_SLACK
        assert goal.measure(path, centre, radius) == pytest.approx(speed**2 / (need * slack), rel=1e-9)
        assert goal.wanted(centre, path, radius) == pytest.approx(speed)
        t = 0.2 / v[0]
        exact = z0 + v[2] * t - 0.5 * 9.81 * t * t - radius
        assert path.height_at_m(centre, 0.2, radius) == pytest.approx(exact, abs=1e-5)
    assert path.height_at_m(centre, 10.0, radius) == -math.inf


@pytest.mark.parametrize("case", ["1-a", "2-a"])
def test_ball_speed_objective_gradient_is_exact(case):
    """The ball-speed objective's derivatives (AutoDiff dJ/dq, dM/dq) against central differences, and
    its value against the impulse module's frictionless launch with the same effective mass."""
    import dataclasses

    from drakevia.ball.impulse import BallModel, impulse
    from drakevia.ball.mobility import robot_mobility
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.problem import prepare_problem

    spec = experiment_spec(case)
    spec = spec.replace(impact=dataclasses.replace(spec.impact, objective="ball_speed"))
    task = prepare_problem(spec).task
    obj = task.ball_objective
    model = obj.model
    rng = np.random.default_rng(7)
    q, v = rng.uniform(-0.4, 0.4, model.n), rng.uniform(-2.0, 2.0, model.n)
    f, gq, gv = obj.value_and_gradient(q, v)
    h = 1e-6
    eye = np.eye(model.n)
    fq = np.array([(obj(q + h * e, v) - obj(q - h * e, v)) / (2 * h) for e in eye])
    fv = np.array([(obj(q, v + h * e) - obj(q, v - h * e)) / (2 * h) for e in eye])
    np.testing.assert_allclose(gq, fq, atol=1e-7 * max(1.0, np.abs(fq).max()))
    np.testing.assert_allclose(gv, fv, atol=1e-7 * max(1.0, np.abs(fv).max()))
    # the value: the impulse model's launch along n (no friction) from the contact point's velocity
    frame = obj.frame
    mob = robot_mobility(model, q, frame, obj.point_in_frame_m)
    from drakevia.ball.mobility import point_jacobian

    v_c = point_jacobian(model, frame, obj.point_in_frame_m, q) @ v
    n = obj.normal
    if n @ v_c > 0:
        out = impulse(mob, n, v_c, BallModel(restitution=obj.restitution, friction=0.0))
        vb = task.heading.T @ out.velocity_m_s
        expected = vb[0] if task.kind == "ground" else 2 * vb[0] * vb[2] / 9.81
        assert f == pytest.approx(expected, rel=1e-9)
    assert task.cost(model, q, v) == pytest.approx(-f)


@pytest.mark.slow
def test_ball_speed_objective_kicks_the_simulated_ball_further():
    """2-a planned for the ball's 2 V_x V_z / g instead of the toe's: in Drake the ball's (measured when
    the foot's contact ends) is higher, by more than 3% (measured: 0.731 -> 0.803 m, +10%)."""
    import dataclasses

    from drakevia.ball.measure import simulated_launch
    from drakevia.model.loading import load_model
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.pipeline import plan

    model = load_model()
    spec = experiment_spec("2-a")
    reach = {}
    for objective in ("toe", "ball_speed"):
        kick = plan(spec.replace(impact=dataclasses.replace(spec.impact, objective=objective)), model)
        assert kick.success
        launch = simulated_launch(kick)
        assert launch is not None
        v = launch.velocity_m_s
        reach[objective] = 2 * v[0] * v[2] / 9.81
    assert reach["ball_speed"] > 1.03 * reach["toe"]


def test_best_reachable_direction_bisects_towards_zero(monkeypatch):
    """The bisection over psi (a stand-in planner reaching |psi| <= 12.3 deg): the best direction is
    within the resolution below the edge, and the error leads with the field and the cause."""
    from drakevia.ball import aim
    from drakevia.ball.target import Goal
    from drakevia.errors import PlanningError

    calls = []

    def fake(spec, psi, model):
        calls.append(psi)
        if abs(psi) > 12.3:
            raise PlanningError(f"planning failed at {psi:.2f} deg")
        return object()

    monkeypatch.setattr(aim, "_strongest", fake)
    best, plans = aim.best_reachable_direction(None, 30.0, None, resolution_deg=0.5, max_plans=20)
    assert best is not None and 11.8 <= best <= 12.3 and plans == len(calls)
    best_neg, _ = aim.best_reachable_direction(None, -30.0, None, resolution_deg=0.5, max_plans=20)
    assert best_neg is not None and -12.3 <= best_neg <= -11.8
    err = aim._unreachable(None, Goal("end", 30.0), 30.0, "planning failed at 30.00 deg", None, None)
    text = str(err)
    assert text.startswith("ball.target: direction +30.0 deg is not reachable: planning failed at 30.00 deg")
    import re

    found = re.search(r"the best reachable direction is ([+-][0-9.]+) deg", text)
    assert found is not None and 11.7 <= float(found.group(1)) <= 12.3
    monkeypatch.setattr(aim, "_strongest", lambda *a: (_ for _ in ()).throw(PlanningError("never")))
    assert aim.best_reachable_direction(None, 30.0, None)[0] is None


#: The air kick's farthest-reaching impact posture on HOAP-3's real foot (theta_f = theta_b = 30 deg: the
#: strongest 2-a lands 0.72 m away in Drake, against 0.47 m at Table 1's 45/45; docs/table1_foot.md).
LOW = {"foot_angle_deg": 30.0, "contact_angle_deg": 30.0}
#: The ball 5 cm right of the kicking toe's line (y = -0.083 m) for a -20 deg kick: on the line the right
#: foot turned 20 deg right meets the support leg (it plans with limits.leg_clearance off; the best
#: reachable direction there is -3.8 deg).
RIGHT_M = -0.133


def test_goal_loop_aims_again_by_the_simulated_bearing(monkeypatch):
    """A stand-in kick whose simulated ball goes 4 deg right of the impulse model's (as HOAP-3's real foot
    at 45/45 did) and travels s^2 x 1 m at re-plan scale s: the first pass lands at -4 deg, the second
    aims 4 deg left and lands on the bearing; with one pass the error stays."""
    from types import SimpleNamespace

    from drakevia.ball import aim
    from drakevia.ball.target import BallPath, Goal

    def strongest(spec, psi, model):
        return SimpleNamespace(psi=psi, scale=1.0, ball={"centre_m": [0.0, 0.0, 0.0]})

    def path(kick, model, settings, launch_model="impulse"):
        bearing = math.radians(kick.psi - (4.0 if launch_model == "simulation" else 0.0))
        end = kick.scale**2 * np.array([math.cos(bearing), math.sin(bearing), 0.0])
        return BallPath(None, end, np.vstack([np.zeros(3), end]), "ground")  # type: ignore[arg-type]

    def replan(_, kick, scale, model):
        return SimpleNamespace(psi=kick.psi, scale=scale, ball=kick.ball), scale

    monkeypatch.setattr(aim, "_strongest", strongest)
    monkeypatch.setattr(aim, "_path", path)
    monkeypatch.setattr(aim, "_replan", replan)
    goal = Goal("end", 0.0, target_m=np.array([0.5, 0.0, 0.0]))
    spec = SimpleNamespace(ball=SimpleNamespace(radius=0.035, obstacle=None))
    aimed = aim.plan_to_goal(spec, goal, settings=object(), model=object())
    assert aimed.plan.psi == pytest.approx(4.0, abs=1e-9)
    assert aimed.path.direction_deg(np.zeros(3)) == pytest.approx(0.0, abs=1e-6)
    assert aimed.path.distance_m(np.zeros(3)) == pytest.approx(0.5, rel=0.02)
    once = aim.plan_to_goal(spec, goal, settings=object(), model=object(), direction_passes=1)
    assert once.path.direction_deg(np.zeros(3)) == pytest.approx(-4.0, abs=1e-6)


def _real(case: str, impact: dict | None = None):
    """Table 1's ``case`` on the real foot (``experiment_spec(case, foot="real")``), its impact posture
    replaced by ``impact``; an air kick keeps its foot out of the ball's predicted flight for 0.1 s
    after t_via (``limits.follow_through_s``: without it the follow-through can catch the ball again)."""
    from drakevia.planning.experiments import experiment_spec

    spec = experiment_spec(case, foot="real")
    if impact:
        spec = spec.replace(impact=dataclasses.replace(spec.impact, **impact))
    if spec.impact.kind == "air":
        spec = spec.replace(limits=dataclasses.replace(spec.limits, follow_through_s=0.1))
    return spec


def _simulate(plan, horizon_s: float):
    from drakevia.sim.run import simulate
    from drakevia.sim.scene import SceneSpec

    trace: dict = {}
    report = simulate(plan, SceneSpec(goal_distance_m=8.0, obstacle_distance_m=None), with_obstacle=False,
                      trace=trace, duration_s=float(plan.t_via[0]) + horizon_s)
    return report, trace


@pytest.mark.slow
@pytest.mark.parametrize("case, distance, direction, impact, lateral_m", [
    pytest.param("1-a", 0.5, 20.0, None, None, id="ground-0.5m-+20deg"),
    pytest.param("1-a", 0.5, -20.0, None, RIGHT_M, id="ground-0.5m--20deg-ball-right"),
    pytest.param("1-a", 1.0, 0.0, None, None, id="ground-1.0m"),
    pytest.param("2-a", 0.3, 0.0, None, None, id="air45-0.3m"),
    pytest.param("2-a", 0.5, 0.0, LOW, None, id="air30-0.5m"),
    pytest.param("2-a", 0.5, 20.0, LOW, None, id="air30-0.5m-+20deg")])
def test_target_is_reached_in_simulation(case, distance, direction, impact, lateral_m):
    """Issue 15's acceptance on the real foot, within 10% of the distance and 3 deg: ground kicks (1-a)
    rolling to a stop 0.5 m away at +20 deg, at -20 deg (the ball 5 cm right of the toe's line) and
    1.0 m straight ahead, air kicks landing 0.3 m away at Table 1's 45/45 and 0.5 m away at theta_f =
    theta_b = 30 deg, straight ahead and at +20 deg; planned, then simulated in full (measured: -0.1%,
    +0.16 deg; -0.4%, -0.27 deg; -0.4%, -0.10 deg; -0.9%, -0.26 deg; -1.3%, +0.06 deg; -0.2%, -0.02 deg;
    ``bench/bench_ball.py --targets``). The 45/45 kick is the one whose simulated contact pushes the ball
    sideways (4.2 deg right before plan_to_goal's second aim by the simulated launch)."""
    from drakevia.ball.aim import plan_to_target
    from drakevia.ball.measure import simulated_end
    from drakevia.model.loading import load_model
    from drakevia.planning.problem import prepare_problem

    model = load_model()
    spec = _real(case, impact)
    if lateral_m is not None:
        spec = spec.replace(ball=dataclasses.replace(spec.ball, lateral_m=lateral_m))
    centre = prepare_problem(spec, model).task.ball_centre_m
    psi = math.radians(direction)
    aimed = plan_to_target(spec, centre[:2] + distance * np.array([math.cos(psi), math.sin(psi)]), model=model)
    report, trace = _simulate(aimed.plan, 1.0 if spec.impact.kind == "air" else 1.0 + 2.5 * distance)
    end = simulated_end(trace, spec.impact.kind, spec.ball.radius, float(report.impact["contact_end_s"]))
    d = end[:2] - centre[:2]
    assert float(np.linalg.norm(trace["ball_v"][-1])) < 0.02 or spec.impact.kind == "air"
    assert np.linalg.norm(d) == pytest.approx(distance, rel=0.10)
    assert math.degrees(math.atan2(d[1], d[0])) == pytest.approx(direction, abs=3.0)


@pytest.mark.slow
def test_air_landing_beyond_the_simulated_reach_is_refused_with_it():
    """0.8 m (the issue's largest air landing) on the real foot at 30/30: the impulse model puts the
    strongest kick at 0.83 m, the Drake contact simulation at 0.72 m; the goal loop refuses it by
    ``ball.target`` with the simulated reach instead of re-planning faster than the strongest kick."""
    import re

    from drakevia.ball.aim import plan_to_target
    from drakevia.errors import UnreachableError
    from drakevia.model.loading import load_model
    from drakevia.planning.problem import prepare_problem

    model = load_model()
    spec = _real("2-a", LOW)
    centre = prepare_problem(spec, model).task.ball_centre_m
    with pytest.raises(UnreachableError, match=r"^ball.target: 0.800 m from the ball is beyond") as info:
        plan_to_target(spec, centre[:2] + np.array([0.8, 0.0]), model=model)
    found = re.search(r"it reaches ([0-9.]+) m\) in the simulation launch model", str(info.value))
    assert found is not None and 0.6 < float(found.group(1)) < 0.8


@pytest.mark.slow
def test_air_kick_with_follow_through_lands_on_target():
    """2-a on the real foot (theta_f = theta_b = 30 deg) to a landing 0.3 m ahead: with
    ``limits.follow_through_s`` (0.1 s, 3 mm) the foot touches the ball once and the simulated ball lands
    within 10% of 0.3 m and 3 deg of straight ahead (measured -1.5%, -0.01 deg)."""
    from drakevia.ball.aim import plan_to_target
    from drakevia.ball.measure import simulated_end
    from drakevia.model.loading import load_model
    from drakevia.planning.problem import prepare_problem

    model = load_model()
    spec = _real("2-a", LOW)
    centre = prepare_problem(spec, model).task.ball_centre_m
    aimed = plan_to_target(spec, centre[:2] + np.array([0.3, 0.0]), model=model)
    report, trace = _simulate(aimed.plan, 1.0)
    touching = np.linalg.norm(trace["ball_robot_f"], axis=1) > 0
    starts = trace["t"][1:][touching[1:] & ~touching[:-1]]
    ends = trace["t"][:-1][touching[:-1] & ~touching[1:]]
    assert len(starts) == 1, (starts, ends, aimed.scale)  # one foot-ball contact: no second touch
    end = simulated_end(trace, "air", spec.ball.radius, float(report.impact["contact_end_s"]))
    d = end[:2] - centre[:2]
    assert np.linalg.norm(d) == pytest.approx(0.3, rel=0.10)
    assert abs(math.degrees(math.atan2(d[1], d[0]))) <= 3.0


@pytest.mark.slow
def test_launch_speed_and_direction_in_simulation():
    """ball.launch {1.0 m/s, +10 deg} on 1-a with the real foot: the simulated ball leaves the foot at
    that speed (10%) and direction (3 deg) (measured +1.5%, +0.03 deg)."""
    from drakevia.ball.aim import plan_to_goal
    from drakevia.ball.target import goal_of_spec
    from drakevia.model.loading import load_model

    model = load_model()
    spec = _real("1-a")
    spec = spec.replace(ball=dataclasses.replace(spec.ball, launch=BallLaunch(1.0, 10.0)))
    goal = goal_of_spec(spec, np.zeros(3))
    assert goal is not None and goal.kind == "speed"
    aimed = plan_to_goal(spec, goal, model=model)
    report, _ = _simulate(aimed.plan, 0.05)
    v = np.asarray(report.ball_velocity_after_impact_m_s)
    assert np.linalg.norm(v) == pytest.approx(1.0, rel=0.10)
    assert math.degrees(math.atan2(v[1], v[0])) == pytest.approx(10.0, abs=3.0)


@pytest.mark.slow
def test_air_kick_clears_the_obstacle_in_simulation():
    """ball.obstacle (a wall 0.2 m from the ball, 5 cm high, 1 cm margin) on 2-a with the real foot at
    theta_f = theta_b = 30 deg: the simulated ball's lowest point passes the wall's distance at least
    the margin above it (2 mm tolerance) and, the kick being the least that does, not more than 1.5 cm
    above that (measured: 1.0 mm above the height and the margin)."""
    from drakevia.ball.aim import plan_to_goal
    from drakevia.ball.target import goal_of_spec
    from drakevia.model.loading import load_model

    model = load_model()
    obstacle = BallObstacle(0.2, 0.05, 0.01)
    spec = _real("2-a", LOW)
    spec = spec.replace(ball=dataclasses.replace(spec.ball, obstacle=obstacle))
    goal = goal_of_spec(spec, np.zeros(3))
    assert goal is not None
    aimed = plan_to_goal(spec, goal, model=model)
    _, trace = _simulate(aimed.plan, 0.5)
    centre = np.asarray(aimed.plan.ball["centre_m"])
    reach = np.linalg.norm(trace["ball_p"][:, :2] - centre[:2], axis=1)
    assert reach.max() > obstacle.distance_m
    k = int(np.argmax(reach >= obstacle.distance_m))
    low = float(trace["ball_p"][k, 2]) - spec.ball.radius
    assert obstacle.height_m + obstacle.margin_m - 2e-3 <= low <= obstacle.height_m + obstacle.margin_m + 0.015


@pytest.mark.slow
def test_replan_figure_and_meshcat_show_both_ball_paths():
    """For a re-plan (Eq. 10 at half the impact speed), the ball figure and the Meshcat scene draw the
    re-plan's predicted ball path and its original's; the slower kick's ball stops about a quarter as far
    (travel goes with the launch speed squared)."""
    from drakevia.model.loading import load_model
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.pipeline import plan, replan
    from drakevia.viz.ball_figure import ball_path_figure, draw_ball_prediction

    model = load_model()
    original = plan(experiment_spec("1-a"), model)
    half = replan(original, scale=0.5, model=model)

    class Recorder:
        def __init__(self) -> None:
            self.lines: dict[str, np.ndarray] = {}

        def SetLine(self, path, vertices, width, rgba):  # noqa: N802 (Meshcat's name)
            self.lines[path] = np.asarray(vertices)

    meshcat = Recorder()
    draw_ball_prediction(half, meshcat, "/kick", original)
    assert set(meshcat.lines) == {"/kick/ball_prediction", "/kick/ball_prediction_original"}
    centre = np.asarray(original.ball["centre_m"])
    reach = {k: float(np.linalg.norm(v[:2, -1] - centre[:2])) for k, v in meshcat.lines.items()}
    assert 0.15 < reach["/kick/ball_prediction"] / reach["/kick/ball_prediction_original"] < 0.35
    fig = ball_path_figure(half, original, model)
    labels = [line.get_label() for line in fig.axes[0].lines]
    assert any(label.startswith("original") for label in labels) and any("launch" in lab for lab in labels)


@pytest.mark.parametrize("text, line", [
    ("ball: {launch: {speed_m_s: -1}}\n", "ball.launch.speed_m_s = -1 is invalid: expected a finite number"),
    ("ball: {obstacle: {distance_m: 0.2, height_m: 0.05}}\n",
     "ball.obstacle = 'impact.kind: ground' is invalid: expected an air kick (impact.kind: air)"),
    ("impact: {objective: ball}\n", "impact.objective = 'ball' is invalid: expected one of"),
])
def test_cli_refuses_bad_ball_goals_in_one_line(tmp_path, text, line):
    import subprocess
    import sys

    config = tmp_path / "kick.yaml"
    config.write_text(text)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "drakevia", "plan", "--config", str(config), "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2, proc.stderr
    lines = [x for x in proc.stderr.splitlines() if x.strip() and "WARNING:drake" not in x]
    assert len(lines) == 1 and line in lines[0] and "Traceback" not in proc.stderr
    assert not out.exists() or not any(out.iterdir())
