"""What one solver run hands back to the semi-infinite loop (``ProgramOutcome``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ProgramOutcome"]


@dataclass(frozen=True)
class ProgramOutcome:
    """One solver run: the full X, the solver's word, and the effort it took."""

    x: np.ndarray
    success: bool
    status: str
    solve_time_s: float
    iterations: int
    constraint_evaluations: int
    gradient_evaluations: int
