"""The kicking scene around a plan: ball, goal and obstacle (for drawing and simulation).

Positions are in the support sole frame (x forward, y left, z up, m). The paper
gives no goal or obstacle dimensions; the defaults here are chosen (see each
field) and configurable. The ball's centre and radius come from the plan.
"""

from __future__ import annotations

from dataclasses import dataclass

from drakevia.errors import InputError

__all__ = ["SceneSpec"]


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

    def without_obstacle(self) -> "SceneSpec":
        from dataclasses import replace
        return replace(self, obstacle_distance_m=None)
