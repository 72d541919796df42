"""The semi-infinite loop on a small problem with a known optimum, and the constraint Jacobians.

The toy SIP: maximise c . x subject to x . u(t) <= 1 for every t in [0, pi/2], with
u(t) = (cos t, sin t) and c = (cos phi, sin phi). Its optimum is x* = c, active at
t = phi only (the unit circle's tangent), objective 1; on any finite grid the
polygon's vertex lies outside the circle, so only the loop's refinement of the
continuous-time maximum finds it. With the loop's grid margin m the optimum is
(1 - m) c.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drakevia import SipSpec, SolverSpec, experiment_spec, prepare_problem
from drakevia.planning.constraints import FAMILIES, GridValues, Verification
from drakevia.planning.program import ProgramOutcome
from drakevia.planning.refine import refine_maxima
from drakevia.planning.sip import SipLoop
from drakevia.trajectory.minjerk import Extrema

PHI = 0.3  # rad, the direction of the objective: not a grid point of any step used here
C = np.array([np.cos(PHI), np.sin(PHI)])
TF = np.pi / 2


class _NoJoints:
    position_limits_rad = np.zeros((0, 2))


class ToyConstraints:
    """The constraint x . u(t) <= 1 as one row, in the interface SipLoop uses."""

    tf, model, active_band = TF, _NoJoints(), np.array([1e-2])
    lb, ub = np.array([-np.inf]), np.array([1.0])

    def evaluate(self, x: np.ndarray, t: np.ndarray, gradient: bool = True) -> GridValues:
        t = np.asarray(t, float)
        u = np.stack([np.cos(t), np.sin(t)], axis=1)
        empty = np.zeros((len(t), 0))
        return GridValues(t, (u @ x)[:, None], u[:, None, :] if gradient else None, empty, empty, empty,
                          empty, empty)

    def slack(self, values: np.ndarray) -> np.ndarray:
        return np.maximum(self.lb - values, values - self.ub)

    def joint_values(self, x: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        return np.zeros((len(t), 0))

    def verify(self, x: np.ndarray, t: np.ndarray) -> Verification:
        def slack_of(times: np.ndarray) -> np.ndarray:
            return self.slack(self.evaluate(x, times, gradient=False).values)

        slack = slack_of(t)
        peak_t, cols, peak_s = refine_maxima(slack_of, t, slack, self.active_band, self.tf)
        worst = max(float(np.maximum(slack, 0).max()), float(np.maximum(peak_s, 0).max(initial=0.0)))
        none = np.zeros(0)
        return Verification({"toy": worst}, np.maximum(slack, 0), peak_t, cols, peak_s,
                            Extrema(none, none, none, none))


class ToyProgram:
    """The LP on the loop's grid (SciPy's HiGHS), with the loop's margin."""

    def __init__(self) -> None:
        self.grids: list[np.ndarray] = []

    def solve(self, grid_t, joint_pairs, x_init, solver, margin=0.0, rows=None, joint_grid_t=None,
              feasibility=1e-9, handback=0.0) -> ProgramOutcome:
        from scipy.optimize import linprog

        self.grids.append(np.array(grid_t))
        u = np.stack([np.cos(grid_t), np.sin(grid_t)], axis=1)
        res = linprog(-C, A_ub=u, b_ub=np.full(len(grid_t), 1.0 - margin), bounds=[(-10, 10)] * 2,
                      method="highs")
        return ProgramOutcome(np.asarray(res.x, float), bool(res.success), res.message, 0.0, int(res.nit), 0, 0)


@pytest.mark.parametrize("coarse", [0.2, 0.05])
def test_sip_loop_finds_the_known_optimum(coarse):
    """Without a grid margin the loop must refine until the continuous maximum holds: then
    1 <= c . x <= 1 + tol (the grid LP relaxes the SIP; feasibility bounds c . x = x . u(phi))."""
    sip = SipSpec(coarse_step_s=coarse, verify_step_s=1e-3, tolerance=1e-7, grid_margin=0.0)
    prog = ToyProgram()
    result = SipLoop(prog, ToyConstraints(), sip, SolverSpec(name="ipopt")).run(np.zeros(2))
    assert result.rounds > 1 and all(o.success for o in result.outcomes)
    first = ToyConstraints().verify(result.outcomes[0].x, np.linspace(0, TF, 1001))
    assert first.report["toy"] > sip.tolerance  # the first grid's optimum is infeasible between its points
    dense = np.linspace(0.0, TF, 200_001)
    worst = float((np.stack([np.cos(dense), np.sin(dense)], axis=1) @ result.x).max()) - 1.0
    assert worst <= sip.tolerance + 1e-12  # a check finer than anything the loop used
    assert result.criterion <= sip.tolerance
    assert 1.0 - 1e-9 <= C @ result.x <= 1.0 + sip.tolerance
    assert np.linalg.norm(result.x - C) <= np.sqrt(3 * sip.tolerance)
    # two tangents 2 d apart meet sec(d) - 1 ~ d^2 / 2 outside the circle: the loop must have put
    # a grid point that close to the active time phi
    assert np.abs(prog.grids[-1] - PHI).min() < 2 * np.sqrt(2 * sip.tolerance)


