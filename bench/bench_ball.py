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

With ``--targets``: the issue's goal cases (``TARGETS``, on ``--foot real`` by default: ground kicks
stopping 0.5 and 1.0 m from the ball, at -20, 0, +20 deg, air kicks landing 0.3, 0.5 and 0.65 m away,
launch speeds, an air kick over a wall) are planned with ``drakevia.ball.aim.plan_to_goal``
(``--launch-model simulation`` or ``impulse``) and simulated in full (no obstacle body, goal 8 m
away); the simulated ball's stop or first landing, launch speed, or height at the obstacle is compared
with the goal. 4-45 s per case on a quiet machine.

With ``--reach``: the strongest air kick's simulated landing per impact posture (``bench/_ball_reach.py``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np


def main() -> None:
    from drakevia.model.loading import load_model
    from drakevia.planning.experiments import experiment_names
    from drakevia.sim.settings import SimSettings

    parser = argparse.ArgumentParser()
    parser.add_argument("--plans", type=Path, default=None, help="directory of <case>.json plans")
    parser.add_argument("--dt", type=float, default=1e-3, help="simulation time step (s)")
    parser.add_argument("--cases", nargs="*", default=None)
    parser.add_argument("--targets", action="store_true", help="run the target cases instead")
    parser.add_argument("--launch-model", default="simulation", help="for --targets: simulation or impulse")
    parser.add_argument("--foot", choices=("real", "paper"), default="real",
                        help="for --targets / --reach: the real foot (a KickSpec's defaults) or the paper's "
                             "(experiment_spec's default; air kicks made ball aware unless --toe-air)")
    parser.add_argument("--toe-air", action="store_true",
                        help="for --targets --foot paper: air kicks with the paper's toe contact")
    parser.add_argument("--follow-through", type=float, default=0.1,
                        help="for --targets / --reach: limits.follow_through_s of the air kicks (0: off)")
    parser.add_argument("--reach", nargs="*", default=None, metavar="THETA_F:THETA_B[:OBJECTIVE]",
                        help="the strongest air kicks of --cases (default 2-a 2-c) at these impact postures "
                             "(deg; objective toe or ball_speed), simulated: how far the ball lands")
    args = parser.parse_args()
    if args.reach is not None:
        from _ball_reach import reach

        reach(args.cases or ["2-a", "2-c"], args.reach or ["45:45"], args.foot, args.dt, args.follow_through)
        return
    if args.targets:
        targets(args.dt, args.cases, args.launch_model, args.foot, not args.toe_air, args.follow_through)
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
        row = _model_row(name, plans[name], model, settings)
        if row is None:
            print(f"| {name} | no predicted contact |")
            continue
        text, err = row
        worst = max(worst, abs(err))
        print(text, flush=True)
    print(f"largest |error| of the predicted speed: {worst:.1%} (target 10%)")


def _model_row(name: str, plan, model, settings) -> tuple[str, float] | None:
    """One case of the model table: (the row, the predicted speed's relative error)."""
    from drakevia.ball.calibrate import simulated_ball_model
    from drakevia.ball.measure import simulated_first_touch
    from drakevia.ball.predict import predict_launch
    from drakevia.sim.run import simulate

    launch = predict_launch(plan, model, simulated_ball_model(settings), settings)
    if launch is None:
        return None
    approach = float(launch.contact.normal @ launch.contact.foot_velocity_m_s)
    launch = predict_launch(plan, model, simulated_ball_model(settings, speed_m_s=approach), settings)
    assert launch is not None
    trace: dict = {}
    report = simulate(plan, with_obstacle=False, settings=settings, duration_s=plan.t_via[0] + 0.1, trace=trace)
    touch = simulated_first_touch(plan, trace, settings, model)
    simulated = float(np.linalg.norm(report.ball_velocity_after_impact_m_s or [np.nan]))
    classic = float(np.linalg.norm(report.ball_velocity_model_m_s or [np.nan]))
    err = launch.impact.speed_m_s / simulated - 1
    touch_s = "none" if touch is None else f"{touch:.4f}"
    text = (f"| {name} | {plan.t_via[0]:.3f} | {launch.contact.time_s:.4f} | {touch_s} "
            f"| {report.impact['time_s']:.4f} | {launch.contact.feature} | {launch.impact.restitution:.3f} "
            f"| {launch.impact.effective_mass_kg:.3f} "
            f"| {launch.duration_s * 1e3:.1f} | {simulated:.3f} | {launch.impact.speed_m_s:.3f} | {err:+.1%} "
            f"| {classic:.3f} | {classic / simulated - 1:+.1%} |")
    return text, err


