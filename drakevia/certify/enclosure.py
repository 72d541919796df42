"""Enclosures of every constraint row of a GridConstraints over K time intervals at once.

The joint trajectories are piecewise quintics, so over an interval [t_lo, t_hi]
inside one segment q, qdot and qddot are exact polynomials in tau in [-1, 1]; they
become degree-D Taylor models (drakevia.certify.taylor) whose remainders hold the
truncated terms. These are propagated through the same recursive Newton-Euler
algorithm and forward kinematics as ``BatchDynamics`` (drakevia.model.batch_dynamics;
its tree, frames and inertias are reused as read), with the K intervals as a numpy
axis and Python loops over bodies only. The floor wrench, the ZMP quotient, the
sole-corner and toe heights and the leg clearances follow as in
``GridConstraints.evaluate``. The result is, per interval and row, an interval
that contains the row's value at every t of the interval.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from drakevia.certify.taylor import ROUND, TM, const, lin, matmul
from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.spatial import CRM_Z as _CRM_Z

if TYPE_CHECKING:
    from drakevia.planning.constraints import GridConstraints

__all__ = ["RowEnclosures", "enclose_rows", "joint_models"]


class RowEnclosures:
    """Per-interval enclosures and reaches of the rows (K, r) and of the joint angles (K, n).

    ``lo``/``hi`` enclose the row over the interval; the row provably reaches a value
    >= ``reach_hi`` and one <= ``reach_lo`` inside it (so these bound the true extremes
    from the inside). ``q_*`` are the same for the joint angles.
    """

    def __init__(self, rows: list[TM], q: TM) -> None:
        kk = q.r.shape[0]
        c = np.concatenate([m.c.reshape(m.c.shape[0], kk, -1) for m in rows], axis=-1)
        r = np.concatenate([m.r.reshape(kk, -1) for m in rows], axis=-1)
        plo, phi, pad = TM(c, r).ranges()
        self.lo, self.hi = plo - pad, phi + pad
        self.reach_lo, self.reach_hi = plo + pad, phi - pad
        qlo, qhi, qpad = q.ranges()
        self.q_lo, self.q_hi = qlo - qpad, qhi + qpad
        self.q_reach_lo, self.q_reach_hi = qlo + qpad, qhi - qpad


def joint_models(seg_coef: np.ndarray, breaks: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray,
                 degree: int) -> list[TM]:
    """Taylor models (K, n) of q, qdot, qddot over each [t_lo, t_hi] (inside one segment).

    seg_coef: (S, n, 6) local coefficients per segment in x = (t - t_j) / h_j in [0, 1].
    The interval is widened by a few ulp so that the union of the intervals, as
    rounded, still covers [0, tf].
    """
    h = np.diff(breaks)
    mid = 0.5 * (t_lo + t_hi)
    seg = np.clip(np.searchsorted(breaks, mid, side="right") - 1, 0, len(h) - 1)
    hs = h[seg]
    xm = (mid - breaks[seg]) / hs
    w = 0.5 * (t_hi - t_lo) / hs
    w = w * (1 + 8 * ROUND) + 8 * ROUND
    p = seg_coef[seg]  # (K, n, 6)
    out = []
    i = np.arange(6)
    for d in range(3):
        fall = np.ones(6 - d)
        for s in range(d):
            fall = fall * (i[d:] - s)
        pd = p[..., d:] * fall / hs[:, None, None] ** d  # coefficients of q^(d) in x, degree 5 - d
        L = 6 - d
        # tau coefficients b_k = w^k sum_i C(i, k) xm^(i - k) p_i (Taylor shift to xm, scale w)
        binom = np.array([[float(math.comb(ii, k)) if ii >= k else 0.0 for ii in range(L)]
                          for k in range(L)])
        powers = xm[:, None, None] ** np.maximum(np.arange(L)[None, :] - np.arange(L)[:, None], 0)
        shift = binom[None] * powers * (w[:, None] ** np.arange(L))[:, :, None]  # (K, k, i)
        b = np.einsum("kli,kni->lkn", shift, pd)  # (L, K, n): coefficient axis first
        absum = (np.abs(pd) * ((np.abs(xm) + w)[:, None, None] ** np.arange(L))).sum(-1)
        keep = min(degree + 1, L)
        c = np.zeros((degree + 1,) + b.shape[1:])
        c[:keep] = b[:keep]
        r = np.abs(b[keep:]).sum(0) + 4 * ROUND * absum
        out.append(TM(c, r))
    return out


def relief_breaks(cons: GridConstraints) -> np.ndarray:
    """Times where the foot-height rows' relief (``GridConstraints.height_relief``) changes polynomial."""
    lim = cons.limits
    if lim.foot_clearance_m == 0.0:
        return np.zeros(0)
    ramp = min(lim.clearance_ramp_s, 0.5 * cons.tf)
    return np.array([ramp, cons.tf - ramp])


