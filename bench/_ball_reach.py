"""How far the strongest air kick sends the ball, per impact posture (``bench_ball.py --reach``).

For each case and impact posture (theta_f, theta_b and the objective), the
strongest kick (Eq. 9) is planned, then simulated in Drake (no obstacle, 1 s
past t_via) and the ball's first landing is read. Printed beside it: the toe's
velocity and its 2 V_x V_z / g (the paper's measure), the launch the impulse
model predicts, the simulated launch (speed, elevation), the lowest point of
the kicking sole box at t_via and the normal approach speed n . v_foot. These
say what limits an air kick: the elevation is set by the contact normal (and
friction), the speed by the foot's approach along it.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np


def _spec(case: str, foot: str, posture: str, follow_through_s: float):
    from drakevia.planning.experiments import experiment_spec

    parts = posture.split(":")
    theta_f, theta_b = float(parts[0]), float(parts[1])
    objective = parts[2] if len(parts) > 2 else "toe"
    spec = experiment_spec(case, foot=foot)
    impact = dataclasses.replace(spec.impact, foot_angle_deg=theta_f, contact_angle_deg=theta_b,
                                 objective=objective)
    limits = spec.limits
    if spec.limits.ball_clearance and follow_through_s > 0:
        limits = dataclasses.replace(limits, follow_through_s=follow_through_s)
    return spec.replace(impact=impact, limits=limits)


def lowest_box_point_m(plan, model, t_s: float) -> float:
    """The lowest height (m) of the kicking sole box's corners at ``t_s``."""
    from drakevia.ball.sdf import kicking_sole_box

    box = kicking_sole_box(model)
    q = plan.trajectory().value(np.array([t_s]))[0]
    p, rot = model.frame_pose(box.frame, q)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    corners = np.asarray(box.centre_m) + signs * np.asarray(box.half_extents_m)
    return float(np.min(p[2] + corners @ rot.T[:, 2]))


def reach(cases: list[str], postures: list[str], foot: str, dt: float, follow_through_s: float) -> None:
    from drakevia.ball.measure import simulated_end
    from drakevia.ball.target import _path
    from drakevia.errors import DrakeviaError
    from drakevia.model.loading import load_model
    from drakevia.planning.pipeline import plan
    from drakevia.sim.run import simulate
    from drakevia.sim.scene import SceneSpec
    from drakevia.sim.settings import SimSettings

    model = load_model()
    settings = SimSettings(time_step_s=dt)
    scene = SceneSpec(goal_distance_m=8.0, obstacle_distance_m=None)
    print(f"foot {foot}, follow-through {follow_through_s:g} s, time step {dt * 1e3:g} ms")
    print("| case | theta_f:theta_b:objective | toe V (m/s) | toe 2VxVz/g (m) | n.v_foot (m/s) "
          "| lowest box point at t_via (mm) | predicted launch (m/s, deg) | predicted landing (m) "
          "| simulated launch (m/s, deg) | simulated landing (m, deg) | touches | plan (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for case in cases:
        for posture in postures:
            spec = _spec(case, foot, posture, follow_through_s)
            wall = time.perf_counter()
            try:
                kick = plan(spec, model)
            except DrakeviaError as exc:
                print(f"| {case} | {posture} | not planned: {str(exc).splitlines()[0][:160]} |", flush=True)
                continue
            wall = time.perf_counter() - wall
            v = np.asarray(kick.impact["velocity_m_s"], dtype=float)
            centre = np.asarray(kick.ball["centre_m"], dtype=float)
            path = _path(kick, model, settings, "impulse")
            c = path.launch.contact
            approach = float(c.normal @ c.foot_velocity_m_s)
            vp = path.launch.impact.velocity_m_s
            trace: dict = {}
            report = simulate(kick, scene, with_obstacle=False, settings=settings, trace=trace,
                              duration_s=float(kick.t_via[0]) + 1.0)
            touching = np.linalg.norm(trace["ball_robot_f"], axis=1) > 0
            touches = int(np.count_nonzero(touching[1:] & ~touching[:-1]))
            vs = np.asarray(report.ball_velocity_after_impact_m_s or [np.nan] * 3, dtype=float)
            contact_end = float(report.impact.get("contact_end_s", c.time_s)) if report.impact else c.time_s
            end = simulated_end(trace, "air", float(kick.ball["radius_m"]), contact_end)
            d = end[:2] - centre[:2]
            low = lowest_box_point_m(kick, model, float(kick.t_via[0]))
            print(f"| {case} | {posture} | ({v[0]:.2f}, {v[1]:.2f}, {v[2]:.2f}) | {2 * v[0] * v[2] / 9.81:.3f} "
                  f"| {approach:.3f} | {low * 1e3:.1f} | {np.linalg.norm(vp):.3f}, {_elev(vp):.1f} "
                  f"| {path.distance_m(centre):.3f} | {np.linalg.norm(vs):.3f}, {_elev(vs):.1f} "
                  f"| {np.linalg.norm(d):.3f}, {math.degrees(math.atan2(d[1], d[0])):+.2f} | {touches} "
                  f"| {wall:.0f} |", flush=True)


def _elev(v) -> float:
    v = np.asarray(v, dtype=float)
    return float(np.degrees(np.arctan2(v[2], np.linalg.norm(v[:2]))))
