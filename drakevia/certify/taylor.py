"""Taylor models in one variable, vectorised: a polynomial in tau in [-1, 1] plus an interval remainder.

A ``TM`` holds arrays ``c`` (D+1, ...) (coefficients of tau^0..tau^D, coefficient axis
first, so that products of models are elementwise on contiguous arrays) and ``r`` (...) >= 0.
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
D = 2: 6 * 3 terms for one coefficient; a 36-term quadratic form). A sum of two
models rounds each coefficient by at most u |result| (round to nearest), so it adds
gamma(N_MAX) times the magnitude of the result's polynomial. The remainder itself
is then rounded upward by the factor (1 + gamma(N_MAX)).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["ROUND", "TM", "const", "lin", "matmul"]

_U = 2.0 ** -53
_N_MAX = 64
ROUND = _N_MAX * _U / (1 - _N_MAX * _U)  # gamma(N_MAX): relative rounding allowance per operation
_UP = 1.0 + ROUND


class TM:
    """Taylor model: coefficients ``c`` (D+1, ...) in tau in [-1, 1] and remainder radius ``r`` (...)."""

    __slots__ = ("_pmag", "c", "r")

    def __init__(self, c: np.ndarray, r: np.ndarray | None) -> None:
        self.c = c
        self._pmag: np.ndarray | None = None
        self.r = r if r is not None else np.zeros(c.shape[1:])

    @property
    def degree(self) -> int:
        """D, the degree of the polynomial part."""
        return self.c.shape[0] - 1

    @property
    def shape(self) -> tuple[int, ...]:
        """The leading (non-coefficient) shape."""
        return self.r.shape

    def mag(self) -> np.ndarray:
        """Upper bound of |g| over the interval, (...)."""
        return self.pmag() + self.r

    def pmag(self) -> np.ndarray:
        """Upper bound of |polynomial part| over the interval, (...) (cached: a TM is not mutated)."""
        if self._pmag is None:
            self._pmag = np.abs(self.c).sum(0)
        return self._pmag

    def ranges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(low, high, pad): g lies in [low - pad, high + pad] over tau in [-1, 1], and g provably
        reaches at least ``high - pad`` and at most ``low + pad`` somewhere in it.

        For D <= 3, [low, high] is the exact range of the polynomial part (endpoints and
        stationary points); above, the value at tau = 0 plus or minus the sum of the other coefficients
        (then only the enclosure, not the reach, is meaningful: low = high = c_0 for the reach).
        """
        c = self.c
        if self.degree == 0:
            lo = hi = c[0]
        elif self.degree == 1:
            lo, hi = c[0] - np.abs(c[1]), c[0] + np.abs(c[1])
        elif self.degree == 2:
            a0, a1, a2 = c[0], c[1], c[2]
            e0, e1 = a0 - a1 + a2, a0 + a1 + a2
            safe = np.where(a2 != 0, a2, 1.0)
            tv = np.where(a2 != 0, -a1 / (2 * safe), 2.0)
            vert = np.where(np.abs(tv) < 1, a0 + tv * (a1 + a2 * tv), e0)
            lo = np.minimum(np.minimum(e0, e1), vert)
            hi = np.maximum(np.maximum(e0, e1), vert)
        elif self.degree == 3:
            lo, hi = _cubic_range(c)
        else:
            lo = hi = c[0]
        pad = np.nan_to_num(self.r * _UP + ROUND * self.pmag(), nan=np.inf)  # inf * 0 -> unbounded
        return lo, hi, pad

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) enclosure of g over tau in [-1, 1], each (...), widened by r and rounding."""
        lo, hi, pad = self.ranges()
        if self.degree > 3:
            spread = np.abs(self.c[1:]).sum(0)
            lo, hi = lo - spread, hi + spread
        return lo - pad, hi + pad

    def __getitem__(self, key: Any) -> TM:
        """Index the leading axes (never the coefficient axis)."""
        k = key if isinstance(key, tuple) else (key,)
        out = TM(self.c[(slice(None), *k)], self.r[key])
        if self._pmag is not None:  # the cached magnitude goes along (computed once for all entries)
            out._pmag = self._pmag[key]
        return out

    def __neg__(self) -> TM:
        out = TM(-self.c, self.r)
        out._pmag = self._pmag
        return out

    def __add__(self, other: TM | float | np.ndarray) -> TM:
        if not isinstance(other, TM):
            c = self.c.copy()
            c[0] = c[0] + other
            out = TM(c, None)
            out.r = self.r * _UP + ROUND * out.pmag()
            return out
        out = TM(self.c + other.c, None)
        out.r = (self.r + other.r) * _UP + ROUND * out.pmag()
        return out

    __radd__ = __add__

    def __sub__(self, other: TM | float | np.ndarray) -> TM:
        return self + (-other)

    def __rsub__(self, other: TM | float | np.ndarray) -> TM:
        return (-self) + other

    def __mul__(self, other: TM | float | np.ndarray) -> TM:
        """Elementwise product with broadcasting of the leading axes (a float or array: a constant)."""
        if not isinstance(other, TM):
            k = np.asarray(other, dtype=float)
            out = TM(self.c * k, None)
            out.r = (np.abs(k) * self.r) * _UP + ROUND * out.pmag()
            return out
        d = self.degree
        full = _convolve(self.c[:, None] * other.c[None, :], d)
        r = self.mag() * other.mag() * (1 + 2 * ROUND) - self.pmag() * other.pmag()  # as in matmul
        return TM(full[:d + 1], (r + np.abs(full[d + 1:]).sum(0)) * _UP)

    __rmul__ = __mul__

    def cos_sin(self) -> tuple[TM, TM]:
        """Enclosures of cos(g) and sin(g) by their degree-D Taylor expansion about c_0.

        The Lagrange remainder of either is at most |delta|^(D+1) / (D+1)! with
        delta = g - c_0, since every derivative of cos and sin is bounded by 1.
        """
        d = self.degree
        q0 = self.c[0]
        dc = self.c.copy()
        dc[0] = 0.0
        delta = TM(dc, self.r)
        c0, s0 = np.cos(q0), np.sin(q0)
        # derivatives of cos at q0: c0, -s0, -c0, s0, ...; of sin: s0, c0, -s0, -c0, ...
        dcos, dsin = [c0, -s0, -c0, s0], [s0, c0, -s0, -c0]
        cos_c = np.zeros(self.c.shape)
        sin_c = np.zeros(self.c.shape)
        cos_c[0], sin_c[0] = c0, s0
        cos_r = sin_r = 4 * _U * np.ones(q0.shape)  # libm cos/sin are accurate to a few ulp
        power = delta
        for k in range(1, d + 1):
            f = 1.0 / math.factorial(k)
            cos_c += (dcos[k % 4] * f) * power.c
            sin_c += (dsin[k % 4] * f) * power.c
            err = power.r + ROUND * power.mag()
            cos_r = cos_r + np.abs(dcos[k % 4]) * f * err
            sin_r = sin_r + np.abs(dsin[k % 4]) * f * err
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
        f0 = self.c[0]
        lo = self.bounds()[0]
        ok = (lo > 0) & (f0 > 0)
        f0s = np.where(ok, f0, 1.0)
        los = np.where(ok, lo, 1.0)
        dc = self.c.copy()
        dc[0] = 0.0
        delta = TM(dc, self.r)
        oc = np.zeros(self.c.shape)
        oc[0] = 1.0 / f0s
        out = TM(oc, 4 * _U / f0s)
        power = delta
        for k in range(1, d + 1):
            out = out + power * ((-1.0) ** k / f0s ** (k + 1))
            if k < d:
                power = power * delta
        tail = delta.mag() ** (d + 1) / los ** (d + 2)
        r = np.where(ok, (out.r + tail) * _UP, np.inf)
        return TM(out.c, r)


def const(value: np.ndarray, degree: int) -> TM:
    """The constant (exact, zero remainder) Taylor model of an array of floats."""
    value = np.asarray(value, dtype=float)
    c = np.zeros((degree + 1,) + value.shape)
    c[0] = value
    return TM(c, np.zeros(value.shape))


def lin(m: np.ndarray, x: TM, axes: str) -> TM:
    """A constant linear map applied to a Taylor model by ``np.einsum(axes, m, x)``.

    ``axes`` names the leading axes only, e.g. ``"ij,kj->ki"``; the coefficient axis is added.
    """
    am = np.abs(m)
    if axes == "ab,kb->ka":  # matrix times a (K, b) vector model
        c = x.c @ m.T
        r = x.r @ am.T * _UP + ROUND * (x.mag() @ am.T)
    elif axes == "b,kab->ka":  # a (K, a, b) matrix model times a vector
        c = x.c @ m
        r = x.r @ am * _UP + ROUND * (x.mag() @ am)
    else:
        left, out = axes.split("->")
        a, b = left.split(",")
        c = np.einsum(f"{a},z{b}->z{out}", m, x.c)
        r = np.einsum(axes, am, x.r) * _UP + ROUND * np.einsum(axes, am, x.mag())
    return TM(c, r)


def matmul(a: TM, b: TM) -> TM:
    """Batched matrix product of Taylor models: a (..., m, k), b (..., k, p) -> (..., m, p)."""
    d = a.degree
    full = _convolve(a.c[:, None] @ b.c[None, :], d)  # all (D+1)^2 coefficient products in one call
    # pa @ rb + ra @ pb + ra @ rb = ma @ mb - pa @ pb (m = p + r); the extra ROUND * ma @ mb
    # covers the rounding of these two products of non-negative terms and of the difference
    r = (a.mag() @ b.mag()) * (1 + 2 * ROUND) - a.pmag() @ b.pmag()
    return TM(full[:d + 1], (r + np.abs(full[d + 1:]).sum(0)) * _UP)


_CONV: dict[int, np.ndarray] = {}
_BLAS_MAX = 2048  # above this many columns OpenBLAS starts its thread pool: slower here


def _convolve(prod: np.ndarray, d: int) -> np.ndarray:
    """Coefficients (2D+1, ...) of a product from the table ``prod`` (D+1, D+1, ...) of a_p b_q: the sums
    over p + q = s (their rounding is covered by the callers' ROUND * |a| |b| term: at most (D+1) k <=
    N_MAX terms, k the inner dimension). One product with a 0/1 matrix for small tables, plain slices
    and adds for large ones."""
    flat = prod.reshape((d + 1) ** 2, -1)
    if flat.shape[1] <= _BLAS_MAX:
        if d not in _CONV:
            m = np.zeros((2 * d + 1, (d + 1) ** 2))
            for p in range(d + 1):
                m[np.arange(d + 1) + p, p * (d + 1) + np.arange(d + 1)] = 1.0
            _CONV[d] = m
        return (_CONV[d] @ flat).reshape((2 * d + 1, *prod.shape[2:]))
    out = np.empty((2 * d + 1, *prod.shape[2:]))
    for s in range(2 * d + 1):
        lo, hi = max(0, s - d), min(s, d)
        if lo == hi:
            out[s] = prod[lo, s - lo]
        else:
            np.add(prod[lo, s - lo], prod[lo + 1, s - lo - 1], out=out[s])
            for p in range(lo + 2, hi + 1):
                out[s] += prod[p, s - p]
    return out


def _cubic_range(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Range over tau in [-1, 1] of a0 + a1 tau + a2 tau^2 + a3 tau^3 (c (4, ...)): ends and the roots of
    the derivative inside (a3 = 0: the quadratic's vertex). The float error of these evaluations is
    covered by the ROUND * pmag widening of ``ranges``."""
    a0, a1, a2, a3 = c

    def at(t: np.ndarray | float) -> np.ndarray:
        return a0 + t * (a1 + t * (a2 + t * a3))

    lo, hi = np.minimum(at(-1.0), at(1.0)), np.maximum(at(-1.0), at(1.0))
    disc = 4 * a2 * a2 - 12 * a1 * a3
    root = np.sqrt(np.maximum(disc, 0.0))
    cubic = a3 != 0
    den = np.where(cubic, 6 * a3, 1.0)
    quad_den = np.where(a2 != 0, 2 * a2, 1.0)
    cands = [np.where(cubic, (-2 * a2 + root) / den, -a1 / quad_den),
             np.where(cubic, (-2 * a2 - root) / den, -a1 / quad_den)]
    ok_any = np.where(cubic, disc >= 0, a2 != 0)
    for t in cands:
        inside = ok_any & (np.abs(t) < 1)
        v = at(np.where(inside, t, 1.0))
        lo, hi = np.where(inside, np.minimum(lo, v), lo), np.where(inside, np.maximum(hi, v), hi)
    return lo, hi
