"""The Newton-Euler pass and forward kinematics of a DynamicsTree on Taylor models, K intervals at once.

The same recursion as ``BatchDynamics.evaluate`` (drakevia.model.batch_dynamics), on the
public tree view (drakevia.model.dynamics_tree), with every quantity a Taylor model in
the interval's tau (drakevia.certify.taylor) and the K intervals as a numpy axis; Python
loops run over bodies only. Each body costs a handful of model operations: one 6 x 6
product carries both the velocity and the acceleration of the parent, the body force
``I a + v x* I v`` is one linear map of [a; the 21 products v_a v_b], and the force goes
back to the parent by one transposed product. Both functions run the same operations in C
(drakevia.certify.taylor_compiled) when that extension was built, outside ``passes.numpy_passes()``.
"""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING

import numpy as np

from drakevia.certify.taylor import _UP, ROUND, TM, const, lin, matmul
from drakevia.certify.taylor_compiled import inverse_dynamics as compiled_inverse_dynamics
from drakevia.certify.taylor_compiled import trig_combo as compiled_trig_combo
from drakevia.certify.taylor_compiled import world_points as compiled_world_points

if TYPE_CHECKING:
    from drakevia.model.dynamics_tree import DynamicsTree

__all__ = ["inverse_dynamics", "trig_combo", "world_points"]

_IA, _IB = np.triu_indices(6)  # the 21 products v_a v_b, a <= b
_CRM_PERM = np.array([1, 0, 2, 4, 3, 5])  # v x [e_z; 0] = sign * v[perm] (spatial.CRM_Z)
_CRM_SIGN = np.array([1.0, -1.0, 0.0, 1.0, -1.0, 0.0])
# per tree, weakly: an id() key could be reused by a later tree and hand it another tree's maps
_FORCE_MAPS: weakref.WeakKeyDictionary[DynamicsTree, np.ndarray] = weakref.WeakKeyDictionary()


def trig_combo(cos: TM, sin: TM, basis: np.ndarray) -> TM:
    """The models cos * basis[:, 0] + sin * basis[:, 1] + basis[:, 2].

    cos, sin: (K, n) models; basis: (n, 3, a, b); the result is (K, n, a, b). In C when built.
    """
    compiled = compiled_trig_combo(cos, sin, basis)
    if compiled is not None:
        return compiled
    b0, b1, b2 = basis[:, 0], basis[:, 1], basis[:, 2]
    c = cos.c[..., None, None] * b0 + sin.c[..., None, None] * b1
    c[0] += b2
    a0, a1 = np.abs(b0), np.abs(b1)
    mag = a0 * cos.mag()[..., None, None] + a1 * sin.mag()[..., None, None]
    r = (a0 * cos.r[..., None, None] + a1 * sin.r[..., None, None]) * (1 + ROUND)
    return TM(c, r + ROUND * (mag + np.abs(b2)))


def _force_maps(tree: DynamicsTree) -> np.ndarray:
    """(n, 6, 27) [I_j | G_j] with f_j = I_j a + v x* I_j v = [I_j | G_j] [a; v_a v_b (a <= b)]."""
    if tree not in _FORCE_MAPS:
        from drakevia.model.spatial import crf

        n = tree.n
        g = np.zeros((n, 6, 6, 6))
        for j in range(n):
            for a, e in enumerate(np.eye(6)):
                g[j, :, a, :] = crf(e) @ tree.inertia[j]  # G[:, a, b] = crf(e_a) I e_b
        sym = g[:, :, _IA, _IB] + np.where(_IA != _IB, g[:, :, _IB, _IA], 0.0)  # v_a v_b = v_b v_a
        _FORCE_MAPS[tree] = np.concatenate([tree.inertia, sym], axis=2)
    return _FORCE_MAPS[tree]


def _add_at(x: TM, at: int, y: TM) -> TM:
    """X (K, 6) with y (K,) added to its entry ``at`` (the others are copied exactly)."""
    c, r = x.c.copy(), x.r.copy()
    c[..., at] += y.c
    r[..., at] = (r[..., at] + y.r) * _UP + ROUND * np.abs(c[..., at]).sum(0)
    return TM(c, r)


def _crm_z(x: TM) -> TM:
    """X x [e_z; 0] for spatial motions x (K, 6): a signed permutation, exact."""
    return TM(x.c[..., _CRM_PERM] * _CRM_SIGN, x.r[..., _CRM_PERM] * np.abs(_CRM_SIGN))


def _cat(*ms: TM) -> TM:
    """Models (K, a_i) joined along the last axis."""
    return TM(np.concatenate([m.c for m in ms], axis=-1), np.concatenate([m.r for m in ms], axis=-1))


