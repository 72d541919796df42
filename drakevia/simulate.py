"""simulate(): play a KickPlan on a floating HOAP-3 in Drake and measure what happens.

The robot is not welded: it stands on a floor with friction, starts at rest in
the plan's start posture (support sole at the origin, flat), and its joints
track the plan with inverse-dynamics feed-forward plus PD feedback, saturated
at the URDF effort limits (see ``sim_scene``). Everything reported is measured
in the simulation, not taken from the plan: support-foot tilt and slip, the
centre of pressure from the support foot's contact forces, the toe velocity
when the ball contact starts, the ball's exit velocity and where the ball goes.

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

from ._io import atomic_write, atomic_write_text
from .errors import DrakeviaError, InputError, SchemaError
from .scene import SceneSpec
from .sim_scene import SOLE_GRID, SimSettings

__all__ = ["REPORT_SCHEMA_VERSION", "SimSettings", "SimulationReport", "simulate", "simulate_file"]

REPORT_SCHEMA_VERSION = 1
FALL_DEVIATION_DEG = 20.0    # pelvis orientation this far from the plan's counts as a fall
FALL_SOLE_TILT_DEG = 10.0    # so does a support sole tilted this much
FALL_HEIGHT_RATIO = 0.7      # or a pelvis lower than this fraction of the plan's pelvis height
MIN_SUPPORT_FORCE_N = 1.0    # the CoP is evaluated only while the support foot carries more than this
DEFAULT_SCENE = SceneSpec()  # frozen, so safe as a default
MAX_EXTRA_S = 3.0            # duration_s=None: follow the ball at most this long after tf + settle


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


def simulate_file(path: str | Path, **kwargs: Any) -> SimulationReport:
    """Load a KickPlan JSON (SchemaError on a bad file) and simulate it; ``kwargs`` go to simulate()."""
    from .results import KickPlan

    return simulate(KickPlan.load(path), **kwargs)


def simulate(plan, scene: SceneSpec = DEFAULT_SCENE, with_obstacle: bool = True, time_step_s: float | None = None,
             duration_s: float | None = None, settings: SimSettings | None = None,
             trace: dict | None = None, meshcat=None) -> SimulationReport:
    """Simulate ``plan`` (a KickPlan) in ``scene``; see the module docstring.

    Args:
        plan: the kick to play (KickPlan; schema checked by KickPlan.load/from_dict).
        scene: ball mass, goal and obstacle (SceneSpec).
        with_obstacle: place the obstacle (scene.obstacle_distance_m must not be None).
        time_step_s: the discrete plant's step in s; None keeps ``settings.time_step_s`` (1 ms).
        duration_s: simulated time in s; None runs tf + settings.settle_s, then on until the
            ball's outcome is decided (at most MAX_EXTRA_S more).
        settings: contact, gains and model settings (SimSettings()).
        trace: if a dict is given, it is filled with the per-step records (numpy arrays keyed by
            name: "t", "sole_p", "ball_p", "q_err", "support_w", ...), for plots and debugging.
        meshcat: a pydrake Meshcat: the run is recorded there as an animation (see export_html).
    """
    from dataclasses import replace

    from .results import KickPlan

    if not isinstance(plan, KickPlan):
        raise InputError("plan", type(plan).__name__, "a KickPlan (load one with KickPlan.load(path))")
    if not isinstance(scene, SceneSpec):
        raise InputError("scene", type(scene).__name__, "a SceneSpec")
    settings = settings or SimSettings()
    if not isinstance(settings, SimSettings):
        raise InputError("settings", type(settings).__name__, "a SimSettings or None")
    if time_step_s is not None:
        settings = replace(settings, time_step_s=time_step_s)
    if duration_s is not None and not (isinstance(duration_s, (int, float)) and 0 < duration_s <= 30):
        raise InputError("duration_s", duration_s, "None or a duration in (0, 30] s")
    if with_obstacle and scene.obstacle_distance_m is None:
        raise InputError("scene.obstacle_distance_m", None, "a distance when with_obstacle=True")
    samples = plan.samples
    for key in ("t_s", "q_rad", "tau_nm"):
        if not isinstance(samples, dict) or key not in samples:
            raise SchemaError(f"plan.samples[{key!r}]", None, "the plan's sampled trajectories")
    t_s, tau = np.asarray(samples["t_s"], dtype=float), np.asarray(samples["tau_nm"], dtype=float)
    if (t_s.ndim != 1 or len(t_s) < 2 or tau.shape != (len(t_s), len(plan.joint_names))
            or abs(t_s[-1] - plan.tf) > 1e-9 or np.any(np.diff(t_s) <= 0) or not np.all(np.isfinite(tau))):
        raise SchemaError("plan.samples", f"t_s {t_s.shape}, tau_nm {tau.shape}",
                          f"increasing times from 0 to tf = {plan.tf} s and finite (K, {len(plan.joint_names)}) torques")
    return _run(plan, scene, with_obstacle, settings, duration_s, trace, meshcat)


def export_html(plan, path: str | Path, **kwargs: Any) -> tuple[SimulationReport, Path]:
    """Simulate ``plan`` and write the simulated run as a self-contained Meshcat HTML file
    (atomically). ``kwargs`` go to ``simulate``. Returns the report and the path."""
    from pydrake.geometry import Meshcat

    path = Path(path)
    if path.is_dir():
        raise InputError("html path", str(path), "a file name, not a directory")
    meshcat = Meshcat()
    report = simulate(plan, meshcat=meshcat, **kwargs)
    return report, atomic_write_text(path, meshcat.StaticHtml())


def _tilt_deg(rotation: np.ndarray) -> float:
    """Angle (deg) between a frame's z axis and the world's vertical."""
    return float(np.degrees(np.arccos(np.clip(rotation[2, 2], -1.0, 1.0))))


def _references(plan, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Desired q (rad), qdot (rad/s) and feed-forward torque (N m) at ``times``, plan joint order.

    After tf the end posture is held with the plan's last torque."""
    traj = plan.trajectory()
    inside = np.clip(times, 0.0, plan.tf)
    q = traj.value(inside)
    qd = traj.value(inside, 1) * (times <= plan.tf)[:, None]
    t_s = np.asarray(plan.samples["t_s"], dtype=float)
    tau_plan = np.asarray(plan.samples["tau_nm"], dtype=float)
    tau = np.stack([np.interp(inside, t_s, tau_plan[:, j]) for j in range(tau_plan.shape[1])], axis=1)
    return q, qd, tau


