"""The maps of a parameterisation remembered per grid: a solve asks for the same ones many times."""

from __future__ import annotations

import numpy as np

from drakevia.trajectory.parameterisation import Parameterisation

__all__ = ["memoise_maps"]

STACKED = (0, 1, 2)  # the derivatives a grid evaluation asks for together


def memoise_maps(param: Parameterisation, size: int = 64) -> None:
    """Remember ``param.maps(t, d)`` for the last ``size`` (grid, derivative) pairs.

    A solve evaluates the same grid some 10-30 times and each evaluation asks for the
    maps of q, qdot, qddot (and the chain rule again): they depend on the times and on
    the parameterisation's own arrays (its boundary conditions), which are part of the
    key, so changing them in place is safe. The cached arrays are read-only, so a caller
    that wrote into one would fail loudly instead of corrupting later evaluations.
    Results are bit-identical. The memo is an attribute of ``param``: a *copy* of it
    would keep answering for the original, so build new parameterisations, do not copy.
    """
    maps = getattr(param, "maps", None)
    if maps is None or getattr(maps, "_drakevia_memo", False):
        return
    cache: dict[tuple[bytes, bytes, int], tuple[np.ndarray, np.ndarray]] = {}
    # ``maps_stack`` (ViaPointParameterisation): several derivatives from one pass of the basis; it must
    # not call ``maps``, which is the memo from here on
    stacked = getattr(param, "maps_stack", None)

    def stack(arr: np.ndarray, ds: tuple[int, ...]) -> list[tuple[np.ndarray, np.ndarray]]:
        return stacked(arr, ds) if stacked is not None else [maps(arr, d) for d in ds]

    def state() -> bytes:
        return b"".join(v.tobytes() for v in vars(param).values()
                        if isinstance(v, np.ndarray) and v.size < 10000)

    def memo(t: np.ndarray, derivative: int) -> tuple[np.ndarray, np.ndarray]:
        arr = np.ascontiguousarray(t, dtype=float)
        times, now = arr.tobytes(), state()
        hit = cache.get((times, now, int(derivative)))
        if hit is None:
            # a grid's q is asked with its qdot and qddot: a miss makes the three at once
            ds = STACKED if derivative in STACKED else (int(derivative),)
            for d, (fixed, w) in zip(ds, stack(arr, ds)):
                fixed, w = np.array(fixed), np.array(w)
                fixed.flags.writeable = w.flags.writeable = False
                while len(cache) >= size:
                    cache.pop(next(iter(cache)))
                cache[(times, now, d)] = (fixed, w)
            hit = cache[(times, now, int(derivative))]
        return hit

    memo._drakevia_memo = True  # type: ignore[attr-defined]
    param.maps = memo  # type: ignore[method-assign]
