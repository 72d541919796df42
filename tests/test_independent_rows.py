"""The nearly active rows handed to Ipopt when a solve fails: a linearly independent subset.

Checked against its definition: a row left out is nearly active, of a thinned family, and its
unit gradient lies within ``spread`` of the span of the nearly active rows kept (least squares,
computed here independently of the Gram-Schmidt inside); every other row is kept.
"""

from __future__ import annotations

import numpy as np
import pytest

from drakevia import experiment_spec, prepare_problem
from drakevia.planning.constraints import GridValues
from drakevia.planning.guess import initial_guess
from drakevia.planning.independent_rows import DEFAULT_SPREAD, independent_rows

PHI = 0.3


class ToyRows:
    """Two rows over x in R^3: a "height" row u(t) . x <= 1 with u(t) = (cos t, sin t, 0), whose
    samples at nearby times are nearly parallel, and a "torque" row x_3 <= 1, the same at every t."""

    r, row_family = 2, ["foot_height_m", "torque_nm"]
    lb, ub = np.array([-np.inf, -np.inf]), np.array([1.0, 1.0])
    row_scale, active_band = np.ones(2), np.full(2, 1e-2)

    def evaluate(self, x: np.ndarray, t: np.ndarray, gradient: bool = True, free=None) -> GridValues:
        u = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
        e3 = np.tile([0.0, 0.0, 1.0], (len(t), 1))
        jac = np.stack([u, e3], axis=1)
        empty = np.zeros((len(t), 0))
        return GridValues(t, jac @ x, jac if gradient else None, empty, empty, empty, empty, empty)

    def slack(self, values: np.ndarray) -> np.ndarray:
        return np.maximum(self.lb - values, values - self.ub)


X = np.array([np.cos(PHI), np.sin(PHI), 1.0])  # on both rows' limits at t = PHI
FREE = np.ones(3, bool)


def test_near_parallel_samples_of_a_thinned_family_are_left_out():
    t = np.array([PHI - 1e-4, PHI, PHI + 1e-4, PHI + 1.0])
    keep = independent_rows(ToyRows(), X, t, FREE)  # type: ignore[arg-type]
    # Height: t = PHI is the most violated (on its limit) and goes first; its neighbours are
    # 1e-4 rad off its direction (< 1%); PHI + 1 is 0.46 inside its limit, not nearly active.
    assert keep[:, 0].tolist() == [False, True, False, True]
    assert keep[:, 1].all()  # the torque rows are not thinned, though they repeat one another


@pytest.mark.parametrize("gap,kept", [(0.02, True), (0.005, False)])
def test_spread_is_the_share_of_the_gradient_outside_the_span(gap, kept):
    """Neighbours ``gap`` rad apart differ by sin(gap) of their unit gradients: a new row at 2%,
    a repeat at 0.5%, against the 1% default."""
    t = np.array([PHI, PHI + gap])
    keep = independent_rows(ToyRows(), X, t, FREE)  # type: ignore[arg-type]
    assert np.sin(gap) > DEFAULT_SPREAD if kept else np.sin(gap) < DEFAULT_SPREAD
    assert keep[:, 0].tolist() == [True, kept]


def test_on_hoap3_the_rows_left_out_are_spanned_by_those_kept():
    """1-a's grid rows at lift-off and touch-down, where the sole's height rows at times 0.1 ms
    apart are nearly the same condition."""
    problem = prepare_problem(experiment_spec("1-a"))
    cons, x = problem.cons, initial_guess(problem)
    tf = cons.tf
    t = np.array([0.005, 0.0051, 0.0052, 0.5, tf - 0.0080, tf - 0.0079, tf - 0.0078, tf - 0.0077])
    free = np.ones(len(x), bool)
    keep = independent_rows(cons, x, t, free)
    gv = cons.evaluate(x, t, gradient=True, free=free)
    near = cons.slack(gv.values) > -cons.active_band[None, :]
    height = np.array(cons.row_family) == "foot_height_m"
    dropped = ~keep
    assert dropped.any(), "no height row repeats another at 0.1 ms spacing"
    assert not dropped[:, ~height].any() and not dropped[~near].any()
    unit = gv.jacobians / np.linalg.norm(gv.jacobians, axis=-1, keepdims=True).clip(1e-300)
    basis = unit[near & keep]  # (rows kept, len(X))
    for k, c in zip(*np.nonzero(dropped)):
        coef = np.linalg.lstsq(basis.T, unit[k, c], rcond=None)[0]
        assert np.linalg.norm(basis.T @ coef - unit[k, c]) < DEFAULT_SPREAD, (t[k], cons.row_names[c])
