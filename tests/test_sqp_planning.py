"""drakevia's SQP inside the semi-infinite loop, where the rows nearly conflict, and its elastic QP.

Re-plan 2-b' (Eq. 10, 13 free velocities) has rounds whose limits conflict at rounding level
(~4e-8, inside sip.tolerance): the SQP proves them inconsistent, the loop re-solves at its looser
tolerance, and the rows' near-conflict gives multipliers of 1e8. These tests hold what the SQP
must do there (planning/sqp_solve.py, solvers/sqp.py): finish on its own, with SNOPT never called,
at a point that verifies, is certified for all t and meets the re-plan's target.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drakevia.solvers.sqp_subproblem import _elastic


@pytest.fixture(scope="module")
def replan_2b(model):
    """Re-plan 2-b' of a 2-b planned with the SQP, and the SNOPT solves made on the way."""
    from drakevia.planning.experiments import experiment_spec, replan_case
    from drakevia.planning.pipeline import plan, replan
    from drakevia.planning.program import ViaPointProgram

    spec = experiment_spec("2-b")
    source = plan(spec.replace(solver=dataclasses.replace(spec.solver, name="sqp")), model)
    engine_calls: list[str] = []
    original = ViaPointProgram.run_engine

    def recording(self, prog, xv, x_init, solver, feasibility):
        engine_calls.append(solver.name)
        return original(self, prog, xv, x_init, solver, feasibility)

    ViaPointProgram.run_engine = recording  # type: ignore[method-assign]
    try:
        case = replan_case("2-b'")
        result = replan(source, scale=case.scale, model=model, name="2-b'", raise_on_failure=False)
    finally:
        ViaPointProgram.run_engine = original  # type: ignore[method-assign]
    return source, result, engine_calls


def test_the_sqp_finishes_a_nearly_conflicting_replan_without_snopt(replan_2b):
    source, result, engine_calls = replan_2b
    assert engine_calls == []  # no fallback: every round was the SQP's own
    assert result.success and result.certificate is not None and result.certificate.proven
    assert max(result.max_violation.values()) <= 1e-6
    target = 0.5 * np.asarray(source.impact["velocity_m_s"])
    np.testing.assert_allclose(result.impact["velocity_m_s"], target, atol=1e-6)


def test_the_same_with_one_blas_thread():
    """The same re-plan with one BLAS thread (the benches' OMP_NUM_THREADS=1: other rounding in the
    products), in a fresh process: DAQP's polished elastic answers sent it to SNOPT there once."""
    import json
    import os
    import subprocess
    import sys

    script = (
        "import dataclasses, json\n"
        "from drakevia.model.loading import load_model\n"
        "from drakevia.planning.experiments import experiment_spec, replan_case\n"
        "from drakevia.planning.pipeline import plan, replan\n"
        "from drakevia.planning.program import ViaPointProgram\n"
        "calls = []\n"
        "run = ViaPointProgram.run_engine\n"
        "def rec(self, *a): calls.append(a[3].name); return run(self, *a)\n"
        "ViaPointProgram.run_engine = rec\n"
        "model = load_model(); spec = experiment_spec('2-b')\n"
        "source = plan(spec.replace(solver=dataclasses.replace(spec.solver, name='sqp')), model)\n"
        "calls.clear()\n"
        "r = replan(source, scale=replan_case(\"2-b'\").scale, model=model, raise_on_failure=False)\n"
        "print(json.dumps([calls, r.success, max(r.max_violation.values())]))\n")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    calls, success, violation = json.loads(out.stdout.strip().splitlines()[-1])
    assert calls == [] and success and violation <= 1e-6


