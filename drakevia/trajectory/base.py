"""What every exact joint trajectory offers (``JointTrajectory``) and its extrema (``Extrema``).

The lowest module of the trajectory layer: the via-point and B-spline trajectories
and the parameterisations all build on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Extrema", "JointTrajectory"]


@dataclass(frozen=True)
class Extrema:
    """Per-joint extrema over [0, tf]: times in s, values in rad/s^derivative, each (n,)."""

    t_min_s: np.ndarray
    min: np.ndarray
    t_max_s: np.ndarray
    max: np.ndarray


@runtime_checkable
class JointTrajectory(Protocol):
    """An exact joint trajectory (n joints on [0, tf])."""

    @property
    def tf(self) -> float:
        """Duration in s."""
        ...

    def value(self, t: Any, derivative: int = 0) -> np.ndarray:
        """(K, n) joint values of the given time derivative on times ``t`` (s)."""
        ...

    def extrema(self, derivative: int = 0) -> Extrema:
        """Exact min and max over [0, tf] of every joint's ``derivative``-th derivative."""
        ...

    def jerk_cost(self) -> np.ndarray:
        """Exact Eq. A1 jerk cost per joint, (n,)."""
        ...
