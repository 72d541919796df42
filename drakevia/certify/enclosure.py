"""Enclosures of every constraint row of a GridConstraints over K time intervals at once.

The joint trajectories are piecewise quintics, so over an interval [t_lo, t_hi]
inside one segment q, qdot and qddot are exact polynomials in tau in [-1, 1]; they
become degree-D Taylor models (drakevia.certify.taylor) whose remainders hold the
truncated terms. These are propagated through the same recursive Newton-Euler
algorithm and forward kinematics as ``BatchDynamics`` (drakevia.model.batch_dynamics;
its tree, frames and inertias are read through its public ``tree`` view), with the K
intervals as a numpy axis and Python loops over bodies only (drakevia.certify.dynamics).
The floor wrench, the ZMP quotient, the sole-corner and toe heights and the leg clearances follow as in
``GridConstraints.evaluate``. The result is, per interval and row, an interval
that contains the row's value at every t of the interval.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from drakevia.certify.ball import ball_enclosure
from drakevia.certify.dynamics import inverse_dynamics, world_points
from drakevia.certify.taylor import ROUND, TM
from drakevia.certify.taylor_compiled import cos_sin as compiled_cos_sin
from drakevia.certify.taylor_compiled import joint_models as compiled_joint_models
from drakevia.certify.taylor_compiled import ranges as compiled_ranges
from drakevia.certify.taylor_compiled import reciprocal as compiled_reciprocal

if TYPE_CHECKING:
    from drakevia.model.batch_dynamics import BatchDynamics
    from drakevia.planning.constraints import GridConstraints

__all__ = ["RowEnclosures", "enclose_rows", "joint_models"]


class RowEnclosures:
    """Per-interval enclosures and reaches of the rows (K, r) and of the joint angles (K, n).

    ``lo``/``hi`` enclose the row over the interval; the row provably reaches a value
    >= ``reach_hi`` and one <= ``reach_lo`` inside it (so these bound the true extremes
    from the inside). ``q_*`` are the same for the joint angles. ``extra``: (lo, hi, reach_lo,
    reach_hi) of rows enclosed otherwise than by a Taylor model (the foot-ball distance), appended.
    """

    def __init__(self, rows: list[TM], q: TM, extra: tuple[np.ndarray, ...] | None = None) -> None:
        kk = q.r.shape[0]
        c = np.concatenate([m.c.reshape(m.c.shape[0], kk, -1) for m in rows], axis=-1)
        r = np.concatenate([m.r.reshape(kk, -1) for m in rows], axis=-1)
        plo, phi, pad = _ranges(TM(c, r))
        self.lo, self.hi = plo - pad, phi + pad
        self.reach_lo, self.reach_hi = plo + pad, phi - pad
        if extra is not None:
            self.lo, self.hi, self.reach_lo, self.reach_hi = (
                np.hstack([a, b]) for a, b in zip((self.lo, self.hi, self.reach_lo, self.reach_hi), extra))
        qlo, qhi, qpad = _ranges(q)
        self.q_lo, self.q_hi = qlo - qpad, qhi + qpad
        self.q_reach_lo, self.q_reach_hi = qlo + qpad, qhi - qpad

    _FIELDS = ("lo", "hi", "reach_lo", "reach_hi", "q_lo", "q_hi", "q_reach_lo", "q_reach_hi")

    @classmethod
    def merged(cls, mask: np.ndarray, where: RowEnclosures, other: RowEnclosures) -> RowEnclosures:
        """The enclosures of len(mask) intervals: ``where``'s at mask, ``other``'s elsewhere (in order)."""
        out = cls.__new__(cls)
        for name in cls._FIELDS:
            a, b = getattr(where, name), getattr(other, name)
            full = np.empty((len(mask), a.shape[1]))
            full[mask], full[~mask] = a, b
            setattr(out, name, full)
        return out


def joint_models(seg_coef: np.ndarray, breaks: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray,
                 degree: int) -> list[TM]:
    """Taylor models (K, n) of q, qdot, qddot over each [t_lo, t_hi] (inside one segment).

    seg_coef: (S, n, 6) local coefficients per segment in x = (t - t_j) / h_j in [0, 1].
    The interval is widened by a few ulp so that the union of the intervals, as
    rounded, still covers [0, tf]. In C (taylor_compiled) when built, outside ``passes.numpy_passes()``.
    """
    found = compiled_joint_models(seg_coef, breaks, t_lo, t_hi, degree)
    if found is not None:
        return found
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


def _ranges(m: TM) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``m.ranges()``, in C (taylor_compiled) when built, outside ``passes.numpy_passes()``."""
    found = compiled_ranges(m)
    return m.ranges() if found is None else found