def _inconsistent_qp(rng: np.random.Generator, n: int = 6):
    """A strictly convex QP whose rows cannot all hold: d_0 >= 1 and d_0 <= -1 among random rows."""
    a = rng.normal(size=(n, n))
    h = a @ a.T + n * np.eye(n)
    g = rng.normal(size=n)
    rows = rng.normal(size=(12, n))
    b = rng.normal(size=12) - 1.0  # random rows, most satisfied at d = 0
    conflict = np.zeros((2, n))
    conflict[0, 0], conflict[1, 0] = 1.0, -1.0
    c_rows = np.vstack([rows, conflict, np.eye(n), -np.eye(n)])
    bounds = np.concatenate([b, [1.0, 1.0], -np.full(2 * n, 5.0)])
    e_rows, e = rng.normal(size=(1, n)), np.array([0.3])
    return h, g, e_rows, e, c_rows, bounds


@pytest.mark.parametrize("seed", range(8))
def test_the_elastic_qp_from_a_hint_has_the_cold_answer(seed):
    """Warm-started from any set of rows (the last QP's active ones, here random), the elastic QP
    ends at the cold start's minimiser: the hint changes the path, never the answer."""
    rng = np.random.default_rng(seed)
    h, g, e_rows, e, c_rows, b = _inconsistent_qp(rng)
    cold = _elastic(h, g, e_rows, e, c_rows, b)
    assert cold is not None
    hint = rng.choice(len(b), size=5, replace=False)
    warm = _elastic(h, g, e_rows, e, c_rows, b, hint)
    assert warm is not None
    assert cold[0].d is not None and warm[0].d is not None
    np.testing.assert_allclose(warm[0].d, cold[0].d, atol=1e-8)
    np.testing.assert_allclose(warm[1], cold[1], atol=1e-8)  # the same slack left on each row
    assert cold[1][len(b) - 2 * len(g) - 2:len(b) - 2 * len(g)].sum() >= 2.0 - 1e-8  # the conflict: 2 left


@pytest.mark.parametrize(("status", "violation", "to_snopt"), [
    ("line search failed", 5e-9, False),  # stalled at rounding level: back to the loop's looser re-solve
    ("line search failed", 5e-4, True),  # stalled far from feasible: SNOPT takes over
    ("infeasible (violation minimised)", 5e-9, False),  # a rounding-level conflict: back to the loop
    ("iteration limit", 5e-9, True),
])
def test_which_unfinished_sqp_solves_go_to_snopt(monkeypatch, status, violation, to_snopt):
    """solve_with_sqp hands an unfinished SQP solve to SNOPT unless it ended within the loop's tolerance
    (``handback``) by stalling or proving a conflict; the outcome says which."""
    from types import SimpleNamespace

    from pydrake.solvers import MathematicalProgram

    import drakevia.planning.sqp_solve as sqp_solve
    from drakevia.planning.outcome import ProgramOutcome
    from drakevia.planning.spec import SolverSpec
    from drakevia.solvers.sqp import SqpResult, SqpState

    prog = MathematicalProgram()
    xv = prog.NewContinuousVariables(2)
    prog.AddBoundingBoxConstraint(-1.0, 1.0, xv)
    monkeypatch.setattr(sqp_solve, "solve_sqp", lambda *a, **k: SqpResult(
        np.zeros(2), False, status, 7, 7, 7, violation, 1e-9))
    engines: list[str] = []

    def engine(prog, xv, x_init, solver, feasibility):
        engines.append(solver.name)
        return ProgramOutcome(np.ones(2), True, "kSolutionFound (info 1)", 0.01, 3, 3, 3)

    program = SimpleNamespace(sqp_state=SqpState(), counts={}, fast_jacobians={}, fast_costs={}, step_limit=2.0,
                              free=np.ones(2, bool), full_x=lambda x: np.asarray(x, float), run_engine=engine)
    out = sqp_solve.solve_with_sqp(program, prog, xv, np.zeros(2), SolverSpec(name="sqp"), 1e-9, handback=1e-6)
    assert engines == (["snopt"] if to_snopt else [])
    assert out.success == to_snopt and ("SNOPT after the SQP" in out.status) == to_snopt
