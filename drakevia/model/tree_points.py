"""Points on the robot's kinematic tree for a batch of samples: where each requested point sits on
the tree, and its world position with exact q-derivatives (part of BatchDynamics' pass)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.errors import InputError

if TYPE_CHECKING:
    from drakevia.model.dynamics_tree import DynamicsTree

#: ``tree`` below is the DynamicsTree (drakevia.model.dynamics_tree) of the BatchDynamics whose pass
#: these functions are part of, or that BatchDynamics itself (its ``tree`` view is read).

__all__ = ["point_nodes", "world_points"]


def _view(tree: Any) -> DynamicsTree:
    """The DynamicsTree of ``tree`` (a DynamicsTree or a BatchDynamics)."""
    return tree.tree if hasattr(tree, "tree") else tree


def point_nodes(tree: Any,
                points: Sequence[tuple[str, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Tree body (P,) and position (P, 3) in its frame (m) of every requested point, in order."""
    tree = _view(tree)
    plant, nodes, local = tree.model.plant, [], []
    for i, item in enumerate(points):
        try:
            name, pts = item
            pts = np.asarray(pts, dtype=float).reshape(-1, 3)
        except (TypeError, ValueError):
            raise InputError(f"points[{i}]", item, "(frame name, (P, 3) array in m)") from None
        if not isinstance(name, str) or not plant.HasFrameNamed(name) or not np.all(np.isfinite(pts)):
            raise InputError(f"points[{i}]", item, "a frame of the plant and finite (P, 3) points")
        frame = plant.GetFrameByName(name)
        if int(frame.body().index()) not in tree.body_pose:
            raise InputError(f"points[{i}]", name, "a frame on a body of the robot")
        k, r_kb, p_kb = tree.body_pose[int(frame.body().index())]
        x_bf = frame.GetFixedPoseInBodyFrame()
        local.append((pts @ x_bf.rotation().matrix().T + x_bf.translation()) @ r_kb.T + p_kb)
        nodes += [k] * len(pts)
    return np.array(nodes, dtype=int), np.concatenate(local) if local else np.zeros((0, 3))


def world_points(tree: Any, trig: np.ndarray, nodes: np.ndarray, local: np.ndarray,
            values: np.ndarray, jac: np.ndarray | None) -> None:
    """Write world point positions (m) and their q-derivatives into values / jac in place.

    trig: (n, K, 3) [cos q, sin q, 1] per joint and sample.
    """
    tree = _view(tree)
    n, kk = tree.n, trig.shape[1]
    rel = (trig @ tree.rotation_basis.reshape(n, 3, 9)).reshape(n, kk, 3, 3)  # child axes in parent axes
    rot, org = np.zeros((kk, n + 1, 3, 3)), np.zeros((kk, n + 1, 3))  # index n (= -1): the root
    rot[:, n] = np.eye(3)
    for j in tree.order:
        p = int(tree.parent[j])
        org[:, j] = org[:, p] + rot[:, p] @ tree.offset_m[j]
        rot[:, j] = rot[:, p] @ rel[j]
    world = org[:, nodes] + (rot[:, nodes] @ local[:, :, None])[..., 0]  # (K, P, 3)
    values[:, n + 6:] = world.reshape(kk, -1)
    if jac is None:
        return
    # d(point)/dq_j = axis_j x (point - origin_j) for the joints between the root and the point.
    a = rot[:, None, :n, :, 2]  # (K, 1, n, 3) world joint axes
    d = world[:, :, None] - org[:, None, :n]  # (K, P, n, 3)
    cross = np.stack([a[..., 1] * d[..., 2] - a[..., 2] * d[..., 1],
                      a[..., 2] * d[..., 0] - a[..., 0] * d[..., 2],
                      a[..., 0] * d[..., 1] - a[..., 1] * d[..., 0]], axis=2)  # (K, P, 3, n)
    jac[:, n + 6:, :n] = (cross * tree.ancestors[nodes][:, None]).reshape(kk, -1, n)