#: (case, goal, value, direction in deg[, overrides {"impact": {...}, "ball": {...}}]). Goals: "end" (stop
#: or first landing that far from the ball, m), "speed" (launch speed, m/s), "clear" ((distance, height,
#: margin) of an obstacle, m; air kicks). Measured on the real foot (docs/table1_foot.md, "Ball targets on
#: the real foot"): every row within 10% of its distance or speed and 3 deg of its direction.
#: _LOW: the air kick's farthest-reaching posture, theta_f = theta_b = 30 deg (strongest 2-a: 0.72 m in
#: Drake; 45/45: 0.47 m). _RIGHT: the ball 5 cm right of the kicking toe's line (y = -0.083 m), for
#: -20 deg: on the line the right foot turned 20 deg right meets the support leg (the kick plans with
#: limits.leg_clearance off), and the best reachable direction there is -3.8 deg.
_LOW = {"impact": {"foot_angle_deg": 30.0, "contact_angle_deg": 30.0}}
_RIGHT = {"ball": {"lateral_m": -0.133}}
TARGETS: list[tuple] = [  # measured on the real foot, simulated against the goal (1 ms step):
    ("1-a", "end", 0.5, 0.0),  # -0.4%, -0.11 deg
    ("1-a", "end", 1.0, 0.0),  # -0.4%, -0.10 deg
    ("1-a", "end", 0.5, 20.0),  # -0.1%, +0.16 deg
    ("1-a", "end", 0.5, -20.0, _RIGHT),  # -0.4%, -0.27 deg
    ("1-a", "speed", 1.0, 10.0),  # +1.5%, +0.03 deg
    ("2-a", "end", 0.3, 0.0),  # -0.9%, -0.26 deg (Table 1's 45/45; -4.18 deg before the second aim)
    ("2-a", "end", 0.3, 0.0, _LOW),  # -1.5%, -0.01 deg
    ("2-a", "end", 0.5, 0.0, _LOW),  # -1.3%, +0.06 deg
    ("2-a", "end", 0.65, 0.0, _LOW),  # -1.1%, +0.06 deg (0.8 m: beyond the strongest, 0.72 m)
    ("2-a", "end", 0.5, 20.0, _LOW),  # -0.2%, -0.02 deg
    ("2-a", "end", 0.5, -20.0, {**_LOW, **_RIGHT}),  # -0.2%, +0.06 deg
    ("2-a", "speed", 2.0, 0.0, _LOW),  # -0.3%, +0.03 deg
    ("2-a", "clear", (0.2, 0.05, 0.01), 0.0, _LOW),  # lowest point 1.0 mm above h + margin
    ("2-c", "end", 0.5, 0.0, _LOW),  # +1.3%, +0.42 deg
]


def _spec(name: str, foot: str = "real", ball_aware: bool = True, follow_through_s: float = 0.0,
          overrides: dict | None = None):
    """The case's spec with ``foot``'s model (``experiment_spec(name, foot=...)``) and the ``overrides``
    of its sections (e.g. {"impact": another theta_f / theta_b, "ball": lateral_m}). The real foot's air
    kicks keep the foot box out of the ball's predicted flight for ``follow_through_s`` after t_via
    (without it the follow-through can catch the ball again). On the paper's foot, air kicks are made "ball aware" (surface contact, no foot point
    in the ball before t_via, but no floor clearance) unless ``ball_aware`` is False: with the paper's
    toe contact the front face touches the ball first and the launch does not follow the impact speed."""
    import dataclasses

    from drakevia.planning.experiments import experiment_spec

    spec = experiment_spec(name, foot=foot)
    for section, fields in (overrides or {}).items():
        spec = spec.replace(**{section: dataclasses.replace(getattr(spec, section), **fields)})
    if spec.impact.kind != "air":
        return spec
    if foot == "paper":
        if not ball_aware:
            return spec
        spec = spec.replace(impact=dataclasses.replace(spec.impact, contact="surface"),
                            limits=dataclasses.replace(spec.limits, ball_clearance=True))
    return spec.replace(limits=dataclasses.replace(spec.limits, follow_through_s=follow_through_s))


def _goal(kind: str, value, direction: float, centre: np.ndarray):
    from drakevia.ball.target import Goal
    from drakevia.planning.spec import BallObstacle

    psi = np.radians(direction)
    if kind == "end":
        return Goal("end", direction, target_m=np.r_[centre[:2] + value * np.array([np.cos(psi), np.sin(psi)]),
                                                      0.0])
    if kind == "speed":
        return Goal("speed", direction, speed_m_s=float(value))
    return Goal("clear", direction, obstacle=BallObstacle(*value))


