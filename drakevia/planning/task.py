"""The kick task: from the ball and the foot posture to the via-point conditions (Eqs. 21-24).

Frame: the support sole's origin (under its ankle, on the floor), x forward,
y left, z up. The support foot's toe is the front edge of its sole rectangle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drakevia.errors import InputError
from drakevia.model.humanoid import GRAVITY_M_S2, HumanoidModel
from drakevia.planning.spec import KickSpec

__all__ = ["KickTask", "box_contact_point", "rot_y", "rot_z", "rotation_error"]


def rot_z(angle_rad: float) -> np.ndarray:
    """The rotation by ``angle_rad`` about z (yaw)."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def box_contact_point(centre_m, half_extents_m, normal, near_m, tol: float = 1e-9) -> np.ndarray:
    """The point of a box (its frame) that a sphere touching it along the unit ``normal`` (box frame,
    out of the box into the ball) meets: the box's support point in that direction. Where the
    support is an edge or a face (a normal component within ``tol`` of 0), the point of it
    nearest ``near_m``. A sphere touching there keeps a signed distance >= 0 to the whole box."""
    c, h, n = (np.asarray(a, dtype=float) for a in (centre_m, half_extents_m, normal))
    free = np.abs(n) <= tol
    return np.where(free, np.clip(near_m, c - h, c + h), c + np.sign(n) * h)


def rot_y(angle_rad: float) -> np.ndarray:
    """The rotation matrix (3, 3) about y by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_error(rot, target: np.ndarray):
    """sin(angle) x axis of target^T rot, in the target's frame (zero iff rot = target near it)."""
    e = target.T @ rot
    return 0.5 * np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])