def relief_models(cons: GridConstraints, t_lo: np.ndarray, t_hi: np.ndarray, degree: int) -> TM | None:
    """(K,) models of the relief c (1 - S(u)), u = clip(min(t, tf - t) / ramp, 0, 1), S the septic
    smoothstep, over intervals that do not straddle ``relief_breaks`` (None when c = 0).

    On each piece the relief is a polynomial of degree 7 in t (0 in the middle), so its
    model is exact up to the truncated terms, which go to the remainder. An interval that
    straddles a break (never made by ``certify``) gets the relief's range as a constant model
    (the relief decreases in u and u is concave in t, so its maximum is at an end).
    """
    c = cons.limits.foot_clearance_m
    if c == 0.0:
        return None
    tf = cons.tf
    ramp = min(cons.limits.clearance_ramp_s, 0.5 * tf)
    p = c * np.array([1.0, 0, 0, 0, -35.0, 84.0, -70.0, 20.0])  # c (1 - S(u)) in powers of u
    mid, half = 0.5 * (t_lo + t_hi), 0.5 * (t_hi - t_lo)
    left, right = t_hi <= ramp, t_lo >= tf - ramp
    um = np.where(left, mid / ramp, (tf - mid) / ramp)
    wu = (half / ramp) * (1 + 8 * ROUND) + 8 * ROUND
    L = len(p)
    binom = np.array([[float(math.comb(i, k)) if i >= k else 0.0 for i in range(L)] for k in range(L)])
    powers = um[:, None, None] ** np.maximum(np.arange(L)[None, None, :] - np.arange(L)[None, :, None], 0)
    b = np.einsum("kli,i->lk", binom[None] * powers * (wu[:, None] ** np.arange(L))[:, :, None], p)
    b = b * np.where(left, 1.0, -1.0)[None, :] ** np.arange(L)[:, None]  # right piece: u = um - wu tau
    absum = (np.abs(p)[None, :] * ((np.abs(um) + wu)[:, None] ** np.arange(L))).sum(-1)
    keep = degree + 1
    coef = np.zeros((keep, len(t_lo)))
    coef[:keep] = b[:keep]
    r = np.abs(b[keep:]).sum(0) + 4 * ROUND * absum
    piece = left | right
    r = np.where(piece, r, 4 * ROUND * c)  # the middle: 0, up to the float noise of evaluating c (1 - S(1))
    coef[:, ~piece] = 0.0  # (straddling intervals: the constant model below)
    odd = ~piece & ~((t_lo >= ramp) & (t_hi <= tf - ramp))
    if odd.any():
        ends = np.stack([cons.height_relief(t_lo[odd]), cons.height_relief(t_hi[odd])])
        low = cons.height_relief(np.clip(0.5 * tf, t_lo[odd], t_hi[odd]))
        top = ends.max(0)
        coef[0, odd] = 0.5 * (low + top)
        r[odd] = (0.5 * (top - low) + 4 * ROUND * c) * (1 + ROUND)
    return TM(coef, r)


def _trig_combo(cos: TM, sin: TM, basis: np.ndarray) -> TM:
    """The models cos * basis[:, 0] + sin * basis[:, 1] + basis[:, 2].

    cos, sin: (K, n) models; basis: (n, 3, a, b); the result is (K, n, a, b).
    """
    b0, b1, b2 = basis[:, 0], basis[:, 1], basis[:, 2]
    c = cos.c[..., None, None] * b0 + sin.c[..., None, None] * b1
    c[0] += b2
    a0, a1 = np.abs(b0), np.abs(b1)
    mag = a0 * cos.mag()[..., None, None] + a1 * sin.mag()[..., None, None]
    r = (a0 * cos.r[..., None, None] + a1 * sin.r[..., None, None]) * (1 + ROUND)
    return TM(c, r + ROUND * (mag + np.abs(b2)))


