"""A MathematicalProgram seen as numpy functions: the cost, the constraint rows, their bounds, Jacobians.

``NlpView`` reads a program with continuous variables only, whose constraints are
linear (linear, linear equality, bounding box) or generic (Python functions that take
float or AutoDiffXd arrays, as drakevia's grid and impact rows do), and whose costs are
quadratic, linear or generic. Linear rows are kept as a dense matrix; a generic row's
Jacobian comes from its AutoDiffXd evaluation seeded with the identity, so every
function is called exactly as Drake's own solvers would call it.

A generic binding may carry a fast path: ``NlpView(prog, jacobians={binding_index: f})``
with ``f(x) -> (values, jacobian)`` in floats, used instead of the AutoDiffXd call; a generic
cost likewise (``cost_gradients={cost_index: f}``, ``f(x) -> (value, gradient)``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["NlpView"]

Jacobian = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
Gradient = Callable[[np.ndarray], tuple[float, np.ndarray]]


@dataclass
class _Generic:
    evaluator: Any
    index: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    fast: Jacobian | None = None


class NlpView:
    """The program's rows as ``lower <= c(x) <= upper``: linear rows first, then the generic ones."""

    def __init__(self, prog: Any, jacobians: dict[int, Jacobian] | None = None,
                 cost_gradients: dict[int, Gradient] | None = None) -> None:
        self.n = int(prog.num_vars())
        self._prog = prog
        rows, lows, highs = [], [], []
        for binding in [*prog.linear_constraints(), *prog.linear_equality_constraints(),
                        *prog.bounding_box_constraints()]:
            ev, idx = binding.evaluator(), self._index(binding)
            a = np.zeros((ev.num_constraints(), self.n))
            a[:, idx] = ev.GetDenseA()
            rows.append(a)
            lows.append(ev.lower_bound())
            highs.append(ev.upper_bound())
        self.linear = np.vstack(rows) if rows else np.zeros((0, self.n))
        self.generic = [_Generic(b.evaluator(), self._index(b), b.evaluator().lower_bound(),
                                 b.evaluator().upper_bound(), (jacobians or {}).get(i))
                        for i, b in enumerate(prog.generic_constraints())]
        self.lower = np.concatenate([*lows, *(g.lower for g in self.generic), np.zeros(0)])
        self.upper = np.concatenate([*highs, *(g.upper for g in self.generic), np.zeros(0)])
        self._quadratic = [(b.evaluator(), self._index(b)) for b in prog.quadratic_costs()]
        self._linear_costs = [(b.evaluator(), self._index(b)) for b in prog.linear_costs()]
        self._generic_costs = [(b.evaluator(), self._index(b), (cost_gradients or {}).get(i))
                               for i, b in enumerate(prog.generic_costs())]
        unsupported = sum(len(getattr(prog, name)()) for name in (
            "lorentz_cone_constraints", "rotated_lorentz_cone_constraints",
            "positive_semidefinite_constraints", "linear_complementarity_constraints",
            "exponential_cone_constraints", "l2norm_costs",
            "quadratic_constraints", "linear_matrix_inequality_constraints"))
        if unsupported:
            raise ValueError(f"NlpView: {unsupported} constraints or costs of a kind it does not read")

    def _index(self, binding: Any) -> np.ndarray:
        return np.asarray(self._prog.FindDecisionVariableIndices(binding.variables()), dtype=int)

    # ------------------------------------------------------------------ cost
    def cost(self, x: np.ndarray, gradient: bool) -> tuple[float, np.ndarray | None]:
        """The total cost, and its gradient when asked."""
        total, grad = 0.0, np.zeros(self.n) if gradient else None
        for ev, idx in self._quadratic:
            xi = x[idx]
            q, b = ev.Q(), ev.b()
            total += 0.5 * float(xi @ q @ xi) + float(b @ xi) + float(ev.c())
            if grad is not None:
                grad[idx] += 0.5 * (q + q.T) @ xi + b
        for ev, idx in self._linear_costs:
            total += float(ev.a() @ x[idx]) + float(ev.b())
            if grad is not None:
                grad[idx] += ev.a()
        for ev, idx, fast in self._generic_costs:
            if grad is not None and fast is not None:
                value_f, grad_f = fast(x[idx])
                total += float(value_f)
                grad[idx] += grad_f
                continue
            value, jac = _call(ev, x[idx], gradient)
            total += float(value[0])
            if grad is not None and jac is not None:
                grad[idx] += jac[0]
        return total, grad

    def quadratic_hessian(self) -> np.ndarray | None:
        """The cost's Hessian when the cost is quadratic (or linear), else None."""
        if self._generic_costs:
            return None
        h = np.zeros((self.n, self.n))
        for ev, idx in self._quadratic:
            q = ev.Q()
            h[np.ix_(idx, idx)] += 0.5 * (q + q.T)
        return h

    # ----------------------------------------------------------- constraints
    def constraints(self, x: np.ndarray, gradient: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Every row's value c(x), and the rows' Jacobian (rows x n) when asked."""
        values = [self.linear @ x]
        jacs = [self.linear] if gradient else []
        for g in self.generic:
            part: np.ndarray | None
            if gradient and g.fast is not None:
                value, part = g.fast(x[g.index])
            else:
                value, part = _call(g.evaluator, x[g.index], gradient)
            values.append(np.asarray(value, float).ravel())
            if gradient:
                full = np.zeros((len(values[-1]), self.n))
                assert part is not None
                full[:, g.index] = part
                jacs.append(full)
        return np.concatenate(values), (np.vstack(jacs) if gradient else None)


def _call(evaluator: Any, x: np.ndarray, gradient: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """An evaluator's values (and Jacobian, by AutoDiffXd seeded with the identity)."""
    if not gradient:
        return np.asarray(evaluator.Eval(x), float).ravel(), None
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    from drakevia.model.eigen import eigen

    out = np.asarray(evaluator.Eval(InitializeAutoDiff(eigen(x)).ravel()))
    value = np.asarray(ExtractValue(out), float).ravel()
    jac = np.asarray(ExtractGradient(out), float)
    if jac.shape != (len(value), len(x)):  # a result that does not depend on x
        jac = np.zeros((len(value), len(x)))
    return value, jac
