"""Kick the ball to a goal: a target point, a launch speed and direction, or over an obstacle.

The ball ends where the launch sends it: a ground kick's ball slides, rolls and
stops (``flight.roll``, rolling resistance c_rr); an air kick's ball lands
(``flight.ballistic_landing``). The launch comes from one of two models:

* ``"simulation"`` (default): the Drake contact simulation of the planned kick,
  run 0.2 s past t_via (``measure.simulated_launch``), the ball read after the
  foot's last touch, whose velocity and spin the flight models carry on. From
  that state the flight and roll models end within 0.5% of the simulated ball.
  Why not the impulse model alone (the targets missed by 10-17% with it):
  a travel distance goes with the launch speed squared, and (measured on 1-a
  at 0.3 of its speed) the impulse model's foot impulse is 3.9% above the
  simulated one (the servo mobility: the PD servos raise the toe's effective
  mass from 0.19 to 0.61 kg in the model, and the simulated foot gives less);
  the ball model's friction was the ball's 0.4, not the 0.571 Drake combines
  with the floor's 1.0 (a 74 ms slide instead of 50 ms: +3.4% on a roll); and
  an air kick's follow-through can catch the ball again (2-a, surface contact:
  75 ms after the first touch, +17% in distance), as can a toe-contact air
  kick's front face before the toe (then the launch hardly follows the impact
  speed and the loop below fails with that cause).
* ``"impulse"``: the analytic impulse model alone (``predict.predict_launch``),
  no simulation, with the bias above.

``plan_to_goal``:

1. the kick direction psi is the goal's bearing; the strongest kick that way is
   planned (Eq. 9 with ``impact.direction_deg`` = psi). Where psi cannot be
   planned, ``direction.best_reachable_direction`` bisects psi towards 0 and the
   UnreachableError gives the cause first and the best reachable direction;
2. the strongest kick must reach the goal (UnreachableError with its reach); it
   is judged by the impulse model (the strongest yawed kicks make the simulated
   robot fall: Drake's support foot has the torsional friction the planner
   lacks), the re-planned kicks below by ``launch_model``;
3. the kick is re-planned (Eq. 10: same via-point angles, so the same contact
   geometry) at a fraction s of its impact velocity. A goal has a measure that
   grows like s (the square root of a travel distance, the launch speed, the
   speed needed to clear an obstacle), so s <- s goal / measure(s) converges in
   a few steps;
4. the launch direction differs from psi by what the robot's mobility and
   friction turn it; psi is corrected once by the impulse model's error when it
   exceeds ``direction_tolerance_deg`` (step 1), and, with the "simulation"
   launch model, once more by the simulated launch's error after step 3, which
   then runs again (``direction_passes``): the simulated contact pushes the
   ball sideways in ways the impulse model does not see (HOAP-3's real foot at
   theta_f = theta_b = 45 deg: 4.2 deg to the right).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drakevia.ball.predict import Launch
from drakevia.errors import InputError, UnreachableError

__all__ = ["CLEARANCE_SLACK", "LAUNCH_MODELS", "BallPath", "Goal", "TargetPlan", "ball_path", "end_goal",
           "goal_of_spec"]

LAUNCH_MODELS = ("simulation", "impulse")


@dataclass(frozen=True)
class BallPath:
    """A predicted ball path: the predicted launch, the end point (landing or stop, m), samples (N, 3),
    the kind of kick, and the launch state the flight starts from (centre m, velocity m/s, spin rad/s)
    with its source ("impulse" or "simulation")."""

    launch: Launch
    end_m: np.ndarray
    path_m: np.ndarray
    kind: str
    start_m: np.ndarray | None = None
    velocity_m_s: np.ndarray | None = None
    spin_rad_s: np.ndarray | None = None
    source: str = "impulse"

    def distance_m(self, centre_m) -> float:
        """Horizontal distance (m) from ``centre_m`` to the end point."""
        return float(np.linalg.norm((self.end_m - np.asarray(centre_m))[:2]))

    def direction_deg(self, centre_m) -> float:
        """Bearing (deg, from x towards y) of the end point seen from ``centre_m``."""
        d = self.end_m - np.asarray(centre_m)
        return float(np.degrees(np.arctan2(d[1], d[0])))

    @property
    def speed_m_s(self) -> float:
        """The launch speed (m/s) of the flight's start state."""
        v = self.launch.impact.velocity_m_s if self.velocity_m_s is None else self.velocity_m_s
        return float(np.linalg.norm(v))

    def height_at_m(self, centre_m, distance_m: float, radius_m: float) -> float:
        """The ball's lowest point (m above the floor) when its centre is ``distance_m`` (horizontal,
        along the flight) from ``centre_m``; -inf if it lands or stops before."""
        rel = self.path_m[:, :2] - np.asarray(centre_m)[:2]
        reach = np.linalg.norm(rel, axis=1)
        if reach.max() < distance_m:
            return -math.inf
        k = int(np.argmax(reach >= distance_m))
        if k == 0:
            return float(self.path_m[0, 2] - radius_m)
        w = (distance_m - reach[k - 1]) / (reach[k] - reach[k - 1])
        return float(self.path_m[k - 1, 2] + w * (self.path_m[k, 2] - self.path_m[k - 1, 2]) - radius_m)


