"""Shared timing helper of the bench scripts (run them as ``python bench/<script>.py``)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def median_time(fn: Callable[[], object], repeats: int | None = None, budget_s: float = 1.0,
                max_repeats: int = 200) -> float:
    """Median wall time of fn() in s after one warm-up call.

    ``repeats`` calls if given, else as many as fit in ``budget_s`` (3 to ``max_repeats``).
    """
    t0 = time.perf_counter()
    fn()
    if repeats is None:
        repeats = int(min(max_repeats, max(3, budget_s / max(time.perf_counter() - t0, 1e-9))))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))
