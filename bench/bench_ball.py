"""Predicted vs simulated ball launch for every Table 1 and Table 2 case (issue 15's impulse model).

For each plan: the first sole-box contact predicted from the plan's trajectory
(drakevia.ball.predict) and the launch from the impulse model with the servo
mobility and the restitution that the simulation's contact has at its time step
(drakevia.ball.calibrate, a throw test); then the plan is simulated in Drake
(no obstacle) and the ball's speed when the foot contact ends is compared.
Also printed: the classic model (rigid joints-free m_eff at the toe, e = 0.6)
that the simulation report uses. Run:
    python bench/bench_ball.py [--plans DIR] [--dt 0.001] [--cases 1-a 2-a]
About 5 s per case at 1 ms on 2 cores.

With ``--targets``: the issue's target cases (``TARGETS``: ground kicks stopping
0.5 and 1.0 m from the ball, air kicks landing 0.3 m away, directions -20, 0,
+20 deg) are planned with ``drakevia.ball.target.plan_to_target`` and simulated
(no obstacle, goal moved 5 m away); the simulated ball's stop (ground) or first
landing (air) is compared with the target: distance error (target 10%) and
direction error (target 3 deg). About 40-80 s per case.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main() -> None:
    from drakevia.ball.calibrate import simulated_ball_model
    from drakevia.ball.measure import simulated_first_touch
    from drakevia.ball.predict import predict_launch
    from drakevia.model.loading import load_model
    from drakevia.planning.experiments import experiment_names
    from drakevia.sim.run import simulate
    from drakevia.sim.settings import SimSettings

    parser = argparse.ArgumentParser()
    parser.add_argument("--plans", type=Path, default=None, help="directory of <case>.json plans")
    parser.add_argument("--dt", type=float, default=1e-3, help="simulation time step (s)")
    parser.add_argument("--cases", nargs="*", default=None)
    parser.add_argument("--targets", action="store_true", help="run the target cases instead")
    args = parser.parse_args()
    if args.targets:
        targets(args.dt, args.cases)
        return
    names = args.cases or experiment_names()
    import importlib.util

    spec = importlib.util.spec_from_file_location("simulate_all", Path(__file__).with_name("simulate_all.py"))
    assert spec is not None and spec.loader is not None
    simulate_all = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(simulate_all)
    plans = simulate_all._plans(names, args.plans)
    model = load_model()
    settings = SimSettings(time_step_s=args.dt)
    print(f"time step {args.dt * 1e3:g} ms")
    print(
        "| case | t_via (s) | contact predicted (s) | first touch simulated (s) | first force step (s) "
        "| feature | e | m_eff servo (kg) | T (ms) | ball speed simulated (m/s) | predicted (m/s) | error "
        "| classic model (m/s) | error |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for name in names:
        plan = plans[name]
        launch = predict_launch(plan, model, simulated_ball_model(settings), settings)
        if launch is None:
            print(f"| {name} | no predicted contact |")
            continue
        approach = float(launch.contact.normal @ launch.contact.foot_velocity_m_s)
        launch = predict_launch(plan, model, simulated_ball_model(settings, speed_m_s=approach), settings)
        assert launch is not None
        trace: dict = {}
        report = simulate(
            plan, with_obstacle=False, settings=settings, duration_s=plan.t_via[0] + 0.1, trace=trace
        )
        touch = simulated_first_touch(plan, trace, settings, model)
        simulated = float(np.linalg.norm(report.ball_velocity_after_impact_m_s))
        classic = float(np.linalg.norm(report.ball_velocity_model_m_s))
        err = launch.impact.speed_m_s / simulated - 1
        worst = max(worst, abs(err))
        touch_s = "none" if touch is None else f"{touch:.4f}"
        print(
            f"| {name} | {plan.t_via[0]:.3f} | {launch.contact.time_s:.4f} | {touch_s} "
            f"| {report.impact['time_s']:.4f} | {launch.contact.feature} | {launch.impact.restitution:.3f} "
            f"| {launch.impact.effective_mass_kg:.3f} "
            f"| {launch.duration_s * 1e3:.1f} | {simulated:.3f} | {launch.impact.speed_m_s:.3f} | {err:+.1%} "
            f"| {classic:.3f} | {classic / simulated - 1:+.1%} |",
            flush=True,
        )
    print(f"largest |error| of the predicted speed: {worst:.1%} (target 10%)")


#: (case, distance from the ball in m, direction in deg): the strongest kicks reach about 7 m
#: (ground, rolling at c_rr = 0.05) and 0.35-0.45 m (air, first landing) on HOAP-3.
TARGETS = [
    ("1-a", 0.5, 0.0),
    ("1-a", 1.0, 0.0),
    ("1-a", 0.5, 20.0),
    ("1-a", 0.5, -20.0),
    ("2-a", 0.3, 0.0),
    ("2-c", 0.3, 0.0),
]


def targets(dt: float, cases: list[str] | None) -> None:
    from drakevia.ball.measure import simulated_end
    from drakevia.ball.target import plan_to_target
    from drakevia.errors import DrakeviaError
    from drakevia.model.loading import load_model
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.problem import prepare_problem
    from drakevia.sim.run import simulate
    from drakevia.sim.scene import SceneSpec
    from drakevia.sim.settings import SimSettings

    model = load_model()
    settings = SimSettings(time_step_s=dt)
    scene = SceneSpec(goal_distance_m=8.0, obstacle_distance_m=None)
    print(f"time step {dt * 1e3:g} ms, c_rr {settings.ball_rolling_resistance:g}")
    print(
        "| case | target (m, deg) | toe speed (m/s) | predicted end (m, deg) | simulated end (m, deg) "
        "| distance error | direction error | plan (s) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, distance, direction in TARGETS:
        if cases and name not in cases:
            continue
        spec = experiment_spec(name)
        centre = prepare_problem(spec, model).task.ball_centre_m
        psi = np.radians(direction)
        import time

        wall = time.perf_counter()
        try:
            tp = plan_to_target(
                spec, centre[:2] + distance * np.array([np.cos(psi), np.sin(psi)]), settings, model
            )
        except DrakeviaError as exc:
            print(
                f"| {name} | {distance:.2f}, {direction:+.0f} "
                f"| not planned: {str(exc).splitlines()[0][:150]} |",
                flush=True,
            )
            continue
        wall = time.perf_counter() - wall
        trace: dict = {}
        launch = tp.path.launch
        horizon = 1.0 if spec.impact.kind == "air" else 4.0 * distance + 1.0
        report = simulate(
            tp.plan,
            scene,
            with_obstacle=False,
            settings=settings,
            trace=trace,
            duration_s=float(tp.plan.t_via[0]) + horizon,
        )
        end = simulated_end(
            trace,
            spec.impact.kind,
            float(tp.plan.ball["radius_m"]),
            float(report.impact.get("contact_end_s", launch.contact.time_s)),
        )
        d = end[:2] - centre[:2]
        sim_dist, sim_dir = float(np.linalg.norm(d)), float(np.degrees(np.arctan2(d[1], d[0])))
        moving = float(np.linalg.norm(trace["ball_v"][-1][:2]))
        note = "" if spec.impact.kind == "air" or moving < 0.02 else f" (still rolling at {moving:.2f} m/s)"
        toe = float(np.linalg.norm(tp.plan.impact["velocity_m_s"]))
        print(
            f"| {name} | {distance:.2f}, {direction:+.0f} | {toe:.3f} | {tp.path.distance_m(centre):.3f}, "
            f"{tp.path.direction_deg(centre):+.2f} | {sim_dist:.3f}, {sim_dir:+.2f}{note} "
            f"| {sim_dist / distance - 1:+.1%} | {sim_dir - direction:+.2f} deg | {wall:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
