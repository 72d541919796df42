"""The certificate's Newton-Euler pass and point kinematics on Taylor models in compiled code, when built.

``drakevia.certify._taylor_ne`` (C, built at install by setup.py; optional) runs the recursion of
``drakevia.certify.dynamics.inverse_dynamics`` one interval at a time, each Taylor-model operation
with the rounding inflation of its numpy counterpart in ``drakevia.certify.taylor`` (the same
formulas; only the order of the float additions differs, which Higham's bound allows), so that its
enclosures are as sound as numpy's and agree with them to rounding; ``world_points`` likewise for
``dynamics.world_points``, and the steps that feed them and read their rows: ``joint_models``
(``enclosure.joint_models``), ``cos_sin``, ``ranges`` and ``reciprocal`` (the ``TM`` methods) and
``trig_combo`` (``dynamics.trig_combo``). Each has its numpy function's contract and returns None when the
extension is absent, the degree is above the compiled one or ``passes.numpy_passes()`` is in force, so that
the caller falls back to numpy (the one place that switch is read for the certificate).
"""

from __future__ import annotations

import weakref
from types import ModuleType
from typing import Any

import numpy as np

from drakevia.certify.taylor import TM
from drakevia.model.extensions import extension
from drakevia.model.passes import numpy_only

__all__ = ["available", "cos_sin", "inverse_dynamics", "joint_models", "ranges", "reciprocal", "trig_combo",
           "world_points"]

_INPUTS: weakref.WeakKeyDictionary[Any, dict[str, np.ndarray]] = weakref.WeakKeyDictionary()


def _kernel() -> ModuleType | None:
    """The extension module, or None when it was not built."""
    return extension("drakevia.certify._taylor_ne")


def available() -> bool:
    """Whether the compiled pass runs (False: the numpy pass serves, the same enclosures to rounding)."""
    return _kernel() is not None


_DYNAMICS = ("parent", "order", "maps", "root_inertia", "root_acceleration", "damping", "reflected_inertia")
_POINTS = ("parent", "order", "offset_m")
_BASES = {"motion_basis": 36, "rotation_basis": 9}  # entries of each body's matrix


