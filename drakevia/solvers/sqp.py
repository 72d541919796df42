"""A dense SQP for small nonlinear programs with many inequality rows, hot-started across solves.

Each major iteration solves the QP of the constraints linearised at x with a damped BFGS
model of the Lagrangian's Hessian (``solvers.dense_qp``, Goldfarb-Idnani), and steps along
its answer with a backtracking line search on the l1 merit function (with a second-order
correction for the Maratos effect); the QP and its elastic mode are ``solvers.sqp_subproblem``.
Stops when the rows hold to ``feasibility`` in their own units and the
step's stationarity residual ``||H d||`` is within ``optimality`` (relative to the
multipliers), the tests SNOPT applies.

Why not SNOPT for drakevia's rounds: SNOPT's cost per minor iteration grows with every
row it carries (1.1-1.3 ms at 734 dense rows over 26 variables, measured), and every
solve restarts its quasi-Newton model. Here the QP is dense numpy work on the rows'
(rows x n) Jacobian, and the Hessian model and penalty carry over (``SqpState``) from one
semi-infinite round to the next, whose problems differ only by a few rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from drakevia.solvers.nlp_view import NlpView
from drakevia.solvers.sqp_subproblem import Point, Step, Subproblem

__all__ = ["SQP_OPTIONS", "SqpResult", "SqpState", "check_sqp_option", "solve_sqp"]

#: the options a spec's ``solver.options`` may give the SQP: name -> (smallest, largest) value.
SQP_OPTIONS = {"optimality_tolerance": (1e-12, 1e-2), "step_limit": (1e-3, 1e3)}


def check_sqp_option(name: str, value: Any) -> tuple[str, float]:
    """(name, value) of a valid SQP option (``solver.options``); InputError naming it otherwise."""
    from drakevia import _coerce
    from drakevia.errors import InputError

    field = f"solver.options[{name!r}]"
    if name not in SQP_OPTIONS:
        hint = _coerce.did_you_mean(name, SQP_OPTIONS)
        raise InputError(field, value, f"an option name that drakevia's SQP accepts{hint}: "
                         + " or ".join(SQP_OPTIONS))
    lo, hi = SQP_OPTIONS[name]
    return name, _coerce.number(field, value, lo, hi)


@dataclass
class SqpState:
    """What one solve hands to the next of the same variables: the Hessian model."""

    hessian: np.ndarray | None = None
    rescale: bool = False  # the model is a shape only: scale it to the curvature seen by the first step


@dataclass(frozen=True)
class SqpResult:
    """One SQP run: the point, whether it converged, and the effort."""

    x: np.ndarray
    success: bool
    status: str
    iterations: int
    evaluations: int
    gradient_evaluations: int
    violation: float
    optimality: float


def _bfgs(h: np.ndarray, s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Powell's damped BFGS update (keeps h positive definite)."""
    hs = h @ s
    shs = float(s @ hs)
    if shs <= 1e-300:
        return h
    sy = float(s @ y)
    if sy < 0.2 * shs:
        theta = 0.8 * shs / (shs - sy)
        y = theta * y + (1.0 - theta) * hs
        sy = float(s @ y)
    return h + np.outer(y, y) / sy - np.outer(hs, hs) / shs


def _positive(h: np.ndarray) -> np.ndarray:
    """H made symmetric with its eigenvalues at least 1e-8 of the largest: rounding in the updates
    otherwise leaves models of condition 1e16 with negative eigenvalues that Cholesky still passes."""
    w, v = np.linalg.eigh(0.5 * (h + h.T))
    floor = 1e-8 * max(float(np.abs(w).max()), 1e-12)
    if w[0] >= floor:
        return 0.5 * (h + h.T)
    return (v * np.maximum(w, floor)) @ v.T


def _initial_hessian(view: NlpView, state: SqpState | None, n: int) -> np.ndarray:
    """The state's model, else the cost's own Hessian when the cost is quadratic, else the identity."""
    if state is not None and state.hessian is not None and state.hessian.shape == (n, n):
        return _positive(state.hessian)
    quad = view.quadratic_hessian()
    if quad is not None and np.all(np.linalg.eigvalsh(quad) > 1e-12 * max(1.0, np.abs(quad).max())):
        return _positive(quad)
    return np.eye(n)


@dataclass
class _Run:
    """The state of one SQP run."""

    prob: Subproblem
    point: Point
    h: np.ndarray
    rho: np.ndarray  # per-row penalty weights of the merit (Powell's rule, as in SLSQP)
    hint: np.ndarray | None  # the last QP's active rows (None before the first)
    stuck: int = 0  # consecutive elastic steps that mend less than a tenth of the violation
    optimal: float = np.inf


