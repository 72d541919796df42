"""The support sole's torsional friction rows (``limits.torsion_coefficient_m``, planning.torsion_rows).

The row is the floor's yaw moment about the ZMP over the normal force: it must equal that quantity
recomputed from the robot's own inverse dynamics, and its Jacobian must match central differences.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drakevia.errors import InputError
from drakevia.planning.spec import LimitsSpec


@pytest.fixture(scope="module")
def cons():
    from drakevia.planning.constraints import GridConstraints
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.problem import prepare_problem

    problem = prepare_problem(experiment_spec("2-a"))
    limits = dataclasses.replace(problem.spec.limits, torsion_coefficient_m=0.02)
    return problem, GridConstraints(problem.model, problem.param, limits)


def _x(problem, seed=0):
    rng = np.random.default_rng(seed)
    n = problem.model.n
    return np.concatenate([problem.start_q + 0.1 * rng.standard_normal(n), 0.5 * rng.standard_normal(n)])


def test_torsion_row_is_the_yaw_moment_about_the_zmp(cons):
    problem, c = cons
    x, t = _x(problem), np.linspace(0.05, problem.param.tf - 0.05, 9)
    col = c.row_family.index("torsion_m")
    assert (c.lb[col], c.ub[col]) == (-0.02, 0.02)
    gv = c.evaluate(x, t, gradient=False)
    dyn = problem.model.inverse_dynamics(gv.q_rad, gv.qd_rad_s, gv.qdd_rad_s2)
    n, f, p = dyn.wrench[:, :3], dyn.wrench[:, 3:], dyn.zmp_m
    expected = (n[:, 2] - (p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0])) / f[:, 2]
    np.testing.assert_allclose(gv.values[:, col], expected, rtol=1e-9, atol=1e-12)


def test_torsion_row_jacobian_matches_central_differences(cons):
    problem, c = cons
    x, t = _x(problem, 1), np.array([0.05, 0.31, 0.8, 1.17, 1.46])
    col = c.row_family.index("torsion_m")
    jac = c.evaluate(x, t, gradient=True).jacobians[:, col]
    h, fd = 1e-6, np.zeros_like(jac)
    for i in range(c.n_x):
        e = np.zeros_like(x)
        e[i] = h
        fd[:, i] = (c.evaluate(x + e, t, False).values[:, col] - c.evaluate(x - e, t, False).values[:, col]) / (2 * h)
    np.testing.assert_allclose(jac, fd, atol=2e-6 * max(1.0, float(np.abs(fd).max())))


def test_torsion_coefficient_is_validated():
    assert LimitsSpec().torsion_coefficient_m is None  # off by default
    for bad in (0.0, -0.01, 2.0, "x"):
        with pytest.raises(InputError, match="limits.torsion_coefficient_m"):
            LimitsSpec(torsion_coefficient_m=bad)  # type: ignore[arg-type]
