"""Enclosures of the foot-ball rows (``ball_distance_m``, drakevia.planning.ball_rows) over intervals.

The row is phi(x_b) - R before the impact time t_via and the constant ``OFF_M`` from
t_via on, with phi the signed distance from the sole box (centre c, half extents h, in
the kicking sole frame F) to the ball centre x_b expressed in F (drakevia.ball.sdf).

Over an interval, Taylor models of the four points that the grid evaluator tracks on F
(its origin o and o + s e_i) give models of F's world axes e_i = (p_i - o) / s and so of
d = x_b - c with x_b,i = e_i . (b - o): smooth polynomials in tau plus remainders.
Their enclosures [l_i, u_i] bound a_i = |d_i| - h_i between
a_lo,i = mig[l_i, u_i] - h_i and a_hi,i = max(|l_i|, |u_i|) - h_i (mig: the smallest |.|
on the interval, 0 when it holds 0). The box's signed distance is

    phi(a) = |max(a, 0)| + min(max_i a_i, 0),

(outside: the length of the positive parts, i.e. the face, edge or corner distance;
inside: minus the depth below the nearest face), a function nondecreasing in every a_i:
both terms are. Hence phi(a_lo) <= phi <= phi(a_hi) over the whole interval, whatever
feature is nearest at each t: a rigorous enclosure of the box-sphere distance. The
same bounds at tau = 0 (the interval's midpoint) give values the row provably reaches.
The few float operations of phi, and the subtraction of R, are covered by widening
outward with ROUND times the magnitudes involved (far more than their rounding error).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from drakevia.certify.taylor import _UP, ROUND, TM

if TYPE_CHECKING:
    from drakevia.planning.ball_rows import BallClearance

__all__ = ["ball_enclosure", "box_distance_bounds"]


def box_distance_bounds(lo: np.ndarray, hi: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds of the box signed distance phi over points with d in [lo, hi] (..., 3).

    d: the point minus the box centre in the box axes; half: (3,) half extents.
    """
    mag = np.maximum(np.abs(lo), np.abs(hi))
    mig = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    err = ROUND * (mag + half).sum(-1)  # covers the rounding of the few operations below

    def phi(a: np.ndarray) -> np.ndarray:
        return np.sqrt((np.maximum(a, 0.0) ** 2).sum(-1)) + np.minimum(a.max(-1), 0.0)

    return phi(mig - half) - err, phi(mag - half) + err


def ball_enclosure(ball: BallClearance, frame_points: list[TM], t_lo: np.ndarray,
                   t_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lo, hi, reach_lo, reach_hi), each (K, 1), of the foot-ball row over each [t_lo, t_hi].

    frame_points: the models (K, 3) of the box frame's four tracked points (``ball.points()``).
    ``lo``/``hi`` enclose the row over the interval; it provably reaches a value <= ``reach_lo``
    and one >= ``reach_hi`` (at the interval's midpoint).
    """
    from drakevia.planning.ball_rows import OFF_M

    o, s = frame_points[0], float(ball.scale_m)
    w = -o + np.asarray(ball.centre_m, dtype=float)  # b - o, (K, 3)
    comps = []
    for i in range(3):
        prod = (frame_points[1 + i] - o) * w  # s e_i * (b - o), entrywise
        comps.append(prod[:, 0] + prod[:, 1] + prod[:, 2])
    d_c = np.stack([m.c for m in comps], axis=-1) / s
    d_r = np.stack([m.r for m in comps], axis=-1) / s * _UP
    d = TM(d_c, d_r + ROUND * np.abs(d_c).sum(0)) + (-np.asarray(ball.box.centre_m, dtype=float))
    half = np.asarray(ball.box.half_extents_m, dtype=float)
    dlo, dhi = d.bounds()
    phi_lo, phi_hi = box_distance_bounds(dlo, dhi, half)
    pad0 = d.r * _UP + ROUND * d.pmag()  # d at tau = 0 lies in c_0 +- pad0
    mid_lo, mid_hi = box_distance_bounds(d.c[0] - pad0, d.c[0] + pad0, half)
    radius, t_via = float(ball.radius_m), float(ball.t_via_s)

    def less_r(v: np.ndarray, sign: float) -> np.ndarray:  # v - R, rounded outward (sign -1: down)
        out = v - radius
        return out + sign * ROUND * (np.abs(out) + radius)

    on, off = t_lo < t_via, t_hi >= t_via  # the row is on for t < t_via, OFF_M from t_via on
    lo = np.where(on, np.where(off, np.minimum(less_r(phi_lo, -1.0), OFF_M), less_r(phi_lo, -1.0)), OFF_M)
    hi = np.where(on, np.where(off, np.maximum(less_r(phi_hi, 1.0), OFF_M), less_r(phi_hi, 1.0)), OFF_M)
    mid_on = 0.5 * (t_lo + t_hi) < t_via
    reach_lo = np.where(mid_on, less_r(mid_hi, 1.0), OFF_M)
    reach_hi = np.where(mid_on, less_r(mid_lo, -1.0), OFF_M)
    return lo[:, None], hi[:, None], reach_lo[:, None], reach_hi[:, None]