@dataclass(frozen=True)
class Goal:
    """What the ball should do. kind "end" (stop or first landing at ``target_m``), "speed" (launch at
    ``speed_m_s`` towards ``direction_deg``) or "clear" (an air kick's ball passes ``obstacle``'s
    distance, along ``direction_deg``, its lowest point ``margin`` above the obstacle's height)."""

    kind: str
    direction_deg: float
    target_m: np.ndarray | None = None
    speed_m_s: float | None = None
    obstacle: object | None = None

    def measure(self, path: BallPath, centre_m, radius_m: float) -> float:
        """A measure of ``path`` that grows about linearly with the impact speed."""
        if self.kind == "end":
            return math.sqrt(path.distance_m(centre_m))
        if self.kind == "speed":
            return path.speed_m_s
        return _clearance_speed(path, centre_m, radius_m, self.obstacle)

    def wanted(self, centre_m, path: BallPath, radius_m: float) -> float:
        """The measure the goal asks for."""
        if self.kind == "end":
            assert self.target_m is not None
            return math.sqrt(float(np.linalg.norm(self.target_m[:2] - np.asarray(centre_m)[:2])))
        if self.kind == "speed":
            assert self.speed_m_s is not None
            return self.speed_m_s
        return path.speed_m_s  # "clear": the measure is the speed the path's elevation needs


#: A "clear" goal aims this fraction above the least launch speed that clears the obstacle by its
#: margin (about 2 mm more height at 0.15 m on HOAP-3), so that the goal loop's 1% lands above it.
CLEARANCE_SLACK = 0.02


def _clearance_speed(path: BallPath, centre_m, radius_m: float, obstacle) -> float:
    """The launch speed that, at this path's elevation, clears ``obstacle`` by its margin (flight module)
    with ``CLEARANCE_SLACK``; the measure of a "clear" goal is path speed^2 / that (linear in the speed,
    equal to it at that speed)."""
    from drakevia.ball.flight import launch_speed_for_clearance

    v = path.launch.impact.velocity_m_s if path.velocity_m_s is None else path.velocity_m_s
    start = np.asarray(centre_m if path.start_m is None else path.start_m, dtype=float)
    elevation = math.atan2(float(v[2]), float(np.linalg.norm(v[:2])))
    offset = float(np.linalg.norm(start[:2] - np.asarray(centre_m)[:2]))
    d = obstacle.distance_m - offset
    need = launch_speed_for_clearance(float(start[2]), (d, d), obstacle.height_m, obstacle.margin_m,
                                      elevation, radius_m)
    return path.speed_m_s**2 / (need * (1.0 + CLEARANCE_SLACK))


