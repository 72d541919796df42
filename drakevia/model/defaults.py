"""Scale-aware defaults for what a robot config may leave out, taken from the robot itself.

- the robot's scale: leg length (support sole to pelvis at q = 0), mass and the
  hip width (the sole-to-sole offset at q = 0);
- the standing foot spacing: the q = 0 spacing (the feet below the hips);
- the pelvis drop: ``PELVIS_DROP_PER_LEG`` x the leg length (HOAP-3: 15 mm of 0.22 m);
- leg-to-leg clearance pairs, when the config gives none: the two inner sole
  edges (toe and heel corners), the ankles (sole origins) and the knees (the leg
  body nearest half the leg's height), with gaps in proportion to the hip width.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from drakevia.model.config import ClearancePair, RobotConfig

__all__ = ["RobotScale", "complete_config", "default_clearance", "robot_scale"]

PELVIS_DROP_PER_LEG = 0.07
EDGE_GAP_PER_LEG = 0.02
ANKLE_GAP_PER_SPACING = 0.5
KNEE_GAP_PER_SPACING = 0.6


@dataclass(frozen=True)
class RobotScale:
    """Sizes that scale the defaults: leg length and hip width (m) at q = 0, mass (kg)."""

    leg_length_m: float
    hip_width_m: float
    mass_kg: float


def robot_scale(model) -> RobotScale:
    """The scale of a HumanoidModel (q = 0: straight legs, soles level)."""
    zero = np.zeros(model.n)
    cfg = model.config
    pelvis = model.frame_pose(cfg.pelvis_body, zero)[0]
    sole = model.frame_pose(cfg.kicking_sole_frame, zero)[0]
    return RobotScale(float(pelvis[2]), float(abs(sole[1])), model.total_mass_kg)


def _chain(plant, body, stop) -> list:
    """Bodies from ``body`` up the URDF's parent links to (not including) ``stop``."""
    parent = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.parent_body().index() != plant.world_body().index():  # not the ground joint
            parent[joint.child_body().index()] = joint.parent_body()
    out = []
    while body.index() != stop.index() and body.index() in parent:
        out.append(body)
        body = parent[body.index()]
    return out


def _knee(model, bodies, leg: float):
    """The leg body whose origin stands nearest half the leg's height at q = 0."""
    zero = np.zeros(model.n)
    heights = [abs(float(model.frame_pose(b.body_frame().name(), zero)[0][2]) - leg / 2) for b in bodies]
    return bodies[int(np.argmin(heights))]


def default_clearance(model, spacing_m: float) -> tuple[ClearancePair, ...]:
    """Leg-to-leg pairs from the sole rectangles and the knee bodies (see the module doc)."""
    cfg = model.config
    plant = model.plant
    scale = robot_scale(model)
    sign = cfg.kicking_side_sign
    kick, support = cfg.kicking_rectangle, cfg.support_rectangle
    k_y = kick.y_m[1] if sign < 0 else kick.y_m[0]
    s_y = support.y_m[0] if sign < 0 else support.y_m[1]
    edge = EDGE_GAP_PER_LEG * scale.leg_length_m
    pairs = [ClearancePair("toe_inner_edge", cfg.kicking_sole_frame, (kick.x_m[1], k_y, 0.0),
                           cfg.support_sole_frame, (support.x_m[1], s_y, 0.0), edge),
             ClearancePair("heel_inner_edge", cfg.kicking_sole_frame, (kick.x_m[0], k_y, 0.0),
                           cfg.support_sole_frame, (support.x_m[0], s_y, 0.0), edge),
             ClearancePair("ankles", cfg.kicking_sole_frame, (0.0, 0.0, 0.0), cfg.support_sole_frame,
                           (0.0, 0.0, 0.0), ANKLE_GAP_PER_SPACING * spacing_m)]
    pelvis = plant.GetFrameByName(cfg.pelvis_body).body()
    kick_leg = _chain(plant, plant.GetFrameByName(cfg.kicking_sole_frame).body(), pelvis)
    support_leg = _chain(plant, plant.GetFrameByName(cfg.support_sole_frame).body(), pelvis)
    if kick_leg and support_leg:
        k_knee = _knee(model, kick_leg, scale.leg_length_m)
        s_knee = _knee(model, support_leg, scale.leg_length_m)
        pairs.append(
            ClearancePair(
                "knees",
                k_knee.body_frame().name(),
                (0.0, 0.0, 0.0),
                s_knee.body_frame().name(),
                (0.0, 0.0, 0.0),
                KNEE_GAP_PER_SPACING * spacing_m,
            )
        )
    return tuple(pairs)


def complete_config(model) -> RobotConfig:
    """The model's config with the standing spacing, pelvis drop and clearance pairs filled in
    where the file leaves them out (the file's own values are kept)."""
    cfg: RobotConfig = model.config
    scale = robot_scale(model)
    changes: dict = {}
    position = cfg.kicking_sole_position_m
    if position is None:
        zero = np.zeros(model.n)
        position = (0.0, float(model.frame_pose(cfg.kicking_sole_frame, zero)[0][1]), 0.0)
        changes["kicking_sole_position_m"] = position
    if cfg.pelvis_drop_m is None:
        changes["pelvis_drop_m"] = PELVIS_DROP_PER_LEG * scale.leg_length_m
    if changes:
        cfg = dataclasses.replace(cfg, **changes)
        model.config = cfg
    if not cfg.clearance:
        cfg = dataclasses.replace(cfg, clearance=default_clearance(model, abs(position[1])))
    return cfg