def _tree_inputs(tree: Any, maps: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The kernel's tree constants as contiguous int64 / float64 arrays, made once per tree: parent, order,
    offset_m and, once ``maps`` (dynamics._force_maps, (n, 6, 27)) is given, the dynamics' (``_DYNAMICS``)."""
    found = _INPUTS.get(tree)
    if found is None:
        found = _INPUTS[tree] = {"parent": np.ascontiguousarray(tree.parent, dtype=np.int64),
                                 "order": np.ascontiguousarray(tree.order, dtype=np.int64),
                                 "offset_m": np.ascontiguousarray(tree.offset_m, dtype=float)}
        for name, size in _BASES.items():  # (n, 3, entries) for the passes' trig_combo
            found[name] = np.ascontiguousarray(getattr(tree, name), dtype=float).reshape(tree.n, 3, size)
    if maps is not None and "maps" not in found:
        found["maps"] = np.ascontiguousarray(maps, dtype=float)
        for name in _DYNAMICS[3:]:
            found[name] = np.ascontiguousarray(getattr(tree, name), dtype=float)
    return found


def _buffers(m: TM) -> tuple[np.ndarray, np.ndarray]:
    return np.ascontiguousarray(m.c, dtype=float), np.ascontiguousarray(m.r, dtype=float)


def _matrices(tree: Any, given: TM | tuple[TM, TM], basis: str) -> tuple[str, list[np.ndarray]]:
    """The kernel's entry and its matrix buffers: a model's (c, r), or for (cos, sin) the tree's ``basis`` and
    their (c, r) (the ``_trig`` entry, which makes ``dynamics.trig_combo`` inside the pass)."""
    if isinstance(given, tuple):
        cos, sin = given
        return "_trig", [_tree_inputs(tree)[basis], *_buffers(cos), *_buffers(sin)]
    return "", list(_buffers(given))


def inverse_dynamics(tree: Any, maps: np.ndarray, xform: TM | tuple[TM, TM], qd: TM,
                     qdd: TM) -> tuple[TM, TM] | None:
    """Torques (K, n) and floor wrench (K, 6) models as ``dynamics.inverse_dynamics`` (maps: its
    ``_force_maps(tree)``; xform the transforms' models or the joints' (cos, sin)); None when it does not
    serve (``_ready``)."""
    deg = qd.degree
    kernel = _ready(deg)
    if kernel is None:
        return None
    n, kk = tree.n, qd.c.shape[1]
    tau_c, tau_r = np.empty((deg + 1, kk, n)), np.empty((kk, n))
    root_c, root_r = np.empty((deg + 1, kk, 6)), np.empty((kk, 6))
    inputs = _tree_inputs(tree, maps)
    entry, matrices = _matrices(tree, xform, "motion_basis")
    getattr(kernel, "inverse_dynamics" + entry)(n, kk, deg, *(inputs[name] for name in _DYNAMICS), *matrices,
                                                *_buffers(qd), *_buffers(qdd), tau_c, tau_r, root_c, root_r)
    return TM(tau_c, tau_r), TM(root_c, root_r)


def world_points(tree: Any, rel_all: TM | tuple[TM, TM], nodes: np.ndarray,
                 local: np.ndarray) -> list[TM] | None:
    """World positions (K, 3) of each point as ``dynamics.world_points`` (rel_all the rotations' models or the
    joints' (cos, sin)); None when it does not serve (``_ready``)."""
    first = rel_all[0] if isinstance(rel_all, tuple) else rel_all
    deg = first.degree
    kernel = _ready(deg)
    if kernel is None:
        return None
    n, kk, count = tree.n, first.c.shape[1], len(nodes)
    inputs = _tree_inputs(tree)
    out_c, out_r = np.empty((deg + 1, kk, count, 3)), np.empty((kk, count, 3))
    entry, matrices = _matrices(tree, rel_all, "rotation_basis")
    getattr(kernel, "world_points" + entry)(n, kk, count, deg, *(inputs[name] for name in _POINTS),
                                            np.ascontiguousarray(nodes, dtype=np.int64),
                                            np.ascontiguousarray(local, dtype=float), *matrices, out_c, out_r)
    return [TM(out_c[:, :, i], out_r[:, i]) for i in range(count)]


def _ready(degree: int) -> ModuleType | None:
    """The extension when it serves: built, compiled for this degree, not under ``passes.numpy_passes()``."""
    kernel = _kernel()
    return kernel if kernel is not None and not numpy_only() and 0 <= degree <= kernel.MAX_DEGREE else None


def _flat(m: TM) -> tuple[np.ndarray, np.ndarray]:
    """A model's c (D+1, M) and r (M), its leading axes flattened (a view when contiguous)."""
    c, r = _buffers(m)
    return c.reshape(c.shape[0], -1), r.reshape(-1)


def joint_models(seg_coef: np.ndarray, breaks: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray,
                 degree: int) -> list[TM] | None:
    """The (K, n) models of q, qdot, qddot as ``enclosure.joint_models``; None without the extension."""
    kernel = _ready(degree)
    if kernel is None:
        return None
    s, n = seg_coef.shape[:2]
    kk = len(t_lo)
    out = [(np.empty((degree + 1, kk, n)), np.empty((kk, n))) for _ in range(3)]
    kernel.joint_models(kk, n, s, degree, np.ascontiguousarray(seg_coef, dtype=float),
                        np.ascontiguousarray(breaks, dtype=float), np.ascontiguousarray(t_lo, dtype=float),
                        np.ascontiguousarray(t_hi, dtype=float), *(a for pair in out for a in pair))
    return [TM(c, r) for c, r in out]


def cos_sin(q: TM) -> tuple[TM, TM] | None:
    """``q.cos_sin()`` (the same shapes); None without the extension."""
    kernel = _ready(q.degree)
    if kernel is None:
        return None
    c, r = _flat(q)
    cc, sc = np.empty(q.c.shape), np.empty(q.c.shape)
    cr, sr = np.empty(q.r.shape), np.empty(q.r.shape)
    kernel.cos_sin(r.size, q.degree, c, r, cc.reshape(c.shape), cr.reshape(-1), sc.reshape(c.shape),
                   sr.reshape(-1))
    return TM(cc, cr), TM(sc, sr)


def trig_combo(cos: TM, sin: TM, basis: np.ndarray) -> TM | None:
    """``dynamics.trig_combo(cos, sin, basis)``: cos, sin (K, n), basis (n, 3, a, b) -> (K, n, a, b); None
    without the extension."""
    kernel = _ready(cos.degree)
    if kernel is None or cos.c.ndim != 3:
        return None
    kk, n = cos.r.shape
    shape = basis.shape[2:]
    size = int(np.prod(shape))
    oc, orr = np.empty((cos.degree + 1, kk, n, *shape)), np.empty((kk, n, *shape))
    kernel.trig_combo(kk, n, size, cos.degree, np.ascontiguousarray(basis, dtype=float).reshape(n, 3, size),
                      *_buffers(cos), *_buffers(sin), oc.reshape(cos.degree + 1, kk, n, size),
                      orr.reshape(kk, n, size))
    return TM(oc, orr)


def ranges(m: TM) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``m.ranges()``; None without the extension."""
    kernel = _ready(m.degree)
    if kernel is None:
        return None
    c, r = _flat(m)
    lo, hi, pad = (np.empty(m.r.shape) for _ in range(3))
    kernel.ranges(r.size, m.degree, c, r, lo.reshape(-1), hi.reshape(-1), pad.reshape(-1))
    return lo, hi, pad


def reciprocal(m: TM) -> TM | None:
    """``m.reciprocal()``; None without the extension."""
    kernel = _ready(m.degree)
    if kernel is None:
        return None
    c, r = _flat(m)
    oc, orr = np.empty(m.c.shape), np.empty(m.r.shape)
    kernel.reciprocal(r.size, m.degree, c, r, oc.reshape(c.shape), orr.reshape(-1))
    return TM(oc, orr)