def _axis_z(x: TM, width: int = 6, at: int = 2) -> TM:
    """The (K, width) Taylor model with x (K,) in entry ``at`` and zeros elsewhere."""
    c = np.zeros(x.c.shape + (width,))
    r = np.zeros(x.r.shape + (width,))
    c[..., at], r[..., at] = x.c, x.r
    return TM(c, r)


def _vec(m: TM) -> TM:
    """(K, a, 1) -> (K, a)."""
    return TM(m.c[..., 0], m.r[..., 0])


def _col(v: TM) -> TM:
    """(K, a) -> (K, a, 1)."""
    return TM(v.c[..., None], v.r[..., None])


def _transpose(m: TM) -> TM:
    return TM(m.c.swapaxes(-1, -2), m.r.swapaxes(-1, -2))


_BIAS: dict[int, np.ndarray] = {}


def _bias_maps(bd: BatchDynamics) -> np.ndarray:
    """(n, 6, 36) G_j with v x* (I_j v) = G_j @ vec(v v^T), per body (read once per BatchDynamics)."""
    key = id(bd)
    if key not in _BIAS:
        from drakevia.model.spatial import crf as _crf

        g = np.zeros((bd.n, 6, 6, 6))
        for j in range(bd.n):
            for a, e in enumerate(np.eye(6)):
                g[j, :, a, :] = _crf(e) @ bd._inertia[j]  # G[:, a, b] = crf(e_a) I e_b
        _BIAS[key] = g.reshape(bd.n, 6, 36)
    return _BIAS[key]


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _split(m: TM) -> tuple[TM, TM]:
    """(K, 6) spatial vector -> its angular and linear (K, 3) halves."""
    return m[:, :3], m[:, 3:]


def _join(top: TM, bottom: TM) -> TM:
    return TM(np.concatenate([top.c, bottom.c], axis=-1), np.concatenate([top.r, bottom.r], axis=-1))


def _cols(*vs: TM) -> TM:
    """(K, 3) models as the columns of a (K, 3, m) model."""
    return TM(np.stack([v.c for v in vs], axis=-1), np.stack([v.r for v in vs], axis=-1))


def inverse_dynamics(bd: BatchDynamics, rel: TM, qd: TM, qdd: TM) -> tuple[TM, TM]:
    """Torques (K, n) and floor wrench (K, 6) of BatchDynamics' Newton-Euler pass on Taylor models.

    rel: (K, n, 3, 3) models of each body's axes in its parent's (R_j). BatchDynamics' motion
    transform parent -> child is X_j = [[R^T, 0], [-R^T skew(r_j), R^T]] (r_j the child origin
    in the parent, constant), so X m = [R^T w; R^T (u - r x w)] and X^T f = [R n + r x R f; R f]
    for m = [w; u], f = [n; f]: 3 x 3 products only.
    """
    kk, deg = qd.c.shape[1], qd.degree
    vel: dict[int, TM | None] = {-1: None}
    acc: dict[int, TM] = {-1: const(np.broadcast_to(bd._a_root, (kk, 6)), deg)}
    force: dict[int, TM] = {}
    rot: dict[int, TM] = {}
    skews = [_skew(r) for r in bd._r]
    bias_maps = _bias_maps(bd)
    for j in bd._order:
        p = int(bd.parent[j])
        qdj, qddj = qd[:, j], qdd[:, j]
        rot[j] = rj = rel[:, j]
        rt = _transpose(rj)
        vp = vel[p]
        aw, au = _split(acc[p])
        au = au - lin(skews[j], aw, "ab,kb->ka")
        if vp is None:
            prod = matmul(rt, _cols(aw, au))
            xa = _join(prod[..., 0], prod[..., 1])
            v = _axis_z(qdj)
            a = xa + _axis_z(qddj)
        else:  # X [v_p, a_p] in one product
            vw, vu = _split(vp)
            vu = vu - lin(skews[j], vw, "ab,kb->ka")
            prod = matmul(rt, _cols(vw, vu, aw, au))
            xv, xa = _join(prod[..., 0], prod[..., 1]), _join(prod[..., 2], prod[..., 3])
            v = xv + _axis_z(qdj)
            a = xa + lin(_CRM_Z, xv, "ab,kb->ka") * qdj[:, None] + _axis_z(qddj)
        vel[j], acc[j] = v, a
        # f = I a + v x* I v, the bias a quadratic form in v: sum_ab G[i, a, b] v_a v_b
        vv = v[:, :, None] * v[:, None, :]
        vv = TM(vv.c.reshape(deg + 1, kk, 36), vv.r.reshape(kk, 36))
        force[j] = lin(bd._inertia[j], a, "ab,kb->ka") + lin(bias_maps[j], vv, "ab,kb->ka")
    root = const(np.broadcast_to(bd._a_root @ bd._root_inertia.T, (kk, 6)), deg)
    tau_c, tau_r = np.zeros(qd.c.shape), np.zeros(qd.r.shape)
    for j in reversed(bd._order):
        p, fj = int(bd.parent[j]), force[j]
        tau_c[:, :, j], tau_r[:, j] = fj.c[:, :, 2], fj.r[:, 2]
        fn, fl = _split(fj)
        prod = matmul(rot[j], _cols(fn, fl))
        rf = prod[..., 1]
        up = _join(prod[..., 0] + lin(skews[j], rf, "ab,kb->ka"), rf)
        if p < 0:
            root = root + up
        else:
            force[p] = force[p] + up
    tau = TM(tau_c, tau_r) + qd * bd._damping + qdd * bd._reflected
    return tau, root


