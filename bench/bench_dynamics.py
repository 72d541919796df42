"""Time the robot layer: torques and ZMP with gradients w.r.t. the 26 via-point parameters.

Prints, for 1 sample and for the paper's 301 samples (5 ms over 1.5 s), the
time of one evaluation of every grid constraint (13 torques, ZMP, normal force,
foot heights, clearance) with exact d/dX (X = 26 via-point parameters), for
Drake's per-sample AutoDiff inverse dynamics and for drakevia's vectorised
Newton-Euler pass. Run: python bench/bench_dynamics.py
"""

from __future__ import annotations

import dataclasses

import numpy as np
from _timing import median_time

from drakevia import experiment_spec, load_model, prepare_problem
from drakevia.planning.guess import initial_guess


def main() -> None:
    model = load_model()
    spec = experiment_spec("1-a")
    rows = []
    for backend in ("drake", "fast"):
        problem = prepare_problem(spec.replace(solver=dataclasses.replace(spec.solver, dynamics=backend)), model)
        cons = problem.cons
        x = initial_guess(problem)
        for k in (1, 301):
            t = np.linspace(0.0, spec.tf_s, k + 2)[1:-1] if k == 1 else np.linspace(0.0, spec.tf_s, k)
            repeats = 5 if (backend == "drake" and k > 1) else 50
            grad = 1e3 * median_time(lambda: cons.evaluate(x, t, gradient=True), repeats)
            value = 1e3 * median_time(lambda: cons.evaluate(x, t, gradient=False), repeats)
            rows.append((backend, k, value, grad, cons.evaluate(x, t).jacobians.shape))
    print("| dynamics | samples | values only (ms) | values + d/dX (ms) | Jacobian shape |")
    print("|---|---|---|---|---|")
    for backend, k, value, grad, shape in rows:
        print(f"| {backend} | {k} | {value:.2f} | {grad:.2f} | {shape} |")


if __name__ == "__main__":
    main()
