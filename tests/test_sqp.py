"""drakevia's SQP (``drakevia.solvers.sqp``) on programs with known answers, against SNOPT, and its
options; the SIP loop with it is checked on Tables 1 and 2 by tests/test_table1.py."""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.errors import InputError
from drakevia.planning.spec import SolverSpec
from drakevia.solvers.nlp_view import NlpView
from drakevia.solvers.sqp import SqpState, check_sqp_option, solve_sqp


def _hs071():
    """Hock-Schittkowski 71: optimum 17.0140173 at (1, 4.7429996, 3.8211499, 1.3794082)."""
    from pydrake.solvers import MathematicalProgram

    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(4)
    prog.AddBoundingBoxConstraint(1.0, 5.0, x)
    prog.AddConstraint(lambda z: [z[0] * z[1] * z[2] * z[3]], [25.0], [np.inf], x)
    prog.AddConstraint(lambda z: [z @ z], [40.0], [40.0], x)
    prog.AddCost(lambda z: z[0] * z[3] * (z[0] + z[1] + z[2]) + z[2], x)
    return prog, x


def test_hs071_reaches_its_known_optimum_and_snopts():
    from pydrake.solvers import SnoptSolver

    prog, x = _hs071()
    x0 = np.array([1.0, 5.0, 5.0, 1.0])
    res = solve_sqp(NlpView(prog), x0)
    assert res.success and res.violation <= 1e-9
    np.testing.assert_allclose(res.x, [1.0, 4.7429996, 3.8211499, 1.3794082], atol=1e-6)
    snopt = SnoptSolver().Solve(prog, x0)
    np.testing.assert_allclose(res.x, snopt.GetSolution(x), atol=1e-6)


def test_a_nonlinear_equality_with_an_analytic_answer():
    """min x + y on the circle x^2 + y^2 = 2: (-1, -1)."""
    from pydrake.solvers import MathematicalProgram

    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(2)
    prog.AddConstraint(lambda v: [v @ v], [2.0], [2.0], z)
    prog.AddLinearCost(np.ones(2), 0.0, z)
    res = solve_sqp(NlpView(prog), np.array([0.3, -1.4]))
    assert res.success
    np.testing.assert_allclose(res.x, [-1.0, -1.0], atol=1e-7)


def test_an_infeasible_program_is_reported_so():
    """Inside the unit circle and x >= 2: no point; the SQP says infeasible, never success."""
    from pydrake.solvers import MathematicalProgram

    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(2)
    prog.AddConstraint(lambda v: [v @ v], [-np.inf], [1.0], z)
    prog.AddLinearConstraint(np.array([[1.0, 0.0]]), [2.0], [np.inf], z)
    prog.AddQuadraticCost(np.eye(2), np.zeros(2), z)
    res = solve_sqp(NlpView(prog), np.array([0.0, 0.5]))
    assert not res.success and res.violation > 0.1, res


def test_the_state_carries_the_model_to_the_next_solve():
    prog, _ = _hs071()
    x0 = np.array([1.0, 5.0, 5.0, 1.0])
    state = SqpState()
    first = solve_sqp(NlpView(prog), x0, state)
    assert state.hessian is not None and np.all(np.linalg.eigvalsh(state.hessian) > 0)
    again = solve_sqp(NlpView(prog), first.x + 1e-3, state)  # near the optimum, with the learnt model
    cold = solve_sqp(NlpView(prog), first.x + 1e-3)
    assert again.success and again.iterations < cold.iterations


def test_the_sqp_options_are_checked_at_the_boundary():
    assert check_sqp_option("step_limit", 0.5) == ("step_limit", 0.5)
    with pytest.raises(InputError, match="optimality_tolerance or step_limit"):
        SolverSpec(name="sqp", options={"Major iterations limit": 5})
    with pytest.raises(InputError, match="step_limit"):
        SolverSpec(name="sqp", options={"step_limit": -1.0})
    assert SolverSpec(name="sqp", options={"step_limit": 0.5}).options == {"step_limit": 0.5}


def test_a_model_of_the_wrong_scale_is_rescaled_by_the_first_step():
    """A first model of the right shape but 1e4 times too stiff crawls; rescaled after the first step
    to the curvature that step met (Oren-Luenberger), it converges as a well-scaled one does."""
    prog, _ = _hs071()
    x0 = np.array([1.0, 5.0, 5.0, 1.0])
    stiff = solve_sqp(NlpView(prog), x0, SqpState(hessian=1e4 * np.eye(4)))
    rescaled = solve_sqp(NlpView(prog), x0, SqpState(hessian=1e4 * np.eye(4), rescale=True))
    assert rescaled.success
    np.testing.assert_allclose(rescaled.x, [1.0, 4.7429996, 3.8211499, 1.3794082], atol=1e-6)
    assert rescaled.iterations < stiff.iterations


def test_an_elastic_qp_starts_from_the_last_ones_active_set():
    """Inconsistent linearised rows (x >= 1 + e and x <= 0 for random e, plus consistent random rows): the
    elastic QP warm-started from the last elastic QP's set (slack bounds included) gives the same step and
    slacks as a cold one, in fewer active-set iterations."""
    from drakevia.solvers.sqp_subproblem import _elastic

    rng = np.random.default_rng(4)
    n, m = 12, 300
    a = rng.normal(size=(m, n))
    h = np.eye(n) + 0.1 * np.diag(rng.uniform(size=n))
    g = rng.normal(size=n)
    e_rows, e = rng.normal(size=(2, n)), rng.normal(size=2)

    def rows(shift: float) -> tuple[np.ndarray, np.ndarray]:
        conflict = np.zeros((40, n))
        conflict[::2, :4], conflict[1::2, :4] = np.eye(4).repeat(5, axis=0), -np.eye(4).repeat(5, axis=0)
        b_conf = np.where(np.arange(40) % 2 == 0, 1.0 + shift + rng.uniform(0, 0.1, 40), 0.0)
        return np.vstack([a, conflict]), np.concatenate([-1.0 - rng.uniform(size=m), b_conf])

    c_rows, b = rows(0.0)
    first = _elastic(h, g, e_rows, e, c_rows, b)
    assert first is not None and first[1].sum() > 0.5  # the rows conflict: slack is left
    c_rows, b = rows(0.01)
    cold, warm = _elastic(h, g, e_rows, e, c_rows, b), _elastic(h, g, e_rows, e, c_rows, b, last=first[2])
    assert cold is not None and warm is not None
    np.testing.assert_allclose(warm[0].d, cold[0].d, atol=1e-8)
    np.testing.assert_allclose(warm[1], cold[1], atol=1e-8)
    assert warm[0].iterations < cold[0].iterations
