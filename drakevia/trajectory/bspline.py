"""The B-spline parameterisation of the kick (the baseline of the paper's Discussion): basis and trajectory.

Each joint is a clamped B-spline of ``order`` (default 6, degree 5) with
``n_control`` control points and uniform interior knots on [0, tf] (s, rad).
The first three and last three control points (``FIXED_PER_END``) are the
standing start and end angles, so q, qdot and qddot match the via-point
trajectory's boundary conditions (clamped knots: q(0) = c_0, qdot(0) ~ c_1 - c_0,
qddot(0) ~ c_0, c_1, c_2).

:class:`BsplineBasis` maps a joint's control points linearly to q^(d)(t) and
gives the exact jerk Gram matrix; :class:`SplineTrajectory` is n joint splines
on one basis, with the exact Eq. A1 cost and exact extrema per knot span;
:func:`peak_abs_jerk` is the largest |q'''| of either parameterisation. The
planning problem over the free control points is ``drakevia.baselines.bspline``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.errors import InputError
from drakevia.trajectory.base import Extrema
from drakevia.trajectory.polynomials import critical_points_unit, falling, horner

if TYPE_CHECKING:
    from drakevia.trajectory.base import JointTrajectory

__all__ = ["BsplineBasis", "SplineTrajectory", "peak_abs_jerk"]

FIXED_PER_END = 3  # control points fixed at each end: position, zero velocity, zero acceleration


@dataclass(frozen=True)
class BsplineBasis:
    """Clamped uniform B-spline basis on [0, tf] s.

    Attributes:
        tf: duration in s (> 0).
        n_control: number of control points N per joint (>= 7, so at least one is free).
        order: spline order k (degree k - 1), 4..6.
    """

    tf: float
    n_control: int = 10
    order: int = 6

    def __post_init__(self) -> None:
        if not (np.isfinite(self.tf) and self.tf > 0):
            raise InputError("tf_s", self.tf, "a finite duration > 0 s")
        if not (4 <= int(self.order) <= 6):
            raise InputError("order", self.order, "a spline order in 4..6 (degree 3..5)")
        if not (2 * FIXED_PER_END + 1 <= int(self.n_control) <= 60):
            raise InputError("control_points", self.n_control, "a number of control points in 7..60")
        object.__setattr__(self, "tf", float(self.tf))

    @property
    def n_free(self) -> int:
        """Free control points per joint, N - 6."""
        return self.n_control - 2 * FIXED_PER_END

    @cached_property
    def breaks(self) -> np.ndarray:
        """Distinct knots [0, ..., tf] (s): the span boundaries, (N - order + 2,)."""
        return np.linspace(0.0, self.tf, self.n_control - self.order + 2)

    @cached_property
    def knots(self) -> np.ndarray:
        """Full clamped knot vector (N + order,) in s."""
        k = self.order
        return np.concatenate([np.zeros(k - 1), self.breaks, np.full(k - 1, self.tf)])

    @cached_property
    def _seg(self) -> np.ndarray:
        """(S, order, N): local coefficients in x = (t - t_s)/h_s of every basis function on span s,
        by the Cox-de Boor recursion carried out on polynomials in x."""
        k, knots, n_spans = self.order, self.knots, len(self.breaks) - 1
        out = np.zeros((n_spans, k, self.n_control))
        for s in range(n_spans):
            ts, h, span = self.breaks[s], self.breaks[s + 1] - self.breaks[s], k - 1 + s
            basis = {span: np.array([1.0])}  # degree 0: only N_span is nonzero here
            for p in range(1, k):
                nxt = {}
                for i in range(span - p, span + 1):
                    poly = np.zeros(p + 1)
                    if i in basis and knots[i + p] > knots[i]:
                        lin = np.array([ts - knots[i], h]) / (knots[i + p] - knots[i])
                        poly[: p + 1] += np.convolve(lin, basis[i])
                    if i + 1 in basis and knots[i + p + 1] > knots[i + 1]:
                        lin = np.array([knots[i + p + 1] - ts, -h]) / (knots[i + p + 1] - knots[i + 1])
                        poly[: p + 1] += np.convolve(lin, basis[i + 1])
                    nxt[i] = poly
                basis = nxt
            for i, poly in basis.items():
                out[s, :, i] = poly
        out.setflags(write=False)
        return out

    def span_index(self, t: np.ndarray) -> np.ndarray:
        """Knot span holding each time (tf in the last), (K,)."""
        return np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, len(self.breaks) - 2)

    def maps(self, t: Any, derivative: int = 0) -> np.ndarray:
        """(K, N): row k applied to a joint's control points gives d^derivative q / dt^derivative at t[k]."""
        if not (0 <= int(derivative) < self.order):
            raise InputError("derivative", derivative, f"an integer in 0..{self.order - 1}")
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.tf)
        j = self.span_index(t)
        h = np.diff(self.breaks)[j][:, None]
        x = ((t - self.breaks[j]) / h[:, 0])[:, None]
        k = np.arange(self.order)[None, :]
        d = int(derivative)
        basis = falling(k, d) * x ** np.maximum(k - d, 0) / h ** d
        return np.einsum("Kk,Kkc->Kc", basis, self._seg[j])

    def jerk_gram(self) -> np.ndarray:
        """(N, N) G with 1/2 c' G c = Eq. A1 cost of one joint with control points c.

        Exact (Gauss-Legendre).
        """
        nodes, weights = np.polynomial.legendre.leggauss(self.order)
        gram = np.zeros((self.n_control, self.n_control))
        for a, b in zip(self.breaks[:-1], self.breaks[1:]):
            w3 = self.maps((a + b) / 2 + (b - a) / 2 * nodes, 3)
            gram += (w3.T * (weights * (b - a) / 2)) @ w3
        return gram


