"""Timing of the via-point trajectory module: maps, value() and extrema().

Run: ``python bench/bench_trajectory.py``. Prints medians over repeats (time.perf_counter).
"""

from __future__ import annotations

import numpy as np
from _timing import median_time

from drakevia.trajectory.minjerk import MinJerkBasis, ViaPointTrajectory


def main() -> None:
    rng = np.random.default_rng(0)
    tf, via = 1.2, (0.6,)
    n = 13
    basis = MinJerkBasis(tf, via)
    print("drakevia.trajectory.minjerk benchmark (median of repeats)")
    print(f"  basis construction (m=1):           {median_time(lambda: MinJerkBasis(tf, via)) * 1e6:9.1f} us")
    for k in (301, 1501):
        t = np.linspace(0.0, tf, k)
        for d in (0, 2):
            ms = median_time(lambda: basis.maps(t, d)) * 1e3
            print(f"  maps, m=1, {k:5d} samples, deriv {d}:   {ms:9.3f} ms")
    traj = ViaPointTrajectory.build(tf, via, rng.normal(size=n), rng.normal(size=n),
                                    rng.normal(size=(1, n)), rng.normal(size=(1, n)))
    t = np.linspace(0.0, tf, 1501)
    print(f"  value(), 13 joints, 1501 samples:   {median_time(lambda: traj.value(t)) * 1e3:9.3f} ms")
    for m in (1, 3):
        vt = tuple(np.linspace(0, tf, m + 2)[1:-1])
        tr = ViaPointTrajectory.build(tf, vt, rng.normal(size=n), rng.normal(size=n),
                                      rng.normal(size=(m, n)), rng.normal(size=(m, n)))
        for d in (0, 1):
            # fresh object each call so the cached per-segment coefficients are included
            def fresh(tr: ViaPointTrajectory = tr, d: int = d) -> object:
                return ViaPointTrajectory(tr.basis, tr.conditions).extrema(d)

            print(f"  extrema(deriv {d}), 13 joints, m={m}:   {median_time(fresh) * 1e3:9.3f} ms")


if __name__ == "__main__":
    main()
