"""A grid's evaluation that takes the samples it already has from another evaluation of the same X.

The SIP loop scans a round's point on a grid five times coarser than the verification grid, and
when the scan finds it feasible it verifies the same point on the full grid: the scan's samples
are a fifth of it. Every sample is computed on its own (the Newton-Euler pass, the points and the
joint maps row by row), so a sample taken over is the one the full grid would compute.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["evaluate_reusing"]

_FIELDS = ("values", "q_rad", "qd_rad_s", "qdd_rad_s2", "wrench", "points_m")


def evaluate_reusing(evaluate: Callable[..., Any], x: np.ndarray, t: np.ndarray, known: Any) -> Any:
    """``evaluate(x, t, gradient=False)`` (a ``planning.constraints.GridValues``; typed Any, as that module
    imports this one), the samples at ``known``'s times (an evaluation of the same
    x, values only) taken from it. ``t`` is sorted; a time of ``known`` that is not exactly one of
    ``t``'s is not used."""
    if known is None or known.jacobians is not None or not len(t):
        return evaluate(x, t, gradient=False)
    at = np.clip(np.searchsorted(t, known.t_s), 0, len(t) - 1)
    hit = t[at] == known.t_s
    fresh = np.ones(len(t), bool)
    fresh[at[hit]] = False
    if fresh.all():
        return evaluate(x, t, gradient=False)
    if not fresh.any() and len(t) == len(known.t_s):
        return known
    new = evaluate(x, t[fresh], gradient=False)

    def merged(name: str) -> np.ndarray:
        part, old = getattr(new, name), getattr(known, name)
        out = np.empty((len(t), *part.shape[1:]))
        out[fresh], out[at[hit]] = part, old[hit]
        return out

    return dataclasses.replace(new, t_s=t, **{name: merged(name) for name in _FIELDS})
