"""A frame's pose and velocity with their exact first derivatives, in floats, from the kinematic tree.

The impact rows of the via-point program (toe pose, toe velocity, the objective) are functions of
(q, qdot) at t_via. Drake's AutoDiffXd plant gives them with derivatives at ~0.5 ms a call, most of it
marshalling; on the tree of ``model.dynamics_tree`` they are a few products over the frame's chain
of joints. With a_j the world axis and o_j the world origin of joint j on the chain from the root to
the frame, p the frame's origin and u_j = a_j x (p - o_j):

    dp/dq_j = u_j,   dR/dq_j = [a_j]x R,   w = sum_j a_j qd_j,   v = sum_j u_j qd_j,
    dw/dq_k = a_k x (sum_{j below k} a_j qd_j),
    dv/dq_k = a_k x (sum_{j below k} u_j qd_j) + (sum_{j up to k} a_j qd_j) x u_k

(a joint below k turns with q_k: d a_j/dq_k = a_k x a_j and d(p - o_j)/dq_k = a_k x (p - o_j), and
by the Jacobi identity their sum in u_j is a_k x u_j; for j up to k only p moves). The tests hold
these against Drake's AutoDiffXd kinematics and against finite differences.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from drakevia.model.passes import numpy_only
from drakevia.model.rnea_compiled import frame_motion as compiled_frame_motion

if TYPE_CHECKING:
    from drakevia.model.dynamics_tree import DynamicsTree

__all__ = ["FrameMotion", "frame_motion", "frame_on_tree", "numpy_frame_motion"]


@dataclass(frozen=True)
class FrameMotion:
    """A frame's world pose and velocity at one (q, qd), with derivatives (n joints; world axes).

    Attributes:
        position_m, rotation: (3,), (3, 3).
        angular_rad_s, velocity_m_s: (3,) the frame's angular velocity and its origin's velocity.
        d_position: (3, n) d/dq. d_rotation: (3, 3, n) d/dq.
        d_angular_q, d_angular_v, d_velocity_q, d_velocity_v: (3, n) d/dq and d/dqd.
    """

    position_m: np.ndarray
    rotation: np.ndarray
    angular_rad_s: np.ndarray
    velocity_m_s: np.ndarray
    d_position: np.ndarray
    d_rotation: np.ndarray
    d_angular_q: np.ndarray
    d_angular_v: np.ndarray
    d_velocity_q: np.ndarray
    d_velocity_v: np.ndarray


def frame_on_tree(tree: DynamicsTree, frame: str) -> tuple[int, np.ndarray, np.ndarray]:
    """(tree body, rotation (3, 3), origin (3,)) of the plant frame ``frame`` in that body's axes."""
    f = tree.model.plant.GetFrameByName(frame)
    k, r_kb, p_kb = tree.body_pose[int(f.body().index())]
    x_bf = f.GetFixedPoseInBodyFrame()
    return int(k), r_kb @ x_bf.rotation().matrix(), r_kb @ x_bf.translation() + p_kb


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b for (..., 3) arrays (np.cross's checks cost more than the product here)."""
    a0, a1, a2, b0, b1, b2 = a[..., 0], a[..., 1], a[..., 2], b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def frame_motion(tree: DynamicsTree, node: int, r_local: np.ndarray, p_local: np.ndarray,
                 q: np.ndarray, qd: np.ndarray) -> FrameMotion:
    """The motion of the frame at (``r_local``, ``p_local``) on tree body ``node`` (module docstring):
    compiled (``rnea_compiled.frame_motion``, ~20x faster) unless the extension is absent or
    ``passes.numpy_passes()`` is in force; the numpy function below is the reference."""
    fast = None if numpy_only() else compiled_frame_motion(tree, node, r_local, p_local, q, qd)
    if fast is None:
        return numpy_frame_motion(tree, node, r_local, p_local, q, qd)
    pose, d_pos, d_rot, d_wq, d_wv, d_vq = fast
    return FrameMotion(pose[:3], pose[3:12].reshape(3, 3), pose[12:15], pose[15:], d_pos, d_rot, d_wq, d_wv,
                       d_vq, d_pos.copy())


def numpy_frame_motion(tree: DynamicsTree, node: int, r_local: np.ndarray, p_local: np.ndarray,
                       q: np.ndarray, qd: np.ndarray) -> FrameMotion:
    """``frame_motion`` in numpy (the fallback, and the reference of the compiled one)."""
    n, chain = tree.n, np.asarray(tree.path(node), dtype=int)  # the joints from the root, root first
    m = len(chain)
    cs = np.stack([np.cos(q[chain]), np.sin(q[chain]), np.ones(m)], axis=1)  # (m, 3)
    rel = (cs[:, None, :] @ tree.rotation_basis[chain].reshape(m, 3, 9))[:, 0].reshape(m, 3, 3)
    rots, orgs = np.empty((m, 3, 3)), np.empty((m, 3))
    rot, org = np.eye(3), np.zeros(3)
    for i, j in enumerate(chain):  # a chain: each joint's parent is the one before it
        org = org + rot @ tree.offset_m[j]
        rot = rot @ rel[i]
        rots[i], orgs[i] = rot, org
    pos, r = org + rot @ p_local, rot @ r_local
    axes = rots[:, :, 2]
    u = _cross(axes, pos - orgs)
    rates = qd[chain][:, None]
    wa, vu = axes * rates, u * rates
    below_w = np.cumsum(wa[::-1], axis=0)[::-1] - wa  # the sums over the joints below each
    below_v = np.cumsum(vu[::-1], axis=0)[::-1] - vu
    d_pos, d_rot = np.zeros((3, n)), np.zeros((3, 3, n))
    d_wq, d_wv, d_vq = np.zeros((3, n)), np.zeros((3, n)), np.zeros((3, n))
    d_pos[:, chain], d_wv[:, chain] = u.T, axes.T
    d_wq[:, chain] = _cross(axes, below_w).T
    d_vq[:, chain] = (_cross(axes, below_v) + _cross(np.cumsum(wa, axis=0), u)).T
    d_rot[:, :, chain] = _cross(axes[:, None, :], r.T[None, :, :]).transpose(2, 1, 0)  # a_j x R's columns
    return FrameMotion(pos, r, wa.sum(axis=0), vu.sum(axis=0), d_pos, d_rot, d_wq, d_wv, d_vq, d_pos.copy())
