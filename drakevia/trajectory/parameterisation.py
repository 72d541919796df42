"""The parameterisation seam: how the decision vector X becomes joint trajectories.

Every parameterisation here is linear and shares one basis across joints: with
``p`` parameters per joint, X (length ``p * n``) is read as a (p, n) array whose
column j belongs to joint j, and for every derivative order d

    q^(d)(t) = fixed_d(t) + W_d(t) @ X.reshape(p, n),

with ``fixed_d`` (K, n) carrying the boundary conditions that X does not hold and
``W_d`` (K, p) the basis weights. Everything that the constraints, the program and
the SIP loop need (joint values, linear joint rows, the chain rule from
[q, qdot, qddot] to X, the jerk quadratic, the impact state and the masks that
Eq. 10 frees) follows from those two maps, so it is written once in
:class:`LinearParameterisation`. :class:`ViaPointParameterisation` is the paper's
(Eq. 3; X = [theta_1, thetadot_1, ..., theta_m, thetadot_m]) and
:class:`BsplineParameterisation` the clamped B-spline baseline (X = the control
points that the standing start and end do not fix).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from drakevia.errors import InputError
from drakevia.trajectory.base import JointTrajectory
from drakevia.trajectory.bspline import FIXED_PER_END, BsplineBasis, SplineTrajectory
from drakevia.trajectory.minjerk import MinJerkBasis, ViaPointTrajectory

__all__ = ["BsplineParameterisation", "JointTrajectory", "LinearParameterisation", "Parameterisation",
           "ViaPointParameterisation"]


@runtime_checkable
class Parameterisation(Protocol):
    """The layout of X and its linear maps to joint trajectories."""

    n: int
    p: int
    tf: float
    start_q: np.ndarray
    end_q: np.ndarray
    impact_time_s: float

    @property
    def n_x(self) -> int:
        """Length of X, ``p * n``."""
        ...

    def maps(self, t: np.ndarray, derivative: int) -> tuple[np.ndarray, np.ndarray]:
        """``(fixed_d, W_d)``: (K, n) and (K, p) with q^(d)(t) = fixed_d + W_d @ X.reshape(p, n)."""
        ...

    def values(self, x: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """q^(d) of every joint on times ``t``: (K, n)."""
        ...

    def joint_rows(self, t: np.ndarray, joints: np.ndarray | None = None,
                   derivative: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (or their ``derivative``) as A @ X + c (see ``LinearParameterisation.joint_rows``)."""
        ...

    def chain(self, js: np.ndarray, t: np.ndarray) -> np.ndarray:
        """d/dX (K, r, len(X)) from d/d[q, qdot, qddot] (K, r, 3n)."""
        ...

    def trajectory(self, x: np.ndarray) -> JointTrajectory:
        """The exact joint trajectory for parameters X."""
        ...

    def jerk_quadratic(self) -> tuple[np.ndarray, np.ndarray]:
        """Total Eq. A1 jerk as X'HX/2 + g'X + const: ``(H, g)``."""
        ...

    def impact_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (rad) and rates (rad/s) at the impact time for parameters X."""
        ...

    def replan_mask(self, free_angles: bool = False) -> np.ndarray:
        """Boolean (n_x,) mask of the entries of X that a re-plan may change (Eq. 10)."""
        ...

    def impact_angle_mask(self) -> np.ndarray:
        """Boolean (n_x,) mask of the entries of X that move the joint angles at the impact time."""
        ...


class LinearParameterisation:
    """What every shared-basis linear parameterisation computes from ``maps``."""

    n: int
    p: int
    tf: float
    start_q: np.ndarray
    end_q: np.ndarray
    impact_time_s: float

    @property
    def n_x(self) -> int:
        """Length of X."""
        return self.p * self.n

    def maps(self, t: np.ndarray, derivative: int) -> tuple[np.ndarray, np.ndarray]:
        """(fixed (K, n), W (K, p)) with q^(d)(t) = fixed + W @ X.reshape(p, n)."""
        raise NotImplementedError

    def values(self, x: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """q^(d) of every joint on times ``t``: (K, n)."""
        fixed, w = self.maps(np.asarray(t, float), derivative)
        return fixed + w @ np.reshape(np.asarray(x, float), (self.p, self.n))

    def joint_rows(self, t: np.ndarray, joints: np.ndarray | None = None,
                   derivative: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles as A @ X + c (rows of A, entries of c); their ``derivative``-th time
        derivative (1: rates, rad/s) with ``derivative``.

        With ``joints`` None: every joint at every time, rows ordered (k, j),
        A (K*n, len(X)). Otherwise one row per pair (t[k], joints[k]).
        """
        fixed, w = self.maps(np.asarray(t, float), derivative)
        k_count, n = len(fixed), self.n
        if joints is None:
            a = np.zeros((k_count, n, self.p, n))
            idx = np.arange(n)
            a[:, idx, :, idx] = w[None]  # a[k, j, s, j] = w[k, s]
            return a.reshape(k_count * n, self.n_x), fixed.reshape(-1)
        joints = np.asarray(joints, dtype=int)
        a = np.zeros((k_count, self.p, n))
        a[np.arange(k_count), :, joints] = w
        return a.reshape(k_count, self.n_x), fixed[np.arange(k_count), joints]

    def chain(self, js: np.ndarray, t: np.ndarray) -> np.ndarray:
        """d/dX (K, r, len(X)) from d/d[q, qdot, qddot] (K, r, 3n): sum_d J_d[k, r, j] W_d[k, s]."""
        n, k_count = self.n, len(t)
        out = np.zeros((k_count, js.shape[1], self.p, n))
        for d in range(3):
            _, w = self.maps(t, d)
            out += np.einsum("krj,ks->krsj", js[:, :, d * n:(d + 1) * n], w)
        return out.reshape(k_count, js.shape[1], self.n_x)

    def state_maps(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q_fixed (n,), Wq (p,), qd_fixed (n,), Wqd (p,)) at one time."""
        fq, wq = self.maps(np.array([t_s]), 0)
        fv, wv = self.maps(np.array([t_s]), 1)
        return fq[0], wq[0], fv[0], wv[0]

    def impact_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, qdot) at the impact time; works on float and AutoDiffXd arrays."""
        fq, wq, fv, wv = self.state_maps(self.impact_time_s)
        ctrl = np.reshape(x, (self.p, self.n))
        return fq + wq @ ctrl, fv + wv @ ctrl

    def replan_mask(self, free_angles: bool = False) -> np.ndarray:
        """The entries of X that a re-plan re-optimises (Eq. 10); every one by default."""
        return np.ones(self.n_x, bool)

    def impact_angle_mask(self) -> np.ndarray:
        """The entries of X that move the joint angles at the impact time."""
        _, wq, _, _ = self.state_maps(self.impact_time_s)
        return np.repeat(wq != 0, self.n)


