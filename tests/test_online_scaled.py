"""The re-plan's program in the jerk coordinates, its margin ramp, and re-plans that now verify
(issue 17, part 2). No timed asserts: bench/bench_online.py prints the times.
"""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.planning.joined import JoinedKickPlan
from drakevia.planning.online import OnlineOptions, replan_from_state
from drakevia.planning.online_loop import remainder_problem, warm_start
from drakevia.planning.online_scaled import JerkScaledProgram

T0 = 0.3


@pytest.fixture(scope="module")
def original(ground):
    return ground  # conftest: 1-a, planned once per session


@pytest.fixture(scope="module")
def program(original, model):
    problem, x_orig, _ = remainder_problem(original, T0, original.kick_spec(), None, model, OnlineOptions())
    target = 0.9 * original.impact_velocity_m_s
    x0 = warm_start(problem, x_orig, target)
    free = np.ones(problem.param.n_x, bool)
    return JerkScaledProgram(problem.cons, problem.task, x0, free, target, margin_ramp_s=0.1), x0


def test_the_jerk_is_the_unit_quadratic_in_y(program):
    """X_free = X_c + L^-T Y maps back and forth exactly, and the total jerk's Hessian in Y is I."""
    prog, x0 = program
    hess = prog.jerk_quadratic[0][np.ix_(prog.free, prog.free)]
    assert np.allclose(prog.to_x.T @ hess @ prog.to_x, np.eye(prog.n_free), atol=1e-9)
    y = np.random.default_rng(1).normal(size=prog.n_free) * 1e-2
    x = prog.full_x(y)
    assert np.allclose(prog.to_y @ (x[prog.free] - prog.centre), y, atol=1e-12)
    assert np.allclose(prog.full_x(np.zeros(prog.n_free)), x0)


def test_the_grid_rows_jacobian_in_y_matches_finite_differences(program):
    """The grid rows' exact Jacobian in Y (J_X L^-T) against central differences of their values."""
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    prog, _ = program
    t = np.linspace(0.05, prog.cons.tf - 0.05, 7)
    rows = np.ones((len(t), prog.cons.r), bool)
    fn = prog._grid_function(t, rows, np.ones(prog.cons.r))
    y = np.random.default_rng(2).normal(size=prog.n_free) * 1e-3
    out = fn(InitializeAutoDiff(y))
    jac, val = ExtractGradient(out), ExtractValue(out).ravel()
    assert np.allclose(val, fn(y))
    h = 1e-6
    for i in range(0, prog.n_free, 5):
        e = np.zeros(prog.n_free)
        e[i] = h
        fd = (fn(y + e) - fn(y - e)) / (2 * h)
        assert np.abs(fd - jac[:, i]).max() <= 1e-5 * (1 + np.abs(jac[:, i]).max())


def test_the_margin_ramps_in_from_the_pinned_state(program):
    """The margin is 0 at t0 (the state is the robot's), full after ``margin_ramp_s``, linear between."""
    prog, _ = program
    f = prog.margin_factor(np.array([0.0, 0.05, 0.1, 0.5]))
    assert f.tolist() == [0.0, 0.5, 1.0, 1.0]


@pytest.mark.parametrize("t0, shift", [(0.5, (0.01, 0.0)), (0.5, (0.01, -0.01))])
def test_requests_at_the_edge_now_verify(original, model, t0, shift):
    """Two requests that the loop of main returned as fallbacks (the torque of the support ankle at its
    limit between the grid points, unproven for all t after 4 rounds) now verify and are certified; the
    joined plan holds every constraint on [t0, tf] on a 0.5 ms grid with Drake's dynamics."""
    result = replan_from_state(original, t0, shift, model=model)
    assert isinstance(result, JoinedKickPlan) and result.success, result.replan["blocking"]
    assert result.certificate is not None and result.certificate.proven
    report = result.check(verify_step_s=5e-4, model=model)
    assert max(report.values()) <= result.kick_spec().sip.tolerance, report
