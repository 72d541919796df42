"""What the simulated ball did: the first foot-ball touch and where the ball ended, from a run's trace.

``drakevia.sim.run.simulate(..., trace=dict)`` records every step's plant
state ("x"), ball centre ("ball_p") and times ("t"). The report's contact time
is the first step with a contact force, which Drake's discrete contact results
give one or two steps after the surfaces meet; ``simulated_first_touch``
instead re-evaluates the box-sphere distance on the recorded states and
interpolates its first zero crossing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SimulatedLaunch", "simulated_end", "simulated_first_touch", "simulated_launch"]


def simulated_first_touch(plan, trace: dict, settings, model, window_s: float = 0.02) -> float | None:
    """The first time (s) the simulated kicking sole box touches the simulated ball.

    The box-sphere distance from the recorded states, its first zero crossing interpolated between steps. (The
    report's contact time is the first step with a contact force, one step or two later.)"""
    from drakevia.ball.sdf import box_point_distance, kicking_sole_box
    from drakevia.sim.diagram import build_scene
    from drakevia.sim.scene import SceneSpec

    box = kicking_sole_box(model)
    sim = build_scene(plan, SceneSpec(), False, settings)
    plant = sim.plant
    ctx = plant.CreateDefaultContext()
    frame = plant.GetFrameByName(model.config.kicking_sole_frame, sim.robot)
    t, x, ball = trace["t"], trace["x"], trace["ball_p"]
    nq, r = plant.num_positions(), float(plan.ball["radius_m"])
    prev = None
    for k in np.flatnonzero(np.abs(t - plan.t_via[0]) <= window_s):
        plant.SetPositions(ctx, x[k][:nq])
        local = frame.CalcPoseInWorld(ctx).inverse().multiply(ball[k])
        d = float(box_point_distance(local, box.centre_m, box.half_extents_m)[0][0] - r)
        if d <= 0:
            if prev is None:
                return float(t[k])
            return float(t[k - 1] + (t[k] - t[k - 1]) * prev / (prev - d))
        prev = d
    return None


def simulated_end(report_trace: dict, kind: str, radius_m: float, contact_end_s: float) -> np.ndarray:
    """Where the simulated ball stops (ground) or first lands (air) after the kick."""
    t, p = report_trace["t"], report_trace["ball_p"]
    after = t > contact_end_s
    if kind == "air":
        z = p[:, 2]
        up = np.flatnonzero(after & (z > radius_m + 2e-3))
        if len(up):
            down = np.flatnonzero((np.arange(len(t)) > up[0]) & (z <= radius_m + 1e-4))
            if len(down):
                return p[down[0]]
    return p[-1]


@dataclass(frozen=True)
class SimulatedLaunch:
    """The simulated ball one step after the foot contact ends: time (s), centre (m), velocity (m/s) and
    spin (rad/s), world = support-sole frame."""

    time_s: float
    centre_m: np.ndarray
    velocity_m_s: np.ndarray
    spin_rad_s: np.ndarray


def simulated_launch(plan, settings=None, after_s: float = 0.2) -> SimulatedLaunch | None:
    """Simulate ``plan`` in Drake (no obstacle) until ``after_s`` past t_via and read the ball one step
    after the foot's last contact with it; None if the foot never touched the ball, UnreachableError if
    the simulated robot fell before the kick.

    This is the contact simulation of the kick only (~1 s of simulated time): the launch the Drake scene
    gives, spin included, for the flight and roll models to carry on. The window is long because the
    swing's follow-through may catch the ball again: an air kick (2-a, surface contact, toe at 1.7 m/s)
    touches it for 6 ms at t_via and again 75 ms later, which sends it 17% further."""
    from drakevia.sim.diagram import build_scene
    from drakevia.sim.run import simulate
    from drakevia.sim.scene import SceneSpec
    from drakevia.sim.settings import SimSettings

    settings = settings or SimSettings()
    scene = SceneSpec(goal_distance_m=8.0, obstacle_distance_m=None)
    trace: dict = {}
    report = simulate(plan, scene, with_obstacle=False, settings=settings, trace=trace,
                      duration_s=float(plan.t_via[0]) + after_s)
    end = report.impact.get("contact_end_s") if report.impact else None
    if end is None:
        if report.fell:
            from drakevia.errors import UnreachableError

            raise UnreachableError(f"the simulated robot falls at t = {report.fall_time_s:.3f} s, before it "
                                   f"kicks ({plan.experiment or 'kick'}: the kick is too strong for the "
                                   "simulated support foot)")
        return None
    t = trace["t"]
    touching = np.flatnonzero(np.linalg.norm(trace["ball_robot_f"], axis=1) > 0)
    # After the last touch, not the first episode's end (see the docstring; the toe-contact air kicks
    # of Table 1 also touch the ball with the foot's front face first and then again with the toe).
    k = min(int(touching[-1]) + 1, len(t) - 1)
    sim = build_scene(plan, scene, False, settings)
    ctx = sim.plant.CreateDefaultContext()
    sim.plant.SetPositionsAndVelocities(ctx, trace["x"][k])
    velocity = sim.ball.EvalSpatialVelocityInWorld(ctx)
    return SimulatedLaunch(float(t[k]), np.array(trace["ball_p"][k], dtype=float),
                           np.array(velocity.translational(), dtype=float),
                           np.array(velocity.rotational(), dtype=float))
