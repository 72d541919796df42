"""build_report: a SimulationReport from the per-step records and events of one simulated run.

The exit velocity is compared with a simple impact model: with u the contact
normal into the ball, the foot's effective mass at the contact point is
m_eff = 1 / (u^T J M^-1 J^T u) (whole-body mass matrix of the floating robot,
joints free) and v_ball = (1 + e) m_eff / (m_eff + m_ball) (u . V_toe) u.

Frames and units: the plan's support-sole world (x forward, y left, z up); m,
s, rad (angles in deg where the name says so), kg, N.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.sim.diagram import SOLE_GRID
from drakevia.sim.report import (
    FALL_DEVIATION_DEG,
    FALL_HEIGHT_RATIO,
    FALL_SOLE_TILT_DEG,
    MIN_SUPPORT_FORCE_N,
    REPORT_SCHEMA_VERSION,
    SimulationReport,
)

if TYPE_CHECKING:
    from drakevia.sim.diagram import SimScene
    from drakevia.sim.scene import SceneSpec
    from drakevia.sim.settings import SimSettings

__all__ = ["ReportInputs", "RunEvents", "build_report"]


def _stats(values: np.ndarray) -> dict[str, float]:
    return {"min": float(np.min(values)), "max": float(np.max(values))}


@dataclass
class RunEvents:
    """What happened during a run, updated step by step (``drakevia.sim.record``).

    Attributes:
        first_contact: {"k": step, "normals": [(normal, point), ...]} of the first foot-ball contact;
            {} without.
        fall_time: when the fall rule first held (s), None if the robot stayed up.
        outcome: "goal", "missed" or "blocked_by_obstacle" once decided, else None.
        crossing: where and when the ball crossed the goal line ({"t_s", "y_m", "z_m"}); {} if it did not.
        touched_obstacle: the ball touched the obstacle.
    """

    first_contact: dict[str, Any] = field(default_factory=dict)
    fall_time: float | None = None
    outcome: str | None = None
    crossing: dict[str, Any] = field(default_factory=dict)
    touched_obstacle: bool = False


@dataclass(frozen=True)
class ReportInputs:
    """What ``build_report`` reads: the run's setting, its per-step records and its events.

    Attributes:
        plan: the KickPlan played (Any: the sim package does not import planning at module level).
        scene: the scene simulated.
        with_obstacle: the obstacle was placed.
        settings: the run's settings.
        sim: the built scene (plant, frames, goal and obstacle geometry).
        records: the per-step records (the ``trace`` arrays of ``simulate``).
        events: first contact, fall, ball outcome, goal-line crossing.
        rect: the support rectangle (x0, x1, y0, y1) in m, sole frame.
        wall_s: the run's wall time in s.
    """

    plan: Any
    scene: SceneSpec
    with_obstacle: bool
    settings: SimSettings
    sim: SimScene
    records: dict[str, np.ndarray]
    events: RunEvents
    rect: tuple[float, float, float, float]
    wall_s: float


def _cop_summary(inp: ReportInputs) -> tuple[dict[str, Any], float]:
    """The support foot's centre of pressure in the sole frame: summary, 10 ms trace and min margin (m)."""
    r, settings, t = inp.records, inp.settings, inp.records["t"]
    x0, x1, y0, y1 = inp.rect
    w = r["support_w"]
    # The support foot's wrench about the sole origin in sole axes; the CoP is where its moment's
    # tangential part vanishes on the sole plane.
    rot = r["sole_R"]
    f_s = np.einsum("kji,kj->ki", rot, w[:, :3])
    m_s = np.einsum("kji,kj->ki", rot, w[:, 3:] - np.cross(r["sole_p"], w[:, :3]))
    loaded = f_s[:, 2] > MIN_SUPPORT_FORCE_N
    fz = np.where(loaded, f_s[:, 2], 1.0)
    cop = np.stack([-m_s[:, 1] / fz, m_s[:, 0] / fz], 1)
    single = loaded & (r["kick_floor_fz"] <= MIN_SUPPORT_FORCE_N)
    edge = np.minimum.reduce([cop[:, 0] - x0, x1 - cop[:, 0], cop[:, 1] - y0, y1 - cop[:, 1]])
    margin = np.where(single, edge, np.inf)
    margin_double = np.where(loaded & ~single, edge, np.inf)
    k_min = int(np.argmin(margin))
    min_margin = float(margin[k_min]) if np.isfinite(margin[k_min]) else float("nan")
    k_dbl = int(np.argmin(margin_double))
    every = max(1, round(0.01 / settings.time_step_s))
    summary = {
        "frame": f"{inp.plan.support_frame} (the moving sole frame)",
        "rectangle_m": {"x": [x0, x1], "y": [y0, y1]},
        "criterion": "single support (the kicking foot off the floor): CoP at least required_margin_m "
        "inside the support rectangle",
        "min_margin_m": min_margin,
        "min_margin_time_s": float(t[k_min]),
        "required_margin_m": settings.cop_margin_m,
        "single_support_fraction": float(single.mean()),
        "double_support_min_margin_m": float(margin_double[k_dbl])
        if np.isfinite(margin_double[k_dbl])
        else None,
        "double_support_min_margin_time_s": float(t[k_dbl]) if np.isfinite(margin_double[k_dbl]) else None,
        "x_m": _stats(cop[loaded, 0]) if loaded.any() else None,
        "y_m": _stats(cop[loaded, 1]) if loaded.any() else None,
        "loaded_fraction": float(loaded.mean()),
        "normal_force_n": _stats(w[:, 2]),
        "trace_step_s": every * settings.time_step_s,
        "trace": [
            [
                round(float(t[k]), 4),
                *(np.round(cop[k], 5).tolist() if loaded[k] else [None, None]),
                round(float(w[k, 2]), 3),
            ]
            for k in range(0, len(t), every)
        ],
        "trace_columns": ["t_s", "x_m", "y_m", "normal_force_n"],
    }
    return summary, min_margin