def _cos_sin(q: TM) -> tuple[TM, TM]:
    """``q.cos_sin()``, in C when built, outside ``passes.numpy_passes()``."""
    found = compiled_cos_sin(q)
    return q.cos_sin() if found is None else found


def _reciprocal(m: TM) -> TM:
    """``m.reciprocal()``, in C when built, outside ``passes.numpy_passes()``."""
    found = compiled_reciprocal(m)
    return m.reciprocal() if found is None else found


def _coordinate(points: list[TM], axis: int) -> TM:
    """The models (K, len(points)) of one coordinate of each point model (K, 3)."""
    return TM(np.stack([m.c[..., axis] for m in points], -1), np.stack([m.r[..., axis] for m in points], -1))


def relief_breaks(cons: GridConstraints) -> np.ndarray:
    """Times where the foot-height rows' relief (``GridConstraints.height_relief``) changes polynomial."""
    ramps = cons.relief_ramps()  # on the whole motion's clock, given in these rows' (a re-plan's piece)
    breaks = np.unique([t for a, d, length, rest, _ in ramps for t in (a - d * rest, a, a + d * length)])
    return breaks[(breaks > 0.0) & (breaks < cons.tf)] if ramps else np.zeros(0)


def relief_models(cons: GridConstraints, t_lo: np.ndarray, t_hi: np.ndarray, degree: int) -> TM | None:
    """(K,) models of the relief D (1 - S(u)), u = direction (t - anchor) / length on each ramp of
    ``cons.relief_ramps()`` (``drakevia.planning.clearance``; D its depth), S the septic smoothstep,
    and D on its rest, over intervals that do not straddle ``relief_breaks`` (None when c = 0).

    On a ramp the relief is a polynomial of degree 7 in t (0 between the ramps), so its
    model is exact up to the truncated terms, which go to the remainder. An interval that
    straddles a break (never made by ``certify``) gets the relief's range as a constant model
    (no ramp's anchor, where the relief peaks, is inside such an interval: its maximum is at an
    end, and its minimum at least 0).
    """
    c = cons.limits.foot_clearance_m
    ramps = cons.relief_ramps()
    if c == 0.0 or not ramps:
        return None
    unit = np.array([1.0, 0, 0, 0, -35.0, 84.0, -70.0, 20.0])  # 1 - S(u) in powers of u
    mid, half = 0.5 * (t_lo + t_hi), 0.5 * (t_hi - t_lo)
    L, keep = len(unit), degree + 1
    binom = np.array([[float(math.comb(i, k)) if i >= k else 0.0 for i in range(L)] for k in range(L)])
    coef, r = np.zeros((keep, len(t_lo))), np.full(len(t_lo), 4 * ROUND * c)  # between ramps: 0 (+ noise)
    covered = np.zeros(len(t_lo), bool)
    for anchor, direction, length, rest, depth in ramps:
        p = depth * unit  # D (1 - S(u))
        lo, hi = sorted((anchor, anchor - direction * rest))
        resting = (t_lo >= lo) & (t_hi <= hi) & ~covered & (rest > 0)
        coef[0, resting], r[resting] = depth, 4 * ROUND * c  # the rest: the constant D
        covered |= resting
        lo, hi = sorted((anchor, anchor + direction * length))
        piece = (t_lo >= lo) & (t_hi <= hi) & ~covered
        if not piece.any():
            continue
        covered |= piece
        um = direction * (mid[piece] - anchor) / length  # u = um + direction wu tau
        wu = (half[piece] / length) * (1 + 8 * ROUND) + 8 * ROUND
        powers = um[:, None, None] ** np.maximum(np.arange(L)[None, None, :] - np.arange(L)[None, :, None], 0)
        b = np.einsum("kli,i->lk", binom[None] * powers * (wu[:, None] ** np.arange(L))[:, :, None], p)
        b = b * direction ** np.arange(L)[:, None]
        absum = (np.abs(p)[None, :] * ((np.abs(um) + wu)[:, None] ** np.arange(L))).sum(-1)
        coef[:, piece] = b[:keep]
        r[piece] = np.abs(b[keep:]).sum(0) + 4 * ROUND * absum
    breaks = relief_breaks(cons)
    odd = ~covered & np.array([bool(np.any((breaks > a) & (breaks < b))) for a, b in zip(t_lo, t_hi)])
    if odd.any():
        top = np.stack([cons.height_relief(t_lo[odd]), cons.height_relief(t_hi[odd])]).max(0)
        coef[:, odd] = 0.0
        coef[0, odd] = 0.5 * top
        r[odd] = (0.5 * top + 4 * ROUND * c) * (1 + ROUND)
    return TM(coef, r)