@dataclass(frozen=True)
class KickTask:
    """What must hold at the impact via-point, and what to maximise there.

    Attributes:
        ball_centre_m: ball centre; ball_radius_m: its radius.
        toe_position_m: P_d, the kicking toe's target position (the contact point).
        toe_rotation: R_d, the kicking sole's target orientation (pitched toe-down by theta_f).
        fixed_velocity_axes: indices of toe velocity components held at zero (ground: y, z; air: y).
        kind: "ground" (maximise V_x, Eq. 23) or "air" (maximise 2 V_x V_z / g, Eq. 24).
        heading: rotation about z by the kick direction psi; velocity components are
            taken in its axes (x along psi, y across, z up).
        contact_point_m: where the foot meets the ball (on the ball's surface).
        contact_normal: the unit normal there, out of the foot into the ball.
        contact_in_foot_m: the foot point (sole frame) that meets it, or None (the toe).
        ball_objective: None (maximise the toe's measure) or a ``drakevia.ball.objective``
            BallSpeedObjective (``impact.objective: ball_speed``).
    """

    ball_centre_m: np.ndarray
    ball_radius_m: float
    toe_position_m: np.ndarray
    toe_rotation: np.ndarray
    fixed_velocity_axes: tuple[int, ...]
    kind: str
    toe_frame: str
    support_toe_x_m: float
    heading: np.ndarray = field(default_factory=lambda: np.eye(3))
    contact_point_m: np.ndarray | None = None
    contact_normal: np.ndarray | None = None
    contact_in_foot_m: np.ndarray | None = None
    ball_objective: Any = field(default=None, compare=False, repr=False)

    @classmethod
    def from_spec(cls, spec: KickSpec, model: HumanoidModel, standing_q: np.ndarray) -> "KickTask":
        """The task of ``spec`` for ``model`` standing at ``standing_q`` (rad)."""
        from drakevia.ball.sdf import kicking_sole_box

        cfg = model.config
        toe_x = cfg.support_rectangle.x_m[1]
        toe_standing = model.frame_pose(cfg.kicking_toe_frame, standing_q)[0]
        sole_p, sole_standing = model.frame_pose(cfg.kicking_sole_frame, standing_q)
        ball = spec.ball
        lateral = float(toe_standing[1]) if ball.lateral_m is None else ball.lateral_m
        centre = np.array([toe_x + ball.distance_m, lateral, ball.height_m])
        theta_b = np.radians(spec.impact.contact_angle_deg)
        heading = rot_z(np.radians(spec.impact.direction_deg))
        r = ball.radius
        normal = heading @ np.array([np.cos(theta_b), 0.0, np.sin(theta_b)])
        contact = centre - r * normal
        rotation = heading @ rot_y(np.radians(spec.impact.foot_angle_deg)) @ sole_standing
        axes = (1, 2) if spec.impact.kind == "ground" else (1,)
        toe_target, in_foot = contact, None
        if spec.impact.contact == "surface":
            # The toe frame is parallel to the sole frame: place the toe so that the box's
            # support point along the normal sits on the contact point.
            toe_local = sole_standing.T @ (toe_standing - sole_p)
            box = kicking_sole_box(model)
            in_foot = box_contact_point(box.centre_m, box.half_extents_m, rotation.T @ normal, toe_local)
            if float((rotation.T @ normal)[0]) < -1e-9:
                raise InputError("impact.contact_angle_deg", spec.impact.contact_angle_deg,
                                 f"a contact the front of the foot can make at foot_angle_deg = "
                                 f"{spec.impact.foot_angle_deg:g} (the foot's normal there points backward)")
            toe_target = contact + rotation @ (toe_local - in_foot)
        ball_objective = None
        if spec.impact.objective == "ball_speed":
            ball_objective = _ball_objective(spec, model, normal, heading, rotation, toe_target, contact)
        return cls(centre, r, toe_target, rotation, axes, spec.impact.kind, cfg.kicking_toe_frame, toe_x,
                   heading, contact, normal, in_foot, ball_objective)

    # The toe frame and the sole frame are parallel (both fixed on the foot with
    # the same axes), so the toe frame's rotation is the sole's posture R.
    def residual(self, model: HumanoidModel, q, v):
        """Equalities at the impact: position (3, m), posture (3, sin of angle), fixed velocities (m/s)."""
        p, rot = model.frame_pose(self.toe_frame, q)
        _, vel = model.frame_velocity(self.toe_frame, q, v)
        return np.concatenate([p - self.toe_position_m, rotation_error(rot, self.toe_rotation),
                               (self.heading.T @ vel)[list(self.fixed_velocity_axes)]])

    @property
    def forward_axes(self) -> tuple[int, ...]:
        """Toe velocity components that must be >= 0 at impact: the kick goes toward the ball
        (x) and, for an air kick, upward (z). Without this the air cost 2 V_x V_z / g is also
        maximised by kicking backward and down."""
        return (0,) if self.kind == "ground" else (0, 2)

    def objective(self, velocity):
        """The quantity to maximise from the toe velocity (world axes; m/s for ground; m for air)."""
        velocity = self.heading.T @ velocity
        if self.kind == "ground":
            return velocity[0]
        return 2.0 * velocity[0] * velocity[2] / GRAVITY_M_S2

    def cost(self, model: HumanoidModel, q, v):
        """Minimised cost: minus the objective (the ball's, with ``ball_objective``)."""
        if self.ball_objective is not None:
            return -self.ball_objective(q, v)
        _, vel = model.frame_velocity(self.toe_frame, q, v)
        return -self.objective(vel)



def _ball_objective(spec: KickSpec, model: HumanoidModel, normal, heading, rotation, toe_target, contact):
    """The BallSpeedObjective of a spec: the foot point that meets the ball, in the toe frame (whose
    posture at impact is ``rotation``), and the restitution of the simulated contact."""
    from drakevia.ball.calibrate import simulated_ball_model
    from drakevia.ball.objective import BallSpeedObjective

    ball = simulated_ball_model()
    point = np.asarray(rotation).T @ (np.asarray(contact) - np.asarray(toe_target))
    return BallSpeedObjective(model, model.config.kicking_toe_frame, point, np.asarray(normal), heading,
                              spec.impact.kind, ball.mass_kg, float(ball.e(2.0)))
