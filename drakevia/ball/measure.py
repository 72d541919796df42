"""What the simulated ball did: the first foot-ball touch and where the ball ended, from a run's trace.

``drakevia.sim.run.simulate(..., trace=dict)`` records every step's plant
state ("x"), ball centre ("ball_p") and times ("t"). The report's contact time
is the first step with a contact force, which Drake's discrete contact results
give one or two steps after the surfaces meet; ``simulated_first_touch``
instead re-evaluates the box-sphere distance on the recorded states and
interpolates its first zero crossing.
"""

from __future__ import annotations

import numpy as np

__all__ = ["simulated_end", "simulated_first_touch"]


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