class ViaPointParameterisation(LinearParameterisation):
    """The paper's Eq. 3: X = [theta_1 (n), thetadot_1 (n), ..., theta_m, thetadot_m] (rad, rad/s).

    Args:
        basis: the via-point times and tf.
        start_q, end_q: the boundary postures (rad); the boundary velocities and
            accelerations are ``start_qd``/``start_qdd`` (zero: from rest) and zero at tf.
        impact_index: which via-point is the impact.
    """

    def __init__(self, basis: MinJerkBasis, start_q: np.ndarray, end_q: np.ndarray, impact_index: int = 0,
                 start_qd: np.ndarray | None = None, start_qdd: np.ndarray | None = None) -> None:
        self.basis = basis
        self.n, self.m, self.p = len(start_q), basis.m, 2 * basis.m
        self.tf = basis.tf
        if not 0 <= impact_index < self.m:
            raise InputError("impact_index", impact_index, f"an index in 0..{self.m - 1}")
        self.impact_index = impact_index
        self.impact_time_s = float(basis.via_times[impact_index])
        self.start_q, self.end_q = np.asarray(start_q, float), np.asarray(end_q, float)
        self.boundary = np.zeros((self.n, 6))
        self.boundary[:, 0], self.boundary[:, 3] = self.start_q, self.end_q
        if start_qd is not None:
            self.boundary[:, 1] = start_qd
        if start_qdd is not None:
            self.boundary[:, 2] = start_qdd

    def maps(self, t: np.ndarray, derivative: int) -> tuple[np.ndarray, np.ndarray]:
        """``(fixed_d, W_d)``: the boundary conditions' part (K, n) and the via-point weights (K, 2m)."""
        return self.maps_stack(t, (derivative,))[0]

    def maps_stack(self, t: np.ndarray, derivatives: tuple[int, ...]) -> list[tuple[np.ndarray, np.ndarray]]:
        """``[maps(t, d) for d in derivatives]`` from one pass of the basis (``MinJerkBasis.maps_stack``)."""
        return [(w[:, :6] @ self.boundary.T, w[:, 6:])
                for w in self.basis.maps_stack(np.asarray(t, float), derivatives)]

    def values(self, x: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """q^(d) of every joint on times ``t``: (K, n).

        Summed per (via-point, angle/velocity) pair, the order of release 0.1: the air
        kicks' optima are flat enough that a different rounding of this sum moves
        SNOPT's stopping point by up to 6e-4 m/s in V (all within its tolerances).
        """
        fixed, w = self.maps(np.asarray(t, float), derivative)
        via = np.asarray(x, dtype=float).reshape(self.m, 2, self.n)
        return fixed + np.einsum("kic,icj->kj", w.reshape(len(fixed), self.m, 2), via)

    def conditions(self, x: np.ndarray) -> np.ndarray:
        """(n, 6 + 2m) condition vectors of every joint for parameters X."""
        via = np.asarray(x, dtype=float).reshape(self.m, 2, self.n)
        return np.hstack([self.boundary, via.transpose(2, 0, 1).reshape(self.n, 2 * self.m)])

    def trajectory(self, x: np.ndarray) -> ViaPointTrajectory:
        """The exact minimum-jerk trajectory (Eq. 3) through the via points X."""
        return ViaPointTrajectory(self.basis, self.conditions(x))

    def angle_slice(self, i: int) -> slice:
        """The entries of X holding via-point i's angles theta_i."""
        return slice(2 * self.n * i, 2 * self.n * i + self.n)

    def velocity_slice(self, i: int) -> slice:
        """The entries of X holding via-point i's velocities thetadot_i."""
        return slice(2 * self.n * i + self.n, 2 * self.n * (i + 1))

    def impact_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(theta, thetadot) of the impact via-point: entries of X, exactly."""
        return x[self.angle_slice(self.impact_index)], x[self.velocity_slice(self.impact_index)]

    def impact_angle_mask(self) -> np.ndarray:
        """The entries of X holding the impact via-point's angles."""
        mask = np.zeros(self.n_x, bool)
        mask[self.angle_slice(self.impact_index)] = True
        return mask

    def replan_mask(self, free_angles: bool = False) -> np.ndarray:
        """Eq. 10: every via-point velocity (and, with ``free_angles``, every angle too)."""
        free = np.full(self.n_x, free_angles)
        for i in range(self.m):
            free[self.velocity_slice(i)] = True
        return free

    def jerk_quadratic(self) -> tuple[np.ndarray, np.ndarray]:
        """Total jerk cost (Eq. A1, summed over joints) as X'HX/2 + g'X + const.

        The jerk is piecewise quadratic in t, so 3-point Gauss-Legendre per
        segment integrates its square exactly.
        """
        nodes, weights = np.polynomial.legendre.leggauss(3)
        breaks = np.concatenate([[0.0], self.basis.via_times, [self.tf]])
        gram = np.zeros((self.basis.n_conditions,) * 2)
        for a, b in zip(breaks[:-1], breaks[1:]):
            w3 = self.basis.maps((a + b) / 2 + (b - a) / 2 * nodes, 3)
            gram += (w3.T * (weights * (b - a) / 2)) @ w3
        via, bnd = gram[6:, 6:], gram[6:, :6]
        hess = np.kron(via, np.eye(self.n))  # X ordered (i, c, j): (2m x 2m) blocks of n x n
        lin = (bnd @ self.boundary.T).reshape(-1)  # rows (i, c), columns j -> X order
        return hess, lin


class BsplineParameterisation(LinearParameterisation):
    """Clamped B-splines: X = [c_3 (n joints), ..., c_{N-4} (n)] (rad), the control points that the
    standing start and end (``FIXED_PER_END`` at each end: rest, zero acceleration) do not fix."""

    def __init__(self, basis: BsplineBasis, start_q: np.ndarray, end_q: np.ndarray,
                 impact_time_s: float) -> None:
        self.basis = basis
        self.n, self.p = len(start_q), basis.n_free
        self.tf = basis.tf
        self.impact_time_s = float(impact_time_s)
        self.start_q, self.end_q = np.asarray(start_q, float), np.asarray(end_q, float)
        self.fixed_control = np.vstack([np.tile(self.start_q, (FIXED_PER_END, 1)),
                                        np.tile(self.end_q, (FIXED_PER_END, 1))])

    def maps(self, t: np.ndarray, derivative: int) -> tuple[np.ndarray, np.ndarray]:
        """``(fixed_d, W_d)``: the fixed control points' part (K, n) and the free ones' weights (K, p)."""
        w = self.basis.maps(np.asarray(t, float), derivative)
        f = FIXED_PER_END
        fixed = w[:, :f] @ self.fixed_control[:f] + w[:, -f:] @ self.fixed_control[f:]
        return fixed, w[:, f:-f]

    def conditions(self, x: np.ndarray) -> np.ndarray:
        """(n, N) control points of every joint (rad) for parameters X."""
        f = FIXED_PER_END
        free = np.asarray(x, dtype=float).reshape(self.p, self.n)
        return np.vstack([self.fixed_control[:f], free, self.fixed_control[f:]]).T

    def trajectory(self, x: np.ndarray) -> SplineTrajectory:
        """The exact clamped B-spline with the free control points X."""
        return SplineTrajectory(self.basis, self.conditions(x))

    def jerk_quadratic(self) -> tuple[np.ndarray, np.ndarray]:
        """Total Eq. A1 jerk as X'HX/2 + g'X + const (exact)."""
        f = FIXED_PER_END
        gram = self.basis.jerk_gram()
        free = np.arange(f, self.basis.n_control - f)
        fixed = np.r_[np.arange(f), np.arange(self.basis.n_control - f, self.basis.n_control)]
        hess = np.kron(gram[np.ix_(free, free)], np.eye(self.n))
        lin = (gram[np.ix_(free, fixed)] @ self.fixed_control).reshape(-1)
        return hess, lin
