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
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main() -> None:
    from drakevia.ball.calibrate import simulated_ball_model
    from drakevia.ball.predict import predict_launch
    from drakevia.model.loading import load_model
    from drakevia.planning.experiments import experiment_names
    from drakevia.sim.run import simulate
    from drakevia.sim.settings import SimSettings

    parser = argparse.ArgumentParser()
    parser.add_argument("--plans", type=Path, default=None, help="directory of <case>.json plans")
    parser.add_argument("--dt", type=float, default=1e-3, help="simulation time step (s)")
    parser.add_argument("--cases", nargs="*", default=None)
    args = parser.parse_args()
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
    print("| case | t_via (s) | contact predicted (s) | contact simulated (s) | feature | e | m_eff servo (kg) "
          "| T (ms) | ball speed simulated (m/s) | predicted (m/s) | error | classic model (m/s) | error |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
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
        report = simulate(plan, with_obstacle=False, settings=settings, duration_s=plan.t_via[0] + 0.1)
        simulated = float(np.linalg.norm(report.ball_velocity_after_impact_m_s))
        classic = float(np.linalg.norm(report.ball_velocity_model_m_s))
        err = launch.impact.speed_m_s / simulated - 1
        worst = max(worst, abs(err))
        print(f"| {name} | {plan.t_via[0]:.3f} | {launch.contact.time_s:.4f} | {report.impact['time_s']:.4f} "
              f"| {launch.contact.feature} | {launch.impact.restitution:.3f} | {launch.impact.effective_mass_kg:.3f} "
              f"| {launch.duration_s * 1e3:.1f} | {simulated:.3f} | {launch.impact.speed_m_s:.3f} | {err:+.1%} "
              f"| {classic:.3f} | {classic / simulated - 1:+.1%} |", flush=True)
    print(f"largest |error| of the predicted speed: {worst:.1%} (target 10%)")


if __name__ == "__main__":
    main()
