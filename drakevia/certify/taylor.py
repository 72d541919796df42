"""Taylor models in one variable, vectorised: a polynomial in tau in [-1, 1] plus an interval remainder.

A ``TM`` holds arrays ``c`` (..., D+1) (coefficients of tau^0..tau^D) and ``r`` (...,) >= 0.
It encloses a function g on the sub-interval tau in [-1, 1] when
``|g(tau) - sum_k c_k tau^k| <= r`` for every tau. The leading axes are free (intervals,
rows of a spatial matrix, ...), so one operation acts on every interval at once.

Soundness of every operation (truncation, products, trig, reciprocal) is by the
triangle inequality on [-1, 1], where |tau^k| <= 1. Floating-point rounding is
accounted for by a stated inflation: an operation whose exact result is a sum of
at most N products of floats is computed with an error at most
gamma(N) = N u / (1 - N u) (u = 2^-53) times the sum of the magnitudes of the terms
(Higham, Accuracy and Stability, Eq. 3.5); each operation adds gamma(N_MAX) times
the product of its operands' magnitudes (an upper bound of that sum) to the
remainder, with N_MAX = 64 >= the longest sum used here (a 6 x 6 product with
D = 2: 6 * 9 terms for one coefficient of the untruncated product is 54). The
remainder itself is then rounded upward by the factor (1 + gamma(N_MAX)).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ROUND", "TM", "const", "lin", "matmul"]

_U = 2.0 ** -53
_N_MAX = 64
ROUND = _N_MAX * _U / (1 - _N_MAX * _U)  # gamma(N_MAX): relative rounding allowance per operation
_UP = 1.0 + ROUND


class TM:
    """Taylor model: coefficients ``c`` (..., D+1) in tau in [-1, 1] and remainder radius ``r`` (...)."""

    __slots__ = ("_pmag", "c", "r")

    def __init__(self, c: np.ndarray, r: np.ndarray) -> None:
        self.c, self.r, self._pmag = c, r, None

    @property
    def degree(self) -> int:
        return self.c.shape[-1] - 1

    @property
    def shape(self) -> tuple[int, ...]:
        return self.r.shape

    def mag(self) -> np.ndarray:
        """Upper bound of |g| over the interval, (...)."""
        return self.pmag() + self.r

    def pmag(self) -> np.ndarray:
        """Upper bound of |polynomial part| over the interval, (...) (cached: a TM is not mutated)."""
        if self._pmag is None:
            self._pmag = np.abs(self.c) @ np.ones(self.c.shape[-1])
        return self._pmag

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) enclosure of g over tau in [-1, 1], each (...): exact range of the polynomial
        part for D <= 2 (endpoints and vertex), a coefficient bound above, widened by r and rounding."""
        c = self.c
        if self.degree == 0:
            lo = hi = c[..., 0]
        elif self.degree == 1:
            lo, hi = c[..., 0] - np.abs(c[..., 1]), c[..., 0] + np.abs(c[..., 1])
        elif self.degree == 2:
            a0, a1, a2 = c[..., 0], c[..., 1], c[..., 2]
            ends = np.stack([a0 - a1 + a2, a0 + a1 + a2], -1)
            safe = np.where(a2 != 0, a2, 1.0)
            tv = np.where(a2 != 0, -a1 / (2 * safe), 2.0)
            inside = np.abs(tv) < 1
            vert = np.where(inside, a0 + tv * (a1 + a2 * tv), ends[..., 0])
            lo = np.minimum(ends.min(-1), vert)
            hi = np.maximum(ends.max(-1), vert)
        else:
            spread = np.abs(c[..., 1:]).sum(-1)
            lo, hi = c[..., 0] - spread, c[..., 0] + spread
        pad = np.nan_to_num(self.r * _UP + ROUND * self.pmag(), nan=np.inf)  # inf * 0 -> unbounded
        return lo - pad, hi + pad

    def __getitem__(self, key: object) -> TM:
        """Index the leading axes (never the coefficient axis)."""
        return TM(self.c[key], self.r[key])

    def __neg__(self) -> TM:
        return TM(-self.c, self.r)

    def __add__(self, other: TM | float | np.ndarray) -> TM:
        if not isinstance(other, TM):
            c = self.c.copy()
            c[..., 0] = c[..., 0] + other
            return TM(c, self.r * _UP + ROUND * (np.abs(c[..., 0]) + self.mag()))
        c = self.c + other.c
        return TM(c, (self.r + other.r) * _UP + ROUND * (self.mag() + other.mag()))

    __radd__ = __add__

    def __sub__(self, other: TM | float | np.ndarray) -> TM:
        return self + (-other)

    def __rsub__(self, other: TM | float | np.ndarray) -> TM:
        return (-self) + other

    def __mul__(self, other: TM | float | np.ndarray) -> TM:
        """Elementwise product with broadcasting of the leading axes (a float or array: a constant)."""
        if not isinstance(other, TM):
            k = np.asarray(other, dtype=float)
            return TM(self.c * k[..., None], (np.abs(k) * self.r) * _UP + ROUND * np.abs(k) * self.mag())
        d = self.degree
        outer = self.c[..., :, None] * other.c[..., None, :]  # (..., D+1, D+1): c_p * c_q
        full = outer.reshape(outer.shape[:-2] + (-1,)) @ _conv(d)  # (..., 2D+1) by degree p + q
        pa, pb = self.pmag(), other.pmag()
        r = (np.abs(full[..., d + 1:]) @ np.ones(d) + pa * other.r + pb * self.r + self.r * other.r
             + ROUND * (pa + self.r) * (pb + other.r))
        return TM(full[..., :d + 1], r * _UP)

    __rmul__ = __mul__

    def cos_sin(self) -> tuple[TM, TM]:
        """Enclosures of cos(g) and sin(g) by their degree-D Taylor expansion about c_0.

        The Lagrange remainder of either is at most |delta|^(D+1) / (D+1)! with
        delta = g - c_0, since every derivative of cos and sin is bounded by 1.
        """
        d = self.degree
        q0 = self.c[..., 0]
        delta = TM(self.c.copy(), self.r)
        delta.c[..., 0] = 0.0
        c0, s0 = np.cos(q0), np.sin(q0)
        # derivatives of cos at q0: c0, -s0, -c0, s0, ...; of sin: s0, c0, -s0, -c0, ...
        dcos, dsin = [c0, -s0, -c0, s0], [s0, c0, -s0, -c0]
        cos_c = np.zeros(self.c.shape)
        sin_c = np.zeros(self.c.shape)
        cos_c[..., 0], sin_c[..., 0] = c0, s0
        cos_r = sin_r = 4 * _U * np.ones(q0.shape)  # libm cos/sin are accurate to a few ulp
        power = delta
        for k in range(1, d + 1):
            cos_c += (dcos[k % 4] / math.factorial(k))[..., None] * power.c
            sin_c += (dsin[k % 4] / math.factorial(k))[..., None] * power.c
            cos_r = cos_r + np.abs(dcos[k % 4]) / math.factorial(k) * (power.r + ROUND * power.mag())
            sin_r = sin_r + np.abs(dsin[k % 4]) / math.factorial(k) * (power.r + ROUND * power.mag())
            if k < d:
                power = power * delta
        tail = delta.mag() ** (d + 1) / math.factorial(d + 1)
        pad = ROUND * (d + 1)
        return (TM(cos_c, (cos_r + tail) * _UP + pad), TM(sin_c, (sin_r + tail) * _UP + pad))

    def reciprocal(self) -> TM:
        """Enclosure of 1/g where g > 0 over the interval; remainder inf where g may reach 0.

        1/(f0 + delta) = sum_{k<=D} (-delta)^k / f0^(k+1) + R with
        |R| <= |delta|^(D+1) / min(g)^(D+2) (Lagrange form of the remainder).
        """
        d = self.degree
        f0 = self.c[..., 0]
        lo = self.bounds()[0]
        ok = (lo > 0) & (f0 > 0)
        f0s = np.where(ok, f0, 1.0)
        los = np.where(ok, lo, 1.0)
        delta = TM(self.c.copy(), self.r)
        delta.c[..., 0] = 0.0
        out = TM(np.zeros(self.c.shape), 4 * _U / f0s)
        out.c[..., 0] = 1.0 / f0s
        power = delta
        for k in range(1, d + 1):
            term = power * ((-1.0) ** k / f0s ** (k + 1))
            out = out + term
            if k < d:
                power = power * delta
        tail = delta.mag() ** (d + 1) / los ** (d + 2)
        r = np.where(ok, (out.r + tail) * _UP, np.inf)
        return TM(out.c, r)


