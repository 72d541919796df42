"""The impact kinematics of one solver iterate, computed once for every constraint and cost that asks."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from drakevia.model.humanoid import HumanoidModel

__all__ = ["KinematicsMemo", "array_key"]


def array_key(values: np.ndarray) -> bytes:
    """Bytes that identify a float or AutoDiffXd array by value and derivatives."""
    if values.dtype != object:
        return np.ascontiguousarray(values, dtype=float).tobytes()
    from pydrake.autodiffutils import ExtractGradient, ExtractValue

    return ExtractValue(values).tobytes() + ExtractGradient(values).tobytes()


class KinematicsMemo:
    """The model's ``frame_pose`` / ``frame_velocity`` remembered for the last few arguments.

    A solver evaluates the impact residual, the forward-kick constraint and the cost at
    the same point, and each asks Drake for the toe's pose or velocity: five kinematics
    calls per point become two. Since the impact rows' derivatives come from their float
    path (``planning.impact_rows``), these calls are the float ones (values only) and the
    ball-speed objective's AutoDiffXd ones. The key holds the values and the derivatives
    of (q, v), so a hit returns exactly what the model would.
    """

    def __init__(self, model: HumanoidModel, size: int = 8) -> None:
        self.model, self.size = model, size
        self.cache: dict[tuple[str, str, bytes, bytes], Any] = {}

    def _get(self, kind: str, frame: str, q: np.ndarray, v: np.ndarray | None, fn: Callable[[], Any]) -> Any:
        key = (kind, frame, array_key(np.asarray(q)), b"" if v is None else array_key(np.asarray(v)))
        hit = self.cache.get(key)
        if hit is None:
            if len(self.cache) >= self.size:
                self.cache.pop(next(iter(self.cache)))
            hit = self.cache[key] = fn()
        return hit

    def frame_pose(self, frame: str, q: np.ndarray) -> Any:
        """``HumanoidModel.frame_pose``, once per (frame, q)."""
        return self._get("pose", frame, q, None, lambda: self.model.frame_pose(frame, q))

    def frame_velocity(self, frame: str, q: np.ndarray, v: np.ndarray) -> Any:
        """``HumanoidModel.frame_velocity``, once per (frame, q, v)."""
        return self._get("velocity", frame, q, v, lambda: self.model.frame_velocity(frame, q, v))