@dataclass(frozen=True)
class TargetPlan:
    """A kick planned to a goal: the kick, its predicted ball path, the strongest kick it scales."""

    plan: object
    path: BallPath
    strongest: object
    target_m: np.ndarray
    scale: float
    iterations: int
    goal: Goal | None = None


def ball_path(plan, model, ball, settings=None, samples: int = 60, start=None) -> BallPath | None:
    """The predicted ball path of a plan; None if the foot never touches the ball. ``start``: a
    ``measure.SimulatedLaunch`` to fly from instead of the impulse model's launch."""
    from drakevia.ball.flight import ballistic_landing, ballistic_position, roll
    from drakevia.ball.predict import predict_launch

    launch = predict_launch(plan, model, ball, settings)
    if launch is None:
        return None
    centre = np.asarray(plan.ball["centre_m"], dtype=float)
    p0, v, w = centre, launch.impact.velocity_m_s, launch.impact.spin_rad_s
    if start is not None:
        p0, v, w = start.centre_m, start.velocity_m_s, start.spin_rad_s
    kind = plan.kick_spec().impact.kind
    if kind == "air" and v[2] > 0:
        t_land, end = ballistic_landing(p0, v, ball.radius_m)
        path = ballistic_position(p0, v, np.linspace(0.0, t_land, samples))
    else:
        out = roll(p0, v, w, ball)
        end = out.stop_m
        path = np.vstack([p0, out.slip_end_m, end])
    return BallPath(launch, np.asarray(end, dtype=float), np.asarray(path, dtype=float), kind,
                    np.asarray(p0, dtype=float), np.asarray(v, dtype=float), np.asarray(w, dtype=float),
                    "impulse" if start is None else "simulation")


def _ball_model(settings, approach_m_s: float):
    from drakevia.ball.calibrate import simulated_ball_model

    return simulated_ball_model(
        settings, speed_m_s=max(0.2, approach_m_s), rolling_resistance=settings.ball_rolling_resistance
    )


def _path(plan, model, settings, launch_model: str = "impulse") -> BallPath:
    from drakevia.ball.measure import simulated_launch

    first = ball_path(plan, model, _ball_model(settings, 2.0), settings)
    if first is None:
        raise UnreachableError(f"the planned foot never touches the ball ({plan.experiment or 'kick'})")
    contact = first.launch.contact
    approach = float(contact.normal @ contact.foot_velocity_m_s)
    start = None
    if launch_model == "simulation":
        start = simulated_launch(plan, settings)
        if start is None:
            raise UnreachableError(f"in the contact simulation the foot never touches the ball "
                                   f"({plan.experiment or 'kick'})")
    path = ball_path(plan, model, _ball_model(settings, approach), settings, start=start)
    assert path is not None
    return path


def goal_of_spec(spec, centre_m) -> Goal | None:
    """The goal a spec's ``ball`` section asks for (None: kick as the objective asks)."""
    ball = spec.ball
    if ball.target is not None:
        target = np.array([ball.target.x_m, ball.target.y_m, 0.0])
        d = target[:2] - np.asarray(centre_m)[:2]
        return Goal("end", math.degrees(math.atan2(d[1], d[0])), target_m=target)
    if ball.launch is not None:
        return Goal("speed", ball.launch.direction_deg, speed_m_s=ball.launch.speed_m_s)
    if ball.obstacle is not None:
        if spec.impact.kind != "air":
            raise InputError("ball.obstacle", "impact.kind: ground", "an air kick (impact.kind: air)")
        return Goal("clear", spec.impact.direction_deg, obstacle=ball.obstacle)
    return None



def end_goal(spec, target_xy_m, model=None) -> Goal:
    """The "end" goal of a target point (support-sole world, m); its bearing from the ball is the
    direction."""
    from drakevia.model.loading import load_model
    from drakevia.planning.problem import prepare_problem

    centre = prepare_problem(spec, model or load_model(spec.robot)).task.ball_centre_m
    target = np.r_[np.asarray(target_xy_m, dtype=float), 0.0]
    d = target[:2] - centre[:2]
    return Goal("end", math.degrees(math.atan2(d[1], d[0])), target_m=target)
