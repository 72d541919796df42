"""The Newton-Euler pass of BatchDynamics with forward tangents along given directions.

``newton_euler(tree, ...)`` runs over the tree of a ``BatchDynamics`` (its arrays: parent,
_order, _pos, _g, _li0, _a_root, _root_inertia, _damping, _reflected and its scratch
``_workspace``; typed Any so that this module need not import it) with the K samples as a
numpy axis. ``direction_seeds`` checks the directions a caller asks for.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from drakevia.errors import InputError
from drakevia.model.spatial import CRM_Z

__all__ = ["direction_seeds", "newton_euler"]


def direction_seeds(seeds: Sequence[np.ndarray] | None, kk: int) -> tuple[np.ndarray, ...]:
    """The (w_q, w_v, w_vd) directions (K, S) of ``evaluate``: unit ones (S = 3) by default."""
    if seeds is None:
        return tuple(np.broadcast_to(np.eye(3)[d], (kk, 3)) for d in range(3))
    try:
        w = tuple(np.asarray(a, dtype=float) for a in seeds)
    except (TypeError, ValueError):
        raise InputError("seeds", seeds, "three float arrays of shape (K, S)") from None
    if len(w) != 3 or any(a.ndim != 2 or a.shape != w[0].shape or len(a) != kk for a in w) \
            or w[0].shape[1] == 0:
        raise InputError("seeds", [np.shape(a) for a in w], f"three arrays of one shape (K = {kk}, S >= 1)")
    return w


def newton_euler(tree: Any, xs: np.ndarray, dxs: np.ndarray, vb: np.ndarray, ab: np.ndarray,
                 w: tuple[np.ndarray, ...] | None) -> tuple[np.ndarray, np.ndarray]:
    """Newton-Euler with tangents: torques (K, n, slots) and the root's force (K, 6, slots).

    Spatial vectors carry slots (last axis): slot 0 the value, then S directions per joint in
    preorder. A body's motion only depends on its ancestors' slots and its force also on its
    subtree's, so each array stops at its last nonzero slot. Velocity and acceleration travel
    together as motion[:, :6] and motion[:, 6:].
    """
    kk, width = len(vb), 0 if w is None else w[0].shape[1]
    motion, force, step, tau = tree._workspace(kk, width)
    motion[-1][:, 6:, 0] = tree._a_root  # gravity as an upward acceleration of the root
    force[-1][:, :, 0] = tree._a_root @ tree._root_inertia.T
    for j in tree._order:
        x, sq, mp, qd = xs[j], 1 + width * tree._pos[j], motion[int(tree.parent[j])], vb[:, j, None, None]
        wf, wp = (1 + width * (tree._pos[j] + 1), mp.shape[2]) if w is not None else (1, 1)
        # v_j = X v_p + S qd;  a_j = X a_p + qd P X v_p + S qdd  (P: v x S = P v, P S = 0).
        px, mj = CRM_Z @ x, motion[j]
        step[:, :6, :6] = step[:, 6:, 6:] = x
        step[:, 6:, :6] = qd * px
        mj[:, :, :wp] = step @ mp
        mj[:, 2, 0] += vb[:, j]
        mj[:, 8, 0] += ab[:, j]
        if w is not None:
            d = mp[:, :, 0].reshape(kk, 2, 6) @ dxs[j].transpose(0, 2, 1)  # dX v_p, dX a_p
            d[:, 1] += qd[:, 0] * (d[:, 0] @ CRM_Z.T)
            block = d.reshape(kk, 12, 1) * w[0][:, None, :]  # along q_j
            block[:, 6:] += (px @ mp[:, :6, :1]) * w[1][:, None, :]  # along v_j: P X v_p, and S
            block[:, 2] += w[1]
            block[:, 8] += w[2]  # along vd_j: S
            mj[:, :, sq:sq + width] = block
        # f_j = I a + v x* I v = [L(v) | I] [v; a] - L(v) v / 2 (tangents: [L(v) | I] [dv; da]).
        fj = force[j]
        li = (mj[:, :6, 0] @ tree._g[j]).reshape(kk, 6, 12) + tree._li0[j]
        fj[:, :, :wf], fj[:, :, wf:] = li @ mj, 0.0
        fj[:, :, 0] -= 0.5 * (li[:, :, :6] @ mj[:, :6, :1])[:, :, 0]
    for j in reversed(tree._order):
        p, fj = int(tree.parent[j]), force[j]
        tau[:, j, :fj.shape[2]] = fj[:, 2]
        force[p][:, :, :fj.shape[2]] += xs[j].transpose(0, 2, 1) @ fj
        if w is not None:
            sq = 1 + width * tree._pos[j]
            force[p][:, :, sq:sq + width] += (np.einsum("kab,ka->kb", dxs[j], fj[:, :, 0])[:, :, None]
                                              * w[0][:, None, :])
    tau[:, :, 0] += tree._damping * vb + tree._reflected * ab
    if w is not None:  # joint damping and rotor inertia along each direction
        for j in range(tree.n):
            sq = 1 + width * tree._pos[j]
            tau[:, j, sq:sq + width] += tree._damping[j] * w[1] + tree._reflected[j] * w[2]
    return tau, force[-1]
