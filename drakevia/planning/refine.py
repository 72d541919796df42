"""Continuous-time maxima of sampled constraint slacks, refined on nested stencils.

Each sampled local maximum is refined in ``levels`` rounds: its bracket (the maximum's two
neighbours, h either side) is sampled at h/4 (six new probes), the best of the nine becomes the
centre of the next bracket, of half width h/4; then one parabolic step through the last
bracket's three points, evaluated. The centre is never below a bracket's ends, so a maximum
cannot walk out of its bracket. Every round evaluates the probes of all maxima in one call: the
evaluation's cost is mostly per call (about 1 ms for HOAP-3's rows at a few tens of times), so
``levels + 1`` calls replace the seven of successive parabolic steps. Measured against a
14-step parabolic refinement over the verification passes of Tables 1-2: at most 4e-11 short
(six parabolic steps: 5.5e-9 short), in 0.44x the time.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["refine_maxima"]

_INNER = np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0]) / 4.0  # a bracket's new probes, in its half width


def refine_maxima(slack_of: Callable[[np.ndarray], np.ndarray], t: np.ndarray, slack: np.ndarray,
                  band: np.ndarray, tf: float, levels: int = 2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Refine every interior local maximum of a nearly active column of ``slack`` to its maximiser.

    Args:
        slack_of: (K,) times -> (K, r) slacks (> 0 violated), the function that ``slack`` samples.
        t: the sample times (K,), uniform.
        slack: ``slack_of(t)``.
        band: (r,) a column's local maxima are refined where its slack exceeds ``-band``.
        tf: the end of the motion (probes are clipped to [0, tf]).
        levels: stencil rounds (module docstring); the last bracket is (t[1] - t[0]) / 4^levels wide.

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
    h = float(t[1] - t[0])
    rows = np.arange(len(ks))
    ends = np.stack([slack[ks - 1, cols], slack[ks + 1, cols]], axis=1)  # at -h and +h
    for _ in range(levels):
        probe = np.clip(peak_t[:, None] + h * _INNER[None, :], 0.0, tf)
        uniq, inv = np.unique(probe.ravel(), return_inverse=True)
        sl = slack_of(uniq)[inv.reshape(-1, len(_INNER)), cols[:, None]]
        full = np.column_stack([ends[:, 0], sl[:, :3], peak_s, sl[:, 3:], ends[:, 1]])  # -h ... +h by h/4
        best = 1 + np.argmax(full[:, 1:-1], axis=1)  # the ends are never above the centre
        peak_t = peak_t + (best - 4) * (h / 4.0)
        peak_s = full[rows, best]
        ends = np.stack([full[rows, best - 1], full[rows, best + 1]], axis=1)
        h /= 4.0
    a, c = ends[:, 0], ends[:, 1]
    curv = a - 2.0 * peak_s + c
    shift = np.where(curv < 0, 0.5 * (a - c) / np.where(curv < 0, curv, -1.0), 0.0)
    vertex = np.clip(peak_t + np.clip(shift, -1.0, 1.0) * h, 0.0, tf)
    final = slack_of(vertex)[rows, cols]
    better = final > peak_s
    return np.where(better, vertex, peak_t), cols, np.maximum(peak_s, final)