def dynamics_rows(cons: GridConstraints) -> int:
    """How many leading rows of ``cons.evaluate`` come from the dynamics (torques, ZMP, normal force)."""
    return cons.n + 3


def dynamics_columns(cons: GridConstraints) -> np.ndarray:
    """Every row of ``cons.evaluate`` that comes from the dynamics: the leading ones and, with
    ``limits.torsion_coefficient_m``, the support foot's torsion row after the clearances."""
    torsion = [torsion_column(cons)] if getattr(cons, "torsion", False) else []
    return np.array(list(range(dynamics_rows(cons))) + torsion, dtype=int)


def torsion_column(cons: GridConstraints) -> int:
    """The torsion row's index: after the torques, ZMP, force, heights and clearances."""
    return dynamics_rows(cons) + cons.n_height + len(cons.pairs)


def enclose_rows(cons: GridConstraints, bd: BatchDynamics, points: tuple[np.ndarray, np.ndarray],
                 seg_coef: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray, degree: int,
                 dynamics: bool = True) -> RowEnclosures:
    """Enclosures (K, r) of every row of ``cons.evaluate`` over each interval [t_lo[k], t_hi[k]].

    points: ``bd._groups(cons._points)``, the tree body and local position of each point row.
    dynamics: False skips the Newton-Euler pass: the dynamics rows (``dynamics_rows``) are then
    unbounded ([-inf, inf], reaching nothing), for intervals where only kinematic rows need a bound.
    """
    q, qd, qdd = joint_models(seg_coef, cons.param.basis.breaks, t_lo, t_hi, degree)  # type: ignore[attr-defined]
    tree = bd.tree
    cos, sin = _cos_sin(q)  # the passes make the rotations and transforms trig_combo(cos, sin, basis) of them
    torsion = None
    if dynamics:
        tau, wrench = inverse_dynamics(tree, (cos, sin), qd, qdd)
        inv_fz = _reciprocal(wrench[:, 5])
        zmp_x, zmp_y = -(wrench[:, 1] * inv_fz), wrench[:, 0] * inv_fz
        rows = [tau, zmp_x, zmp_y, wrench[:, 5]]
        if getattr(cons, "torsion", False):  # (n_z - (p_x f_y - p_y f_x)) / f_z, as planning.torsion_rows
            torsion = (wrench[:, 2] - (zmp_x * wrench[:, 4] - zmp_y * wrench[:, 3])) * inv_fz
    else:
        shape = (len(t_lo), dynamics_rows(cons))
        rows = [TM(np.zeros((degree + 1, *shape)), np.full(shape, np.inf))]
        if getattr(cons, "torsion", False):  # unbounded, reaching nothing, like the rows above
            torsion = TM(np.zeros((degree + 1, len(t_lo))), np.full(len(t_lo), np.inf))
    nodes, local = points
    pts = world_points(tree, (cos, sin), nodes, local)
    relief = relief_models(cons, t_lo, t_hi, degree)
    base, pairs = cons.n_height, len(cons.pairs)
    if base:  # all heights in one model (K, n_height): the same operation on every entry, one numpy call
        heights = _coordinate(pts[:base], 2)
        rows.append(heights if relief is None else heights + TM(relief.c[..., None], relief.r[..., None]))
    if pairs:
        ends = base + 2 * pairs
        left, right = _coordinate(pts[base:ends:2], 1), _coordinate(pts[base + 1:ends:2], 1)
        rows.append((left - right) * float(cons.side))
    if torsion is not None:
        rows.append(torsion)
    extra, ball = None, getattr(cons, "ball", None)
    if ball is not None:  # the foot-ball row: its four frame points come last (GridConstraints)
        base += 2 * len(cons.pairs)
        extra = ball_enclosure(ball, pts[base:base + 4], t_lo, t_hi)
    return RowEnclosures(rows, q, extra)
