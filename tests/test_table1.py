"""Issue 4's acceptance on the whole of Tables 1 and 2, with both solvers of the pip wheel.

``run_table`` (the CLI's ``drakevia table1``) plans the six experiments and the
six re-plans with the real foot (issue 15: the foot's collision box meets the ball
with its surface normal and keeps out of it before t_via; the swing sole keeps 5 mm
above the floor); every saved plan is then loaded back and checked against the
paper's conditions: re-verified on a 0.1 ms grid (ten times finer than the
planner's verification grid), the toe pose at impact, the velocity equalities,
the ordering of the impact velocities, and each re-plan's target; and against the
foot's: no part of it in the ball before t_via, touching it at t_via, the sole clear
of the floor. The paper's own foot model (``foot="paper"``) is planned once for 2-a.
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


@pytest.fixture(params=("snopt", "ipopt"))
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
    """Vx in about 1-3 m/s (the air kicks' from 0.8: with the real foot their toe edge is 1.8 mm above
    the floor at impact and rises into the ball, so the floor bounds the kick, most at the far ball
    2-b, 1.04 m/s); a nearer ball (smaller d) gives a faster kick, and a higher one in the air
    (2 V_x V_z / g); air kicks go up."""
    plans = table[3]
    for group in ("1", "2"):
        by_distance = sorted((experiment_spec(f"{group}-{c}").ball.distance_m, f"{group}-{c}") for c in "abc")
        vx = [plans[name].impact_velocity_m_s[0] for _, name in by_distance]
        assert all((1.0 if group == "1" else 0.8) <= v <= 3.0 for v in vx), vx
        assert vx[0] > vx[1] > vx[2], (by_distance, vx)
        if group == "2":
            reach = [-plans[name].cost for _, name in by_distance]  # 2 V_x V_z / g, m
            assert reach[0] > reach[1] > reach[2] > 0.02, (by_distance, reach)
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


def _foot_rows(result):
    """(t on a 0.1 ms grid, lowest sole point's height (m), foot-ball signed distance (m)) of a plan."""
    from drakevia.planning.problem import prepare_problem

    spec = result.kick_spec()
    problem = prepare_problem(spec.replace(start_q_rad=tuple(result.start_positions_rad),
                                           end_q_rad=tuple(result.end_positions_rad)))
    cons = problem.cons
    t = np.linspace(0.0, result.tf, round(result.tf / 1e-4) + 1)
    values = cons.evaluate(result.x(), t, gradient=False).values
    fam = np.array(cons.row_family)
    heights = values[:, fam == "foot_height_m"] - cons.height_relief(t)[:, None]
    box = _foot_box(problem)
    q = cons.joint_values(result.x(), t[::10])  # 1 ms for the distance (Drake kinematics per sample)
    from drakevia.ball.sdf import foot_ball_distance

    dist, _ = foot_ball_distance(problem.model, box, problem.task.ball_centre_m, problem.task.ball_radius_m, q,
                                 with_gradient=False)
    return t, heights.min(axis=1), t[::10], dist, cons


def _foot_box(problem):
    from drakevia.ball.sdf import kicking_sole_box

    return kicking_sole_box(problem.model)


def test_the_foot_meets_the_ball_at_impact_and_not_before(tables):
    """Issue 15: the foot's box keeps out of the ball on [0, t_via) and touches it at t_via (the
    planned surface contact), and the swing sole keeps the 5 mm clearance away from lift-off,
    touch-down and the impact (where the ball sets the foot's height), never below the floor."""
    for name, result in tables("snopt")[3].items():
        spec = result.kick_spec()
        t, lowest, t_d, dist, cons = _foot_rows(result)
        t_via = spec.via_times_s[0]
        assert dist[t_d < t_via - 1e-9].min() >= -1e-6, name
        assert abs(dist[np.argmin(np.abs(t_d - t_via))]) <= 1e-6, name  # touching, at the planned point
        assert lowest.min() >= -1e-6, name  # never into the floor
        away = cons.height_relief(t) == 0.0
        assert away.sum() > 0.45 * len(t), name  # the full 5 mm on [0.3, 0.7] and [0.9, 1.2] s
        assert lowest[away].min() >= spec.limits.foot_clearance_m - 1e-6, name


def test_the_papers_foot_model_is_one_switch_away(model):
    """``foot="paper"``: the toe point meets the ball (the paper's model), and nothing else of the
    foot is checked against it: at theta_f = theta_b = 45 deg the top of HOAP-3's 12 mm sole is
    12 mm inside the ball at t_via (along the normal), which the real foot's plan does not allow."""
    from drakevia.ball.sdf import foot_ball_distance, kicking_sole_box
    from drakevia.planning.pipeline import plan

    paper = plan(experiment_spec("2-a", foot="paper"), model)
    assert paper.success and paper.kick_spec().impact.contact == "toe"
    task_contact = np.asarray(paper.impact["position_m"])
    centre = np.array([model.config.support_rectangle.x_m[1] + 0.065, task_contact[1], 0.035])
    assert np.linalg.norm(task_contact - centre) == pytest.approx(0.035, abs=1e-6)  # the toe on the ball
    q_via = paper.parameterisation().impact_state(paper.x())[0]
    dist, _ = foot_ball_distance(model, kicking_sole_box(model), centre, 0.035, q_via, with_gradient=False)
    assert dist[0] == pytest.approx(-0.012, abs=1e-4)
