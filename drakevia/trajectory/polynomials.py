"""Small batched helpers for polynomials of degree <= 5 on the unit interval.

Coefficient arrays are in ascending order, ``coef[..., k]`` multiplies ``x^k``.
"""

from __future__ import annotations

from math import factorial

import numpy as np

FACT = np.array([factorial(k) for k in range(6)], dtype=float)


def falling(k: np.ndarray, d: np.ndarray | int) -> np.ndarray:
    """Falling factorial k! / (k - d)! for integer arrays k in 0..5 (broadcast with d), zero where k < d."""
    return np.where(k >= d, FACT[np.clip(k, 0, 5)] / FACT[np.clip(k - d, 0, 5)], 0.0)


def hermite5() -> np.ndarray:
    """(6, 6) matrix H: the quintic on x in [0, 1] with p, p', p'' = (y0, y0', y0'')
    at 0 and (y1, y1', y1'') at 1 has coefficients ``H @ [y0, y0', y0'', y1, y1', y1'']``."""
    k = np.arange(6)
    ends = np.stack([falling(k, d) * x ** np.maximum(k - d, 0) for x in (0.0, 1.0)
                     for d in range(3)])
    return np.linalg.inv(ends)


def horner(coef: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Evaluate ``coef[..., :]`` (batch shape B) at ``x`` of shape B + (C,)."""
    out = np.zeros(np.broadcast_shapes(coef.shape[:-1] + (1,), x.shape))
    for k in range(coef.shape[-1] - 1, -1, -1):
        out = out * x + coef[..., k:k + 1]
    return out


def critical_points_unit(q: np.ndarray, newton_steps: int = 2) -> np.ndarray:
    """Candidate roots in [0, 1] of a batch of polynomials q (shape B + (D+1,), D >= 1).

    Eigenvalues of the stacked companion matrices (one ``np.linalg.eigvals`` call),
    real parts clipped to [0, 1], then Newton-polished on q. Complex or spurious
    roots only add harmless candidates: every returned point lies in [0, 1]. A
    vanishing leading coefficient (degree drop, zero polynomial) is replaced by
    1e-13 of the coefficient scale, which only pushes the extra roots far away.

    Returns:
        B + (D,) points in [0, 1].
    """
    deg = q.shape[-1] - 1
    scale = np.abs(q).max(-1, keepdims=True)
    qs = q / np.where(scale > 0, scale, 1.0)
    lead = qs[..., -1:]
    lead = np.where(np.abs(lead) < 1e-13, np.where(lead < 0, -1e-13, 1e-13), lead)
    comp = np.zeros(q.shape[:-1] + (deg, deg))
    comp[..., np.arange(1, deg), np.arange(deg - 1)] = 1.0
    comp[..., :, -1] = -qs[..., :-1] / lead
    x = np.clip(np.linalg.eigvals(comp).real, 0.0, 1.0)
    dq = q[..., 1:] * np.arange(1, deg + 1)
    for _ in range(newton_steps):
        num, den = horner(q, x), horner(dq, x)
        step = num / np.where(den == 0, 1.0, den)
        ok = (den != 0) & np.isfinite(step)
        x = np.clip(np.where(ok, x - step, x), 0.0, 1.0)
    return x
