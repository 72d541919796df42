"""The grid rows an interior-point solver (Ipopt) is given: of the nearly active ones, a linearly
independent subset.

Near lift-off and touch-down the swing sole's height rows at neighbouring grid times are almost
the same condition (the height there is ~ (tf - t)^3 times the sole's jerk at tf), so a grid that
refines those peaks holds many nearly active rows with nearly parallel gradients: in re-plan
2-b' with Ipopt, 28 of them over 13 variables, singular values 1e-2 down to 1e-19. An active-set
solver (SNOPT) picks a basis among them; Ipopt's barrier instead drives the multipliers of all of
them up (dual infeasibility 1e11, 500-iteration rounds, the loop failed). Handing it a linearly
independent subset of those rows restores the constraint qualification it relies on: the same
round then converges in 20-30 iterations. ``SipLoop`` does so when an Ipopt solve fails, so a
solve that converges with every row is not changed.

Soundness does not rest on the subset: a row left out here stays in the continuous-time
verification, which alone decides when the semi-infinite loop stops, and whose peaks join the
grid of the next round.
"""

from __future__ import annotations

import numpy as np

from drakevia.planning.constraints import GridConstraints

__all__ = ["DEFAULT_SPREAD", "THINNED_FAMILIES", "independent_rows"]

DEFAULT_SPREAD = 0.01  # a row is new when >= 1% of its unit gradient lies outside those kept
THINNED_FAMILIES = ("foot_height_m",)  # the families whose rows may be left out


def independent_rows(cons: GridConstraints, x: np.ndarray, grid_t: np.ndarray, free: np.ndarray,
                     families: tuple[str, ...] = THINNED_FAMILIES,
                     spread: float = DEFAULT_SPREAD) -> np.ndarray:
    """(K, r) mask of the grid rows to give the solver at ``x``.

    Every row is kept except nearly active rows (within ``cons.active_band`` of a limit, or past
    it) of ``families`` whose unit gradient over the ``free`` variables has less than ``spread``
    of its length outside the span of the nearly active rows kept before it. The other
    families' nearly active rows come first and are all kept; then the thinned families' rows,
    most violated first (in units of each row's scale). A row that no free variable moves is
    left out.
    """
    grid_t = np.asarray(grid_t, float)
    keep = np.ones((len(grid_t), cons.r), bool)
    if not len(grid_t):
        return keep
    gv = cons.evaluate(x, grid_t, gradient=True, free=free)
    assert gv.jacobians is not None  # evaluated with gradient=True
    slack = cons.slack(gv.values)
    ks, cs = np.nonzero(slack > -cons.active_band[None, :])
    thinned = np.isin(np.asarray(cons.row_family), families)[cs]
    order = np.lexsort((-(slack[ks, cs] / cons.row_scale[cs]), thinned))  # kept families first
    basis = np.zeros((0, int(np.count_nonzero(free))))
    for k, c, may_drop in zip(ks[order], cs[order], thinned[order]):
        g = gv.jacobians[k, c][free]
        norm = float(np.linalg.norm(g))
        left = 0.0
        if norm > 0.0:
            g = g / norm
            g = g - basis.T @ (basis @ g)  # twice: Gram-Schmidt keeps its orthogonality
            g = g - basis.T @ (basis @ g)
            left = float(np.linalg.norm(g))
        if left >= spread:
            basis = np.vstack([basis, g / left])
        elif may_drop:
            keep[k, c] = False
    return keep