@dataclass(frozen=True, eq=False)
class SplineTrajectory:
    """n joint B-splines sharing one basis; ``control`` is (n, N) in rad."""

    basis: BsplineBasis
    control: np.ndarray

    @property
    def tf(self) -> float:
        """Duration in s."""
        return self.basis.tf

    def value(self, t: Any, derivative: int = 0) -> np.ndarray:
        """(K, n) d^derivative q / dt^derivative (rad/s^derivative) at times t (s)."""
        return self.basis.maps(t, derivative) @ self.control.T

    def jerk_cost(self) -> np.ndarray:
        """Exact Eq. A1 cost 1/2 int q'''^2 dt per joint, (n,) rad^2/s^5."""
        return 0.5 * np.einsum("jc,cd,jd->j", self.control, self.basis.jerk_gram(), self.control)

    def extrema(self, derivative: int = 0) -> Extrema:
        """Exact min and max over [0, tf] of q^(derivative) per joint.

        Candidates are the span ends and the interior critical points.
        """
        k0 = self.basis.order
        d = int(derivative)
        if not (0 <= d <= k0 - 3):
            raise InputError("derivative", derivative, f"an integer in 0..{k0 - 3}")
        h = np.diff(self.basis.breaks)
        c = np.einsum("skc,nc->snk", self.basis._seg, self.control)  # (S, n, order) in x
        k = np.arange(k0 - d)
        p = c[..., d:] * falling(k + d, d) / h[:, None, None] ** d
        x = critical_points_unit(p[..., 1:] * k[1:])
        S, n = c.shape[:2]
        x = np.concatenate([np.zeros((S, n, 1)), np.ones((S, n, 1)), x], axis=-1)
        vals = horner(p, x).transpose(1, 0, 2).reshape(n, -1)
        times = (self.basis.breaks[:-1, None, None] + h[:, None, None] * x).transpose(1, 0, 2).reshape(n, -1)
        imax, imin, rows = vals.argmax(1), vals.argmin(1), np.arange(n)
        return Extrema(t_min_s=times[rows, imin], min=vals[rows, imin], t_max_s=times[rows, imax],
                       max=vals[rows, imax])

    def to_drake(self) -> Any:
        """The same spline as a ``pydrake.trajectories.BsplineTrajectory`` (n x 1 values)."""
        from pydrake.math import BsplineBasis as DrakeBasis
        from pydrake.trajectories import BsplineTrajectory

        basis = DrakeBasis(self.basis.order, list(self.basis.knots))
        return BsplineTrajectory(basis, [c.reshape(-1, 1) for c in self.control.T])


def peak_abs_jerk(trajectory: JointTrajectory, breaks: np.ndarray) -> float:
    """Largest |q'''| (rad/s^3) over all joints and times of a trajectory whose jerk is quadratic
    between ``breaks`` (both parameterisations): exact vertex of the quadratic through 3 interior samples."""
    a, b = np.asarray(breaks[:-1]), np.asarray(breaks[1:])
    xs = np.array([0.25, 0.5, 0.75])
    t = (a[:, None] + (b - a)[:, None] * xs[None, :]).ravel()
    jerk = trajectory.value(t, 3).reshape(len(a), 3, -1)  # (S, 3, n)
    vander = np.vander(xs, 3, increasing=True)
    coef = np.einsum("ik,skn->sni", np.linalg.inv(vander), jerk)  # (S, n, 3) ascending in x
    vertex = np.clip(-coef[..., 1] / np.where(coef[..., 2] == 0, np.inf, 2 * coef[..., 2]), 0.0, 1.0)
    cand = np.stack([np.zeros_like(vertex), np.ones_like(vertex), vertex], axis=-1)
    return float(np.abs(horner(coef, cand)).max())
