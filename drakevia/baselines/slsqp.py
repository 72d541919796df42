"""The paper's own pipeline: via-point X on one fixed grid, solved by SQP (SciPy's SLSQP).

The paper solved Eq. 9 with MATLAB's fmincon on a fixed time grid. Here every
per-sample row (torque, ZMP, normal force, foot height, clearance) at every
interior point of the ``sip.fixed_step_s`` grid (5 ms: 299 points for tf =
1.5 s) and every joint limit at those points are handed to
``scipy.optimize.minimize(method="SLSQP")`` at once, with either

- ``gradients="fd"``: SciPy's own 2-point finite differences of the objective
  and of the nonlinear constraints (fmincon's default), or
- ``gradients="exact"``: the chain-rule Jacobians of ``GridConstraints.evaluate``
  and AutoDiff of the impact conditions.

Joint limits are linear in X and given with their constant Jacobian in both
modes (as fmincon takes linear constraints as matrices). Each nonlinear row is
divided by its limit span (1 for unbounded-above rows: 1 N, 1 cm scale) so
that SLSQP's merit function weighs N m, m and N alike. Results are KickPlans
(``solver`` "slsqp-fd" / "slsqp-exact"), verified between the grid points.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from drakevia.errors import InputError
from drakevia.model.humanoid import HumanoidModel
from drakevia.planning.build import ReplanInfo, build_plan
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.guess import initial_guess
from drakevia.planning.pipeline import Pipeline, check_scale, replan_spec, run_pipeline
from drakevia.planning.problem import Problem
from drakevia.planning.program import ProgramOutcome
from drakevia.planning.results import KickPlan
from drakevia.planning.sip import SipResult
from drakevia.planning.spec import KickSpec
from drakevia.planning.task import KickTask
from drakevia.trajectory.parameterisation import ViaPointParameterisation

__all__ = ["SlsqpProblem", "plan_slsqp", "replan_slsqp"]

GRADIENTS = ("exact", "fd")


class SlsqpProblem:
    """Eq. 9 (``target_velocity_m_s`` None) or Eq. 10 on the grid ``grid_t`` (s) as SLSQP functions
    of the free entries z of X; ``counts`` tallies grid value and grid Jacobian evaluations."""

    def __init__(self, cons: GridConstraints, task: KickTask, x_ref: np.ndarray, free: np.ndarray,
                 grid_t: np.ndarray, target_velocity_m_s: np.ndarray | None = None) -> None:
        self.cons, self.task, self.model = cons, task, cons.model
        self.x_ref, self.free = np.asarray(x_ref, float).copy(), np.asarray(free, bool)
        self.grid_t = np.asarray(grid_t, float)
        self.target = None if target_velocity_m_s is None else np.asarray(target_velocity_m_s, float)
        k = len(self.grid_t)
        param = cons.param
        if not isinstance(param, ViaPointParameterisation):
            raise InputError("parameterisation", type(param).__name__, "via-points for the SLSQP pipeline")
        i = param.impact_index
        self._state: np.ndarray = np.r_[np.arange(self.x_ref.size)[param.angle_slice(i)],
                            np.arange(self.x_ref.size)[param.velocity_slice(i)]]
        span = np.where(np.isfinite(cons.ub), cons.ub - cons.lb, 1.0)
        self._scale: np.ndarray = np.tile(1.0 / span, k)
        self._lo: np.ndarray = np.tile(cons.lb, k)
        self._hi: np.ndarray = np.tile(cons.ub, k)
        self._has_lo: np.ndarray = np.isfinite(self._lo)
        self._has_hi: np.ndarray = np.isfinite(self._hi)
        a, c = cons.joint_rows(self.grid_t)
        lo, hi = (np.tile(v, k) for v in cons.model.position_limits_rad.T)
        shift = c + a[:, ~self.free] @ self.x_ref[~self.free]
        self._joint_a: np.ndarray = np.vstack([a[:, self.free], -a[:, self.free]])
        self._joint_b: np.ndarray = np.concatenate([shift - lo, hi - shift])
        self.jerk: tuple[np.ndarray, np.ndarray] | None = (param.jerk_quadratic() if self.target is not None
                                                           else None)
        self.counts: dict[str, int] = {"constraint": 0, "gradient": 0}

    def full_x(self, z: np.ndarray) -> np.ndarray:
        """The whole X: ``x_ref`` with its free entries replaced by z."""
        x = self.x_ref.copy()
        x[self.free] = z
        return x

    # ------------------------------------------------------------------ grid rows, as g(z) >= 0
    def _rows(self, values: np.ndarray) -> np.ndarray:
        v = values.ravel()
        return np.concatenate([((v - self._lo) * self._scale)[self._has_lo],
                               ((self._hi - v) * self._scale)[self._has_hi]])

    def grid_ineq(self, z: np.ndarray) -> np.ndarray:
        """Every nonlinear grid row as a scaled slack, >= 0 when the limit holds."""
        self.counts["constraint"] += 1
        return self._rows(self.cons.evaluate(self.full_x(z), self.grid_t, gradient=False).values)

    def grid_ineq_jac(self, z: np.ndarray) -> np.ndarray:
        """Exact d grid_ineq / dz (chain rule through the robot's Jacobians)."""
        self.counts["gradient"] += 1
        jacobians = self.cons.evaluate(self.full_x(z), self.grid_t, gradient=True).jacobians
        assert jacobians is not None, "evaluate(gradient=True) returns Jacobians"
        jac = jacobians.reshape(-1, self.cons.n_x)[:, self.free] * self._scale[:, None]
        return np.vstack([jac[self._has_lo], -jac[self._has_hi]])

    def joint_ineq(self, z: np.ndarray) -> np.ndarray:
        """Joint limits on the grid (linear), >= 0 inside."""
        return self._joint_a @ z + self._joint_b

    # ------------------------------------------------------------------ impact conditions
    def _impact(self, z: np.ndarray,
                gradient: bool) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """Values (and d/dz) of the impact equalities, the forward inequalities and the cost."""
        from pydrake.autodiffutils import (
            ExtractGradient,
            ExtractValue,
            InitializeAutoDiff,
        )

        # pydrake's stubs spell arrays ndarray[float64, ...] (a dtype where numpy has the shape).
        initialize_autodiff: Any = InitializeAutoDiff
        x, n = self.full_x(z), self.cons.n
        state = x[self._state]
        if gradient:
            state = initialize_autodiff(state).ravel()
        q, v = state[:n], state[n:]
        _, vel = self.model.frame_velocity(self.task.toe_frame, q, v)
        if self.target is None:
            funcs = {"eq": self.task.residual(self.model, q, v),
                     "ineq": vel[list(self.task.forward_axes)],
                     "cost": np.atleast_1d(-self.task.objective(vel))}
        else:
            eq = vel - self.target
            if self.free[self._state[:n]].any():
                eq = np.concatenate([self.task.residual(self.model, q, v)[:6], eq])
            funcs = {"eq": eq, "ineq": np.zeros(0)}
        if not gradient:
            return {k: np.asarray(f, float) for k, f in funcs.items()}, {}
        vals: dict[str, np.ndarray] = {}
        grads: dict[str, np.ndarray] = {}
        for key, f in funcs.items():
            f = np.asarray(f, dtype=object)
            vals[key] = ExtractValue(f).ravel() if f.size else np.zeros(0)
            g = np.zeros((f.size, len(x)))
            if f.size:
                g[:, self._state] = ExtractGradient(f)
            grads[key] = g[:, self.free]
        return vals, grads

    def objective(self, z: np.ndarray) -> float:
        """Eq. 9: minus the impact objective; Eq. 10 (a target velocity): the Eq. A1 jerk."""
        if self.jerk is not None:  # set exactly when there is a target velocity
            hess, lin = self.jerk
            x = self.full_x(z)
            return float(0.5 * x @ hess @ x + lin @ x)
        return float(self._impact(z, False)[0]["cost"][0])

    def objective_grad(self, z: np.ndarray) -> np.ndarray:
        """Exact d objective / dz."""
        if self.jerk is not None:
            hess, lin = self.jerk
            return (hess @ self.full_x(z) + lin)[self.free]
        return self._impact(z, True)[1]["cost"][0]

    # ------------------------------------------------------------------ solve
    def constraints(self, exact: bool) -> list[dict[str, Any]]:
        """SciPy constraint dicts; without ``exact`` the nonlinear ones get no ``jac`` (SciPy FD)."""
        out: list[dict[str, Any]] = [
            {"type": "ineq", "fun": self.joint_ineq, "jac": lambda z: self._joint_a},
            {"type": "ineq", "fun": self.grid_ineq, **({"jac": self.grid_ineq_jac} if exact else {})},
            {"type": "eq", "fun": lambda z: self._impact(z, False)[0]["eq"],
             **({"jac": lambda z: self._impact(z, True)[1]["eq"]} if exact else {})}]
        if self.target is None:
            out.append({"type": "ineq", "fun": lambda z: self._impact(z, False)[0]["ineq"],
                        **({"jac": lambda z: self._impact(z, True)[1]["ineq"]} if exact else {})})
        return out

    def solve(self, z0: np.ndarray, exact: bool, max_iterations: int = 300,
              ftol: float = 1e-10) -> ProgramOutcome:
        """Run SLSQP from z0.

        Args:
            z0: start values of the free entries of X.
            exact: pass the exact Jacobians (else SciPy's 2-point finite differences).
            max_iterations: SLSQP's ``maxiter``.
            ftol: SLSQP's ``ftol``.

        Returns:
            The outcome, with the full X and the evaluation counts of this solve.
        """
        from scipy.optimize import minimize

        self.counts = {"constraint": 0, "gradient": 0}
        start = time.perf_counter()
        res = minimize(self.objective, np.asarray(z0, float), method="SLSQP",
                       jac=self.objective_grad if exact else None, constraints=self.constraints(exact),
                       options={"maxiter": max_iterations, "ftol": ftol})
        elapsed = time.perf_counter() - start
        return ProgramOutcome(self.full_x(res.x), bool(res.success),
                              f"SLSQP: {res.message} (status {res.status})", elapsed, int(res.nit),
                              self.counts["constraint"], self.counts["gradient"])


def _fixed_grid(spec: KickSpec) -> np.ndarray:
    count = max(round(spec.tf_s / spec.sip.fixed_step_s), 1)
    return np.linspace(0.0, spec.tf_s, count + 1)[1:-1]


class SlsqpLoop:
    """The pipeline's solve stage for SLSQP: one solve on the whole fixed grid, then the checks."""

    def __init__(self, prob: SlsqpProblem, problem: Problem, exact: bool, max_iterations: int) -> None:
        self.prob, self.problem, self.exact, self.max_iterations = prob, problem, exact, max_iterations

    def run(self, x0: np.ndarray) -> SipResult:
        """Solve from X0; the criterion is the worst violation on the fixed grid's points."""
        prob, cons, spec = self.prob, self.problem.cons, self.problem.spec
        out = prob.solve(x0[prob.free], self.exact, self.max_iterations)
        x = out.x
        slack = cons.slack(cons.evaluate(x, prob.grid_t, gradient=False).values)
        q = cons.joint_values(x, prob.grid_t)
        lo, hi = cons.model.position_limits_rad.T
        worst = max(float(slack.max()), float(np.maximum(lo - q, q - hi).max()))
        t = np.linspace(0.0, spec.tf_s, round(spec.tf_s / spec.sip.verify_step_s) + 1)
        return SipResult(x, 1, [out], cons.verify(x, t), worst, len(prob.grid_t))


def _check(gradients: str) -> None:
    if gradients not in GRADIENTS:
        raise InputError("gradients", gradients, "one of " + ", ".join(GRADIENTS))


def _slsqp(gradients: str, max_iterations: int) -> Callable[[SlsqpProblem, Problem], SlsqpLoop]:
    def loop(prob: SlsqpProblem, problem: Problem) -> SlsqpLoop:
        return SlsqpLoop(prob, problem, gradients == "exact", max_iterations)
    return loop


def _labelled(gradients: str,
              replan: ReplanInfo | None = None) -> Callable[[Problem, SipResult, float], KickPlan]:
    def finish(problem: Problem, result: SipResult, wall_s: float) -> KickPlan:
        return dataclasses.replace(build_plan(problem, result, wall_s, replan), solver=f"slsqp-{gradients}")
    return finish


def plan_slsqp(spec: KickSpec, gradients: str = "exact", model: HumanoidModel | None = None,
               max_iterations: int = 300) -> KickPlan:
    """Eq. 9 on the fixed ``spec.sip.fixed_step_s`` grid by SLSQP, from the planner's IK initial guess."""
    _check(gradients)
    spec = spec.replace(sip=dataclasses.replace(spec.sip, mode="fixed"))

    def program(problem: Problem, x0: np.ndarray) -> SlsqpProblem:
        return SlsqpProblem(problem.cons, problem.task, x0, np.ones(problem.param.n_x, bool),
                            _fixed_grid(spec))

    return run_pipeline(Pipeline(spec, initial_guess, program, _labelled(gradients), model=model,
                                 loop=_slsqp(gradients, max_iterations), raise_on_failure=False))


def replan_slsqp(original: KickPlan, scale: float = 0.5, gradients: str = "exact",
                 model: HumanoidModel | None = None, max_iterations: int = 300,
                 name: str | None = None) -> KickPlan:
    """Eq. 10 by SLSQP on the fixed grid: via-point velocities only, ``scale`` x the impact velocity,
    least total jerk; warm-started from the original velocities times ``scale``."""
    _check(gradients)
    scale = check_scale(scale)
    spec = replan_spec(original, None, None, name)
    spec = spec.replace(sip=dataclasses.replace(spec.sip, mode="fixed"))
    x_orig, target = original.x(), scale * original.impact_velocity_m_s

    def guess(problem: Problem) -> np.ndarray:
        x = x_orig.copy()
        x[problem.param.replan_mask()] *= scale
        return x

    def program(problem: Problem, x0: np.ndarray) -> SlsqpProblem:
        return SlsqpProblem(problem.cons, problem.task, x_orig, problem.param.replan_mask(),
                            _fixed_grid(spec), target)

    def finish(problem: Problem, result: SipResult, wall_s: float) -> KickPlan:
        info = ReplanInfo(original, scale, target, problem.param.replan_mask())
        return _labelled(gradients, info)(problem, result, wall_s)

    return run_pipeline(Pipeline(spec, guess, program, finish, model=model,
                                 loop=_slsqp(gradients, max_iterations), raise_on_failure=False))