def _impact(inp: ReportInputs) -> tuple[dict[str, Any], Any, Any, Any]:
    """The foot-ball impact: its summary, the toe velocity before it, the ball's after it and the model's."""
    from drakevia.sim.contacts import effective_mass_kg

    r, t, plan, plant = inp.records, inp.records["t"], inp.plan, inp.sim.plant
    first_contact, m_ball = inp.events.first_contact, inp.scene.ball_mass_kg
    impact: dict[str, Any] = {"detected": bool(first_contact), "restitution_model": inp.settings.restitution}
    if not first_contact:
        return impact, None, None, None
    k = first_contact["k"]
    touching = np.linalg.norm(r["ball_robot_f"], axis=1) > 0
    last = k
    while last + 1 < len(t) and touching[last + 1]:
        last += 1
    episodes = int(np.sum(touching[1:] & ~touching[:-1]))
    toe_v = r["toe_v"][k - 1]
    ball_after = r["ball_v"][last]
    normals = first_contact["normals"]
    if normals:
        u = np.mean([n for n, _ in normals], axis=0)
        u /= np.linalg.norm(u)
        point = np.mean([p for _, p in normals], axis=0)
    else:  # no point-pair normal recorded: use the force direction
        u = r["ball_robot_f"][k] / np.linalg.norm(r["ball_robot_f"][k])
        point = r["ball_p"][k - 1] - inp.sim.ball_radius_m * u
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, r["x"][k - 1])
    toe_body = plant.GetFrameByName(plan.toe_frame, inp.sim.robot).body()
    m_eff = effective_mass_kg(plant, ctx, toe_body, point, u)
    e = inp.settings.restitution
    model_v = (1 + e) * m_eff / (m_eff + m_ball) * float(u @ toe_v) * u
    along = float(u @ ball_after)
    implied_e = along * (m_eff + m_ball) / (m_eff * float(u @ toe_v)) - 1 if u @ toe_v > 0 else None
    impact.update({
        "time_s": float(t[k]), "planned_time_s": float(plan.t_via[0]), "contact_steps": int(last - k + 1),
        "contact_episodes": episodes, "contact_end_s": float(t[last]), "normal_into_ball": u.tolist(),
        "contact_point_m": point.tolist(), "effective_mass_kg": m_eff, "ball_mass_kg": m_ball,
        "toe_speed_along_normal_m_s": float(u @ toe_v), "ball_speed_along_normal_m_s": along,
        "implied_restitution": implied_e,
        "planned_toe_velocity_m_s": list(plan.impact["velocity_m_s"]),
        "planned_toe_position_m": list(plan.impact["position_m"]),
        "toe_position_at_impact_m": r["toe_p"][k - 1].tolist()})
    return impact, toe_v, ball_after, model_v


