"""The kicking scene around a plan: ball, goal and obstacle (for drawing and simulation).

Positions are in the support sole frame (x forward, y left, z up, m). The paper
gives no goal or obstacle dimensions; the defaults here are chosen (see each
field) and configurable. The ball's centre and radius come from the plan.
"""

from __future__ import annotations

from dataclasses import dataclass

from drakevia.errors import DrakeviaError, InputError

__all__ = ["SceneSpec", "ball_scale_warning", "scene_for_plan", "scene_for_robot"]


@dataclass(frozen=True)
class SceneSpec:
    """Scene dimensions in m and kg.

    ball_mass_kg: the ball's mass (chosen: 50 g, a light plastic ball).
    goal_distance_m: x of the goal mouth's line, measured from the ball centre.
    goal_width_m / goal_height_m: the goal mouth (a frame of posts and a bar).
    obstacle_distance_m: x of the obstacle's front face, from the ball centre;
        None = no obstacle.
    obstacle_height_m / obstacle_thickness_m / obstacle_width_m: a box on the floor.

    Why these defaults (checked in simulation, ``bench/simulate_all.py``; the
    plans' ball has radius r = 3.5 cm, centre 13.3 cm ahead of the support sole):
    - obstacle: a low barrier 4 cm high, 2 cm thick, 40 cm wide, its front face
      30 cm from the ball. It is higher than r, so a ball rolling along the
      floor meets it above its centre and cannot climb it: every simulated
      ground kick (Table 1 and 2) stops there. The Table 1 air kicks pass it
      with the ball's lowest point 7-11 cm up. The half-speed air re-plans of
      Table 2 lift the ball's lowest point at most 2-3 cm, less than r, so no
      barrier that stops a rolling ball can let them through.
    - goal: mouth 1 m from the ball, 40 cm wide, 20 cm high (posts and bar of
      2 cm square section). Air-kicked balls come down after 0.4-0.6 m and cross
      the line rolling; every simulated kick without the obstacle scores.
    """

    ball_mass_kg: float = 0.05
    goal_distance_m: float = 1.0
    goal_width_m: float = 0.40
    goal_height_m: float = 0.20
    obstacle_distance_m: float | None = 0.30
    obstacle_height_m: float = 0.04
    obstacle_thickness_m: float = 0.02
    obstacle_width_m: float = 0.40

    def __post_init__(self) -> None:
        for name in ("ball_mass_kg", "goal_distance_m", "goal_width_m", "goal_height_m", "obstacle_height_m",
                     "obstacle_thickness_m", "obstacle_width_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value > 0 and value < 100):
                raise InputError(f"scene.{name}", value, "a positive size in m (or mass in kg) below 100")
        if self.obstacle_distance_m is not None:
            if not 0 < self.obstacle_distance_m < self.goal_distance_m:
                raise InputError("scene.obstacle_distance_m", self.obstacle_distance_m,
                                 f"None or a distance in (0, goal_distance_m = {self.goal_distance_m}) m")

    def without_obstacle(self) -> SceneSpec:
        """A copy without the obstacle."""
        from dataclasses import replace
        return replace(self, obstacle_distance_m=None)


HOAP3_LEG_M = 0.25     # HOAP-3's leg length (support sole to pelvis at q = 0): the scale the defaults are for
HOAP3_BALL_M = 0.035   # the radius those defaults were chosen with


def scene_for_robot(leg_length_m: float, ball_radius_m: float) -> SceneSpec:
    """The default scene scaled to a robot and its ball (HOAP-3's and its 3.5 cm ball: ``SceneSpec()``).

    Distances and the goal scale with the leg length; the obstacle's height with the ball
    (it must stand above the ball's centre to stop a rolling ball); the ball's mass with its
    surface (a hollow ball: 50 g at 3.5 cm, 0.49 kg at 11 cm, a football's).
    """
    s = leg_length_m / HOAP3_LEG_M
    b = ball_radius_m / HOAP3_BALL_M
    base = SceneSpec()
    return SceneSpec(
        ball_mass_kg=base.ball_mass_kg * b * b,
        goal_distance_m=base.goal_distance_m * s,
        goal_width_m=max(base.goal_width_m * s, 6 * ball_radius_m),
        goal_height_m=max(base.goal_height_m * s, 3 * ball_radius_m),
        obstacle_distance_m=base.obstacle_distance_m * s if base.obstacle_distance_m else None,
        obstacle_height_m=base.obstacle_height_m * b,
        obstacle_thickness_m=base.obstacle_thickness_m * s,
        obstacle_width_m=max(base.obstacle_width_m * s, 6 * ball_radius_m),
    )


def scene_for_plan(plan) -> SceneSpec:
    """``scene_for_robot`` for a saved plan's robot and ball; ``SceneSpec()`` for HOAP-3's scale."""
    from drakevia.model.defaults import robot_scale
    from drakevia.model.loading import load_model

    source = getattr(plan, "robot_config", "") or None
    radius = float(plan.ball["radius_m"])
    try:
        leg = robot_scale(load_model(source)).leg_length_m
    except DrakeviaError:  # a plan of a robot whose config is gone: keep the unscaled defaults
        return SceneSpec()
    if abs(leg - HOAP3_LEG_M) < 1e-9 and abs(radius - HOAP3_BALL_M) < 1e-9:
        return SceneSpec()
    return scene_for_robot(leg, radius)


def ball_scale_warning(leg_length_m: float, ball_radius_m: float) -> str | None:
    """A one-line warning when the ball is far from the robot's scale (outside 0.5-2 x 0.14 leg lengths)."""
    nominal = HOAP3_BALL_M / HOAP3_LEG_M * leg_length_m
    if 0.5 * nominal <= ball_radius_m <= 2.0 * nominal:
        return None
    return (f"ball radius {ball_radius_m:.3f} m is out of scale for a robot with {leg_length_m:.3f} m legs "
            f"(about {nominal:.3f} m expected: set ball.height_m / ball.radius_m)")
