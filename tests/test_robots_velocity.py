"""Joint-velocity limits as a constraint family (issue 14; ``drakevia.planning.velocity_limits``).

The rows are linear in X: they must equal the rate of the exact trajectory, be the time derivative
of the angle rows, and be exact in X. The continuous-time check uses the exact extrema of each
joint's rate, which dense sampling must never exceed. A HOAP-3 plan with the limit lowered below
its free peak rate must bind the limit and hold it on a 0.1 ms grid, with a certificate.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from drakevia.errors import InputError
from drakevia.planning.spec import KickSpec, LimitsSpec


@pytest.fixture(scope="module")
def problem():
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.problem import prepare_problem

    return prepare_problem(experiment_spec("1-a"))


def _random_x(problem, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(scale=0.5, size=problem.param.n_x)


def test_rate_rows_are_the_exact_rates_and_the_time_derivative_of_the_angle_rows(problem):
    param, x = problem.param, _random_x(problem)
    t = np.linspace(0.01, param.tf - 0.01, 37)
    joints = np.arange(len(t)) % param.n
    a, c = param.joint_rows(t, joints, derivative=1)
    rates = param.values(x, t, 1)[np.arange(len(t)), joints]
    np.testing.assert_allclose(a @ x + c, rates, rtol=1e-12, atol=1e-10)
    h = 1e-6  # central difference in t of the angle rows: O(h^2) ~ 1e-12 relative to the rates
    a_p, c_p = param.joint_rows(t + h, joints)
    a_m, c_m = param.joint_rows(t - h, joints)
    fd = ((a_p @ x + c_p) - (a_m @ x + c_m)) / (2 * h)
    np.testing.assert_allclose(fd, rates, rtol=1e-6, atol=1e-6 * np.abs(rates).max())
    # linear in X: the finite difference in X of the rate is the row of A, to rounding
    e = np.zeros(param.n_x)
    for col in (0, param.n_x // 2, param.n_x - 1):
        e[:] = 0.0
        e[col] = 1e-3
        d = (param.values(x + e, t, 1) - param.values(x - e, t, 1))[np.arange(len(t)), joints] / 2e-3
        np.testing.assert_allclose(d, a[:, col], atol=1e-8)
    # every joint at every time: ordered (k, j)
    a_all, c_all = param.joint_rows(t[:3], derivative=1)
    np.testing.assert_allclose((a_all @ x + c_all).reshape(3, param.n), param.values(x, t[:3], 1), atol=1e-10)


def test_exact_rate_extrema_bound_dense_sampling(problem):
    param = problem.param
    for seed in range(3):
        x = _random_x(problem, seed)
        ext = param.trajectory(x).extrema(1)
        dense_t = np.linspace(0.0, param.tf, 150_001)  # 10 us
        qd = param.values(x, dense_t, 1)
        scale = np.abs(qd).max()
        assert np.all(qd.max(axis=0) <= ext.max + 1e-9 * scale)
        assert np.all(qd.min(axis=0) >= ext.min - 1e-9 * scale)
        # the extrema are attained where they are reported, and dense sampling comes within O(h^2)
        at_max = param.values(x, ext.t_max_s, 1)[np.arange(param.n), np.arange(param.n)]
        np.testing.assert_allclose(at_max, ext.max, atol=1e-9 * scale)
        assert np.all(ext.max - qd.max(axis=0) <= 1e-5 * scale)


def test_verification_reports_the_family_only_when_it_is_on(problem):
    from drakevia.planning.constraints import GridConstraints

    x = _random_x(problem)
    t = np.linspace(0.0, problem.param.tf, 301)
    def cons(on):
        return GridConstraints(problem.model, problem.param, dataclasses.replace(problem.spec.limits,
                                                                                 joint_velocity=on))

    off = cons(False).verify(x, t)
    assert "joint_velocity_rad_s" not in off.report and off.velocity_extrema is None
    on = cons(True).verify(x, t)
    lim = problem.model.velocity_limits_rad_s
    peak = np.maximum(-on.velocity_extrema.min, on.velocity_extrema.max)
    assert on.report["joint_velocity_rad_s"] == pytest.approx(max(float((peak - lim).max()), 0.0), abs=1e-12)


def test_limits_switch_is_validated_and_read_from_yaml_data():
    assert LimitsSpec().joint_velocity is True  # on by default: Tables 1-2 are unchanged by it
    assert KickSpec.from_dict({"limits": {"joint_velocity": False}}).limits.joint_velocity is False
    with pytest.raises(InputError, match="limits.joint_velocity"):
        LimitsSpec(joint_velocity="maybe")  # type: ignore[arg-type]
    spec = KickSpec.from_dict({"limits": {"joint_velocity": True}})
    assert spec.limits.joint_velocity is True
    assert KickSpec.from_dict(spec.to_dict()).limits.joint_velocity is True


def test_a_plan_with_a_binding_velocity_limit_holds_it_on_a_fine_grid():
    """HOAP-3's 1-a peaks at 6.3 rad/s (right hip pitch) without the family: at 5 rad/s the limit binds."""
    from drakevia.model.loading import load_model
    from drakevia.planning.constraints import GridConstraints
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.pipeline import plan

    limit = 5.0
    model = copy.copy(load_model())  # the cached model stays as it is
    model.velocity_limits_rad_s = np.full(model.n, limit)
    spec = experiment_spec("1-a")
    spec = dataclasses.replace(spec, limits=dataclasses.replace(spec.limits, joint_velocity=True))
    result = plan(spec, model)
    assert result.success, result.status
    param = result.parameterisation()
    t = np.linspace(0.0, param.tf, round(param.tf / 1e-4) + 1)
    qd = param.values(result.x(), t, 1)
    peak = float(np.abs(qd).max())
    assert peak <= limit + spec.sip.tolerance
    assert peak >= limit - 1e-3  # binding: the free plan goes to 6.3 rad/s
    cons = GridConstraints(model, param, spec.limits)
    report = cons.verify(result.x(), t).report
    assert report["joint_velocity_rad_s"] <= spec.sip.tolerance
    assert max(report.values()) <= spec.sip.tolerance
    assert result.certificate is not None
    fam = result.certificate.family("joint_velocity_rad_s")
    assert fam.proven and fam.bound >= fam.sampled and fam.bound == pytest.approx(peak - limit, abs=1e-6)
