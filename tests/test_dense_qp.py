"""The dense QP (``drakevia.solvers.dense_qp``): its answers meet the KKT conditions of the QP,
which for a strictly convex QP prove them optimal; degenerate, duplicate and hinted rows; and a
proof of inconsistency for rows that cannot hold together."""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.solvers.compiled_qp import solve_compiled
from drakevia.solvers.dense_qp import QpResult, solve_qp

ENGINES = ["compiled", "numpy"]


def _random_qp(rng: np.random.Generator, n: int, me: int, mi: int, tight: bool):
    """A strictly convex QP feasible at a known point x0 (every row active there when ``tight``)."""
    m = rng.normal(size=(n, n))
    g = m @ m.T + 0.1 * np.eye(n)
    a = rng.normal(size=n) * 3.0
    x0 = rng.normal(size=n)
    e_rows = rng.normal(size=(me, n))
    c_rows = rng.normal(size=(mi, n))
    if mi > 2:
        c_rows[mi // 2] = c_rows[0] * (1.0 + 1e-13)  # a near twin of another row
    b = c_rows @ x0 - (0.0 if tight else rng.uniform(0.0, 1.0, mi))
    return g, a, e_rows, e_rows @ x0, c_rows, b


def _kkt_residual(g, a, e_rows, e, c_rows, b, res) -> float:
    d = res.d
    stationarity = g @ d + a - e_rows.T @ res.eq_multipliers - c_rows.T @ res.in_multipliers
    primal = max(np.abs(e_rows @ d - e).max(initial=0.0), (b - c_rows @ d).max(initial=0.0))
    complementarity = np.abs(res.in_multipliers * (c_rows @ d - b)).max(initial=0.0)
    dual = -res.in_multipliers.min(initial=0.0)
    return float(max(np.abs(stationarity).max(), primal, complementarity, dual))


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("tight", [False, True])
def test_random_qps_meet_their_kkt_conditions(tight, engine):
    rng = np.random.default_rng(7 + tight)
    for _ in range(60):
        n = int(rng.integers(2, 30))
        problem = _random_qp(rng, n, int(rng.integers(0, min(n, 6))), int(rng.integers(0, 300)), tight)
        res = solve_qp(*problem, engine=engine)
        assert res.feasible and res.d is not None
        assert _kkt_residual(*problem, res) < 1e-8


def test_daqp_itself_answers_and_agrees_with_the_numpy_method():
    """DAQP's own answers (not a fallback to the numpy method) meet the KKT conditions, with the
    numpy method's minimiser and multipliers, zero rows left out, from a cold start and a hint."""
    rng = np.random.default_rng(11)
    for trial in range(40):
        n = int(rng.integers(2, 30))
        g, a, e_rows, e, c_rows, b = _random_qp(rng, n, int(rng.integers(0, min(n, 6))), int(rng.integers(1, 300)),
                                                tight=False)
        c_rows[0], b[0] = 0.0, 1.0  # a zero row that can never hold: skipped, as the numpy method does
        norms = np.sqrt(np.einsum("ij,ij->i", c_rows, c_rows))
        reference = solve_qp(g, a, e_rows, e, c_rows, b, engine="numpy")
        hint = list(reference.active) if trial % 2 else []
        answer = solve_compiled(g, a, e_rows, e, c_rows, b, hint, 1e-12, np.linalg.norm(e_rows, axis=1), norms)
        assert answer is not None
        d, lam, mu, _ = answer
        assert mu[0] == 0.0
        res = QpResult(d, lam, mu[1:], np.flatnonzero(mu > 0), True, 0)  # KKT without the skipped row
        assert _kkt_residual(g, a, e_rows, e, c_rows[1:], b[1:], res) < 1e-8
        np.testing.assert_allclose(d, reference.d, atol=1e-8)
        np.testing.assert_allclose(mu, reference.in_multipliers, atol=1e-6 * (1 + np.abs(mu).max()))
        assert set(res.active) == set(reference.active)


def test_the_unconstrained_minimum_when_no_row_binds():
    g, a = np.diag([2.0, 4.0]), np.array([-2.0, -4.0])  # minimum at (1, 1)
    res = solve_qp(g, a, np.zeros((0, 2)), np.zeros(0), np.array([[1.0, 0.0]]), np.array([-5.0]))
    np.testing.assert_allclose(res.d, [1.0, 1.0], atol=1e-14)
    assert len(res.active) == 0


def test_a_known_constrained_optimum():
    """min (x-2)^2 + (y-1)^2 s.t. x + y <= 2: the projection (1.5, 0.5), multiplier 1."""
    g, a = 2.0 * np.eye(2), np.array([-4.0, -2.0])
    res = solve_qp(g, a, np.zeros((0, 2)), np.zeros(0), np.array([[-1.0, -1.0]]), np.array([-2.0]))
    np.testing.assert_allclose(res.d, [1.5, 0.5], atol=1e-13)
    np.testing.assert_allclose(res.in_multipliers, [1.0], atol=1e-13)


@pytest.mark.parametrize("engine", ENGINES)
def test_inconsistent_rows_are_reported_infeasible(engine):
    g = np.eye(3)
    c_rows = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    res = solve_qp(g, np.zeros(3), np.zeros((0, 3)), np.zeros(0), c_rows, np.array([1.0, 0.0]),  # x >= 1, x <= 0
                   engine=engine)
    assert not res.feasible and res.d is None
    # DAQP proves them infeasible too (solve_qp takes its proof: d None, no multipliers)
    answer = solve_compiled(g, np.zeros(3), np.zeros((0, 3)), np.zeros(0), c_rows, np.array([1.0, 0.0]), [], 1e-12,
                            np.zeros(0), np.ones(2))
    assert answer is not None and answer[0] is None and not answer[2].any()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_hint_gives_the_same_optimum(engine):
    rng = np.random.default_rng(3)
    problem = _random_qp(rng, 20, 3, 400, tight=False)
    cold = solve_qp(*problem, engine=engine)
    warm = solve_qp(*problem, hint=list(cold.active), engine=engine)
    assert warm.iterations == 1  # the hinted active set is the optimum's: one linear solve
    np.testing.assert_allclose(warm.d, cold.d, atol=1e-10)
    wrong = solve_qp(*problem, hint=list(rng.choice(400, 15, replace=False)), engine=engine)
    assert _kkt_residual(*problem, wrong) < 1e-8
    np.testing.assert_allclose(wrong.d, cold.d, atol=1e-8)