def _ball_summary(inp: ReportInputs) -> tuple[dict[str, Any], str]:
    """Where the ball went, and its outcome (decided here if the run did not decide it)."""
    r, sim, ev, with_obstacle = inp.records, inp.sim, inp.events, inp.with_obstacle
    outcome = ev.outcome
    if outcome is None:
        back = sim.obstacle_x_m[1] if with_obstacle and sim.obstacle_x_m is not None else None
        if back is not None and ev.touched_obstacle and r["ball_p"][:, 0].max() < back + sim.ball_radius_m:
            outcome = "blocked_by_obstacle"
        else:
            outcome = "missed"
    apex = int(np.argmax(r["ball_p"][:, 2]))
    obstacle = sim.obstacle_x_m if with_obstacle else None
    ball: dict[str, Any] = {
        "final_position_m": r["ball_p"][-1].tolist(), "max_height_m": float(r["ball_p"][apex, 2]),
        "max_height_x_m": float(r["ball_p"][apex, 0]), "max_x_m": float(r["ball_p"][:, 0].max()),
        "touched_obstacle": bool(ev.touched_obstacle), "touched_goal_frame": bool((r["ball_goal"] > 0).any()),
        "goal_line_crossing": ev.crossing or None, "goal_line_x_m": sim.goal_x_m, "goal_y_m": sim.goal_y_m,
        "obstacle_x_m": list(obstacle) if obstacle is not None else None}
    if obstacle is not None:
        x_front = obstacle[0]
        over = np.flatnonzero((r["ball_p"][:-1, 0] < x_front) & (r["ball_p"][1:, 0] >= x_front))
        ball["height_at_obstacle_m"] = float(r["ball_p"][over[0] + 1, 2]) if len(over) else None
    return ball, outcome


def _robot_summary(inp: ReportInputs) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """Joint tracking, pelvis and torso summaries."""
    r, sim, plan, t = inp.records, inp.sim, inp.plan, inp.records["t"]
    err = np.abs(r["q_err"])
    limits = sim.effort_limits_nm
    u_abs = np.abs(r["u"][1:])
    saturated = (u_abs >= 0.999 * limits).mean(axis=0) if len(u_abs) else np.zeros(len(limits))
    tracking = {"max_abs_error_rad": dict(zip(plan.joint_names, err.max(axis=0).round(6).tolist())),
                "max_abs_error_until_tf_rad": float(err[t <= plan.tf].max()),
                "saturated_fraction": dict(zip(sim.actuated_joints, saturated.round(4).tolist()))}
    pelvis = {
        "height_m": {**_stats(r["pelvis_p"][:, 2]), "start": float(r["pelvis_p"][0, 2])},
        "tilt_deg": _stats(r["pelvis_tilt"]),
        "deviation_from_plan_deg_max": float(r["pelvis_dev"].max()),
        "height_below_plan_m_max": float((r["pelvis_plan_z"] - r["pelvis_p"][:, 2]).max()),
        "fall_rule": f"pelvis orientation > {FALL_DEVIATION_DEG:g} deg from the plan's, support sole tilt > "
        f"{FALL_SOLE_TILT_DEG:g} deg, pelvis below {FALL_HEIGHT_RATIO:g} x the plan's height, "
        f"or a robot part other than the feet on the floor",
    }
    return tracking, pelvis, {"tilt_deg": _stats(r["torso_tilt"])}


def _settings_summary(inp: ReportInputs) -> dict[str, Any]:
    """The run's settings with the contact and controller models spelled out."""
    return {
        **inp.settings.to_dict(),
        "solver": "SAP",
        "contact_model": "point",
        "contact_pairs": f"soles on the floor through a {SOLE_GRID[0]} x {SOLE_GRID[1]} grid of contact "
        "points per sole; the sole boxes, shank/thigh cylinders, ball, goal and obstacle "
        "boxes with point contact",
        "controller": "Drake PD-controlled joint actuators, u = clamp(-kp (q - q_plan) - kd (v - v_plan) "
        "+ tau_plan, -effort, effort)",
        "effort_limits_nm": dict(zip(inp.sim.actuated_joints, inp.sim.effort_limits_nm.tolist())),
    }


