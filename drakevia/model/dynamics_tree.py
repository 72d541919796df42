"""DynamicsTree: a read-only view of the kinematic tree and inertias that BatchDynamics built.

``BatchDynamics`` (drakevia.model.batch_dynamics) reads a HumanoidModel's Drake plant
once into a plain tree rooted at the support foot: composite bodies, one frame per
joint (origin on the axis, z the signed axis), constant offsets and inertias. Code
that runs its own pass over the same tree (the certificate's Taylor models,
drakevia.certify; the tree points, drakevia.model.tree_points) reads it here, not
through BatchDynamics' private arrays. Every array is a read-only copy.

Conventions (as in BatchDynamics): joint ``j`` moves tree body ``j``, whose parent is
``parent[j]`` (-1: the root, the support foot = the world at q = 0). The child's axes in
the parent's are ``cos q_j B[j, 0] + sin q_j B[j, 1] + B[j, 2]`` with
B = ``rotation_basis``; its origin in the parent is ``offset_m[j]`` (constant). Units: m,
kg, s.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from drakevia.model.humanoid import HumanoidModel

__all__ = ["DynamicsTree"]

#: BatchDynamics -> its view (BatchDynamics is typed Any here: it imports this module, not the reverse)
_VIEWS: weakref.WeakKeyDictionary[Any, DynamicsTree] = weakref.WeakKeyDictionary()


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=float, copy=True)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class DynamicsTree:
    """The tree of a BatchDynamics (read-only).

    Attributes:
        model: the HumanoidModel the tree was read from.
        n: number of controlled joints (= tree bodies besides the root).
        parent: (n,) parent tree body of each joint's body (-1: the root).
        sign: (n,) +1 where the tree follows the URDF parent -> child direction, -1 where reversed.
        order: the joints in depth-first preorder (every body after its ancestors).
        offset_m: (n, 3) each body's origin in its parent's frame.
        rotation_basis: (n, 3, 3, 3) [cos, sin, 1] bases of each body's axes in its parent's.
        motion_basis: (n, 3, 6, 6) the same for the spatial motion transform parent -> child.
        inertia: (n, 6, 6) composite spatial inertia of each body about its origin, in its axes.
        root_inertia: (6, 6) the root's (support foot's) spatial inertia.
        root_acceleration: (6,) the root's spatial acceleration that stands for gravity.
        damping: (n,) joint viscous damping (N m s / rad).
        reflected_inertia: (n,) rotor inertia reflected to each joint (kg m^2).
        ancestors: (n + 1, n) row k: 1 at the joints between the root and body k (row n: the root).
        body_pose: Drake body index -> (tree body, rotation (3, 3), position (3,)) of that body in
            the tree body's frame.
    """

    model: HumanoidModel
    n: int
    parent: np.ndarray
    sign: np.ndarray
    order: tuple[int, ...]
    offset_m: np.ndarray
    rotation_basis: np.ndarray
    motion_basis: np.ndarray
    inertia: np.ndarray
    root_inertia: np.ndarray
    root_acceleration: np.ndarray
    damping: np.ndarray
    reflected_inertia: np.ndarray
    ancestors: np.ndarray
    body_pose: Mapping[int, tuple[int, np.ndarray, np.ndarray]]

    @classmethod
    def of(cls, bd: Any) -> DynamicsTree:
        """The view of ``bd`` (built once per BatchDynamics; its tree is fixed after construction)."""
        found = _VIEWS.get(bd)
        if found is None:
            n = bd.n
            parent = np.array(bd.parent, dtype=int, copy=True)
            parent.flags.writeable = False
            pose = {int(b): (int(k), _frozen(r), _frozen(p)) for b, (k, r, p) in bd._body_pose.items()}
            found = _VIEWS[bd] = cls(
                model=bd.model, n=n, parent=parent, sign=_frozen(bd.sign),
                order=tuple(int(j) for j in bd._order),
                offset_m=_frozen(bd._r), rotation_basis=_frozen(bd._rbasis.reshape(n, 3, 3, 3)),
                motion_basis=_frozen(bd._xbasis.reshape(n, 3, 6, 6)), inertia=_frozen(bd._inertia),
                root_inertia=_frozen(bd._root_inertia), root_acceleration=_frozen(bd._a_root),
                damping=_frozen(bd._damping), reflected_inertia=_frozen(bd._reflected),
                ancestors=_frozen(bd._mask), body_pose=MappingProxyType(pose))
        return found

    def path(self, body: int) -> list[int]:
        """The joints from the root to tree body ``body`` (-1: none), root first."""
        out: list[int] = []
        while body >= 0:
            out.append(body)
            body = int(self.parent[body])
        return out[::-1]