def const(value: np.ndarray, degree: int) -> TM:
    """The constant (exact, zero remainder) Taylor model of an array of floats."""
    value = np.asarray(value, dtype=float)
    c = np.zeros(value.shape + (degree + 1,))
    c[..., 0] = value
    return TM(c, np.zeros(value.shape))


def lin(m: np.ndarray, x: TM, axes: str) -> TM:
    """A constant linear map applied to a Taylor model by ``np.einsum(axes, m, x)``.

    ``axes`` names the leading axes only, e.g. ``"ij,kj->ki"``; the coefficient axis is added.
    """
    am = np.abs(m)
    if axes == "ab,kb->ka":  # matrix times a (K, b) vector model
        c = m @ x.c
        r = x.r @ am.T * _UP + ROUND * (x.mag() @ am.T)
    elif axes == "b,kab->ka":  # a (K, a, b) matrix model times a vector
        c = np.swapaxes(x.c, -1, -2) @ m
        r = x.r @ am * _UP + ROUND * (x.mag() @ am)
    else:
        left, out = axes.split("->")
        a, b = left.split(",")
        c = np.einsum(f"{a},{b}z->{out}z", m, x.c)
        r = np.einsum(axes, am, x.r) * _UP + ROUND * np.einsum(axes, am, x.mag())
    return TM(c, r)