def _episodes(touching: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) step of every run of True in ``touching``."""
    edges = np.diff(np.r_[0, touching.astype(int), 0])
    return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist()))


def swing_floor_summary(t: np.ndarray, force_n: np.ndarray, tf: float, ramp_s: float) -> dict[str, Any]:
    """The kicking (swing) foot's floor contact: lift-off, touch-down and every contact in between.

    ``force_n`` (K,): the floor's normal force on the kicking foot per step (N). Lift-off is the first
    step without it; touch-down the start of the contact that lasts to the end of the run (None if the
    run ends in the air). A swing contact is any contact episode between them; ``contact_away_from_ends``
    holds if one of them reaches into the window [``ramp_s``, tf - ``ramp_s``] (between the plan's
    clearance ramps, where the sole must be off the floor by the clearance), or if the foot leaves the
    floor later than ``ramp_s`` or lands earlier than tf - ``ramp_s``.
    """
    touching = np.asarray(force_n) > 0
    touching[0] = True  # the run starts standing on both feet (no contact results at step 0)
    episodes = _episodes(touching)
    first_end = episodes[0][1]
    lift = float(t[first_end + 1]) if first_end + 1 < len(t) else None
    last = episodes[-1] if len(episodes) > 1 and episodes[-1][1] == len(t) - 1 else None
    land = float(t[last[0]]) if last is not None else None
    swing = [ep for ep in episodes[1:] if ep is not last]
    away = [ep for ep in swing if t[ep[1]] >= ramp_s and t[ep[0]] <= tf - ramp_s]
    late = lift is None or lift > ramp_s
    early = land is not None and land < tf - ramp_s
    return {
        "lift_off_s": lift, "touch_down_s": land, "window_s": [ramp_s, tf - ramp_s],
        "swing_contacts": [{"start_s": float(t[a]), "end_s": float(t[b]),
                            "max_force_n": float(np.max(force_n[a:b + 1]))} for a, b in swing],
        "contact_away_from_ends": bool(away or late or early),
        "criterion": "no kicking-foot floor contact in the window between the clearance ramps, lift-off "
        "before the first ramp's end and touch-down after the closing ramp's start",
    }


def _as_list(v: Any) -> list[float] | None:
    return None if v is None else np.asarray(v).tolist()


def build_report(inp: ReportInputs) -> SimulationReport:
    """The SimulationReport of one run from its per-step records and events (see ``ReportInputs``)."""
    r, plan, settings, scene = inp.records, inp.plan, inp.settings, inp.scene
    t = r["t"]
    slip = np.linalg.norm(r["sole_p"][:, :2] - r["sole_p"][0, :2], axis=1)
    cop_summary, min_margin = _cop_summary(inp)
    impact, toe_v, ball_after, model_v = _impact(inp)
    notes = [] if inp.events.first_contact else ["the foot never touched the ball"]
    ball, outcome = _ball_summary(inp)
    tracking, pelvis, torso = _robot_summary(inp)
    return SimulationReport(
        schema_version=REPORT_SCHEMA_VERSION,
        experiment=plan.experiment,
        kick_kind=plan.kick_spec().impact.kind,
        with_obstacle=inp.with_obstacle,
        duration_s=float(t[-1]),
        wall_time_s=float(inp.wall_s),
        fell=inp.events.fall_time is not None,
        fall_time_s=inp.events.fall_time,
        support_tilt_deg_max=float(r["sole_tilt"].max()),
        support_slip_m_max=float(slip.max()),
        cop_inside_sole=bool(np.isfinite(min_margin) and min_margin >= settings.cop_margin_m),
        toe_velocity_at_impact_m_s=_as_list(toe_v),
        ball_velocity_after_impact_m_s=_as_list(ball_after),
        ball_velocity_model_m_s=_as_list(model_v),
        ball_outcome=outcome,
        impact=impact,
        pelvis=pelvis,
        torso=torso,
        cop=cop_summary,
        tracking=tracking,
        ball=ball,
        scene={
            **asdict(scene),
            "with_obstacle": inp.with_obstacle,
            "ball_radius_m": inp.sim.ball_radius_m,
            "ball_centre_m": inp.sim.ball_centre_m.tolist(),
        },
        settings=_settings_summary(inp),
        plan={
            "experiment": plan.experiment,
            "tf_s": plan.tf,
            "t_via_s": list(plan.t_via),
            "impact_velocity_m_s": list(plan.impact["velocity_m_s"]),
            "success": plan.success,
        },
        notes=notes,
        swing_floor=swing_floor_summary(t, r["kick_floor_fz"], plan.tf,
                                        plan.kick_spec().limits.clearance_ramp_s),
    )