def _verdict(run: _Run, qp: Step, feasibility: float, optimality: float) -> str | None:
    """"optimal", "infeasible ..." or None (go on) at the run's point, given its QP step."""
    prob, p = run.prob, run.point
    viol = prob.violation(p.c)
    raw = prob.raw_violation(p.c)
    multipliers = float(np.abs(qp.lam).max(initial=0.0))
    run.optimal = float(np.abs(run.h @ qp.d).max(initial=0.0)) / (1.0 + multipliers)
    tiny_step = float(np.abs(qp.d).max(initial=0.0)) <= 1e-12 * (1.0 + float(np.abs(p.x).max(initial=0.0)))
    if raw <= feasibility and (run.optimal <= optimality or tiny_step):
        return "optimal"
    # Elastic steps that mend less than a tenth of the violation twice running: the linearised
    # violation is at a local minimum, so no feasible point is near (SNOPT's info 13).
    run.stuck = run.stuck + 1 if float(qp.left.sum()) > 0.9 * float(viol.sum()) > 0.0 else 0
    return "infeasible (violation minimised)" if run.stuck >= 2 else None


def solve_sqp(view: NlpView, x0: np.ndarray, state: SqpState | None = None, feasibility: float = 1e-9,
              optimality: float = 1e-7, max_iterations: int = 500, step_limit: float = 2.0) -> SqpResult:
    """Minimise the view's cost subject to its rows from ``x0`` (see the module docstring)."""
    x0 = np.asarray(x0, float).copy()
    prob = Subproblem(view, x0, feasibility)
    run = _Run(prob, prob.point(x0, gradient=True), _initial_hessian(view, state, view.n),
               np.zeros(len(view.lower)), None)
    status, success, iterations = "iteration limit", False, 0
    for iterations in range(1, max_iterations + 1):
        p = run.point
        box = step_limit * np.maximum(1.0, np.abs(p.x))
        qp = prob.qp(run.h, p, p.c, box, run.hint)
        if qp is None:
            status = "QP infeasible (linearised rows inconsistent, also in elastic mode)"
            break
        run.hint = qp.active
        verdict = _verdict(run, qp, feasibility, optimality)
        if verdict is not None:
            status, success = verdict, verdict == "optimal"
            break
        run.rho = np.maximum(np.abs(qp.lam), 0.5 * (run.rho + np.abs(qp.lam)))
        new = _line_search(prob, p, qp, run.h, run.rho, box)
        if new is None:
            # No decrease of the merit beyond rounding: at a feasible point whose stationarity is
            # within 100x the tolerance this is convergence at rounding level (SNOPT's info 41).
            success = prob.raw_violation(p.c) <= feasibility and run.optimal <= 100.0 * optimality
            status = "optimal at rounding level" if success else "line search failed"
            break
        assert p.g is not None and p.jac is not None and new.g is not None and new.jac is not None
        y = (new.g - new.jac.T @ qp.lam) - (p.g - p.jac.T @ qp.lam)  # the Lagrangian's gradient change
        step = new.x - p.x
        if state is not None and state.rescale:  # Oren-Luenberger: the model's scale from the first step
            state.rescale = False
            shs, sy = float(step @ run.h @ step), float(step @ y)
            if shs > 0.0 and sy > 0.0:
                run.h = run.h * (sy / shs)
        run.h = _positive(_bfgs(run.h, step, y))
        run.point = new
    if state is not None:
        state.hessian = run.h
    return SqpResult(run.point.x, success, status, iterations, prob.counts["values"], prob.counts["gradient"],
                     prob.raw_violation(run.point.c), run.optimal)


def _merit(prob: Subproblem, p: Point, rho: np.ndarray) -> float:
    return p.f + float(rho @ prob.violation(p.c))


def _line_search(prob: Subproblem, p: Point, qp: Step, h: np.ndarray, rho: np.ndarray,
                 box: np.ndarray) -> Point | None:
    """The next point (with its gradient): the full step, its second-order correction, or a
    backtracked step; None if none decreases the merit."""
    assert p.g is not None and p.jac is not None
    d = qp.d
    phi0 = _merit(prob, p, rho)
    noise = 1e-13 * (1.0 + abs(phi0))  # merit changes below this are rounding
    before = prob.violation(p.c)
    slope = min(float(p.g @ d) - float(rho @ (before - qp.left)), -1e-16)
    trial = prob.point(p.x + d, gradient=True)  # the full step is usually taken: its gradient is then needed
    merit, after = _merit(prob, trial, rho), float(prob.violation(trial.c).sum())
    if merit <= phi0 + 1e-4 * slope + noise:
        return trial
    # Rows that nearly conflict give multipliers (and penalties) of 1e8: the slope then promises the
    # penalty times a violation that the linearisation removes and the rows do not, and Armijo refuses
    # a step that cuts the violation 99% without raising the merit (re-plan 2-b': -3203 promised,
    # -3e-4 met, every backtrack refused, SNOPT took over). Such a step is taken.
    if merit <= phi0 + noise and after <= 0.5 * float(before.sum()):
        return trial
    if after > 0.0:  # second-order correction: re-linearise the rows' constants
        soc = prob.qp(h, p, trial.c - p.jac @ d, box, qp.active)
        if soc is not None:
            corrected = prob.point(p.x + soc.d, gradient=False)
            if _merit(prob, corrected, rho) <= phi0 + 1e-4 * slope + noise:
                return prob.point(corrected.x, gradient=True)
    alpha = 0.5
    while alpha >= 1e-2:
        trial = prob.point(p.x + alpha * d, gradient=False)
        if _merit(prob, trial, rho) <= phi0 + 1e-4 * alpha * slope + noise:
            return prob.point(trial.x, gradient=True)
        alpha *= 0.5
    return None
