"""Continuous-time maxima of sampled constraint slacks, by successive parabolic refinement."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["refine_maxima"]


def refine_maxima(slack_of: Callable[[np.ndarray], np.ndarray], t: np.ndarray, slack: np.ndarray,
                  band: np.ndarray, tf: float, steps: int = 6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Refine every interior local maximum of a nearly active column of ``slack`` to its maximiser.

    Args:
        slack_of: (K,) times -> (K, r) slacks (> 0 violated), the function that ``slack`` samples.
        t: the sample times (K,), uniform.
        slack: ``slack_of(t)``.
        band: (r,) a column's local maxima are refined where its slack exceeds ``-band``.
        tf: the end of the motion (probes are clipped to [0, tf]).
        steps: parabolic steps; the bracket shrinks 4x per step, so 6 steps locate a
            maximiser to about (t[1] - t[0]) / 8000.

    Returns:
        (times, columns, slacks) of the refined maxima; each slack is the largest
        value seen for that maximum (never below the sampled one).
    """
    mid = slack[1:-1]
    inner = (mid > -band) & (mid >= slack[:-2]) & (mid >= slack[2:])
    ks, cols = np.nonzero(inner)
    ks = ks + 1
    peak_t = t[ks].astype(float)
    peak_s = slack[ks, cols]
    if not len(ks):
        return peak_t, cols, peak_s
    h = np.full(len(ks), 0.5 * (t[1] - t[0]) if len(t) > 1 else 0.0)
    rows = np.arange(len(ks))
    for _ in range(steps):
        probe = np.clip(np.stack([peak_t - h, peak_t, peak_t + h], 1), 0.0, tf)
        uniq, inv = np.unique(probe.ravel(), return_inverse=True)
        sl = slack_of(uniq)[inv.reshape(-1, 3), cols[:, None]]
        curv = sl[:, 0] - 2 * sl[:, 1] + sl[:, 2]
        shift = np.where(curv < 0, 0.5 * (sl[:, 0] - sl[:, 2]) / np.where(curv < 0, curv, -1.0), 0.0)
        best = np.argmax(sl, axis=1)
        candidate = np.where(curv < 0, peak_t + np.clip(shift, -1, 1) * h, probe[rows, best])
        keep = sl.max(axis=1) >= peak_s
        peak_s = np.maximum(peak_s, sl.max(axis=1))
        peak_t = np.where(keep, candidate, peak_t)
        h = h / 4
    final = slack_of(np.clip(peak_t, 0, tf))
    peak_s = np.maximum(peak_s, final[rows, cols])
    return peak_t, cols, peak_s
