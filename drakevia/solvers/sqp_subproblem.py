"""The QP subproblem of ``solvers.sqp``: the rows linearised at a point, scaled, in QP form.

Rows are scaled down by their gradient's size at the start of a solve, never up; rows already
within the feasibility tolerance are asked only not to get worse; when the linearised rows are
inconsistent, the l1-elastic QP (SNOPT's elastic mode) gives the step that mends them most.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakevia.solvers.dense_qp import QpResult, solve_qp
from drakevia.solvers.nlp_view import NlpView

__all__ = ["Point", "Step", "Subproblem"]


@dataclass
class Point:
    """A point with its cost, scaled rows and (when asked) their derivatives."""

    x: np.ndarray
    f: float
    c: np.ndarray  # scaled rows
    g: np.ndarray | None = None
    jac: np.ndarray | None = None  # scaled


class Subproblem:
    """The view's rows scaled (by each gradient's size at x0, at least 1) and put in QP form."""

    def __init__(self, view: NlpView, x0: np.ndarray, feasibility: float) -> None:
        self.view = view
        self.counts = {"values": 0, "gradient": 0}
        c, jac = view.constraints(x0, gradient=True)
        assert jac is not None
        norms = np.abs(jac).max(axis=1, initial=0.0)
        # Rows are scaled down by their gradient's size, never up: a foot-height row at lift-off has
        # gradients of 1e-7 m per unit of X, and scaling it up turned its 1e-9 m into QP violations
        # of 1e-2 that no step could mend (the linearised rows then looked inconsistent).
        self.scale = np.maximum(norms, 1.0)
        self.feasibility = feasibility
        self.lower, self.upper = view.lower / self.scale, view.upper / self.scale
        self.eq = np.isfinite(self.lower) & (view.lower == view.upper)
        self.has_lo = np.isfinite(self.lower) & ~self.eq
        self.has_hi = np.isfinite(self.upper) & ~self.eq
        self._lo, self._hi = np.flatnonzero(self.has_lo), np.flatnonzero(self.has_hi)
        self._first: tuple[np.ndarray, np.ndarray, np.ndarray] | None = (x0.copy(), c, jac)
        self._elastic_set: ElasticSet | None = None  # the last elastic QP's active set, by row

    def point(self, x: np.ndarray, gradient: bool) -> Point:
        """The cost and scaled rows at x (and their derivatives with ``gradient``)."""
        first = self._first
        jac: np.ndarray | None
        if gradient and first is not None and np.array_equal(x, first[0]):
            self._first = None
            c, jac = first[1], first[2]
        else:
            c, jac = self.view.constraints(x, gradient)
        f, g = self.view.cost(x, gradient)
        self.counts["gradient" if gradient else "values"] += 1
        return Point(x, f, c / self.scale, g, None if jac is None else jac / self.scale[:, None])

    def raw_violation(self, c: np.ndarray) -> float:
        """The largest violation of scaled rows ``c``, in each row's own unit."""
        return float((self.violation(c) * self.scale).max(initial=0.0))

    def violation(self, c: np.ndarray) -> np.ndarray:
        """Each scaled row's violation (>= 0)."""
        lo = np.where(np.isfinite(self.lower), self.lower - c, 0.0)
        hi = np.where(np.isfinite(self.upper), c - self.upper, 0.0)
        return np.maximum(np.maximum(lo, hi), 0.0)

    def qp(self, h: np.ndarray, p: Point, c: np.ndarray, box: np.ndarray,
           hint: np.ndarray | None) -> Step | None:
        """The QP at p with constant rows ``c`` (p.c, or a corrected c).

        When the linearised rows are inconsistent, the elastic QP instead (``_elastic``).
        """
        jac, n = p.jac, len(p.x)
        assert jac is not None and p.g is not None
        # A row already within the feasibility tolerance (its own unit) is asked only not to get
        # worse: demanding the last 1e-9 of rows with tiny gradients makes the QP inconsistent.
        tol = self.feasibility / self.scale
        lower = np.where(c >= self.lower - tol, np.minimum(self.lower, c), self.lower)
        upper = np.where(c <= self.upper + tol, np.maximum(self.upper, c), self.upper)
        e_rows, e = jac[self.eq], np.where(np.abs(self.lower - c) <= tol, 0.0, self.lower - c)[self.eq]
        c_rows = self._inequality_rows(jac)
        b = np.concatenate([lower[self.has_lo] - c[self.has_lo], c[self.has_hi] - upper[self.has_hi],
                            -box, -box])
        if hint is None:  # a solve's first QP: the rows at their bounds at its start (the last active set)
            hint = np.flatnonzero(np.abs(b[:len(b) - 2 * n]) <= 1e-7)
        res = solve_qp(h, p.g, e_rows, e, c_rows, b, hint=[int(i) for i in hint])
        residual = np.zeros(len(b) + len(e))  # linearised violation left by the step: c rows, then e rows
        if res.d is None:
            elastic = _elastic(h, p.g, e_rows, e, c_rows, b, hint, self._elastic_set)
            if elastic is None:
                return None
            res, residual, self._elastic_set = elastic
        assert res.d is not None
        lam = self._per_row(res.eq_multipliers, res.in_multipliers, -1.0)
        left = self._per_row(residual[len(b):], residual, 1.0)
        return Step(res.d, lam, res.active, left, res.iterations)

    def _inequality_rows(self, jac: np.ndarray) -> np.ndarray:
        """[J_lo; -J_hi; I; -I] written once into one array (masked copies and a vstack copied the ~2000 x 26
        rows three times per QP: 16 ms of a 1-a plan)."""
        n, n_lo, n_hi = jac.shape[1], len(self._lo), len(self._hi)
        rows = np.zeros((n_lo + n_hi + 2 * n, n))
        np.take(jac, self._lo, axis=0, out=rows[:n_lo])
        upper = rows[n_lo:n_lo + n_hi]
        np.take(jac, self._hi, axis=0, out=upper)
        np.negative(upper, out=upper)
        box = n_lo + n_hi + np.arange(n)
        rows[box, np.arange(n)], rows[box + n, np.arange(n)] = 1.0, -1.0
        return rows

    def _per_row(self, eq: np.ndarray, one_sided: np.ndarray, upper_sign: float) -> np.ndarray:
        """A quantity of the QP's rows (equalities; then the lower-bound, upper-bound, ... inequality
        rows) on the program's rows, an upper-bound row's with ``upper_sign``."""
        out = np.zeros(len(self.lower))
        n_lo, n_hi = int(self.has_lo.sum()), int(self.has_hi.sum())
        out[self.eq] = eq
        out[self.has_lo] += one_sided[:n_lo]
        out[self.has_hi] += upper_sign * one_sided[n_lo:n_lo + n_hi]
        return out


