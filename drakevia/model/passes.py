"""Which pass computes BatchDynamics' torques, floor wrench and points: compiled or numpy.

The compiled kernel (``rnea_compiled``, C, built at install when a compiler is present) serves
every evaluation when it is there: the same values for every number of samples and
directions, ~3x faster on the gradient grids and ~7x on the 1 ms verification grid. Without
it (or under ``numpy_passes()``) the numpy passes serve: ``rnea_tangents`` with derivatives and
for small grids, ``rnea_values`` for values-only grids of ``VALUES_PASS_MIN_SAMPLES`` samples
and more, ``tree_points`` for the points. Tests run both and compare them to rounding.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from drakevia.model import rnea_compiled
from drakevia.model.rnea_tangents import newton_euler
from drakevia.model.rnea_values import newton_euler_values
from drakevia.model.tree_points import world_points

__all__ = ["VALUES_PASS_MIN_SAMPLES", "numpy_only", "numpy_passes", "points", "torques", "trig_table"]

# Values-only evaluations of at least this many samples take rnea_values' pass (numpy only): the 1 ms
# verification (1501 samples on HOAP-3: 28-35 -> 8-10 ms). Below it the tangents' layout (301: 2.9 -> 2.0 ms,
# ~100 even, 29: 0.6 against 1.0 ms). Not from 128: the two passes' values differ at 1e-14, and the SIP
# loop's 5 ms scans pick their points by comparing values, so on flat optima (1-a polished from its own X
# moved 0.016 rad for a 6e-6 relative cost change) the scans' pass would change where a plan ends for 5 ms of
# a 1.3 s plan. The compiled pass computes the values the same way for every K and S.
VALUES_PASS_MIN_SAMPLES = 1000

_NUMPY_ONLY = [False]


@contextmanager
def numpy_passes() -> Iterator[None]:
    """Within the block, the numpy passes serve even when the compiled kernels are built (BatchDynamics'
    and the certificate's Taylor-model pass; tests, benches; the switch is process-wide, not per thread)."""
    before = _NUMPY_ONLY[0]
    _NUMPY_ONLY[0] = True
    try:
        yield
    finally:
        _NUMPY_ONLY[0] = before


def numpy_only() -> bool:
    """Whether ``numpy_passes()`` is in force: then the certificate's Taylor-model pass
    (drakevia.certify.dynamics) takes its numpy path too, so one switch governs both kernels."""
    return _NUMPY_ONLY[0]


def trig_table(qb: np.ndarray) -> np.ndarray:
    """(n, K, 3) [cos q, sin q, 1] of joint positions qb (K, n), the passes' input X_j = [c, s, 1] . basis_j,
    C-contiguous (made from the transposed qb it came out F-ordered and the compiled points pass copied it:
    0.5 MB at the 1 ms grid's 1501 samples)."""
    qt = np.ascontiguousarray(qb.T)
    return np.stack([np.cos(qt), np.sin(qt), np.ones_like(qt)], axis=2)


def torques(tree: Any, qb: np.ndarray, vb: np.ndarray, ab: np.ndarray, w: tuple[np.ndarray, ...] | None,
            trig: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Torques (K, n, W) and the floor's wrench (K, 6, W) of BatchDynamics ``tree`` (slot 0 the values,
    then the tangents along the directions ``w``; W = 1 without them); trig (n, K, 3) [cos, sin, 1]."""
    compiled = None if _NUMPY_ONLY[0] else rnea_compiled.newton_euler(tree, qb, vb, ab, w)
    if compiled is not None:
        return compiled
    n, kk = tree.n, len(qb)
    if w is not None:
        trig = np.concatenate([trig, np.stack([-trig[:, :, 1], trig[:, :, 0], np.zeros_like(trig[:, :, 0])],
                                              axis=2)], axis=1)
    xs = (trig @ tree._xbasis).reshape(n, -1, 6, 6)  # (n, K or 2K, 6, 6) parent -> child
    xs, dxs = xs[:, :kk], xs[:, kk:]  # X_j (K, 6, 6) = xs[j], dX_j/dq_j
    if w is None and kk >= VALUES_PASS_MIN_SAMPLES:  # the verification grids: no tangent layout
        tau, root = newton_euler_values(tree, xs, vb, ab)
        return tau[:, :, None], root[:, :, None]
    return newton_euler(tree, xs, dxs, vb, ab, w)


def points(tree: Any, trig: np.ndarray, nodes: np.ndarray, local: np.ndarray, values: np.ndarray,
           jac: np.ndarray | None) -> None:
    """Write the world positions (m) of points on the tree and, into ``jac``, their q-derivatives,
    in place (values[:, n + 6:] and jac[:, n + 6:, :n], as ``tree_points.world_points``)."""
    want = jac is not None
    compiled = None if _NUMPY_ONLY[0] else rnea_compiled.world_points(tree, trig, nodes, local, want)
    if compiled is None:
        world_points(tree, trig, nodes, local, values, jac)
        return
    n, kk = tree.n, len(values)
    values[:, n + 6:] = compiled[0].reshape(kk, -1)
    if jac is not None and compiled[1] is not None:
        jac[:, n + 6:, :n] = compiled[1]