def test_sip_loop_grid_margin_keeps_the_true_limit():
    """With the grid tightened by m the loop may stop early, but never outside the true limit and
    never below the tightened optimum 1 - m."""
    sip = SipSpec(coarse_step_s=0.05, verify_step_s=1e-3, tolerance=1e-7, grid_margin=1e-4)
    result = SipLoop(ToyProgram(), ToyConstraints(), sip, SolverSpec(name="ipopt")).run(np.zeros(2))
    dense = np.linspace(0.0, TF, 200_001)
    assert float((np.stack([np.cos(dense), np.sin(dense)], axis=1) @ result.x).max()) <= 1.0 + sip.tolerance
    assert 1.0 - sip.grid_margin - 1e-9 <= C @ result.x <= 1.0 + sip.tolerance



class RoundingProgram(ToyProgram):
    """Fails at the tightened limits, and at the true ones at the solver's own 1e-9 unless ``far``; its
    failed point is the grid's optimum (within tolerance of the true limits), or 1.5 times it (``far``)."""

    def __init__(self, far: bool, failure: str = "kInfeasibleConstraints") -> None:
        super().__init__()
        self.far, self.failure, self.calls = far, failure, []

    def solve(self, grid_t, joint_pairs, x_init, solver, margin=0.0, rows=None, joint_grid_t=None,
              feasibility=1e-9, handback=0.0) -> ProgramOutcome:
        self.calls.append((margin, feasibility))
        out = super().solve(grid_t, joint_pairs, x_init, solver, 0.0)
        ok = margin == 0.0 and (self.far or feasibility > 1e-9)
        x = out.x if ok or not self.far else 1.5 * out.x
        return dataclasses.replace(out, x=x, success=ok,
                                   status="kSolutionFound" if ok else self.failure)


@pytest.mark.parametrize("far", [False, True])
@pytest.mark.parametrize("straight", [True, False])
@pytest.mark.parametrize("failure", ["kInfeasibleConstraints", "kSolverSpecificError"])
def test_a_tightened_failure_within_tolerance_goes_to_the_looser_solve(far, straight, failure):
    """A tightened solve that found its rows infeasible at a point already within sip.tolerance of the
    true limits is re-solved at the true limits with the looser feasibility at once (at 1e-9 it fails as
    well); one that failed far from them, or failed otherwise (a line search), is re-solved at the true
    limits first. Without ``straight_to_loose`` (the on-line loop, whose guard reads that re-solve) the
    untightened re-solve always comes first."""
    sip = SipSpec(coarse_step_s=0.05, verify_step_s=1e-3, tolerance=1e-7, grid_margin=1e-4)
    prog = RoundingProgram(far, failure)
    loop = SipLoop(prog, ToyConstraints(), sip, SolverSpec(name="ipopt"))
    loop.straight_to_loose = straight
    result = loop.run(np.zeros(2))
    loose = (0.0, 0.1 * sip.tolerance)
    direct = straight and failure == "kInfeasibleConstraints"
    want = [(1e-4, 1e-9), (0.0, 1e-9)] if far else [(1e-4, 1e-9), loose] if direct else [
        (1e-4, 1e-9), (0.0, 1e-9), loose]
    assert prog.calls[:len(want)] == want
    assert result.outcomes[len(want) - 1].success and result.criterion <= sip.tolerance


def test_the_on_line_loop_keeps_the_untightened_re_solve():
    from drakevia.planning.online_loop import _Sip

    assert SipLoop.straight_to_loose and not _Sip.straight_to_loose


def test_each_round_solves_at_the_loops_round_feasibility():
    """Every solve of a round asks the loop's ``round_feasibility`` (the on-line loop sets a tenth of
    sip.tolerance) until a conflict at rounding level sends it to the looser 0.1 sip.tolerance."""
    sip = SipSpec(coarse_step_s=0.05, verify_step_s=1e-3, tolerance=1e-7, grid_margin=1e-4)
    prog = ToyProgram()
    asked = []
    solve = prog.solve
    prog.solve = lambda *a, feasibility=1e-9, **k: asked.append(feasibility) or solve(*a, **k)
    loop = SipLoop(prog, ToyConstraints(), sip, SolverSpec(name="ipopt"))
    assert loop.round_feasibility == 1e-9  # a plan's rounds
    loop.round_feasibility = 3e-9
    assert loop.run(np.zeros(2)).criterion <= sip.tolerance
    assert asked and set(asked) == {3e-9}

