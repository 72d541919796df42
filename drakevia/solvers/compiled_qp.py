"""The dense QP of ``solvers.dense_qp`` by DAQP (Arnström, Bemporad, Axehill 2022), a dual active-set
solver in C for dense QPs: the same method as the numpy one here, ~20x less time per active-set
change (8 us instead of ~150 us at 26 variables and 2000 rows), which is what the SQP's QPs spend.

    minimise  1/2 d'G d + a'd   subject to   E d = e,   C d >= b

Rows are scaled to unit length (as in the numpy method, so that DAQP's primal tolerance is a
distance in the variables' units) and zero rows are left out (the numpy method skips them too).
An optimum and a proof of infeasibility are taken from DAQP; any other exit (cycling, iteration
limit, ...) returns None and the caller runs the numpy method. DAQP proves a QP infeasible in
~0.5 ms where the numpy method took 7-9 ms to prove it again (re-plans from a state, whose first
SQP steps are elastic); the SQP's elastic QP that follows is its own check: were the rows consistent
after all, its slacks end at zero and its step is the QP's optimum.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["solve_compiled"]

_INF = 1e30  # DAQP's infinity
_EQUALITY, _ACTIVE_LOWER = 5, 3  # DAQP's sense flags: equality; active (1) at its lower bound (2)
_OPTIMAL, _INFEASIBLE = 1, -1  # DAQP's exit flags (2: soft optimum, -2: cycling, -4: iteration limit, ...)


def solve_compiled(g: np.ndarray, a: np.ndarray, e_rows: np.ndarray, e: np.ndarray, c_rows: np.ndarray,
                   b: np.ndarray, hint: Sequence[int], tol: float, norms_e: np.ndarray,
                   norms_c: np.ndarray) -> tuple[np.ndarray | None, np.ndarray, np.ndarray, int] | None:
    """(d, eq_multipliers, in_multipliers, iterations) at the optimum; d None (multipliers zero) when
    DAQP proves the rows inconsistent; None when DAQP reports neither. ``hint``: inequality rows to
    start active; ``norms_e``, ``norms_c``: E's and C's row lengths (``solve_qp`` computes them once
    for all its methods)."""
    import daqp

    me, mi = len(e), len(b)
    keep_e, keep_c = np.flatnonzero(norms_e > 0.0), np.flatnonzero(norms_c > 0.0)
    scale = np.concatenate([norms_e[keep_e], norms_c[keep_c]])
    rows = np.empty((len(scale), len(a)))  # the unit rows, written once (~2000 x 26 in a plan's QPs)
    ne = len(keep_e)
    np.divide(e_rows if ne == len(e_rows) else e_rows[keep_e], scale[:ne, None], out=rows[:ne])
    np.divide(c_rows if len(keep_c) == len(c_rows) else c_rows[keep_c], scale[ne:, None], out=rows[ne:])
    lower = np.concatenate([e[keep_e], b[keep_c]]) / scale
    upper = lower.copy()
    upper[len(keep_e):] = _INF
    sense = np.zeros(len(rows), dtype=np.int32)
    sense[:len(keep_e)] = _EQUALITY
    position = np.full(mi, -1)
    position[keep_c] = np.arange(len(keep_c)) + len(keep_e)
    started = position[[h for h in hint if 0 <= h < mi]]
    sense[started[started >= 0]] = _ACTIVE_LOWER
    d, _, flag, info = daqp.solve(np.ascontiguousarray(g, float), np.ascontiguousarray(a, float), rows, upper,
                                  lower, sense, primal_tol=tol)
    eq, ineq = np.zeros(me), np.zeros(mi)
    if flag == _INFEASIBLE:
        return None, eq, ineq, int(info["iterations"])
    if flag != _OPTIMAL or not np.all(np.isfinite(d)):
        return None
    lam = -np.asarray(info["lam"], float) / scale  # DAQP: G d + a + rows' lam = 0; here G d + a = E'l + C'm
    eq[keep_e], ineq[keep_c] = lam[:len(keep_e)], np.maximum(lam[len(keep_e):], 0.0)
    return np.asarray(d, float), eq, ineq, int(info["iterations"])
