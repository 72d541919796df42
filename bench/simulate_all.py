"""Simulate every Table 1 and Table 2 case, with and without the obstacle, and print a table.

Plans come from ``--plans DIR`` (``<case>.json`` files, e.g. written by the CLI)
or are planned fresh (Table 1 with plan(), Table 2 with replan() of its source).
Each row is one simulation; the acceptance columns are checked against the
issue's targets: no fall, support tilt < 2 deg, slip < 5 mm, CoP inside the
support sole, and the expected ball outcome (with the obstacle: ground kicks
blocked, air kicks in the goal; without it: every kick in the goal).
Run: python bench/simulate_all.py [--plans DIR] [--out DIR] [--dt 0.001] [--cases 1-a 2-a]
About 50 s on 2 cores at 1 ms (12 plans, 24 simulations of about 1.7 s each); twice that at 0.5 ms.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

TILT_DEG, SLIP_M = 2.0, 0.005


def _plans(names: list[str], plan_dir: Path | None) -> dict:
    from drakevia import KickPlan, experiment_spec, load_model, plan, replan
    from drakevia.planning.experiments import is_replan, replan_case

    plans: dict = {}
    model = None
    for name in names:
        if plan_dir is not None:
            plans[name] = KickPlan.load(plan_dir / f"{name}.json")
            continue
        model = model or load_model()
        if is_replan(name):
            case = replan_case(name)
            source = plans.get(case.source) or plan(experiment_spec(case.source), model)
            plans[name] = replan(source, scale=case.scale, model=model, name=name)
        else:
            plans[name] = plan(experiment_spec(name), model)
    return plans


def expected_outcome(kind: str, with_obstacle: bool) -> str:
    return "blocked_by_obstacle" if (with_obstacle and kind == "ground") else "goal"


def main() -> None:
    from drakevia import simulate
    from drakevia.planning.experiments import experiment_names

    parser = argparse.ArgumentParser()
    parser.add_argument("--plans", type=Path, default=None, help="directory of <case>.json plans")
    parser.add_argument("--out", type=Path, default=None, help="write <case>[_no_obstacle].sim.json reports here")
    parser.add_argument("--dt", type=float, default=1e-3, help="plant time step (s)")
    parser.add_argument("--cases", nargs="*", default=None)
    args = parser.parse_args()
    names = args.cases or experiment_names()
    plans = _plans(names, args.plans)
    print(f"time step {args.dt * 1e3:g} ms; targets: no fall, tilt < {TILT_DEG} deg, slip < {SLIP_M * 1e3:g} mm, "
          f"CoP inside the sole, outcome as expected")
    print("| case | obstacle | fell | tilt (deg) | slip (mm) | CoP margin (mm) | toe V at impact (m/s) "
          "| ball V after (m/s) | model V (m/s) | m_eff (kg) | e implied | ball apex (m) | outcome | expected "
          "| all targets | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    failures = 0
    for name in names:
        for with_obstacle in (True, False):
            start = time.perf_counter()
            report = simulate(plans[name], with_obstacle=with_obstacle, time_step_s=args.dt)
            wall = time.perf_counter() - start
            if args.out is not None:
                report.save(args.out / f"{name}{'' if with_obstacle else '_no_obstacle'}.sim.json")
            want = expected_outcome(report.kick_kind, with_obstacle)
            ok = (not report.fell and report.support_tilt_deg_max < TILT_DEG
                  and report.support_slip_m_max < SLIP_M and report.cop_inside_sole and report.ball_outcome == want)
            failures += not ok

            def vec(v):
                return "-" if v is None else "(" + ", ".join(f"{c:.2f}" for c in v) + ")"
            imp = report.impact
            e_impl = imp.get("implied_restitution")
            print(f"| {name} | {'yes' if with_obstacle else 'no'} | {'YES' if report.fell else 'no'} | "
                  f"{report.support_tilt_deg_max:.2f} | {report.support_slip_m_max * 1e3:.2f} | "
                  f"{report.cop['min_margin_m'] * 1e3:.1f} | {vec(report.toe_velocity_at_impact_m_s)} | "
                  f"{vec(report.ball_velocity_after_impact_m_s)} | {vec(report.ball_velocity_model_m_s)} | "
                  f"{imp.get('effective_mass_kg', float('nan')):.3f} | "
                  f"{'-' if e_impl is None else f'{e_impl:.2f}'} | {report.ball['max_height_m']:.3f} | "
                  f"{report.ball_outcome} | {want} | {'ok' if ok else 'NO'} | {wall:.1f} |")
    print(f"\n{failures} of {2 * len(names)} simulations miss a target "
          f"(model: e = {np.nan if not names else report.impact['restitution_model']})")


if __name__ == "__main__":
    main()
