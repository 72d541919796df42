"""``eigen``: pass a numpy array (or list) to a pydrake function that takes an Eigen vector or matrix.

pydrake 1.51's stubs type every Eigen argument as ``ndarray[float64, dtype[Any]]``,
which puts the dtype where numpy's stubs expect the shape, so no real numpy array
matches it and mypy refuses correct calls. ``eigen`` returns its argument unchanged,
typed ``Any``: the call site says why it opts out of the check, nothing is converted
(AutoDiff object arrays pass through as they are).
"""

from __future__ import annotations

from typing import Any

__all__ = ["eigen"]


def eigen(value: Any) -> Any:
    """``value`` unchanged, typed Any for a pydrake Eigen argument (see the module docstring)."""
    return value
