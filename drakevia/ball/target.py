"""Kick the ball to a target point: direction from the target, strength by re-planning the impact speed.

The ball ends where the launch sends it: a ground kick's ball slides, rolls and
stops (``flight.roll``, rolling resistance c_rr); an air kick's ball lands
(``flight.ballistic_landing``). The launch comes from the plan through the
impulse model (``predict.predict_launch``) with the simulation's contact.

``plan_to_target``:

1. the kick direction psi is the bearing of the target from the ball; the
   strongest kick that way is planned (Eq. 9 with ``impact.direction_deg`` = psi);
2. its predicted end point must reach at least the target's distance, otherwise
   UnreachableError gives the farthest predicted distance;
3. the kick is re-planned (Eq. 10: same via-point angles, so the same contact
   geometry) at a fraction s of its impact velocity. The ball's travel scales
   with the launch speed squared (exactly for the roll, nearly for the flight),
   so s <- s sqrt(D / D(s)) converges in a few steps;
4. the launch direction differs from psi by what the robot's mobility and
   friction turn it (typically < 1 deg); psi is corrected once by that error
   when it exceeds ``direction_tolerance_deg``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from drakevia.ball.predict import Launch
from drakevia.errors import UnreachableError

__all__ = ["BallPath", "TargetPlan", "ball_path", "plan_to_target"]


@dataclass(frozen=True)
class BallPath:
    """A predicted ball path: the launch, the end point (landing or stop, m) and samples (N, 3) of it."""

    launch: Launch
    end_m: np.ndarray
    path_m: np.ndarray
    kind: str

    def distance_m(self, centre_m) -> float:
        """Horizontal distance (m) from ``centre_m`` to the end point."""
        return float(np.linalg.norm((self.end_m - np.asarray(centre_m))[:2]))

    def direction_deg(self, centre_m) -> float:
        """Bearing (deg, from x towards y) of the end point seen from ``centre_m``."""
        d = self.end_m - np.asarray(centre_m)
        return float(np.degrees(np.arctan2(d[1], d[0])))


@dataclass(frozen=True)
class TargetPlan:
    """A kick planned to a target: the kick, its predicted ball path, the strongest kick it scales."""

    plan: object
    path: BallPath
    strongest: object
    target_m: np.ndarray
    scale: float
    iterations: int


def ball_path(plan, model, ball, settings=None, samples: int = 60) -> BallPath | None:
    """The predicted ball path of a plan (module docstring); None if the foot never touches the ball."""
    from drakevia.ball.flight import ballistic_landing, ballistic_position, roll
    from drakevia.ball.predict import predict_launch

    launch = predict_launch(plan, model, ball, settings)
    if launch is None:
        return None
    centre = np.asarray(plan.ball["centre_m"], dtype=float)
    v = launch.impact.velocity_m_s
    kind = plan.kick_spec().impact.kind
    if kind == "air" and v[2] > 0:
        t_land, end = ballistic_landing(centre, v, ball.radius_m)
        path = ballistic_position(centre, v, np.linspace(0.0, t_land, samples))
    else:
        out = roll(centre, v, launch.impact.spin_rad_s, ball)
        end = out.stop_m
        path = np.vstack([centre, out.slip_end_m, end])
    return BallPath(launch, np.asarray(end, dtype=float), np.asarray(path, dtype=float), kind)


def _ball_model(settings, approach_m_s: float):
    from drakevia.ball.calibrate import simulated_ball_model

    return simulated_ball_model(
        settings, speed_m_s=max(0.2, approach_m_s), rolling_resistance=settings.ball_rolling_resistance
    )


def _path(plan, model, settings) -> BallPath:
    first = ball_path(plan, model, _ball_model(settings, 2.0), settings)
    if first is None:
        raise UnreachableError(f"the planned foot never touches the ball ({plan.experiment or 'kick'})")
    contact = first.launch.contact
    approach = float(contact.normal @ contact.foot_velocity_m_s)
    path = ball_path(plan, model, _ball_model(settings, approach), settings)
    assert path is not None
    return path


def plan_to_target(
    spec,
    target_xy_m,
    settings=None,
    model=None,
    tolerance: float = 0.01,
    max_iterations: int = 5,
    direction_tolerance_deg: float = 0.5,
) -> TargetPlan:
    """Plan ``spec``'s kick so that the ball ends at ``target_xy_m`` (support-sole world, m; see module).

    settings: the SimSettings of the simulation the ball model is matched to (None: defaults)."""
    from drakevia.model.loading import load_model
    from drakevia.planning.pipeline import plan, replan
    from drakevia.planning.problem import prepare_problem
    from drakevia.sim.settings import SimSettings

    settings = settings or SimSettings()
    model = model or load_model(spec.robot)
    target = np.asarray(target_xy_m, dtype=float)
    centre = prepare_problem(spec, model).task.ball_centre_m
    goal = target - centre[:2]
    distance, bearing = float(np.linalg.norm(goal)), math.degrees(math.atan2(goal[1], goal[0]))
    psi = bearing
    for _ in range(2):
        strongest = plan(spec.replace(impact=dataclasses.replace(spec.impact, direction_deg=psi)), model)
        full = _path(strongest, model, settings)
        error = (bearing - full.direction_deg(centre) + 180.0) % 360.0 - 180.0
        if abs(error) <= direction_tolerance_deg:
            break
        psi += error
    reach = full.distance_m(centre)
    if reach < distance:
        raise UnreachableError(
            f"ball.target: {distance:.3f} m from the ball is beyond the strongest "
            f"{spec.impact.kind} kick towards {bearing:.1f} deg (it reaches {reach:.3f} m)"
        )
    scale, path, kick, k = math.sqrt(distance / reach), full, strongest, 0
    for k in range(1, max_iterations + 1):
        kick = replan(strongest, scale=scale, model=model)
        path = _path(kick, model, settings)
        got = path.distance_m(centre)
        if abs(got - distance) <= tolerance * distance:
            break
        scale *= math.sqrt(distance / got)
    return TargetPlan(kick, path, strongest, np.r_[target, 0.0], scale, k)
