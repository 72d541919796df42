"""A dense strictly convex QP by the dual active-set method of Goldfarb and Idnani (1983).

    minimise  1/2 d'G d + a'd   subject to   E d = e,   C d >= b

with G symmetric positive definite. The method starts at the unconstrained minimum
and adds one violated constraint at a time, keeping the iterate dual feasible, so
that it ends at the optimum or proves the constraints inconsistent. It suits the
sequential QPs of ``solvers.sqp``: a few tens of variables, hundreds to thousands of
dense rows, of which at most a few tens are active. Cost per iteration: one product
C d (rows x variables) and O(n^2) updates of the factors J = L^-T Q and R.

Rows are normalised to unit length before use, so the tolerance ``tol`` is a
distance in the variables' units. A ``hint`` of rows active at the last solve is
added first (the warm start of a sequence of nearby QPs). ``solve_qp`` hands the
method's work to DAQP, the same method in C (``solvers.compiled_qp``), and runs
this numpy one where DAQP reports neither an optimum nor infeasibility.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular
from scipy.linalg.blas import dtrsv

__all__ = ["QpResult", "solve_qp"]

_DEPENDENT = 1e-8  # a dependent row violated by less than this (unit rows) counts as satisfied


@dataclass(frozen=True)
class QpResult:
    """The QP's answer.

    Attributes:
        d: the minimiser (None when infeasible).
        eq_multipliers: (len(e),) multipliers of E d = e (G d + a = E'l + C'm).
        in_multipliers: (len(b),) multipliers of C d >= b, >= 0, zero off the active set.
        active: indices of the active inequality rows.
        feasible: False when the constraints were proven inconsistent (or the iteration limit hit).
        iterations: constraints added or dropped.
    """

    d: np.ndarray | None
    eq_multipliers: np.ndarray
    in_multipliers: np.ndarray
    active: np.ndarray
    feasible: bool
    iterations: int


class _Factors:
    """J = L^-T Q and the upper-triangular R with J'N = [R; 0] for the active normals N."""

    def __init__(self, j0: np.ndarray) -> None:
        n = j0.shape[0]
        self.j = np.asfortranarray(j0)
        self.r = np.zeros((n, n), order="F")
        self.q = 0

    def directions(self, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(d = J'n, the primal step z, the dual step r) for adding ``normal``."""
        q = self.q
        d = normal @ self.j
        z = self.j[:, q:] @ d[q:]
        r = dtrsv(self.r[:q, :q], d[:q]) if q else np.zeros(0)
        return d, z, r

    def add(self, d: np.ndarray) -> None:
        """Append the normal whose J'n is ``d`` (a Householder reflection of J's free columns)."""
        q, v = self.q, d[self.q:].copy()
        alpha = -math.copysign(math.sqrt(float(v @ v)), v[0])
        v[0] -= alpha
        vv = float(v @ v)
        if vv > 0.0:
            jq = self.j[:, q:]
            jq -= np.outer(jq @ v, v * (2.0 / vv))
        self.r[:q, q] = d[:q]
        self.r[q, q] = alpha
        self.q += 1

    def drop(self, k: int) -> None:
        """Remove the k-th active normal and restore R to triangular form."""
        q = self.q
        hess = np.delete(self.r[:q, :q], k, axis=1)  # upper Hessenberg from column k on
        if k < q - 1:
            p, t = np.linalg.qr(hess[k:, k:], mode="complete")
            self.j[:, k:q] = self.j[:, k:q] @ p
            hess[k:, k:] = t
        self.r[:q, :q] = 0.0
        self.r[:q, :q - 1] = hess
        self.r[q - 1, :] = 0.0
        self.q -= 1


def _row_norms(rows: np.ndarray) -> np.ndarray:
    """Each row's Euclidean length (einsum: half the time of np.linalg.norm's axis reduction here)."""
    return np.sqrt(np.einsum("ij,ij->i", rows, rows))


def solve_qp(g: np.ndarray, a: np.ndarray, e_rows: np.ndarray, e: np.ndarray, c_rows: np.ndarray,
             b: np.ndarray, hint: Sequence[int] = (), tol: float = 1e-12,
             max_iterations: int | None = None, engine: str = "compiled", polish: bool = True) -> QpResult:
    """Minimise 1/2 d'G d + a'd subject to E d = e and C d >= b (see the module docstring).

    With a ``hint``, the rows of the hint (and every equality) are first tried as the active
    set: if that equality-constrained QP's answer satisfies every row with multipliers >= 0,
    it is the optimum (one linear solve). Otherwise the dual method runs from the hint: DAQP's
    (``engine="compiled"``, ``solvers.compiled_qp``) when it reports an optimum, else (and with
    ``engine="numpy"`` or a ``max_iterations``) the numpy one here, which also proves rows
    inconsistent. ``polish``: DAQP's answer re-solved on its active set (below).
    """
    if engine not in ("compiled", "numpy"):
        raise ValueError(f"solve_qp: engine = {engine!r}, expected 'compiled' or 'numpy'")
    n = len(a)
    e_rows, c_rows = np.asarray(e_rows, float).reshape(-1, n), np.asarray(c_rows, float).reshape(-1, n)
    e, b = np.asarray(e, float), np.asarray(b, float)
    norms = _row_norms(c_rows)  # once per QP: the guess, DAQP and the dual method all scale by them
    norms_e = _row_norms(e_rows)
    if len(hint):
        guessed = _guess(g, a, e_rows, e, c_rows, b, np.asarray(hint, int), tol, norms)
        if guessed is not None:
            return guessed
    if engine == "compiled" and max_iterations is None:
        from drakevia.solvers.compiled_qp import solve_compiled

        answer = solve_compiled(g, a, e_rows, e, c_rows, b, hint, tol, norms_e, norms)
        if answer is not None and answer[0] is None:  # DAQP's proof that the rows are inconsistent
            return QpResult(None, answer[1], answer[2], np.zeros(0, int), False, answer[3])
        if answer is not None:
            d, lam, mu, iterations = answer
            assert d is not None
            active = np.flatnonzero(mu > 0.0)
            # DAQP's active set, re-solved here (one KKT solve): DAQP's own answer is up to ~5e-9 off
            # in d and 1e-5 in the multipliers (1-a's QPs), and the SQP's path, whose BFGS update and
            # merit read them, is sensitive to that (1-a with m = 3: 1226 gradient evaluations with
            # DAQP's answers, 213 polished, 259 with the numpy method's)
            polished = _guess(g, a, e_rows, e, c_rows, b, active, tol, norms) if polish else None
            if polished is not None:
                return dataclasses.replace(polished, iterations=iterations)
            return QpResult(d, lam, mu, active, True, iterations)
    dual = _Dual(g, a, e_rows, e, c_rows, b, hint, tol, max_iterations, norms_e, norms)
    if len(hint):
        dual.warm_start(g, a, hint)
    while (p := dual.next_row()) is not None:
        if not dual.satisfy(p):
            return dual.result(feasible=False)
    return dual.result(feasible=True)


class _Dual:
    """The dual method's state: the iterate d, the active rows with their multipliers u, the factors."""

    def __init__(self, g: np.ndarray, a: np.ndarray, e_rows: np.ndarray, e: np.ndarray, c_rows: np.ndarray,
                 b: np.ndarray, hint: Sequence[int], tol: float, max_iterations: int | None,
                 norms_e: np.ndarray, norms_c: np.ndarray) -> None:
        n = len(a)
        factor = cho_factor(g, lower=True, check_finite=False)
        self.d = -cho_solve(factor, a, check_finite=False)  # the unconstrained minimum
        self.f = _Factors(solve_triangular(factor[0], np.eye(n), lower=True, trans="T", check_finite=False))
        self.me, self.mi = len(e), len(b)
        # Every row scaled to unit length, in one array (the inequalities are a view of its tail: the
        # ~2000 x 26 rows are copied once per QP, not three times)
        self.normals = np.vstack([e_rows, c_rows])
        norms = np.concatenate([norms_e, norms_c])  # E's and C's row lengths (solve_qp's)
        scale = np.where(norms > 0.0, norms, 1.0)
        self.normals /= scale[:, None]
        self.rhs = np.concatenate([e, b]) / scale
        self.escale, self.cscale = scale[:self.me], scale[self.me:]
        self.cn, self.cv = self.normals[self.me:], self.rhs[self.me:]
        self.sign = np.ones(self.me + self.mi)
        self.active: list[int] = []  # indices into normals (equalities first: 0..me-1)
        self.u = np.zeros(0)
        self.tol, self.iterations = tol, 0
        self.limit = max_iterations if max_iterations is not None else 10 * (self.me + self.mi + n) + 100
        self.order = [int(i) for i in np.flatnonzero(norms[:self.me] > 0.0)]
        # A row is violated below this (a zero row can never be made to hold: it is skipped).
        self.floor = np.where(norms[self.me:] > 0.0, -tol * (1.0 + np.abs(self.cv)), -np.inf)
        self.preferred = np.zeros(self.mi, bool)
        self.preferred[[h for h in hint if 0 <= h < self.mi]] = True
        self.in_active = np.zeros(self.mi, bool)

    def warm_start(self, g: np.ndarray, a: np.ndarray, hint: Sequence[int]) -> None:
        """Start from the minimum with the hint's rows and the equalities active, after dropping the
        rows whose multipliers it makes negative (a dual-feasible start, as the method needs); the
        rows that start violates are then added as usual. Left cold when those rows are dependent."""
        n = len(a)
        wanted = list(dict.fromkeys(
            [*self.order, *(self.me + h for h in hint if 0 <= h < self.mi and np.isfinite(self.floor[h]))]))
        rows = _independent(self.f.j.T, self.normals, wanted, self.me)
        while True:
            if not rows or len(rows) > n:
                return
            normals = self.normals[rows]
            kkt = np.zeros((n + len(rows), n + len(rows)))
            kkt[:n, :n], kkt[:n, n:], kkt[n:, :n] = g, -normals.T, normals
            try:
                sol = np.linalg.solve(kkt, np.concatenate([-a, self.rhs[rows]]))
            except np.linalg.LinAlgError:
                return
            u = sol[n:]
            ineq = np.array(rows) >= self.me
            worst = int(np.argmin(np.where(ineq, u, np.inf)))
            if not ineq[worst] or u[worst] >= -1e-12 * (1.0 + float(np.abs(u).max())):
                break
            rows.pop(worst)
        q, r = np.linalg.qr(self.f.j.T @ normals.T, mode="complete")  # L^-1 N = Q R, J = L^-T Q
        diag = np.abs(np.diag(r[:len(rows)]))
        if not np.all(np.isfinite(sol)) or diag.min() <= 1e-10 * max(float(diag.max()), 1e-300):
            return
        self.f.j = np.asfortranarray(self.f.j @ q)
        self.f.r[:] = 0.0
        self.f.r[:len(rows), :len(rows)] = r[:len(rows)]
        self.f.q = len(rows)
        self.d, self.u, self.active, self.order = sol[:n], u, rows, []
        self.in_active[[i - self.me for i in rows if i >= self.me]] = True

    def next_row(self) -> int | None:
        """The next row to add: each equality first (signed to be violated upwards), then the most
        violated inequality (the hint's first); None at the optimum."""
        while self.order:
            p = self.order.pop(0)
            s = float(self.normals[p] @ self.d - self.rhs[p])
            if abs(s) > self.tol * (1.0 + abs(self.rhs[p])):
                self.sign[p] = -1.0 if s > 0 else 1.0
                return p
        slack = self.cn @ self.d - self.cv
        bad = (slack < self.floor) & ~self.in_active
        if not bad.any():
            return None
        pick = bad & self.preferred
        cand = np.flatnonzero(pick if pick.any() else bad)
        return self.me + int(cand[np.argmin(slack[cand])])

    def satisfy(self, p: int) -> bool:
        """Step until row p holds, dropping rows whose multiplier would turn negative; False when
        the rows are proven inconsistent (or the iteration limit is hit)."""
        normal, target, up = self.sign[p] * self.normals[p], self.sign[p] * self.rhs[p], 0.0
        while True:
            self.iterations += 1
            if self.iterations > self.limit:
                return False
            s = float(normal @ self.d - target)
            dd, z, r = self.f.directions(normal)
            t1, k = np.inf, -1
            droppable = (np.asarray(self.active) >= self.me) & (r > 1e-14)
            if droppable.any():
                ratio = np.where(droppable, self.u / np.where(droppable, r, 1.0), np.inf)
                k = int(np.argmin(ratio))
                t1 = float(ratio[k])
            zn = float(z @ normal)
            t2 = -s / zn if zn > 1e-14 * max(1.0, float(normal @ normal)) else np.inf
            t = min(t1, t2)
            if not np.isfinite(t):
                if p >= self.me and s >= -_DEPENDENT * (1.0 + abs(target)):
                    # A row that depends on the active ones and is violated only at rounding
                    # level (a near twin of an active row): left out as satisfied.
                    self.floor[p - self.me] = -np.inf
                    return True
                return False
            if np.isfinite(t2):
                self.d = self.d + t * z
            self.u, up = self.u - t * r, up + t
            if t == t2:
                self.f.add(dd)
                self.active.append(p)
                if p >= self.me:
                    self.in_active[p - self.me] = True
                self.u = np.append(self.u, up)
                return True
            self.f.drop(k)
            self.in_active[self.active.pop(k) - self.me] = False
            self.u = np.delete(self.u, k)

    def result(self, feasible: bool) -> QpResult:
        return _result(self.d if feasible else None, self.active, self.u, self.me, self.mi, self.escale,
                       self.cscale, self.sign, feasible, self.iterations)


def _result(d: np.ndarray | None, active: list[int], u: np.ndarray, me: int, mi: int, escale: np.ndarray,
            cscale: np.ndarray, sign: np.ndarray, feasible: bool, iterations: int) -> QpResult:
    """Multipliers back in the rows' own scale and sign."""
    lam, mu = np.zeros(me), np.zeros(mi)
    for pos, idx in enumerate(active):
        if idx < me:
            lam[idx] = sign[idx] * u[pos] / escale[idx]
        else:
            mu[idx - me] = u[pos] / cscale[idx - me]
    act = np.array(sorted(i - me for i in active if i >= me), dtype=int)
    return QpResult(d, lam, mu, act, feasible, iterations)


def _independent(linv: np.ndarray, normals: np.ndarray, rows: list[int], me: int) -> list[int]:
    """A linearly independent subset of ``rows`` (of L^-1 N, ``linv`` = L^-1, for these rows only),
    every equality kept (or none: then the start stays cold): near twins of a row at neighbouring
    grid times are dropped."""
    if not rows:
        return rows
    from scipy.linalg import qr

    _, r, order = qr(linv @ normals[rows].T, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    keep = [rows[i] for i, size in zip(order, diag) if size > 1e-8 * max(float(diag[0]), 1e-300)]
    if sum(1 for i in keep if i < me) < sum(1 for i in rows if i < me):
        return []
    return sorted(keep, key=rows.index)


def _guess(g: np.ndarray, a: np.ndarray, e_rows: np.ndarray, e: np.ndarray, c_rows: np.ndarray, b: np.ndarray,
           hint: np.ndarray, tol: float, norms: np.ndarray) -> QpResult | None:
    """The QP's optimum if the hint's rows are its active set, else None (``norms``: C's row lengths)."""
    n, me = len(a), len(e)
    hint = hint[(hint >= 0) & (hint < len(b))]
    rows = np.vstack([e_rows, c_rows[hint]])
    k = len(rows)
    if k > n:
        return None
    kkt = np.zeros((n + k, n + k))
    kkt[:n, :n], kkt[:n, n:], kkt[n:, :n] = g, -rows.T, rows
    try:
        sol = np.linalg.solve(kkt, np.concatenate([-a, e, b[hint]]))
    except np.linalg.LinAlgError:
        return None
    d, lam = sol[:n], sol[n:]
    if not np.all(np.isfinite(sol)):
        return None
    slack = c_rows @ d - b
    mu = lam[me:]
    scale_mu = norms[hint] * (1.0 + float(np.abs(lam).max(initial=0.0)))
    if np.any(slack < -1e3 * tol * norms * (1.0 + np.abs(b) / np.maximum(norms, 1e-300))) or np.any(
            mu < -1e-12 * scale_mu):
        return None
    full = np.zeros(len(b))
    full[hint] = np.maximum(mu, 0.0)
    return QpResult(d, lam[:me], full, np.sort(hint), True, 1)