def world_points(bd: BatchDynamics, rel_all: TM, nodes: np.ndarray, local: np.ndarray) -> list[TM]:
    """World positions (K, 3) of each point (tree body ``nodes[i]``, position ``local[i]`` in its frame).

    rel_all: (K, n, 3, 3) models of each body's axes in its parent's.
    """
    kk, deg = rel_all.c.shape[1], rel_all.degree
    needed: set[int] = set()
    for k in nodes:
        k = int(k)
        while k >= 0 and k not in needed:
            needed.add(k)
            k = int(bd.parent[k])
    rot: dict[int, TM | None] = {-1: None}
    org: dict[int, TM | None] = {-1: None}
    for j in bd._order:
        if j not in needed:
            continue
        p = int(bd.parent[j])
        rel = rel_all[:, j]
        rp, op = rot[p], org[p]
        if rp is None or op is None:
            rot[j], org[j] = rel, const(np.broadcast_to(bd._r[j], (kk, 3)), deg)
        else:
            rot[j] = matmul(rp, rel)
            org[j] = op + lin(bd._r[j], rp, "b,kab->ka")
    out = []
    for i, k in enumerate(nodes):
        rk, ok = rot[int(k)], org[int(k)]
        if rk is None or ok is None:  # a point on the root (support foot): fixed in the world
            out.append(const(np.broadcast_to(local[i], (kk, 3)), deg))
        else:
            out.append(ok + lin(local[i], rk, "b,kab->ka"))
    return out


def enclose_rows(cons: GridConstraints, bd: BatchDynamics, points: tuple[np.ndarray, np.ndarray],
                 seg_coef: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray, degree: int) -> RowEnclosures:
    """Enclosures (K, r) of every row of ``cons.evaluate`` over each interval [t_lo[k], t_hi[k]].

    points: ``bd._groups(cons._points)``, the tree body and local position of each point row.
    """
    q, qd, qdd = joint_models(seg_coef, cons.param.basis.breaks, t_lo, t_hi, degree)  # type: ignore[attr-defined]
    cos, sin = q.cos_sin()
    rel = _trig_combo(cos, sin, bd._rbasis.reshape(bd.n, 3, 3, 3))  # (K, n, 3, 3): all bodies at once
    tau, wrench = inverse_dynamics(bd, rel, qd, qdd)
    inv_fz = wrench[:, 5].reciprocal()
    zmp = [-(wrench[:, 1] * inv_fz), wrench[:, 0] * inv_fz]
    nodes, local = points
    pts = world_points(bd, rel, nodes, local)
    rows = [tau, *zmp, wrench[:, 5]]
    relief = relief_models(cons, t_lo, t_hi, degree)
    rows += [pts[i][:, 2] if relief is None else pts[i][:, 2] + relief for i in range(cons.n_height)]
    base = cons.n_height
    for i in range(len(cons.pairs)):
        rows.append((pts[base + 2 * i][:, 1] - pts[base + 2 * i + 1][:, 1]) * float(cons.side))
    return RowEnclosures(rows, q)