@dataclass(frozen=True)
class Step:
    """A QP's answer: the step, the rows' multipliers, the active inequality rows, each row's
    linearised violation left by the step (zero unless the rows were inconsistent), the QP's iterations."""

    d: np.ndarray
    lam: np.ndarray
    active: np.ndarray
    left: np.ndarray
    iterations: int


@dataclass(frozen=True)
class ElasticSet:
    """An elastic QP's active set by row, to start the next one of the same solve from: the active rows
    (indices of the QP's inequality rows), the rows whose slack ended at zero (its bound active), and the
    equalities' slacks at zero (positions 0 .. 2 me - 1)."""

    rows: np.ndarray
    slack_rows: np.ndarray
    eq_slacks: np.ndarray

    def hint(self, bad: np.ndarray, n_rows: int, me: int) -> list[int]:
        """The hint of an elastic QP whose slacked rows are ``bad`` (its slack bounds follow its n_rows)."""
        place = {int(i): t for t, i in enumerate(bad)}
        slack = [n_rows + place[int(i)] for i in self.slack_rows if int(i) in place]
        eq = [n_rows + len(bad) + int(t) for t in self.eq_slacks if t < 2 * me]
        return [int(i) for i in self.rows if i < n_rows] + slack + eq


def _elastic(h: np.ndarray, g: np.ndarray, e_rows: np.ndarray, e: np.ndarray, c_rows: np.ndarray,
             b: np.ndarray, hint: np.ndarray | None = None, last: ElasticSet | None = None
             ) -> tuple[QpResult, np.ndarray, ElasticSet] | None:
    """The l1-elastic QP of inconsistent rows (SNOPT's elastic mode): every inequality row violated at
    d = 0 and every equality gets its own slack, penalised by M = 1e3 (1 + |g|) per unit (plus a small
    quadratic term, for the dual method). Warm-started from ``hint`` (the last QP's active rows: cold,
    re-plan 2-b's elastic QPs took 107-135 iterations, 10-15 ms each). Returns (the QP's answer in d,
    each row's slack left), or None when even these rows are inconsistent."""
    n, me = len(g), len(e)
    bad = np.flatnonzero(b > 0.0)
    k, extra = len(bad), len(bad) + 2 * me
    weight = 1e3 * (1.0 + float(np.abs(g).max(initial=0.0)))
    h2 = np.zeros((n + extra, n + extra))
    h2[:n, :n] = h
    h2[n:, n:] = np.eye(extra) * max(float(np.mean(np.diag(h))), 1e-8)
    c_slack = np.zeros((len(b), extra))
    c_slack[bad, np.arange(k)] = 1.0
    c2 = np.vstack([np.hstack([c_rows, c_slack]), np.hstack([np.zeros((extra, n)), np.eye(extra)])])
    b2 = np.concatenate([b, np.zeros(extra)])
    e2 = np.hstack([e_rows, np.zeros((me, k)), np.eye(me), -np.eye(me)])
    # DAQP's own answer, not polished on its active set: the slack rows make that set degenerate, and
    # the re-solve's other multipliers sent re-plan 2-b' to SNOPT (one thread) where DAQP's, like the
    # numpy method's, let the loop re-solve at its looser tolerance; the numpy method here costs 3-10x
    # (hundreds of slack variables: re-plans from a state 1.5x slower)
    start = [int(i) for i in hint if i < len(b)] if hint is not None else []
    if last is not None:  # the last elastic QP's set, slack bounds included: ~250 -> tens of iterations
        start = list(dict.fromkeys(last.hint(bad, len(b), me) + start))
    res = solve_qp(h2, np.concatenate([g, np.full(extra, weight)]), e2, e, c2, b2, hint=start, polish=False)
    if res.d is None:
        return None
    z = res.d
    left = np.zeros(len(b) + me)
    left[bad] = np.maximum(z[n:n + k], 0.0)
    left[len(b):] = np.abs(z[n + k:n + k + me] - z[n + k + me:])
    act = res.active
    kept = ElasticSet(act[act < len(b)], bad[act[(act >= len(b)) & (act < len(b) + k)] - len(b)],
                      act[act >= len(b) + k] - len(b) - k)
    return QpResult(z[:n], res.eq_multipliers, res.in_multipliers[:len(b)], act[act < len(b)],
                    True, res.iterations), left, kept
