"""Via-point minimum-jerk joint trajectories (paper Eqs. 1-3, 18, Appendices A-B).

Each joint follows, on ``[0, tf]`` (seconds, radians),

    theta(t) = sum_k a_k t^k + sum_i [pi_i2 (t - t_i)_+^4 / 24 + pi_i1 (t - t_i)_+^5 / 120]

whose ``6 + 2m`` coefficients are fixed by the condition vector ``b`` laid out as
:data:`CONDITION_LAYOUT`. The linear map ``b -> trajectory`` depends only on the
times, so one small solve (see :class:`MinJerkBasis`, in ``drakevia.trajectory.minjerk_basis``)
serves every joint. Internally
time is normalised (``s = t / tf`` and per segment ``x = (t - t_j) / h_j``); every
public quantity is in SI units. Derivatives of order 4 and 5 jump at the via points;
at ``t = t_i`` they return the right-hand limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from drakevia.errors import InputError
from drakevia.trajectory.base import Extrema
from drakevia.trajectory.minjerk_basis import CONDITION_LAYOUT, MinJerkBasis, check_derivative
from drakevia.trajectory.polynomials import (
    critical_points_unit,
    falling,
    horner,
)

__all__ = ["CONDITION_LAYOUT", "MinJerkBasis", "condition_vector", "ViaPointTrajectory", "Extrema"]


def _as_array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, value, f"a numeric array of shape {shape}") from None
    if arr.shape != shape:
        raise InputError(f"{name}.shape", arr.shape, f"shape {shape}")
    if not np.all(np.isfinite(arr)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise InputError(f"{name}{list(idx)}", arr[idx], "a finite number")
    return arr


def condition_vector(basis: MinJerkBasis, start_pos: ArrayLike, end_pos: ArrayLike,
                     via_pos: ArrayLike | None, via_vel: ArrayLike | None,
                     start_vel: ArrayLike | None = None, start_acc: ArrayLike | None = None,
                     end_vel: ArrayLike | None = None, end_acc: ArrayLike | None = None) -> np.ndarray:
    """Stack per-joint condition vectors laid out as :data:`CONDITION_LAYOUT`.

    Args:
        basis: Time structure (m via points).
        start_pos: (n,) start angles, rad.
        end_pos: (n,) end angles, rad.
        via_pos: (m, n) via-point angles, rad; may be None when m == 0.
        via_vel: (m, n) via-point rates, rad/s; may be None when m == 0.
        start_vel: (n,) start rates, rad/s; default 0.
        start_acc: (n,) start accelerations, rad/s^2; default 0.
        end_vel: (n,) end rates, rad/s; default 0.
        end_acc: (n,) end accelerations, rad/s^2; default 0.

    Returns:
        (n, 6+2m) float64.
    """
    sp = np.asarray(start_pos, dtype=float) if start_pos is not None else None
    if sp is None or sp.ndim != 1 or sp.size == 0:
        raise InputError("start_pos.shape", None if sp is None else sp.shape, "shape (n,), n >= 1")
    n, m = sp.size, basis.m
    cols = [_as_array("start_pos", sp, (n,))]
    for name, val in (("start_vel", start_vel), ("start_acc", start_acc), ("end_pos", end_pos),
                      ("end_vel", end_vel), ("end_acc", end_acc)):
        cols.append(np.zeros(n) if val is None and name != "end_pos" else _as_array(name, val, (n,)))
    vias = [np.zeros((0, n)) if val is None and m == 0 else _as_array(name, val, (m, n))
            for name, val in (("via_pos", via_pos), ("via_vel", via_vel))]
    out = np.empty((n, basis.n_conditions))
    out[:, :6] = np.stack(cols, axis=1)
    out[:, 6::2], out[:, 7::2] = vias[0].T, vias[1].T
    return out


@dataclass(frozen=True, eq=False)
class ViaPointTrajectory:
    """n joint trajectories sharing one :class:`MinJerkBasis`.

    Attributes:
        basis: Times.
        conditions: (n, 6+2m) condition vectors (:data:`CONDITION_LAYOUT`), read-only copy.
    """

    basis: MinJerkBasis
    conditions: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.basis, MinJerkBasis):
            raise InputError("basis", self.basis, "a MinJerkBasis")
        c = np.array(self.conditions, dtype=float)
        if c.ndim != 2 or c.shape[0] == 0 or c.shape[1] != self.basis.n_conditions:
            raise InputError("conditions.shape", c.shape, f"shape (n, {self.basis.n_conditions}), n >= 1")
        c = _as_array("conditions", c, c.shape)
        c.setflags(write=False)
        object.__setattr__(self, "conditions", c)

    @classmethod
    def build(cls, tf: float, via_times: ArrayLike, start_pos: ArrayLike, end_pos: ArrayLike,
              via_pos: ArrayLike | None, via_vel: ArrayLike | None,
              start_vel: ArrayLike | None = None, start_acc: ArrayLike | None = None,
              end_vel: ArrayLike | None = None, end_acc: ArrayLike | None = None) -> ViaPointTrajectory:
        """Build from duration tf (s), via times (s) and the data of :func:`condition_vector`."""
        basis = MinJerkBasis(tf, via_times)  # type: ignore[arg-type]  # any sequence; validated there
        return cls(basis, condition_vector(basis, start_pos, end_pos, via_pos, via_vel,
                                           start_vel, start_acc, end_vel, end_acc))

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return self.conditions.shape[0]

    @property
    def tf(self) -> float:
        """Duration in s."""
        return self.basis.tf

    @property
    def via_times(self) -> tuple[float, ...]:
        """Via-point times in s."""
        return self.basis.via_times

    @property
    def coefficients(self) -> np.ndarray:
        """(n, 6+2m): ``[a0..a5, pi_12, pi_11, pi_22, pi_21, ...]`` in SI units (Eq. 3)."""
        return self.conditions @ self.basis.condition_to_coefficients().T

    def multipliers(self) -> np.ndarray:
        """(n, m, 2) Lagrange multipliers (Eq. B10): [..., 0] = pi_i1 = jump of the 5th
        derivative (rad/s^5), [..., 1] = pi_i2 = jump of the 4th derivative (rad/s^4)."""
        return self.coefficients[:, 6:].reshape(self.n_joints, self.basis.m, 2)[..., ::-1].copy()

    def value(self, t: ArrayLike, derivative: int = 0) -> np.ndarray:
        """d^derivative theta / dt^derivative at times t (s); (K, n) in rad/s^derivative."""
        return self.basis.maps(t, derivative) @ self.conditions.T

    def sample(self, t: ArrayLike) -> dict[str, np.ndarray]:
        """Positions, velocities, accelerations and jerks at t (s), each (K, n)."""
        t_s = self.basis._check_times(t)
        keys = ("q_rad", "qd_rad_s", "qdd_rad_s2", "jerk_rad_s3")
        return {"t_s": t_s, **{key: self.value(t_s, d) for d, key in enumerate(keys)}}

    @cached_property
    def _segment_coefficients(self) -> np.ndarray:
        """(m+1, n, 6) local coefficients per segment in x = (t - t_j) / h_j."""
        return np.einsum("jkc,nc->jnk", self.basis._seg, self.conditions)

    def jerk_cost(self) -> np.ndarray:
        """Exact Eq. A1 cost ``1/2 int_0^tf (theta''')^2 dt`` per joint, (n,) rad^2/s^5.

        The jerk is quadratic on each segment, so 3-node Gauss-Legendre is exact.
        """
        x, w = np.polynomial.legendre.leggauss(3)
        br = self.basis.breaks
        half = 0.5 * np.diff(br)
        t = (0.5 * (br[:-1] + br[1:])[:, None] + half[:, None] * x[None, :]).ravel()
        jerk = self.value(t, 3)
        return 0.5 * ((half[:, None] * w[None, :]).ravel() @ jerk ** 2)

    def extrema(self, derivative: int = 0) -> Extrema:
        """Exact max and min over [0, tf] of theta^(derivative), derivative in 0..2.

        Candidates are segment ends and the real roots of the next derivative on each
        segment (batched companion-matrix eigenvalues, Newton-polished).
        """
        d = check_derivative(derivative, range(3))
        h = np.diff(self.basis.breaks)
        c = self._segment_coefficients  # (S, n, 6) in x = (t - t_j) / h_j
        S, n = c.shape[:2]
        k = np.arange(6 - d)
        # theta^(d)(t_j + h_j x) = sum_k p_k x^k, x in [0, 1]
        p = c[..., d:] * falling(k + d, d) / h[:, None, None] ** d
        x = critical_points_unit(p[..., 1:] * k[1:])  # roots of the next derivative
        x = np.concatenate([np.zeros((S, n, 1)), np.ones((S, n, 1)), x], axis=-1)
        vals = horner(p, x)  # (S, n, C), exact polynomial values
        times = self.basis.breaks[:-1, None, None] + h[:, None, None] * x
        vals = vals.transpose(1, 0, 2).reshape(n, -1)
        times = times.transpose(1, 0, 2).reshape(n, -1)
        imax, imin, rows = vals.argmax(1), vals.argmin(1), np.arange(n)
        return Extrema(t_min_s=np.minimum(times[rows, imin], self.tf), min=vals[rows, imin],
                       t_max_s=np.minimum(times[rows, imax], self.tf), max=vals[rows, imax])

    def to_piecewise_polynomial(self) -> Any:
        """Exact ``pydrake.trajectories.PiecewisePolynomial`` (n x 1, one quintic per
        segment per joint, breaks ``[0, t_1, ..., t_m, tf]`` s)."""
        from pydrake.polynomial import Polynomial
        from pydrake.trajectories import PiecewisePolynomial

        # pydrake's stubs spell arrays ndarray[float64, ...] (a dtype where numpy has the shape),
        # which no numpy array matches: the two classes are used untyped.
        polynomial: Any = Polynomial
        piecewise: Any = PiecewisePolynomial
        h = np.diff(self.basis.breaks)
        local = self._segment_coefficients / h[:, None, None] ** np.arange(6)  # u = t - t_j
        pieces = [np.array([[polynomial(np.ascontiguousarray(cj))] for cj in seg], dtype=object)
                  for seg in local]
        return piecewise(pieces, list(self.basis.breaks))