def _robot_bodies(plan, sim):
    """(pelvis, torso) bodies from the plan's robot config; the floating base twice without one."""
    from .sim_scene import _floating_base

    base = _floating_base(sim.plant, sim.robot)
    try:
        from .robot_config import RobotConfig
        cfg = RobotConfig.from_yaml(plan.robot_config) if plan.robot_config else None
    except (DrakeviaError, OSError):  # an unreadable config only costs the torso measurement
        cfg = None
    if cfg is None:
        return base, base
    get = sim.plant.GetBodyByName
    return get(cfg.pelvis_body, sim.robot), get(cfg.torso_body, sim.robot)


def _run(plan, scene: SceneSpec, with_obstacle: bool, settings: SimSettings,
         duration_s: float | None, trace: dict | None, meshcat=None) -> SimulationReport:
    import time as _time

    from pydrake.systems.analysis import Simulator

    from .sim_scene import (
        build_scene,
        effective_mass_kg,
        geometry_roles,
        set_initial_state,
        tally_contacts,
    )

    wall0 = _time.perf_counter()
    sim = build_scene(plan, scene, with_obstacle, settings, meshcat=meshcat)
    plant, dt = sim.plant, settings.time_step_s
    context = sim.diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(context)
    q_start = np.asarray(plan.start_positions_rad, dtype=float)
    set_initial_state(sim, context, q_start, plan)
    roles = geometry_roles(sim)

    base_time = plan.tf + settings.settle_s
    end_time = duration_s if duration_s is not None else base_time + MAX_EXTRA_S
    n_steps = round(end_time / dt)
    times = dt * np.arange(n_steps + 1)
    q_des, qd_des, tau_ff = _references(plan, times)
    if settings.feedforward == "none":
        tau_ff = np.zeros_like(tau_ff)
    order = sim.plan_to_actuator
    desired_port = plant.get_desired_state_input_port(sim.robot)
    actuation_port = plant.get_actuation_input_port(sim.robot)
    net_port = plant.get_net_actuation_output_port(sim.robot)
    contact_port = plant.get_contact_results_output_port()
    joints = [plant.GetJointByName(j, sim.robot) for j in plan.joint_names]
    q_index = np.array([j.position_start() for j in joints])

    sole = plant.GetFrameByName(plan.support_frame, sim.robot)
    toe = plant.GetFrameByName(plan.toe_frame, sim.robot)
    pelvis, torso = _robot_bodies(plan, sim)
    rect = plan.limits["support_sole_m"]
    (x0, x1), (y0, y1) = rect["x"], rect["y"]
    r_ball, half_w = sim.ball_radius_m, scene.goal_width_m / 2

    rec: dict[str, list] = {k: [] for k in (
        "t", "sole_p", "sole_R", "sole_tilt", "sole_yaw", "pelvis_p", "pelvis_tilt", "pelvis_dev", "pelvis_plan_z", "torso_tilt", "toe_p", "toe_v", "ball_p", "ball_v",
        "support_w", "kick_floor_fz", "ball_robot_f", "ball_obstacle", "ball_goal", "other_floor", "q_err",
        "u", "x")}
    first_contact: dict[str, Any] = {}
    fall_time = None
    outcome = None
    crossing: dict[str, Any] = {}
    touched_obstacle = False
    scratch = plant.CreateDefaultContext()  # the planned posture, support sole at the origin
    q_scratch = plant.GetPositions(pctx).copy()
    simulator = Simulator(sim.diagram, context)
    if sim.visualizer is not None:
        sim.visualizer.StartRecording(False)
    simulator.Initialize()
    for k in range(n_steps + 1):
        if k > 0:
            desired_port.FixValue(pctx, np.r_[q_des[k, order], qd_des[k, order]])
            actuation_port.FixValue(pctx, tau_ff[k, order])
            simulator.AdvanceTo(times[k])
        else:
            desired_port.FixValue(pctx, np.r_[q_des[0, order], qd_des[0, order]])
            actuation_port.FixValue(pctx, tau_ff[0, order])
        X_sole = sole.CalcPoseInWorld(pctx)
        X_pelvis = pelvis.EvalPoseInWorld(pctx)
        ball_pose = sim.ball.EvalPoseInWorld(pctx)
        ball_vel = sim.ball.EvalSpatialVelocityInWorld(pctx).translational()
        tally = tally_contacts(contact_port.Eval(pctx), roles) if k > 0 else None
        positions = plant.GetPositions(pctx)
        rec["t"].append(times[k])
        rec["sole_p"].append(X_sole.translation())
        R_sole = X_sole.rotation().matrix()
        rec["sole_R"].append(R_sole)
        rec["sole_tilt"].append(_tilt_deg(R_sole))
        rec["sole_yaw"].append(float(np.degrees(np.arctan2(R_sole[1, 0], R_sole[0, 0]))))
        rec["pelvis_p"].append(X_pelvis.translation())
        rec["pelvis_tilt"].append(_tilt_deg(X_pelvis.rotation().matrix()))
        q_scratch[q_index] = q_des[k]
        plant.SetPositions(scratch, q_scratch)
        X_SP = plant.CalcRelativeTransform(scratch, sole, pelvis.body_frame())
        rec["pelvis_dev"].append(float(np.degrees(
            X_SP.rotation().InvertAndCompose(X_pelvis.rotation()).ToAngleAxis().angle())))
        rec["pelvis_plan_z"].append(X_SP.translation()[2])
        rec["torso_tilt"].append(_tilt_deg(torso.EvalPoseInWorld(pctx).rotation().matrix()))
        rec["toe_p"].append(toe.CalcPoseInWorld(pctx).translation())
        rec["toe_v"].append(toe.CalcSpatialVelocityInWorld(pctx).translational())
        rec["ball_p"].append(ball_pose.translation())
        rec["ball_v"].append(ball_vel)
        rec["q_err"].append(positions[q_index] - q_des[k])
        rec["u"].append(net_port.Eval(pctx) if k > 0 else np.zeros(len(order)))
        rec["x"].append(np.r_[positions, plant.GetVelocities(pctx)])
        if tally is None:
            for key in ("support_w", "kick_floor_fz", "ball_robot_f", "ball_obstacle", "ball_goal", "other_floor"):
                rec[key].append(np.zeros(6) if key == "support_w" else np.zeros(3) if key == "ball_robot_f" else 0.0)
        else:
            rec["support_w"].append(tally.get("support_foot", "floor"))
            rec["kick_floor_fz"].append(tally.get("kicking_foot", "floor")[2])
            f_ball = tally.force_on_ball_from_robot()
            rec["ball_robot_f"].append(f_ball)
            rec["ball_obstacle"].append(float(np.linalg.norm(tally.get("ball", "obstacle")[:3])))
            rec["ball_goal"].append(float(np.linalg.norm(tally.get("ball", "goal")[:3])))
            rec["other_floor"].append(float(np.linalg.norm(tally.get("robot", "floor")[:3])))
            if not first_contact and np.linalg.norm(f_ball) > 0:
                first_contact = {"k": k, "normals": tally.ball_robot_normals}
        # Ball outcome events.
        touched_obstacle = touched_obstacle or (k > 0 and rec["ball_obstacle"][-1] > 0)
        if not crossing and k > 0 and rec["ball_p"][-2][0] < sim.goal_x_m <= ball_pose.translation()[0]:
            a, b = rec["ball_p"][-2], ball_pose.translation()
            s = (sim.goal_x_m - a[0]) / (b[0] - a[0])
            at = a + s * (b - a)
            crossing = {"t_s": float(times[k - 1] + s * dt), "y_m": float(at[1]), "z_m": float(at[2])}
            inside = abs(at[1] - sim.goal_y_m) < half_w and at[2] < scene.goal_height_m
            outcome = "goal" if inside else "missed"
        if (outcome is None and touched_obstacle and ball_vel[0] < 0
                and ball_pose.translation()[0] < sim.obstacle_x_m[0]):
            outcome = "blocked_by_obstacle"
        # Fall.
        if fall_time is None and (rec["pelvis_dev"][-1] > FALL_DEVIATION_DEG
                                  or rec["sole_tilt"][-1] > FALL_SOLE_TILT_DEG
                                  or X_pelvis.translation()[2] < FALL_HEIGHT_RATIO * rec["pelvis_plan_z"][-1]
                                  or (k > 0 and rec["other_floor"][-1] > 0)):
            fall_time = float(times[k])
        if fall_time is not None and times[k] >= fall_time + 0.1:
            break
        if duration_s is None and times[k] >= base_time:
            kicked = bool(first_contact)
            speed = float(np.linalg.norm(ball_vel))
            if outcome is not None or not kicked or speed < 1e-3:
                break
    arrays = {key: np.asarray(val) for key, val in rec.items()}
    if trace is not None:
        trace.update(arrays)
    if sim.visualizer is not None:
        sim.visualizer.StopRecording()
        sim.visualizer.PublishRecording()
    return _report(plan, scene, with_obstacle, settings, sim, arrays, first_contact, fall_time, outcome, crossing,
                   touched_obstacle, (x0, x1, y0, y1), r_ball, effective_mass_kg, pctx,
                   _time.perf_counter() - wall0)


def _stats(values: np.ndarray) -> dict[str, float]:
    return {"min": float(np.min(values)), "max": float(np.max(values))}


def _report(plan, scene, with_obstacle, settings, sim, r, first_contact, fall_time, outcome, crossing,
            touched_obstacle, rect, r_ball, effective_mass_kg, pctx, wall_s) -> SimulationReport:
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
