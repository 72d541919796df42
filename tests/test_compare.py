"""B-spline parameterisation, the paper's SLSQP pipeline and the comparison report."""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.baselines.bspline import (
    b_splines,
    fit_control_points,
    plan_bspline,
    replan_bspline,
)
from drakevia.planning.experiments import experiment_spec
from drakevia.planning.pipeline import prepare_problem
from drakevia.trajectory.bspline import BsplineBasis, SplineTrajectory

FINE_STEP_S = 1e-4


@pytest.fixture(scope="module")
def setup(model):
    """The via-point problem of experiment 1-a and its B-spline constraint set (N = 10)."""
    spec = experiment_spec("1-a")
    vproblem = prepare_problem(spec, model)
    cons = prepare_problem(spec, model, b_splines(10)).cons
    return spec, vproblem, vproblem.task, cons


@pytest.fixture(scope="module")
def plans(model):
    """B-spline plans: 1-a at the default N = 10, 1-a and 2-a at N = 8."""
    return {(name, n): plan_bspline(experiment_spec(name), n, model)
            for name, n in (("1-a", 10), ("1-a", 8), ("2-a", 8))}


def _random_x(cons, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    stand = cons.param.start_q
    return (stand[None, :] + 0.05 * rng.standard_normal((cons.param.p, cons.n))).reshape(-1)


def test_basis_matches_drake_bspline():
    basis = BsplineBasis(1.5, 10)
    control = np.random.default_rng(1).standard_normal((3, 10))
    ours, drake = SplineTrajectory(basis, control), SplineTrajectory(basis, control).to_drake()
    t = np.linspace(0.0, 1.5, 41)
    for d in range(4):
        traj = drake.MakeDerivative(d) if d else drake
        ref = np.hstack([traj.value(ti) for ti in t]).T
        np.testing.assert_allclose(ours.value(t, d), ref, atol=1e-10 * max(1.0, np.abs(ref).max()))
    np.testing.assert_allclose(basis.maps(t, 0).sum(axis=1), 1.0, atol=1e-13)  # partition of unity


def test_boundary_conditions_and_finite_differences(setup):
    _, vproblem, _, cons = setup
    x = _random_x(cons)
    ends = np.array([0.0, cons.tf])
    np.testing.assert_allclose(cons.joint_values(x, ends, 0), np.vstack([vproblem.start_q, vproblem.end_q]),
                               atol=1e-12)
    for d in (1, 2):
        np.testing.assert_allclose(cons.joint_values(x, ends, d), 0.0, atol=1e-9)
    t, h = np.linspace(0.05, 1.45, 29), 1e-6
    for d in (1, 2, 3):
        fd = (cons.trajectory(x).value(t + h, d - 1) - cons.trajectory(x).value(t - h, d - 1)) / (2 * h)
        exact = cons.trajectory(x).value(t, d)
        np.testing.assert_allclose(exact, fd, atol=1e-5 * max(1.0, np.abs(exact).max()))
    np.testing.assert_allclose(cons.joint_values(x, t, 2), cons.trajectory(x).value(t, 2), atol=1e-12)


def test_jerk_quadratic_and_extrema_are_exact(setup):
    _, _, _, cons = setup
    x = _random_x(cons, 2)
    hess, lin = cons.param.jerk_quadratic()
    const = cons.trajectory(np.zeros_like(x)).jerk_cost().sum()
    total = cons.trajectory(x).jerk_cost().sum()
    assert abs(0.5 * x @ hess @ x + lin @ x + const - total) < 1e-9 * total
    t = np.linspace(0.0, cons.tf, 300001)
    jerk = cons.trajectory(x).value(t, 3)
    assert abs(0.5 * np.trapezoid(jerk ** 2, t, axis=0).sum() - total) < 1e-6 * total
    ext, q = cons.trajectory(x).extrema(0), cons.trajectory(x).value(t, 0)
    assert np.all(ext.max >= q.max(0) - 1e-12) and np.all(ext.max - q.max(0) < 1e-8)
    assert np.all(ext.min <= q.min(0) + 1e-12) and np.all(q.min(0) - ext.min < 1e-8)


def test_constraint_jacobian_matches_finite_differences(setup):
    _, _, _, cons = setup
    x, t = _random_x(cons, 3), np.array([0.2, 0.8, 1.3])
    jac = cons.evaluate(x, t, gradient=True).jacobians
    h = 1e-6
    for i in np.random.default_rng(4).choice(cons.n_x, 8, replace=False):
        e = np.zeros_like(x)
        e[i] = h
        fd = (cons.evaluate(x + e, t, False).values - cons.evaluate(x - e, t, False).values) / (2 * h)
        np.testing.assert_allclose(jac[:, :, i], fd, rtol=1e-5, atol=1e-5)
    a, c = cons.joint_rows(t)
    np.testing.assert_allclose(a @ x + c, cons.joint_values(x, t).ravel(), atol=1e-12)


def test_fit_matches_impact_state(setup, model):
    spec, vproblem, task, cons = setup
    from drakevia.planning.guess import initial_guess

    x_via = initial_guess(vproblem)
    ref = vproblem.cons.trajectory(x_via)
    x = fit_control_points(cons.param, ref, spec.via_times_s[0])
    tv = np.array(spec.via_times_s)
    for d in (0, 1):
        np.testing.assert_allclose(cons.joint_values(x, tv, d), ref.value(tv, d), atol=1e-9)


@pytest.mark.parametrize("key", [("1-a", 10), ("1-a", 8), ("2-a", 8)])
def test_bspline_plan_satisfies_the_constraints(plans, key, model):
    result = plans[key]
    assert result.success, result.status
    assert result.decision_variables == 13 * (key[1] - 6)
    spec = result.kick_spec()
    problem = prepare_problem(spec, model, b_splines(result.n_control))
    cons, task = problem.cons, problem.task
    t = np.linspace(0.0, result.tf, round(result.tf / FINE_STEP_S) + 1)
    report = cons.verify(result.x(), t).report
    assert max(report.values()) <= 1e-6, report
    tv = np.array([result.t_via])
    q, v = cons.joint_values(result.x(), tv, 0)[0], cons.joint_values(result.x(), tv, 1)[0]
    p, _ = model.frame_pose(task.toe_frame, q)
    _, vel = model.frame_velocity(task.toe_frame, q, v)
    assert np.abs(p - task.toe_position_m).max() < 1e-4
    assert result.impact["rotation_error_deg"] < 1e-3
    assert np.abs(vel[list(task.fixed_velocity_axes)]).max() < 1e-6
    assert vel[0] > 0.3 and result.objective > 0


def test_replan_bspline_halves_velocity(plans, model):
    original = plans[("1-a", 8)]
    result = replan_bspline(original, 0.5, model)
    assert result.success and result.decision_variables == original.decision_variables
    np.testing.assert_allclose(result.impact_velocity_m_s, 0.5 * original.impact_velocity_m_s, atol=1e-6)
    assert result.impact["position_error_m"] < 1e-6 and result.jerk_cost < original.jerk_cost


def test_slsqp_exact_gradients_match_finite_differences(model):
    from drakevia.baselines.slsqp import SlsqpProblem

    spec = experiment_spec("2-a")
    problem = prepare_problem(spec, model)
    cons, task = problem.cons, problem.task
    rng = np.random.default_rng(5)
    x = np.concatenate([problem.start_q + 0.05 * rng.standard_normal(13), 0.3 * rng.standard_normal(13)])
    grid = np.linspace(0.1, 1.4, 9)
    for target in (None, np.array([1.0, 0.0, 0.3])):
        free = np.ones(cons.n_x, bool) if target is None else np.r_[np.zeros(13, bool), np.ones(13, bool)]
        prob = SlsqpProblem(cons, task, x, free, grid, target)
        z, h = x[free], 1e-6
        pairs = [(prob.grid_ineq, prob.grid_ineq_jac),
                 (lambda w, p=prob: p._impact(w, False)[0]["eq"], lambda w, p=prob: p._impact(w, True)[1]["eq"]),
                 (lambda w, p=prob: np.atleast_1d(p.objective(w)),
                  lambda w, p=prob: np.atleast_1d(p.objective_grad(w)))]
        for fun, jac in pairs:
            fd = np.stack([(fun(z + h * e) - fun(z - h * e)) / (2 * h) for e in np.eye(len(z))], axis=-1)
            exact = jac(z).reshape(fd.shape)
            np.testing.assert_allclose(exact, fd, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(fd).max()))
        assert prob.counts["gradient"] >= 1 and prob.counts["constraint"] >= 2 * len(z)


def test_tiny_comparison_has_every_column(tmp_path):
    from drakevia.baselines.compare import run_comparison

    doc = run_comparison(cases=("1-a",), out_dir=tmp_path, methods=("viapoint", "bspline"), control_points=(8,))
    for column in ("method", "case", "time (s)", "f evals", "∇ evals", "vars", "V at impact", "objective",
                   "max violation, 0.1 ms grid", "jerk cost (Eq. A1)", "peak jerk"):
        assert column in doc
    rows = [line for line in doc.splitlines() if line.startswith("| ") and "| 1-a |" in line]
    assert len(rows) == 3  # two methods, and the equal-state jerk table
    assert "nproc" in doc and "(b) Minimum-jerk" in doc
    assert (tmp_path / "comparison.md").read_text() == doc and (tmp_path / "rows.json").is_file()