def inverse_dynamics(tree: DynamicsTree, xform: TM | tuple[TM, TM], qd: TM, qdd: TM) -> tuple[TM, TM]:
    """Torques (K, n) and floor wrench (K, 6) of the Newton-Euler pass on Taylor models.

    xform: (K, n, 6, 6) models of each body's motion transform parent -> child (X_j), or the joints'
    (cos, sin) models (K, n), of which they are ``trig_combo(cos, sin, tree.motion_basis)`` (made body by
    body inside the C pass, the same floats, rather than as one (K, n, 6, 6) array first).
    v_j = X_j v_p + S qd_j, a_j = X_j a_p + qd_j (X_j v_p) x S + S qdd_j (S = e_z), f_j as above,
    f_p += X_j^T f_j, tau_j = f_j[2] plus damping and reflected inertia; the root's wrench
    starts at I_root a_root (gravity as an upward acceleration of the root).
    """
    compiled = compiled_inverse_dynamics(tree, _force_maps(tree), xform, qd, qdd)  # C, when it serves
    if compiled is not None:
        return compiled
    if isinstance(xform, tuple):
        xform = trig_combo(*xform, tree.motion_basis)
    kk, deg = qd.c.shape[1], qd.degree
    a_root = const(np.broadcast_to(tree.root_acceleration, (kk, 6)), deg)
    motion: dict[int, tuple[TM, TM] | None] = {-1: None}
    force: dict[int, TM] = {}
    maps = _force_maps(tree)
    xform.pmag()  # once for every body (indexing carries it)
    for j in tree.order:
        p = int(tree.parent[j])
        qdj, x = qd[:, j], xform[:, j]
        prev = motion[p]
        if prev is None:  # a child of the root, which is at rest: v_p = 0, a_p = a_root
            xa = lin(tree.root_acceleration, x, "b,kab->ka")
            v = _add_at(TM(np.zeros(xa.c.shape), None), 2, qdj)
            a = _add_at(xa, 2, qdd[:, j])
        else:  # X [v_p, a_p] in one product
            both = matmul(x, TM(np.stack([prev[0].c, prev[1].c], -1), np.stack([prev[0].r, prev[1].r], -1)))
            xv, xa = both[..., 0], both[..., 1]
            v = _add_at(xv, 2, qdj)
            a = _add_at(xa + _crm_z(xv) * qdj[:, None], 2, qdd[:, j])
        motion[j] = (v, a)
        force[j] = lin(maps[j], _cat(a, v[:, _IA] * v[:, _IB]), "ab,kb->ka")
    root = lin(tree.root_inertia, a_root, "ab,kb->ka")
    tau_c, tau_r = np.zeros(qd.c.shape), np.zeros(qd.r.shape)
    for j in reversed(tree.order):
        p, fj = int(tree.parent[j]), force[j]
        tau_c[:, :, j], tau_r[:, j] = fj.c[:, :, 2], fj.r[:, 2]
        xt = xform[:, j]
        up = matmul(TM(xt.c.swapaxes(-1, -2), xt.r.swapaxes(-1, -2)), TM(fj.c[..., None], fj.r[..., None]))
        up = TM(up.c[..., 0], up.r[..., 0])
        if p < 0:
            root = root + up
        else:
            force[p] = force[p] + up
    tau = TM(tau_c, tau_r) + qd * tree.damping + qdd * tree.reflected_inertia
    return tau, root


def world_points(tree: DynamicsTree, rel_all: TM | tuple[TM, TM], nodes: np.ndarray,
                 local: np.ndarray) -> list[TM]:
    """World positions (K, 3) of each point (tree body ``nodes[i]``, position ``local[i]`` in its frame).

    rel_all: (K, n, 3, 3) models of each body's axes in its parent's, or the joints' (cos, sin) models, of
    which they are ``trig_combo(cos, sin, tree.rotation_basis)`` (made inside the C pass, as above).
    """
    compiled = compiled_world_points(tree, rel_all, nodes, local)  # C, when it serves
    if compiled is not None:
        return compiled
    if isinstance(rel_all, tuple):
        rel_all = trig_combo(*rel_all, tree.rotation_basis)
    kk, deg = rel_all.c.shape[1], rel_all.degree
    needed: set[int] = set()
    for k in nodes:
        needed.update(tree.path(int(k)))
    rot: dict[int, TM | None] = {-1: None}
    org: dict[int, TM | None] = {-1: None}
    rel_all.pmag()  # once for every body (indexing carries it)
    for j in tree.order:
        if j not in needed:
            continue
        p = int(tree.parent[j])
        rel = rel_all[:, j]
        rp, op = rot[p], org[p]
        if rp is None or op is None:
            rot[j], org[j] = rel, const(np.broadcast_to(tree.offset_m[j], (kk, 3)), deg)
        else:
            rot[j] = matmul(rp, rel)
            org[j] = op + lin(tree.offset_m[j], rp, "b,kab->ka")
    out = []
    for i, k in enumerate(nodes):
        rk, ok = rot[int(k)], org[int(k)]
        if rk is None or ok is None:  # a point on the root (support foot): fixed in the world
            out.append(const(np.broadcast_to(local[i], (kk, 3)), deg))
        else:
            out.append(ok + lin(local[i], rk, "b,kab->ka"))
    return out