def test_refined_maxima_reach_the_true_maxima():
    """Every sampled local maximum of smooth rows (sums of sinusoids, peaks anywhere between samples,
    one near each end) is refined to the true maximum, found independently by Newton's method on
    the derivative: never above it (the value is a sample) and short of it by < 1e-10 of its scale,
    with three evaluations in all."""
    rng = np.random.default_rng(7)
    amp, freq, phase = rng.uniform(0.5, 2, (3, 4)), rng.uniform(3, 25, (3, 4)), rng.uniform(0, 2 * np.pi, (3, 4))

    def rows(tt: np.ndarray, d: int = 0) -> np.ndarray:
        arg = tt[:, None, None] * freq[None] + phase[None] + d * np.pi / 2
        return (amp[None] * freq[None] ** d * np.sin(arg)).sum(axis=2)  # (K, 3): d-th derivative

    calls = []

    def slack_of(tt: np.ndarray) -> np.ndarray:
        calls.append(len(tt))
        return rows(np.asarray(tt, float))

    t = np.linspace(0.0, 1.5, 301)
    slack = rows(t)
    peak_t, cols, peak_s = refine_maxima(slack_of, t, slack, np.full(3, np.inf), 1.5)
    assert len(calls) == 3 and len(peak_t) >= 10
    for tk, col, sk in zip(peak_t, cols, peak_s):
        ts = np.array([tk])
        for _ in range(20):  # Newton on the derivative from the refined time
            ts = ts - rows(ts, 1)[:, col] / rows(ts, 2)[:, col]
        true = float(rows(ts)[0, col])
        assert abs(ts[0] - tk) < 1e-3 and rows(ts, 2)[0, col] < 0  # the same maximum
        assert true - 1e-10 * amp[col].sum() <= sk <= true + 1e-12


def test_grid_jacobian_matches_finite_differences(model):
    """Every family's rows of the via-point GridConstraints against central differences in X."""
    spec = experiment_spec("2-a")  # with the foot-ball rows (issue 15's surface contact) in the set
    spec = spec.replace(impact=dataclasses.replace(spec.impact, contact="surface"),
                        limits=dataclasses.replace(spec.limits, ball_clearance=True))
    problem = prepare_problem(spec, model)
    cons = problem.cons
    rng = np.random.default_rng(11)
    x = np.concatenate([problem.start_q + 0.1 * rng.standard_normal(model.n), 0.5 * rng.standard_normal(model.n)])
    t = np.array([0.05, 0.31, 0.8, 1.17, 1.46])
    jac = cons.evaluate(x, t, gradient=True).jacobians
    h = 1e-6
    fd = np.zeros_like(jac)
    for i in range(cons.n_x):
        e = np.zeros_like(x)
        e[i] = h
        fd[:, :, i] = (cons.evaluate(x + e, t, False).values - cons.evaluate(x - e, t, False).values) / (2 * h)
    fam = np.array(cons.row_family)
    checked = set()
    for family in FAMILIES[1:]:
        cols = fam == family
        if not cols.any():
            continue
        scale = max(1.0, float(np.abs(fd[:, cols]).max()))
        np.testing.assert_allclose(jac[:, cols], fd[:, cols], atol=2e-6 * scale, err_msg=family)
        checked.add(family)
    assert checked == {"torque_nm", "zmp_m", "normal_force_n", "foot_height_m", "leg_clearance_m",
                       "ball_distance_m"}
    # joint rows are linear in X: A X + c reproduces the trajectory exactly
    a, c = cons.joint_rows(t)
    np.testing.assert_allclose(a @ x + c, cons.joint_values(x, t).ravel(), atol=1e-12)


def test_seeded_jacobians_match_the_chain_rule(model):
    """d/dX seeded with the parameterisation's weights (the fast path) equals Drake's d/d[q, qd, qdd]
    chained through W_d, on every row; a re-plan's velocity-only columns match the full Jacobian's."""
    spec = experiment_spec("1-a")
    problem = prepare_problem(spec, model)
    reference = prepare_problem(spec.replace(solver=dataclasses.replace(spec.solver, dynamics="drake")), model)
    rng = np.random.default_rng(5)
    x = np.concatenate([problem.start_q + 0.1 * rng.standard_normal(model.n), 0.5 * rng.standard_normal(model.n)])
    t = np.array([0.12, 0.4, 0.9, 1.3])
    seeded = problem.cons.evaluate(x, t, gradient=True).jacobians
    chained = reference.cons.evaluate(x, t, gradient=True).jacobians
    assert seeded is not None and chained is not None and seeded.shape == chained.shape
    np.testing.assert_allclose(seeded, chained, rtol=1e-9, atol=1e-9 * float(np.abs(chained).max()))
    free = problem.param.replan_mask()
    free[: model.n] = False  # the velocities only (Eq. 10)
    part = problem.cons.evaluate(x, t, gradient=True, free=free).jacobians
    assert part is not None
    np.testing.assert_allclose(part[:, :, free], seeded[:, :, free], rtol=1e-12, atol=1e-12)
