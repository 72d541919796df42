"""Issue 4's acceptance on the whole of Tables 1 and 2, with drakevia's SQP and both solvers of the pip wheel.

``run_table`` (the CLI's ``drakevia table1``) plans the six experiments and the
six re-plans; every saved plan is then loaded back and checked against the
paper's conditions: re-verified on a 0.1 ms grid (ten times finer than the
planner's verification grid), the toe pose at impact, the velocity equalities,
the ordering of the impact velocities, and each re-plan's target.
"""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.planning.experiments import (
    experiment_names,
    experiment_spec,
    is_replan,
    replan_case,
)
from drakevia.planning.results import KickPlan
from drakevia.planning.table import run_table

pytestmark = pytest.mark.slow  # all twelve cases with both solvers: minutes

PLANS = experiment_names(include_replans=False)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """solver -> (solver, Markdown table, all succeeded, {case: plan loaded from its JSON}), run once each."""
    cache = {}

    def get(solver: str):
        if solver not in cache:  # run once per solver, also when it fails (the error is kept and raised again)
            out = tmp_path_factory.mktemp(f"table1_{solver}")
            try:
                text, ok = run_table(out, solver=solver)
                cache[solver] = solver, text, ok, {n: KickPlan.load(out / f"{n}.json") for n in experiment_names()}
            except Exception as exc:  # noqa: BLE001 - kept for every test of this solver
                cache[solver] = exc
        if isinstance(cache[solver], Exception):
            raise cache[solver]
        return cache[solver]

    return get


@pytest.fixture(params=("sqp", "snopt", "ipopt"))
def table(request, tables):
    return tables(request.param)


def test_every_case_succeeds(table):
    solver, text, ok, plans = table
    assert ok, text
    assert "failed" not in text
    for name, result in plans.items():
        assert result.success and result.solver == solver, (name, result.status)
        assert result.experiment == name


def test_constraints_hold_on_a_finer_grid(table):
    """Nothing is violated by more than 1e-6 (in its unit) on a 0.1 ms grid, re-evaluated with Drake."""
    for name, result in table[3].items():
        worst = result.check(verify_step_s=1e-4)
        assert max(worst.values()) <= 1e-6, (name, worst)


def test_toe_pose_and_velocity_equalities(table):
    for name, result in table[3].items():
        impact = result.impact
        assert impact["position_error_m"] <= 1e-4, name  # 0.1 mm
        assert impact["rotation_error_deg"] <= 0.1, name
        v = np.asarray(impact["velocity_m_s"])
        assert abs(v[1]) <= 1e-6, name  # no sideways toe velocity in any kick
        if not is_replan(name) and experiment_spec(name).impact.kind == "ground":
            assert abs(v[2]) <= 1e-6, name


def test_velocities_are_ordered_like_the_papers(table):
    """Vx in about 1-3 m/s; a nearer ball (smaller d) gives a faster kick; air kicks go up."""
    plans = table[3]
    for group in ("1", "2"):
        by_distance = sorted((experiment_spec(f"{group}-{c}").ball.distance_m, f"{group}-{c}") for c in "abc")
        vx = [plans[name].impact_velocity_m_s[0] for _, name in by_distance]
        assert all(1.0 <= v <= 3.0 for v in vx), vx
        assert vx[0] > vx[1] > vx[2], (by_distance, vx)
    for name in ("2-a", "2-b", "2-c"):
        assert plans[name].impact_velocity_m_s[2] > 0.1, name


def test_replans_hit_their_targets_and_keep_the_angles(table):
    plans = table[3]
    for name in experiment_names():
        if not is_replan(name):
            continue
        case = replan_case(name)
        source, result = plans[case.source], plans[name]
        np.testing.assert_allclose(result.impact_velocity_m_s, case.scale * source.impact_velocity_m_s, atol=1e-6)
        np.testing.assert_allclose(result.via_positions_rad, source.via_positions_rad, atol=0)
        assert result.replan["of"] == case.source and result.decision_variables == 13


def test_solvers_reach_comparable_optima(tables):
    """SNOPT and Ipopt find local optima of the same program: their costs agree to a few per cent."""
    snopt, ipopt = tables("snopt")[3], tables("ipopt")[3]
    for name in PLANS:
        a, b = ipopt[name].cost, snopt[name].cost
        assert abs(a - b) <= 0.05 * abs(b), (name, a, b)
