"""Timing of BatchDynamics.evaluate against DrakeGridDynamics.evaluate (HOAP-3, 13 joints).

Run: ``python bench/bench_fast_dynamics.py``. Prints medians over repeats (time.perf_counter)
for K = 1, 30, 60 and 301 samples, with and without the Jacobians, with the points the
tests use (kicking sole corners, kicking toe, both shanks, a support sole point).
"""

from __future__ import annotations

import time

import numpy as np
from _timing import median_time

from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.drake_dynamics import DrakeGridDynamics
from drakevia.model.humanoid import HumanoidModel


def points(model: HumanoidModel) -> list[tuple[str, np.ndarray]]:
    """The point groups of tests/test_fast_dynamics.py (9 points on 5 frames)."""
    return [(model.config.kicking_sole_frame, np.array(model.config.kicking_rectangle.corners_m())),
            (model.config.kicking_toe_frame, np.zeros((1, 3))),
            ("left_shank", np.zeros((1, 3))),
            ("right_shank", np.array([[0.01, -0.02, -0.03], [0.0, 0.0, 0.0]])),
            (model.config.support_sole_frame, np.array([[0.02, 0.01, 0.0]]))]


def main() -> None:
    model = HumanoidModel.load()
    t0 = time.perf_counter()
    fast = BatchDynamics(model)
    build_ms = (time.perf_counter() - t0) * 1e3
    drake = DrakeGridDynamics(model)
    pts = points(model)
    rng = np.random.default_rng(0)
    lo, hi = model.position_limits_rad.T
    print("drakevia.model.batch_dynamics benchmark (median of repeats, ms)")
    print(f"  BatchDynamics construction: {build_ms:.1f} ms")
    print(f"  {'K':>4s}  {'gradient':>8s}  {'BatchDynamics':>13s}  {'DrakeGridDynamics':>17s}  {'speed-up':>8s}")
    for k in (1, 30, 60, 301):
        q = rng.uniform(lo, hi, (k, model.n))
        v, vd = rng.uniform(-3.0, 3.0, (2, k, model.n))
        for gradient in (False, True):
            fast_s = median_time(lambda: fast.evaluate(q, v, vd, pts, gradient=gradient))
            drake_s = median_time(lambda: drake.evaluate(q, v, vd, pts, gradient=gradient), budget_s=2.0)
            print(f"  {k:4d}  {str(gradient):>8s}  {fast_s * 1e3:13.3f}  {drake_s * 1e3:17.3f}  "
                  f"{drake_s / fast_s:7.1f}x")


if __name__ == "__main__":
    main()
