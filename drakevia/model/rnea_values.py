"""The Newton-Euler pass of BatchDynamics for values only (no tangents), for many samples at once.

The verification grids (1501 samples on the 1 ms grid, the 5 ms scans, the refinement's
batches) need the torques and the floor's wrench but no derivatives. ``rnea_tangents.newton_euler``
computes them too, but through its tangent layout: a (K, 12, 12) step matrix built per body
and a (K, 6, 12) force map, four times the arithmetic of the values and as many writes.
Here every body takes one (K, 6, 6) x (K, 6, 2) product for [v a], closed-form cross
products for the bias terms, and one transposed product on the way back (Featherstone's RNEA,
spatial vectors [angular; linear], the tree rooted at the support sole).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["newton_euler_values"]


def _cross_z(u: np.ndarray) -> np.ndarray:
    """The motion cross product u x [e_z; 0] for u (K, 6): (u_y, -u_x, 0, u_y', -u_x', 0), as CRM_Z @ u."""
    out = np.zeros_like(u)
    out[:, 0], out[:, 1], out[:, 3], out[:, 4] = u[:, 1], -u[:, 0], u[:, 4], -u[:, 3]
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b for (K, 3) arrays (np.cross's checks cost more than the product at small K)."""
    a0, a1, a2, b0, b1, b2 = a[:, 0], a[:, 1], a[:, 2], b[:, 0], b[:, 1], b[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=1)


def _cross_force(v: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The force cross product v x* h for motions v and forces h (K, 6): [w x n + u x f; w x f]."""
    w, u, n, f = v[:, :3], v[:, 3:], h[:, :3], h[:, 3:]
    return np.concatenate([_cross(w, n) + _cross(u, f), _cross(w, f)], axis=1)


def newton_euler_values(tree: Any, xs: np.ndarray, vb: np.ndarray,
                        ab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Torques (K, n) and the root's force (K, 6): the same values as ``newton_euler(..., w=None)``.

    ``xs[j]`` (K, 6, 6) is joint j's parent-to-child motion transform, ``vb`` and ``ab`` (K, n)
    the joint rates and accelerations; ``tree`` a BatchDynamics (its parent, _order, _inertia,
    _a_root, _root_inertia, _damping, _reflected).
    """
    kk, n = len(vb), tree.n
    vel: dict[int, np.ndarray] = {-1: np.zeros((kk, 6))}
    acc: dict[int, np.ndarray] = {-1: np.broadcast_to(tree._a_root, (kk, 6))}  # gravity, as in tangents
    force: dict[int, np.ndarray] = {}
    for j in tree._order:
        p = int(tree.parent[j])
        va = xs[j] @ np.stack([vel[p], acc[p]], axis=2)  # (K, 6, 2): X v_p, X a_p
        v, a = va[:, :, 0], va[:, :, 1]
        v[:, 2] += vb[:, j]
        a += vb[:, j, None] * _cross_z(v)  # qd P X v_p (P S = 0, so v with S qd gives the same)
        a[:, 2] += ab[:, j]
        inertia = tree._inertia[j]
        force[j] = a @ inertia.T + _cross_force(v, v @ inertia.T)
        vel[j], acc[j] = v, a
    tau = np.zeros((kk, n))
    root = np.broadcast_to(tree._a_root @ tree._root_inertia.T, (kk, 6)).copy()
    for j in reversed(tree._order):
        p, fj = int(tree.parent[j]), force[j]
        tau[:, j] = fj[:, 2]
        moved = (fj[:, None, :] @ xs[j])[:, 0]  # X^T f
        if p < 0:
            root += moved
        else:
            force[p] += moved
    tau += tree._damping * vb + tree._reflected * ab
    return tau, root
