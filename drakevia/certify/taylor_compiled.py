"""The certificate's Newton-Euler pass and point kinematics on Taylor models in compiled code, when built.

``drakevia.certify._taylor_ne`` (C, built at install by setup.py; optional) runs the recursion of
``drakevia.certify.dynamics.inverse_dynamics`` one interval at a time, each Taylor-model operation
with the rounding inflation of its numpy counterpart in ``drakevia.certify.taylor`` (the same
formulas; only the order of the float additions differs, which Higham's bound allows), so that its
enclosures are as sound as numpy's and agree with them to rounding; ``world_points`` likewise for
``dynamics.world_points``. Both have the numpy functions' contracts and return None when the extension
is absent or the degree is above the compiled one, so that the caller (``dynamics``) falls back to numpy.
"""

from __future__ import annotations

import weakref
from types import ModuleType
from typing import Any

import numpy as np

from drakevia.certify.taylor import TM
from drakevia.model.extensions import extension

__all__ = ["available", "inverse_dynamics", "world_points"]

_INPUTS: weakref.WeakKeyDictionary[Any, dict[str, np.ndarray]] = weakref.WeakKeyDictionary()


def _kernel() -> ModuleType | None:
    """The extension module, or None when it was not built."""
    return extension("drakevia.certify._taylor_ne")


def available() -> bool:
    """Whether the compiled pass runs (False: the numpy pass serves, the same enclosures to rounding)."""
    return _kernel() is not None


_DYNAMICS = ("parent", "order", "maps", "root_inertia", "root_acceleration", "damping", "reflected_inertia")
_POINTS = ("parent", "order", "offset_m")


def _tree_inputs(tree: Any, maps: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The kernel's tree constants as contiguous int64 / float64 arrays, made once per tree: parent, order,
    offset_m and, once ``maps`` (dynamics._force_maps, (n, 6, 27)) is given, the dynamics' (``_DYNAMICS``)."""
    found = _INPUTS.get(tree)
    if found is None:
        found = _INPUTS[tree] = {"parent": np.ascontiguousarray(tree.parent, dtype=np.int64),
                                 "order": np.ascontiguousarray(tree.order, dtype=np.int64),
                                 "offset_m": np.ascontiguousarray(tree.offset_m, dtype=float)}
    if maps is not None and "maps" not in found:
        found["maps"] = np.ascontiguousarray(maps, dtype=float)
        for name in _DYNAMICS[3:]:
            found[name] = np.ascontiguousarray(getattr(tree, name), dtype=float)
    return found


def _buffers(m: TM) -> tuple[np.ndarray, np.ndarray]:
    return np.ascontiguousarray(m.c, dtype=float), np.ascontiguousarray(m.r, dtype=float)


def inverse_dynamics(tree: Any, maps: np.ndarray, xform: TM, qd: TM, qdd: TM) -> tuple[TM, TM] | None:
    """Torques (K, n) and floor wrench (K, 6) models as ``dynamics.inverse_dynamics`` (maps: its
    ``_force_maps(tree)``); None when the extension is absent or the degree is above its ``MAX_DEGREE``."""
    kernel = _kernel()
    deg = qd.degree
    if kernel is None or deg > kernel.MAX_DEGREE:
        return None
    n, kk = tree.n, qd.c.shape[1]
    tau_c, tau_r = np.empty((deg + 1, kk, n)), np.empty((kk, n))
    root_c, root_r = np.empty((deg + 1, kk, 6)), np.empty((kk, 6))
    inputs = _tree_inputs(tree, maps)
    kernel.inverse_dynamics(n, kk, deg, *(inputs[name] for name in _DYNAMICS), *_buffers(xform),
                            *_buffers(qd), *_buffers(qdd), tau_c, tau_r, root_c, root_r)
    return TM(tau_c, tau_r), TM(root_c, root_r)


def world_points(tree: Any, rel_all: TM, nodes: np.ndarray, local: np.ndarray) -> list[TM] | None:
    """World positions (K, 3) of each point as ``dynamics.world_points``; None when the extension is absent
    or the degree is above its ``MAX_DEGREE``."""
    kernel = _kernel()
    deg = rel_all.degree
    if kernel is None or deg > kernel.MAX_DEGREE:
        return None
    n, kk, count = tree.n, rel_all.c.shape[1], len(nodes)
    inputs = _tree_inputs(tree)
    out_c, out_r = np.empty((deg + 1, kk, count, 3)), np.empty((kk, count, 3))
    kernel.world_points(n, kk, count, deg, *(inputs[name] for name in _POINTS),
                        np.ascontiguousarray(nodes, dtype=np.int64), np.ascontiguousarray(local, dtype=float),
                        *_buffers(rel_all), out_c, out_r)
    return [TM(out_c[:, :, i], out_r[:, i]) for i in range(count)]
