"""One solve of the via-point program by drakevia's SQP (``drakevia.solvers.sqp``), SNOPT its fallback.

Each :class:`~drakevia.planning.program.ViaPointProgram` keeps one ``SqpState``: the quasi-Newton
model a semi-infinite round ends with is the next round's start, so that a round which adds a few
rows to the last one's converges in a few iterations (1-b: 41 iterations in round 1, then 4-7 per
round, where SNOPT restarts its model and took 28, then 4-13 major iterations).

The first model: for Eq. 10 (least total jerk) the cost's own Hessian; for Eq. 9 the total jerk's
Hessian over the free variables as a metric of X, normalised to a mean diagonal of
``EQ9_METRIC_SCALE`` and rescaled after the first step to the curvature it met (Oren-Luenberger:
2-a then ends at SNOPT's 0.3239 m instead of 0.3224 m, iCub's ground kick at 2.385 m/s instead of
2.314). Measured over Tables 1-2 (0.01 ... 1): with the identity, the air kicks'
first rounds crawl away from the saddle 2 Vx Vz / g = 0 (2-a: 161 iterations); with the metric at
0.02 every HOAP-3 plan ends at SNOPT's objective to 4 digits, at 0.05-1 2-b ends at a lower local
optimum (0.2486 against 0.2510 m). Other robots' air kicks end elsewhere (G1: 0.84 against 1.15 m
at 0.02, 1.12 m at 0.1): why SNOPT stays the default solver (docs/speed.md).

A solve the SQP cannot finish (its line search stalls, or its QP is inconsistent even in elastic
mode) is handed to SNOPT from the same start; the outcome's status says so. Not when it proves the
rows inconsistent with them violated by no more than the caller's ``handback`` (the SIP loop's
tolerance): the rows then conflict at rounding level, the loop re-solves that point at a looser
tolerance, and SNOPT from there ended infeasible too (re-plan 2-b': two fallbacks, 100 and 260 ms,
both SNOPT info 13). Nor when its line search stalls at a point that violates the rows by no more than
``handback``: the loop re-solves that point at its looser tolerance too (re-plans from a state of 1-a
and 2-a: 3 of the 54 stalled so, each then handed to SNOPT for ~100 ms).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Protocol

import numpy as np

from drakevia.planning.outcome import ProgramOutcome
from drakevia.planning.spec import SolverSpec
from drakevia.solvers.nlp_view import NlpView
from drakevia.solvers.sqp import SqpState, solve_sqp


class ViaPointProgram(Protocol):
    """What this module reads of ``planning.program.ViaPointProgram`` (which imports this module)."""

    target_velocity: np.ndarray | None
    cons: Any
    free: np.ndarray
    sqp_state: Any
    counts: dict[str, int]
    fast_jacobians: dict[int, Any]
    fast_costs: dict[int, Any]
    step_limit: float

    def full_x(self, x_free: np.ndarray) -> np.ndarray: ...

    def run_engine(self, prog: Any, xv: Any, x_init: np.ndarray, solver: SolverSpec,
                   feasibility: float) -> ProgramOutcome: ...

__all__ = ["EQ9_METRIC_SCALE", "solve_with_sqp"]

EQ9_METRIC_SCALE = 0.02


def _first_hessian(program: ViaPointProgram) -> np.ndarray | None:
    """The SQP's first quasi-Newton model (module docstring); None: the cost's own Hessian."""
    if program.target_velocity is not None:
        return None
    hess = program.cons.param.jerk_quadratic()[0]
    free = program.free
    metric = 0.5 * (hess + hess.T)[np.ix_(free, free)]
    mean = float(np.mean(np.diag(metric)))
    if not np.isfinite(mean) or mean <= 0.0:
        return None
    return metric * (EQ9_METRIC_SCALE / mean)


def solve_with_sqp(program: ViaPointProgram, prog: Any, xv: Any, x_init: np.ndarray, solver: SolverSpec,
                   feasibility: float, fallback: bool = True, handback: float = 0.0) -> ProgramOutcome:
    """Solve ``prog`` (built by ``program``) from ``x_init`` (full X) with the SQP, else SNOPT."""
    if program.sqp_state is None:
        program.sqp_state = SqpState(hessian=_first_hessian(program), rescale=program.target_velocity is None)
    program.counts = {"constraint": 0, "gradient": 0}
    view = NlpView(prog, jacobians={k: f for k, f in program.fast_jacobians.items() if f is not None},
                   cost_gradients=program.fast_costs)
    options = dict(solver.options)
    start = time.perf_counter()
    res = solve_sqp(view, np.asarray(x_init, float)[program.free], program.sqp_state, feasibility=feasibility,
                    optimality=float(options.get("optimality_tolerance", 1e-7)),
                    max_iterations=solver.max_iterations,
                    step_limit=float(options.get("step_limit", program.step_limit)))
    elapsed = time.perf_counter() - start
    grads = res.gradient_evaluations
    if res.success:
        return ProgramOutcome(program.full_x(res.x), True, f"kSolutionFound (SQP: {res.status})", elapsed,
                              res.iterations, res.evaluations, grads)
    conflict = res.status.startswith("infeasible") and res.violation <= handback  # rounding-level conflict
    stalled = res.status == "line search failed" and res.violation <= handback  # at rounding level too
    if not fallback or conflict or stalled:
        word = "kInfeasibleConstraints" if res.status.startswith("infeasible") else (
            "kIterationLimit" if res.status == "iteration limit" else "kSolverSpecificError")
        return ProgramOutcome(program.full_x(res.x), False, f"{word} (SQP: {res.status})", elapsed,
                              res.iterations, res.evaluations, grads)
    snopt = dataclasses.replace(solver, name="snopt", options={})
    out = program.run_engine(prog, xv, x_init, snopt, feasibility)
    return ProgramOutcome(out.x, out.success, f"{out.status}; SNOPT after the SQP ({res.status}, "
                          f"{res.iterations} iterations)", elapsed + out.solve_time_s,
                          res.iterations + out.iterations, res.evaluations + out.constraint_evaluations,
                          grads + out.gradient_evaluations)
