"""Signed distance between the kicking sole box (faces, edges, corners) and the ball's sphere.

A box of half extents h centred at c in a foot frame F (axes aligned with F)
and a point x in F: with d = x - c and a = |d| - h (per axis),

* outside (some a_i > 0): phi = |s| with s_i = max(a_i, 0) sign(d_i); the closest
  feature is a face (one a_i > 0), an edge (two) or a corner (three); the
  gradient is s / |s|;
* inside (every a_i <= 0): phi = max_i a_i (<= 0), gradient sign(d_i) e_i at the
  maximising axis (the nearest face).

The ball's signed distance is phi(x_b) - R with x_b the ball centre in F. The
gradient is a unit vector wherever it exists and phi is 1-Lipschitz, so the
constraint phi - R >= 0 is well scaled (metres).

Derivatives in q. With F moving and the ball fixed, x_b = R_WF^T (b - p_WF) and
dx_b/dt = -R_WF^T v_B, v_B the velocity of F's material point coinciding with b.
Hence d(phi - R)/dq = -(R_WF grad)^T J_b(q), J_b that point's translational
Jacobian: exact, by the same Jacobian chain as every other point constraint.
(The witness point on the box moves with velocity v_B + w x (w - b), whose
component along the normal equals v_B's, so the two give the same derivative.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakevia.errors import ModelError

__all__ = ["SoleBox", "box_point_distance", "foot_ball_distance", "kicking_sole_box"]


@dataclass(frozen=True)
class SoleBox:
    """A box fixed in ``frame``: centre_m and half_extents_m in that frame's axes (m)."""

    frame: str
    centre_m: tuple[float, float, float]
    half_extents_m: tuple[float, float, float]

    def corners_m(self) -> np.ndarray:
        """(8, 3) corners in the box's frame."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        return np.asarray(self.centre_m) + signs * np.asarray(self.half_extents_m)


def box_point_distance(points_m, centre_m, half_extents_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance (K,), unit gradient (K, 3) and closest feature (K,) of points (K, 3) in the box frame.

    The feature is the number of axes outside the box: 1 face, 2 edge, 3 corner, 0 inside
    (then the distance is minus the depth below the nearest face)."""
    pts = np.atleast_2d(np.asarray(points_m, dtype=float))
    d = pts - np.asarray(centre_m, dtype=float)
    sign = np.where(d >= 0, 1.0, -1.0)
    a = np.abs(d) - np.asarray(half_extents_m, dtype=float)
    s = np.maximum(a, 0.0) * sign
    outside_norm = np.linalg.norm(s, axis=1)
    feature = (a > 0).sum(axis=1)
    inside = feature == 0
    axis = np.argmax(a, axis=1)
    dist = np.where(inside, a[np.arange(len(a)), axis], outside_norm)
    grad = np.zeros_like(pts)
    out = ~inside
    grad[out] = s[out] / outside_norm[out, None]
    grad[inside, axis[inside]] = sign[inside, axis[inside]]
    return dist, grad, feature


def kicking_sole_box(model) -> SoleBox:
    """The kicking foot's collision box from the URDF, in the kicking sole frame (model.config)."""
    from pydrake.geometry import Box, SceneGraph
    from pydrake.multibody.plant import MultibodyPlant

    from drakevia.model.robot_plant import add_robot

    cfg = model.config
    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    # The config's frames (sole, toe) as the planner sees them; meshes are dropped (a mesh is never
    # the box this needs, and Drake cannot read some robots' STL collision meshes).
    add_robot(plant, cfg, lambda element, mesh, path, kind: False)
    sole = plant.GetFrameByName(cfg.kicking_sole_frame)
    inspector = scene_graph.model_inspector()
    boxes = []
    for gid in plant.GetCollisionGeometriesForBody(sole.body()):
        shape = inspector.GetShape(gid)
        if isinstance(shape, Box):
            X_FG = sole.GetFixedPoseInBodyFrame().inverse().multiply(inspector.GetPoseInFrame(gid))
            boxes.append((X_FG, shape))
    if len(boxes) != 1:
        raise ModelError(
            f"the kicking foot body {sole.body().name()!r} has {len(boxes)} collision boxes; "
            "the foot-ball distance needs exactly one (impact.contact: surface and limits.ball_clearance, "
            "the defaults); for a foot without one set impact.contact: toe and limits.ball_clearance: false"
        )
    X_FG, shape = boxes[0]
    if not np.allclose(X_FG.rotation().matrix(), np.eye(3), atol=1e-9):
        raise ModelError(
            f"the kicking foot's collision box is rotated in {cfg.kicking_sole_frame!r}; "
            "the foot-ball distance needs it aligned with the sole frame"
        )
    half = (shape.width() / 2, shape.depth() / 2, shape.height() / 2)
    c = X_FG.translation()
    return SoleBox(cfg.kicking_sole_frame, (float(c[0]), float(c[1]), float(c[2])), half)


def foot_ball_distance(
    model, box: SoleBox, ball_centre_m, radius_m: float, q, with_gradient: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Signed distance (K,) in m from the sole box to the ball at joint angles q ((n,) or (K, n)),
    and its exact gradient d/dq (K, n) (module docstring)."""
    from drakevia.ball.mobility import point_jacobian

    qb = np.atleast_2d(np.asarray(q, dtype=float))
    centre = np.asarray(ball_centre_m, dtype=float)
    pose_p, pose_r = model.frame_pose(box.frame, qb)
    pose_p, pose_r = np.atleast_2d(pose_p), pose_r.reshape(-1, 3, 3)
    local = np.einsum("kji,kj->ki", pose_r, centre - pose_p)
    dist, grad_local, _ = box_point_distance(local, box.centre_m, box.half_extents_m)
    if not with_gradient:
        return dist - radius_m, None
    grads = np.empty((len(qb), model.n))
    for k, qk in enumerate(qb):
        jac = point_jacobian(model, box.frame, local[k], qk)
        grads[k] = -(pose_r[k] @ grad_local[k]) @ jac
    return dist - radius_m, grads
