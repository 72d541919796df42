"""The Newton-Euler pass of BatchDynamics in compiled code, when the extension was built.

``drakevia.model._rnea`` (C, built at install by setup.py; optional) runs the algorithm of
``rnea_tangents.newton_euler`` one sample at a time: no per-body numpy calls (their overhead was
~1.2 ms of a 3.3 ms grid Jacobian on HOAP-3) and only the slots a body's motion and force carry
(its ancestors' and its subtree's directions). ``newton_euler`` here has the numpy pass's
contract and output layout and returns None when the extension is absent, so that the caller
(``passes``) falls back to numpy; tests compare the two to rounding.
"""

from __future__ import annotations

import weakref
from types import ModuleType
from typing import Any

import numpy as np

from drakevia.model.extensions import extension

__all__ = ["available", "frame_motion", "newton_euler", "world_points"]


def _kernel() -> ModuleType | None:
    """The extension module, or None when it was not built."""
    return extension("drakevia.model._rnea")


def available() -> bool:
    """Whether the compiled Newton-Euler pass runs (False: the numpy pass serves, same values)."""
    return _kernel() is not None


_DYNAMICS = ("parent", "_order", "_pos", "_size", "_inertia", "_root_inertia", "_a_root", "_damping",
             "_reflected", "_xbasis")  # the kernel's newton_euler inputs, in its order
_POINTS = ("parent", "_order", "_rbasis", "_r")  # and world_points'


def _tree_arrays(tree: Any, names: tuple[str, ...] = _DYNAMICS) -> tuple[np.ndarray, ...]:
    """The tree's constant inputs ``names`` as contiguous int64 (the tree's integers) or float64 arrays,
    each made once per tree."""
    cache: dict[str, np.ndarray] | None = getattr(tree, "_compiled_inputs", None)
    if cache is None:
        cache = tree._compiled_inputs = {}
        for name in set(_DYNAMICS) | set(_POINTS):
            value = np.asarray(getattr(tree, name))
            cache[name] = np.ascontiguousarray(value, dtype=np.int64 if value.dtype.kind in "iu" else float)
    return tuple(cache[name] for name in names)


def newton_euler(tree: Any, qb: np.ndarray, vb: np.ndarray, ab: np.ndarray,
                 w: tuple[np.ndarray, ...] | None) -> tuple[np.ndarray, np.ndarray] | None:
    """Torques (K, n, W) and the root's force (K, 6, W), W = 1 + S n, as ``rnea_tangents.newton_euler``
    for joint positions, rates and accelerations (K, n) (the transforms X_j(q) are made inside);
    None when the extension is absent."""
    kernel = _kernel()
    if kernel is None:
        return None
    n, kk = tree.n, len(vb)
    s = 0 if w is None else w[0].shape[1]
    slots = 1 + s * n
    tau, root = np.empty((kk, n, slots)), np.empty((kk, 6, slots))
    seeds = [np.ascontiguousarray(a, dtype=float) for a in w] if w is not None else [np.zeros(0)] * 3
    kernel.newton_euler(n, kk, s, *_tree_arrays(tree), *(np.ascontiguousarray(a, dtype=float)
                                                         for a in (qb, vb, ab)), *seeds, tau, root)
    return tau, root


def world_points(tree: Any, trig: np.ndarray, nodes: np.ndarray, local: np.ndarray,
                 jacobian: bool) -> tuple[np.ndarray, np.ndarray | None] | None:
    """World positions (K, P, 3) (m) of points fixed on the tree's bodies and, with ``jacobian``, their
    q-derivatives (K, 3P, n), as ``tree_points.world_points``; None when the extension is absent.

    trig: (n, K, 3) [cos q, sin q, 1] per joint and sample; nodes (P,) tree bodies (-1: the root),
    local (P, 3) the points in their bodies' frames (m).
    """
    kernel = _kernel()
    if kernel is None:
        return None
    n, kk, count = tree.n, trig.shape[1], len(nodes)
    world = np.empty((kk, count, 3))
    jac = np.empty((kk, 3 * count, n)) if jacobian else np.zeros(0)
    kernel.world_points(n, kk, count, *_tree_arrays(tree, _POINTS),
                        np.ascontiguousarray(nodes, dtype=np.int64), np.ascontiguousarray(local, dtype=float),
                        np.ascontiguousarray(trig, dtype=float), world, jac)
    return world, jac if jacobian else None


FRAME_MAX_CHAIN = 64  # joints between the root and a frame that _frame.c takes (its FRAME_MAX_CHAIN)
_FRAME_INPUTS: weakref.WeakKeyDictionary[Any, dict[Any, np.ndarray]] = weakref.WeakKeyDictionary()


def frame_motion(tree: Any, node: int, r_local: np.ndarray, p_local: np.ndarray, q: np.ndarray,
                 qd: np.ndarray) -> tuple[np.ndarray, ...] | None:
    """``frame_kinematics.frame_motion``'s numbers for the frame at (r_local, p_local) on tree body ``node``
    of a DynamicsTree: (pose (18,) = [p, R row-major, w, v], d_position (3, n), d_rotation (3, 3, n),
    d_angular_q, d_angular_v, d_velocity_q (3, n)); None when the extension is absent."""
    kernel = _kernel()
    if kernel is None:
        return None
    inputs = _FRAME_INPUTS.get(tree)
    if inputs is None:
        inputs = _FRAME_INPUTS[tree] = {"rbasis": np.ascontiguousarray(tree.rotation_basis, dtype=float),
                                        "offset": np.ascontiguousarray(tree.offset_m, dtype=float)}
    chain = inputs.get(node)
    if chain is None:
        chain = inputs[node] = np.asarray(tree.path(node), dtype=np.int64)
    if len(chain) > FRAME_MAX_CHAIN:
        return None  # the numpy function serves chains longer than the kernel's stack arrays
    n = tree.n
    pose, d_pos, d_rot = np.empty(18), np.empty((3, n)), np.empty((3, 3, n))
    d_wq, d_wv, d_vq = np.empty((3, n)), np.empty((3, n)), np.empty((3, n))
    kernel.frame_motion(n, len(chain), chain, inputs["rbasis"], inputs["offset"],
                        *(np.ascontiguousarray(a, dtype=float) for a in (q, qd, r_local, p_local)),
                        pose, d_pos, d_rot, d_wq, d_wv, d_vq)
    return pose, d_pos, d_rot, d_wq, d_wv, d_vq
