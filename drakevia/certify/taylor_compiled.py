"""The certificate's Newton-Euler pass on Taylor models in compiled code, when the extension was built.

``drakevia.certify._taylor_ne`` (C, built at install by setup.py; optional) runs the recursion of
``drakevia.certify.dynamics.inverse_dynamics`` one interval at a time, each Taylor-model operation
with the rounding inflation of its numpy counterpart in ``drakevia.certify.taylor`` (the same
formulas; only the order of the float additions differs, which Higham's bound allows), so that its
enclosures are as sound as numpy's and agree with them to rounding. ``inverse_dynamics`` here has the
numpy function's contract and returns None when the extension is absent or the degree is above the
compiled one, so that the caller (``dynamics``) falls back to numpy.
"""

from __future__ import annotations

import weakref
from types import ModuleType
from typing import Any

import numpy as np

from drakevia.certify.taylor import TM

__all__ = ["available", "inverse_dynamics"]

_KERNEL: list[ModuleType | None] = []
_INPUTS: weakref.WeakKeyDictionary[Any, tuple[np.ndarray, ...]] = weakref.WeakKeyDictionary()


def _kernel() -> ModuleType | None:
    """The extension module, or None when it was not built."""
    if not _KERNEL:
        module: ModuleType | None
        try:
            from drakevia.certify import _taylor_ne as module  # type: ignore[attr-defined, no-redef]
        except ImportError:
            module = None
        _KERNEL.append(module)
    return _KERNEL[0]


def available() -> bool:
    """Whether the compiled pass runs (False: the numpy pass serves, the same enclosures to rounding)."""
    return _kernel() is not None


def _tree_inputs(tree: Any, maps: np.ndarray) -> tuple[np.ndarray, ...]:
    """The kernel's tree constants, contiguous int64 / float64, made once per tree: parent, order, the force
    maps (n, 6, 27), root_inertia, root_acceleration, damping, reflected_inertia."""
    found = _INPUTS.get(tree)
    if found is None:
        ints = [np.ascontiguousarray(a, dtype=np.int64) for a in (tree.parent, tree.order)]
        constants = (maps, tree.root_inertia, tree.root_acceleration, tree.damping, tree.reflected_inertia)
        floats = [np.ascontiguousarray(a, dtype=float) for a in constants]
        found = _INPUTS[tree] = (*ints, *floats)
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
    kernel.inverse_dynamics(n, kk, deg, *_tree_inputs(tree, maps), *_buffers(xform), *_buffers(qd),
                            *_buffers(qdd), tau_c, tau_r, root_c, root_r)
    return TM(tau_c, tau_r), TM(root_c, root_r)