def matmul(a: TM, b: TM) -> TM:
    """Batched matrix product of Taylor models: a (..., m, k), b (..., k, p) -> (..., m, p)."""
    d = a.degree
    ac, bc = a.c, b.c
    mm, kk, nn, p1 = ac.shape[-3], ac.shape[-2], bc.shape[-2], d + 1
    lhs = np.swapaxes(ac, -1, -2).reshape(ac.shape[:-3] + (mm * p1, kk))  # rows (m, p)
    rhs = bc.reshape(bc.shape[:-3] + (kk, nn * p1))  # columns (n, q)
    outer = (lhs @ rhs).reshape(np.broadcast_shapes(ac.shape[:-3], bc.shape[:-3]) + (mm, p1, nn, p1))
    full = np.swapaxes(outer, -2, -3).reshape(outer.shape[:-4] + (mm, nn, p1 * p1)) @ _conv(d)
    pa, pb = a.pmag(), b.pmag()
    r = (np.abs(full[..., d + 1:]) @ np.ones(d) + pa @ b.r + a.r @ pb + a.r @ b.r
         + ROUND * ((pa + a.r) @ (pb + b.r)))
    return TM(full[..., :d + 1], r * _UP)


_CONV: dict[int, np.ndarray] = {}


def _conv(d: int) -> np.ndarray:
    """((D+1)^2, 2D+1) 0/1 matrix summing the products c_p c_q of an outer product by degree p + q."""
    if d not in _CONV:
        m = np.zeros(((d + 1) ** 2, 2 * d + 1))
        for p in range(d + 1):
            for q in range(d + 1):
                m[p * (d + 1) + q, p + q] = 1.0
        _CONV[d] = m
    return _CONV[d]
