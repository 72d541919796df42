"""Issue 15's foot model on Table 1's cases (``experiment_spec(name, foot="real")``, a KickSpec's defaults).

The foot's collision box keeps out of the ball on [0, t_via) and touches it at t_via at the planned
surface contact; the swing sole keeps 5 mm above the floor away from its rests, ramps and the impact
window, and never goes into it; checked on a 0.1 ms grid (ten times finer than the planner's
verification). The whole real-foot table (11 of 12; 2-b' has no feasible Eq. 10 re-plan) is in
docs/table1_foot.md. And the paper's own foot model, which Tables 1-2 reproduce: the toe point on the
ball, with the top of HOAP-3's 12 mm sole 12 mm inside it at t_via, which the real foot does not allow.
"""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.planning.experiments import experiment_spec

pytestmark = pytest.mark.slow  # two real-foot plans (about 10 s each)


@pytest.fixture(scope="module")
def real_plans(model):
    from drakevia.planning.pipeline import plan

    return {name: plan(experiment_spec(name, foot="real"), model) for name in ("1-a", "2-a")}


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


def test_the_foot_meets_the_ball_at_impact_and_not_before(real_plans):
    """No part of the foot in the ball before t_via, touching at t_via (the planned point), the sole never
    in the floor, and the full 5 mm wherever the relief is 0 (on [0.3, 0.7] and [0.9, 1.2] s)."""
    for name, result in real_plans.items():
        assert result.success, name
        spec = result.kick_spec()
        assert spec.impact.contact == "surface" and spec.limits.ball_clearance
        t, lowest, t_d, dist, cons = _foot_rows(result)
        t_via = spec.via_times_s[0]
        assert dist[t_d < t_via - 1e-9].min() >= -1e-6, name
        assert abs(dist[np.argmin(np.abs(t_d - t_via))]) <= 1e-6, name  # touching, at the planned point
        assert lowest.min() >= -1e-6, name  # never into the floor
        away = cons.height_relief(t) == 0.0
        assert away.sum() > 0.45 * len(t), name
        assert lowest[away].min() >= spec.limits.foot_clearance_m - 1e-6, name


def test_the_papers_foot_model_puts_the_sole_inside_the_ball(model, air):
    """The paper's toe point meets the ball (``foot="paper"``, the default of the experiments), and nothing
    else of the foot is checked against it: at theta_f = theta_b = 45 deg the top of HOAP-3's 12 mm sole
    is 12 mm inside the ball at t_via (along the normal), which the real foot's plan does not allow."""
    from drakevia.ball.sdf import foot_ball_distance, kicking_sole_box

    paper = air  # conftest: experiment_spec("2-a"), the paper's foot
    assert paper.success and paper.kick_spec().impact.contact == "toe"
    task_contact = np.asarray(paper.impact["position_m"])
    centre = np.array([model.config.support_rectangle.x_m[1] + 0.065, task_contact[1], 0.035])
    assert np.linalg.norm(task_contact - centre) == pytest.approx(0.035, abs=1e-6)  # the toe on the ball
    q_via = paper.parameterisation().impact_state(paper.x())[0]
    dist, _ = foot_ball_distance(model, kicking_sole_box(model), centre, 0.035, q_via, with_gradient=False)
    assert dist[0] == pytest.approx(-0.012, abs=1e-4)
