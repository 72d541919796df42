"""Median plan and re-plan times of the paper's experiments (Tables 1 and 2).

Each of the six Table 1 cases is planned ``--runs`` times (default 5) and each
Table 2 re-plan is solved as many times from its source plan; the script prints
median wall time, SIP rounds, grid points, gradient and value evaluations,
the impact velocity and the largest violation (continuous-time check).
Targets on a 2-core machine: <= 2 s per plan, <= 0.5 s per re-plan.
Run: python bench/bench_plan.py [--runs 5] [--solver snopt|ipopt]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

from drakevia.model.loading import load_model
from drakevia.planning.experiments import (
    experiment_names,
    experiment_spec,
    is_replan,
    replan_case,
)
from drakevia.planning.pipeline import plan, replan


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--solver", default="snopt", choices=("snopt", "ipopt"))
    args = parser.parse_args()
    model = load_model()
    print(f"| case | median time (s) | min..max (s) | SIP rounds | grid pts | grad evals | value evals "
          f"| V (m/s) | max violation | status |  ({args.solver}, {args.runs} runs)")
    print("|---|---|---|---|---|---|---|---|---|---|")
    sources = {}
    for name in experiment_names():
        times, result = [], None
        for _ in range(args.runs):
            start = time.perf_counter()
            if is_replan(name):
                case = replan_case(name)
                result = replan(sources[case.source], scale=case.scale, model=model, name=name)
            else:
                spec = experiment_spec(name)
                spec = spec.replace(solver=replace(spec.solver, name=args.solver))
                result = plan(spec, model)
            times.append(time.perf_counter() - start)
        if not is_replan(name):
            sources[name] = result
        v = ", ".join(f"{c:.3f}" for c in result.impact_velocity_m_s)
        print(f"| {name} | {statistics.median(times):.3f} | {min(times):.3f}..{max(times):.3f} | "
              f"{result.sip_rounds} | {result.grid_points} | {result.evaluations['gradient']} | "
              f"{result.evaluations['constraint']} | ({v}) | {max(result.max_violation.values()):.1e} | "
              f"{result.status} |")


if __name__ == "__main__":
    main()