def _outcome(kind: str, value, direction: float, trace: dict, report, centre, radius: float, contact_end):
    """(simulated result, error against the goal) as text."""
    from drakevia.ball.measure import simulated_end

    if kind == "speed":
        v = np.asarray(report.ball_velocity_after_impact_m_s, dtype=float)
        bearing = float(np.degrees(np.arctan2(v[1], v[0])))
        return (f"{np.linalg.norm(v):.3f} m/s, {bearing:+.2f}",
                f"{np.linalg.norm(v) / value - 1:+.1%}, {bearing - direction:+.2f} deg")
    if kind == "clear":
        distance, height, margin = value
        rel = np.linalg.norm(trace["ball_p"][:, :2] - centre[:2], axis=1)
        k = int(np.argmax(rel >= distance))
        low = float(trace["ball_p"][k, 2] - radius) if rel.max() >= distance else float("-inf")
        return f"lowest point {low:.3f} m at {distance:.2f} m", f"{low - height - margin:+.4f} m over h + margin"
    end = simulated_end(trace, trace["kind"], radius, contact_end)
    d = end[:2] - centre[:2]
    dist, bearing = float(np.linalg.norm(d)), float(np.degrees(np.arctan2(d[1], d[0])))
    return f"{dist:.3f}, {bearing:+.2f}", f"{dist / value - 1:+.1%}, {bearing - direction:+.2f} deg"


def targets(dt: float, cases: list[str] | None, launch_model: str = "simulation", foot: str = "real",
            ball_aware: bool = True, follow_through_s: float = 0.0) -> None:
    import time

    from drakevia.ball.aim import plan_to_goal
    from drakevia.errors import DrakeviaError
    from drakevia.model.loading import load_model
    from drakevia.planning.problem import prepare_problem
    from drakevia.sim.run import simulate
    from drakevia.sim.scene import SceneSpec
    from drakevia.sim.settings import SimSettings

    model = load_model()
    settings = SimSettings(time_step_s=dt)
    scene = SceneSpec(goal_distance_m=8.0, obstacle_distance_m=None)
    air = "real foot" if foot == "real" else ("paper foot, surface contact + ball clearance" if ball_aware
                                              else "paper foot, toe contact")
    print(f"air kicks: {air}, follow-through "
          f"{follow_through_s:g} s, time step {dt * 1e3:g} ms, c_rr {settings.ball_rolling_resistance:g}, launch model {launch_model}")
    print("| case | goal | direction (deg) | toe speed (m/s) | predicted | simulated | error | plan (s) |")
    print("|---|---|---|---|---|---|---|---|")
    value: Any
    for row in TARGETS:
        name, kind, value, direction = row[:4]
        overrides = row[4] if len(row) > 4 else {}
        keys = {name, f"{name}:{kind}", f"{name}:{kind}:{value}:{direction:g}",
                f"{name}:{kind}:{value}:{direction:g}:{'low' if 'impact' in overrides else 'table'}"}
        if cases and not keys & set(cases):
            continue
        spec = _spec(name, foot, ball_aware, follow_through_s, overrides)
        centre = prepare_problem(spec, model).task.ball_centre_m
        label = f"{kind} {value}" + ("" if not overrides else " (" + ", ".join(
            f"{k.removesuffix('_deg')} {v}" for part in overrides.values() for k, v in part.items()) + ")")
        wall = time.perf_counter()
        try:
            tp = plan_to_goal(spec, _goal(kind, value, direction, centre), settings, model,
                              launch_model=launch_model)
        except DrakeviaError as exc:
            print(f"| {name} | {label} | {direction:+.0f} | not planned: {str(exc).splitlines()[0]} |", flush=True)
            continue
        wall = time.perf_counter() - wall
        kick: Any = tp.plan  # a KickPlan (TargetPlan.plan is typed object)
        trace: dict = {"kind": spec.impact.kind}
        horizon = 1.0 if spec.impact.kind == "air" else 4.0 * (value if kind == "end" else 1.0) + 1.0
        report = simulate(kick, scene, with_obstacle=False, settings=settings, trace=trace,
                          duration_s=float(kick.t_via[0]) + horizon)
        contact_end = float(report.impact.get("contact_end_s", tp.path.launch.contact.time_s))
        sim, err = _outcome(kind, value, direction, trace, report, centre, float(kick.ball["radius_m"]),
                            contact_end)
        predicted = (f"{tp.path.distance_m(centre):.3f}, {tp.path.direction_deg(centre):+.2f}" if kind == "end"
                     else f"{tp.path.speed_m_s:.3f} m/s")
        toe = float(np.linalg.norm(kick.impact["velocity_m_s"]))
        print(f"| {name} | {label} | {direction:+.0f} | {toe:.3f} | {predicted} | {sim} | {err} | {wall:.0f} |",
              flush=True)


if __name__ == "__main__":
    main()
