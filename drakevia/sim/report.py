"""SimulationReport: what one simulated kick did, and how it is built from the run's records.

Every number is measured in the simulation, not taken from the plan: support-foot
tilt and slip, the centre of pressure from the support foot's contact forces, the
toe velocity when the ball contact starts, the ball's exit velocity and where the
ball goes. ``build_report`` turns the per-step records of ``simulate`` (see its
``trace``) into the report; the report is versioned JSON (``save`` / ``load``).

The exit velocity is compared with a simple impact model: with u the contact
normal into the ball, the foot's effective mass at the contact point is
m_eff = 1 / (u^T J M^-1 J^T u) (whole-body mass matrix of the floating robot,
joints free) and v_ball = (1 + e) m_eff / (m_eff + m_ball) (u . V_toe) u.

Frames and units: the plan's support-sole world (x forward, y left, z up); m,
s, rad (angles in the report in deg where the name says so), kg, N.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from drakevia._io import atomic_write
from drakevia.errors import SchemaError
from drakevia.sim.diagram import SOLE_GRID

__all__ = ["FALL_DEVIATION_DEG", "FALL_HEIGHT_RATIO", "FALL_SOLE_TILT_DEG", "REPORT_SCHEMA_VERSION",
           "SimulationReport", "build_report"]

REPORT_SCHEMA_VERSION = 1
FALL_DEVIATION_DEG = 20.0    # pelvis orientation this far from the plan's counts as a fall
FALL_SOLE_TILT_DEG = 10.0    # so does a support sole tilted this much
FALL_HEIGHT_RATIO = 0.7      # or a pelvis lower than this fraction of the plan's pelvis height
MIN_SUPPORT_FORCE_N = 1.0    # the CoP is evaluated only while the support foot carries more than this


@dataclass(frozen=True)
class SimulationReport:
    """What one simulated kick did; every number is measured in the simulation.

    Fields (units in names): ``fell``; ``support_tilt_deg_max`` (angle of the
    support sole's normal from vertical); ``support_slip_m_max`` (horizontal
    displacement of the support sole origin from its start); ``cop_inside_sole``
    (the CoP of the support foot's floor contact stayed in the support rectangle
    with at least ``cop.min_margin_m`` > 0); ``toe_velocity_at_impact_m_s`` (toe
    frame velocity just before the first ball contact, None without contact);
    ``ball_velocity_after_impact_m_s`` (when the foot contact ends);
    ``ball_velocity_model_m_s`` (the impact model); ``ball_outcome`` ("goal",
    "blocked_by_obstacle" or "missed"); ``impact`` (time, normal, m_eff, e, implied e);
    ``pelvis`` / ``torso`` extremes; ``cop`` summary and a 10 ms trace;
    ``tracking`` (joint errors, saturation); ``ball`` (trajectory summary);
    ``scene``; ``settings``; ``plan`` (experiment, plan's impact velocity).
    """

    schema_version: int
    experiment: str | None
    kick_kind: str
    with_obstacle: bool
    duration_s: float
    wall_time_s: float
    fell: bool
    fall_time_s: float | None
    support_tilt_deg_max: float
    support_slip_m_max: float
    cop_inside_sole: bool
    toe_velocity_at_impact_m_s: list[float] | None
    ball_velocity_after_impact_m_s: list[float] | None
    ball_velocity_model_m_s: list[float] | None
    ball_outcome: str
    impact: dict[str, Any]
    pelvis: dict[str, Any]
    torso: dict[str, Any]
    cop: dict[str, Any]
    tracking: dict[str, Any]
    ball: dict[str, Any]
    scene: dict[str, Any]
    settings: dict[str, Any]
    plan: dict[str, Any]
    notes: list[str] = field(default_factory=list)
    online: dict[str, Any] | None = None  # the ball moved during the run: drakevia.sim.online

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def save(self, path: str | Path) -> Path:
        """Write JSON atomically (a temporary file renamed into place)."""
        return atomic_write(path, lambda fh: json.dump(self.to_dict(), fh, indent=1, allow_nan=False))

    @classmethod
    def load(cls, path: str | Path) -> SimulationReport:
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise SchemaError("simulation report", str(path), f"a readable JSON file ({exc})") from None
        if not isinstance(data, dict) or data.get("schema_version") != REPORT_SCHEMA_VERSION:
            raise SchemaError("schema_version", data.get("schema_version") if isinstance(data, dict) else None,
                              f"{REPORT_SCHEMA_VERSION} (this drakevia's SimulationReport format)")
        try:
            return cls(**data)
        except TypeError as exc:
            raise SchemaError("simulation report", str(path), f"every SimulationReport field ({exc})") from None

    def summary_row(self) -> dict[str, Any]:
        """The headline numbers (for tables)."""
        def speed(v):
            return None if v is None else float(np.linalg.norm(v))
        return {"experiment": self.experiment, "kick": self.kick_kind, "obstacle": self.with_obstacle,
                "fell": self.fell, "tilt_deg": self.support_tilt_deg_max, "slip_mm": 1e3 * self.support_slip_m_max,
                "cop_inside": self.cop_inside_sole, "cop_margin_mm": 1e3 * self.cop["min_margin_m"],
                "toe_v": self.toe_velocity_at_impact_m_s, "ball_v": self.ball_velocity_after_impact_m_s,
                "model_v": self.ball_velocity_model_m_s, "ball_speed": speed(self.ball_velocity_after_impact_m_s),
                "model_speed": speed(self.ball_velocity_model_m_s), "outcome": self.ball_outcome}


def _stats(values: np.ndarray) -> dict[str, float]:
    return {"min": float(np.min(values)), "max": float(np.max(values))}


def build_report(plan, scene, with_obstacle, settings, sim, r, first_contact, fall_time, outcome, crossing,
                 touched_obstacle, rect, r_ball, effective_mass_kg, pctx, wall_s) -> SimulationReport:
    """The SimulationReport of one run from its per-step records ``r`` (the trace arrays) and events."""
    plant, t = sim.plant, r["t"]
    x0, x1, y0, y1 = rect
    notes: list[str] = []
    # Support foot: tilt, slip, CoP in the sole frame.
    slip = np.linalg.norm(r["sole_p"][:, :2] - r["sole_p"][0, :2], axis=1)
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
    cop_summary = {
        "frame": f"{plan.support_frame} (the moving sole frame)", "rectangle_m": {"x": [x0, x1], "y": [y0, y1]},
        "criterion": "single support (the kicking foot off the floor): CoP at least required_margin_m "
                     "inside the support rectangle",
        "min_margin_m": min_margin, "min_margin_time_s": float(t[k_min]), "required_margin_m": settings.cop_margin_m,
        "single_support_fraction": float(single.mean()),
        "double_support_min_margin_m": float(margin_double[k_dbl]) if np.isfinite(margin_double[k_dbl]) else None,
        "double_support_min_margin_time_s": float(t[k_dbl]) if np.isfinite(margin_double[k_dbl]) else None,
        "x_m": _stats(cop[loaded, 0]) if loaded.any() else None,
        "y_m": _stats(cop[loaded, 1]) if loaded.any() else None,
        "loaded_fraction": float(loaded.mean()), "normal_force_n": _stats(w[:, 2]),
        "trace_step_s": every * settings.time_step_s,
        "trace": [[round(float(t[k]), 4), *(np.round(cop[k], 5).tolist() if loaded[k] else [None, None]),
                   round(float(w[k, 2]), 3)] for k in range(0, len(t), every)],
        "trace_columns": ["t_s", "x_m", "y_m", "normal_force_n"]}
    # Impact.
    m_ball = scene.ball_mass_kg
    toe_v = ball_after = model_v = None
    impact: dict[str, Any] = {"detected": bool(first_contact), "restitution_model": settings.restitution}
    if first_contact:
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
            point = r["ball_p"][k - 1] - r_ball * u
        ctx = plant.CreateDefaultContext()
        plant.SetPositionsAndVelocities(ctx, r["x"][k - 1])
        toe_body = plant.GetFrameByName(plan.toe_frame, sim.robot).body()
        m_eff = effective_mass_kg(plant, ctx, toe_body, point, u)
        e = settings.restitution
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
    else:
        notes.append("the foot never touched the ball")
    # Ball.
    final = r["ball_p"][-1]
    if outcome is None:
        back = sim.obstacle_x_m[1] if with_obstacle else None
        if with_obstacle and touched_obstacle and r["ball_p"][:, 0].max() < back + r_ball:
            outcome = "blocked_by_obstacle"
        else:
            outcome = "missed"
    apex = int(np.argmax(r["ball_p"][:, 2]))
    ball = {"final_position_m": final.tolist(), "max_height_m": float(r["ball_p"][apex, 2]),
            "max_height_x_m": float(r["ball_p"][apex, 0]), "max_x_m": float(r["ball_p"][:, 0].max()),
            "touched_obstacle": bool(touched_obstacle), "touched_goal_frame": bool((r["ball_goal"] > 0).any()),
            "goal_line_crossing": crossing or None, "goal_line_x_m": sim.goal_x_m, "goal_y_m": sim.goal_y_m,
            "obstacle_x_m": list(sim.obstacle_x_m) if with_obstacle else None}
    if with_obstacle:
        x_front = sim.obstacle_x_m[0]
        over = np.flatnonzero((r["ball_p"][:-1, 0] < x_front) & (r["ball_p"][1:, 0] >= x_front))
        ball["height_at_obstacle_m"] = float(r["ball_p"][over[0] + 1, 2]) if len(over) else None
    # Robot.
    fell = fall_time is not None
    err = np.abs(r["q_err"])
    limits = sim.effort_limits_nm
    u_abs = np.abs(r["u"][1:])
    saturated = (u_abs >= 0.999 * limits).mean(axis=0) if len(u_abs) else np.zeros(len(limits))
    tracking = {"max_abs_error_rad": dict(zip(plan.joint_names, err.max(axis=0).round(6).tolist())),
                "max_abs_error_until_tf_rad": float(err[t <= plan.tf].max()),
                "saturated_fraction": dict(zip(sim.actuated_joints, saturated.round(4).tolist()))}
    pelvis = {"height_m": {**_stats(r["pelvis_p"][:, 2]), "start": float(r["pelvis_p"][0, 2])},
              "tilt_deg": _stats(r["pelvis_tilt"]),
              "deviation_from_plan_deg_max": float(r["pelvis_dev"].max()),
              "height_below_plan_m_max": float((r["pelvis_plan_z"] - r["pelvis_p"][:, 2]).max()),
              "fall_rule": f"pelvis orientation > {FALL_DEVIATION_DEG:g} deg from the plan's, support sole tilt > "
                           f"{FALL_SOLE_TILT_DEG:g} deg, pelvis below {FALL_HEIGHT_RATIO:g} x the plan's height, "
                           f"or a robot part other than the feet on the floor"}
    torso = {"tilt_deg": _stats(r["torso_tilt"])}
    kick = plan.kick_spec().impact.kind
    settings_d = {**settings.to_dict(), "solver": "SAP", "contact_model": "point",
                  "contact_pairs": f"soles on the floor through a {SOLE_GRID[0]} x {SOLE_GRID[1]} grid of contact points "
                                   "per sole; the sole boxes, shank/thigh cylinders, ball, goal and obstacle "
                                   "boxes with point contact",
                  "controller": "Drake PD-controlled joint actuators, u = clamp(-kp (q - q_plan) - kd (v - v_plan) "
                                "+ tau_plan, -effort, effort)",
                  "effort_limits_nm": dict(zip(sim.actuated_joints, limits.tolist()))}
    return SimulationReport(
        schema_version=REPORT_SCHEMA_VERSION, experiment=plan.experiment, kick_kind=kick, with_obstacle=with_obstacle,
        duration_s=float(t[-1]), wall_time_s=float(wall_s), fell=fell, fall_time_s=fall_time,
        support_tilt_deg_max=float(r["sole_tilt"].max()), support_slip_m_max=float(slip.max()),
        cop_inside_sole=bool(np.isfinite(min_margin) and min_margin >= settings.cop_margin_m),
        toe_velocity_at_impact_m_s=None if toe_v is None else np.asarray(toe_v).tolist(),
        ball_velocity_after_impact_m_s=None if ball_after is None else np.asarray(ball_after).tolist(),
        ball_velocity_model_m_s=None if model_v is None else np.asarray(model_v).tolist(),
        ball_outcome=outcome, impact=impact, pelvis=pelvis, torso=torso, cop=cop_summary, tracking=tracking,
        ball=ball, scene={**asdict(scene), "with_obstacle": with_obstacle, "ball_radius_m": r_ball,
                          "ball_centre_m": sim.ball_centre_m.tolist()},
        settings=settings_d,
        plan={"experiment": plan.experiment, "tf_s": plan.tf, "t_via_s": list(plan.t_via),
              "impact_velocity_m_s": list(plan.impact["velocity_m_s"]), "success": plan.success},
        notes=notes)
