"""The minimum-jerk basis (paper Eqs. 1-3, Appendices A-B): the linear map from the condition vector to
the coefficients of every joint's via-point trajectory.

The map ``b -> trajectory`` depends only on the times, so one small solve serves
every joint. Internally time is normalised (``s = t / tf`` and per segment
``x = (t - t_j) / h_j``); every public quantity is in SI units (s, rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from drakevia.errors import InputError
from drakevia.trajectory.polynomials import (
    falling,
    hermite5,
)

__all__ = ["CONDITION_LAYOUT", "MinJerkBasis", "check_derivative"]

#: Order of the per-joint condition vector ``b`` (length ``6 + 2m``); the last pair
#: repeats for via points ``i = 1..m``. Units: rad, rad/s, rad/s^2.
CONDITION_LAYOUT: tuple[str, ...] = (
    "start_pos", "start_vel", "start_acc", "end_pos", "end_vel", "end_acc", "via_pos", "via_vel")


def check_derivative(derivative: Any, allowed: range) -> int:
    """``derivative`` as an int in ``allowed`` (InputError otherwise)."""
    if isinstance(derivative, bool) or not isinstance(derivative, (int, np.integer)) \
            or int(derivative) not in allowed:
        raise InputError("derivative", derivative, f"an integer in {allowed.start}..{allowed.stop - 1}")
    return int(derivative)


@dataclass(frozen=True)
class MinJerkBasis:
    """Time structure of a via-point minimum-jerk trajectory.

    Attributes:
        tf: Duration in s, finite and > 0.
        via_times: Via-point times in s, strictly increasing, inside the open (0, tf)
            with gaps (to each other and to 0 and tf) above 1e-9 tf.

    The optimum is a C^3 piecewise quintic with breaks at the via points. It is
    computed segment-locally (x = (t - t_j) / h_j in [0, 1], quintic Hermite data
    pos/vel/acc at both ends): the only unknowns are the m via accelerations, fixed by
    jerk continuity through one (m, m) solve. The truncated-power coefficients of
    Eq. 3 are then derived exactly; solving for them directly is far worse
    conditioned (condition ~1e9 already for a via gap of 0.1 tf).
    """

    tf: float
    via_times: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        tf = self.tf
        if isinstance(tf, bool) or not isinstance(tf, (int, float, np.floating, np.integer)) \
                or not np.isfinite(tf) or tf <= 0:
            raise InputError("tf_s", tf, "a finite duration > 0 s")
        tf = float(tf)
        try:
            arr = np.asarray(self.via_times, dtype=float)
        except (TypeError, ValueError):
            raise InputError("via_times_s", self.via_times, "a sequence of times in s") from None
        if arr.ndim > 1:
            raise InputError("via_times_s", self.via_times, "a 1-D sequence of times in s")
        times = tuple(float(x) for x in arr.reshape(-1))
        gap = 1e-9 * tf
        for i, ti in enumerate(times):
            lo = gap if i == 0 else times[i - 1] + gap
            what = "(0, tf)" if i == 0 else f"(via_times_s[{i - 1}], tf), sorted and unique,"
            if not (np.isfinite(ti) and lo <= ti <= tf - gap):
                raise InputError(f"via_times_s[{i}]", ti,
                                 f"a time in {what} = [{lo:.9g}, {tf - gap:.9g}] s")
        object.__setattr__(self, "tf", tf)
        object.__setattr__(self, "via_times", times)
        _ = self._seg  # solve now, so that a bad basis fails at construction

    @cached_property
    def _seg(self) -> np.ndarray:
        """(m+1, 6, 6+2m) read-only :meth:`_solve` result, computed once by ``__post_init__``."""
        seg = self._solve()
        seg.setflags(write=False)
        return seg

    def _solve(self) -> np.ndarray:
        """(m+1, 6, 6+2m): SI condition vector -> local-x coefficients of each segment."""
        m, nb, tf = self.m, self.n_conditions, self.tf
        eta = np.diff(self.breaks) / tf  # normalised segment lengths
        # knot data (pos, vel, acc in normalised time s = t/tf) at each break, affine in
        # b and the unknown via accelerations z: knot = P @ b + Q @ z
        P, Q = np.zeros((m + 2, 3, nb)), np.zeros((m + 2, 3, m))
        for r, (ip, iv, ia) in enumerate([(0, 1, 2)] + [(6 + 2 * i, 7 + 2 * i, None)
                                                        for i in range(m)] + [(3, 4, 5)]):
            P[r, 0, ip], P[r, 1, iv] = 1.0, tf
            if ia is None:
                Q[r, 2, r - 1] = 1.0
            else:
                P[r, 2, ia] = tf * tf
        herm = hermite5()  # x in [0, 1]: coefficients = herm @ [p0, p0', p0'', p1, p1', p1'']
        scale = np.stack([np.array([1.0, e, e * e] * 2) for e in eta])  # d/dx = eta d/ds
        def seg(M: np.ndarray) -> np.ndarray:
            data = np.concatenate([M[:-1], M[1:]], axis=1) * scale[:, :, None]
            return np.einsum("ij,sjc->sic", herm, data)
        seg_p, seg_q = seg(P), seg(Q)
        if m:  # jerk continuity at each via point: left end of segment i-1 == start of i
            j3 = falling(np.arange(6), 3)

            def rows(S: np.ndarray) -> np.ndarray:
                return (np.einsum("k,skc->sc", j3, S[:-1]) / eta[:-1, None] ** 3
                        - 6.0 * S[1:, 3] / eta[1:, None] ** 3)

            z = np.linalg.solve(rows(seg_q), -rows(seg_p))
            seg_p = seg_p + seg_q @ z
        return seg_p

    @property
    def m(self) -> int:
        """Number of via points."""
        return len(self.via_times)

    @property
    def n_conditions(self) -> int:
        """Length of the per-joint condition vector, ``6 + 2m``."""
        return 6 + 2 * self.m

    @cached_property
    def breaks(self) -> np.ndarray:
        """Segment boundaries ``[0, t_1, ..., t_m, tf]`` in s, shape (m+2,)."""
        return np.array((0.0, *self.via_times, self.tf))

    @cached_property
    def _spans(self) -> np.ndarray:
        """Segment durations h_j (m+1,) in s."""
        return np.diff(self.breaks)

    @cached_property
    def _monomials(self) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """Per derivative d: the falling factorials k!/(k-d)! (1, 6) and the powers max(k - d, 0) (1, 6)
        of the d-th derivative of x^k (made once: a grid evaluation asks for them three times)."""
        k = np.arange(6)[None, :]
        return tuple((falling(k, d), np.maximum(k - d, 0)) for d in range(6))

    def _rows(self, j: np.ndarray, x: np.ndarray, d: int, seg: np.ndarray | None = None) -> np.ndarray:
        """(K, 6+2m) maps to the d-th time derivative on segment j[k] at local x[k] (``seg``: the
        segments' coefficient maps ``_seg[j]``, when the caller has gathered them already)."""
        fall, power = self._monomials[d]
        h = self._spans[j][:, None]
        basis = fall * x[:, None] ** power / h ** d
        return np.einsum("Kk,Kkc->Kc", basis, self._seg[j] if seg is None else seg)

    def condition_to_coefficients(self) -> np.ndarray:
        """Matrix ``A^-1`` (6+2m, 6+2m): ``coefficients = A^-1 @ b`` (Eq. 3).

        Coefficients are ordered ``[a0..a5, pi_12, pi_11, pi_22, pi_21, ...]`` in SI
        units (a_k in rad/s^k, pi_i2 in rad/s^4, pi_i1 in rad/s^5): a_k are the
        Taylor coefficients at t = 0, pi_i2 / pi_i1 the 4th / 5th derivative jumps.
        """
        h0 = self.breaks[1]
        out = [self._seg[0] / h0 ** np.arange(6)[:, None]]
        for i in range(1, self.m + 1):
            jj, x = np.array([i - 1, i]), np.array([1.0, 0.0])
            for d in (4, 5):
                left, right = self._rows(jj, x, d)
                out.append((right - left)[None, :])
        return np.concatenate(out, axis=0)

    def _check_times(self, t: ArrayLike) -> np.ndarray:
        arr = np.asarray(t, dtype=float)
        if arr.ndim > 1:
            raise InputError("t_s", arr.shape, "a scalar or a 1-D array of times")
        arr = np.atleast_1d(arr)
        tol = 1e-12 * self.tf
        bad = ~((arr >= -tol) & (arr <= self.tf + tol))  # also catches NaN
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InputError(f"t_s[{k}]", float(arr[k]), f"a time in [0, {self.tf:.9g}] s")
        return np.clip(arr, 0.0, self.tf)

    def maps(self, t: ArrayLike, derivative: int = 0) -> np.ndarray:
        """Linear maps from condition vectors to d^derivative theta / dt^derivative.

        Args:
            t: Times in s, scalar or shape (K,), inside [0, tf] (1e-12 tf slack).
            derivative: 0..5 (unit rad/s^derivative); 4 and 5 give right limits at t_i.

        Returns:
            (K, 6+2m); row k applied to ``b`` gives the derivative at ``t[k]``.
        """
        return self.maps_stack(t, (derivative,))[0]

    def maps_stack(self, t: ArrayLike, derivatives: tuple[int, ...]) -> list[np.ndarray]:
        """``[maps(t, d) for d in derivatives]`` (the same arrays), with the times checked, placed in their
        segments and the segments' maps gathered once: a grid evaluation needs q, qdot and qddot."""
        ds = [check_derivative(d, range(6)) for d in derivatives]
        arr = self._check_times(t)
        j = self._segment(arr)
        x = (arr - self.breaks[j]) / self._spans[j]
        seg = self._seg[j]
        return [self._rows(j, x, d, seg) for d in ds]

    def segment_index(self, t: ArrayLike) -> np.ndarray:
        """Index j of the segment ``[t_j, t_{j+1})`` holding each time (tf in the last), (K,)."""
        return self._segment(self._check_times(t))

    def _segment(self, checked: np.ndarray) -> np.ndarray:
        """``segment_index`` of times already checked (``_check_times``)."""
        return np.searchsorted(np.asarray(self.via_times), checked, side="right")
