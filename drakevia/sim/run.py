"""simulate(): play a KickPlan on a floating HOAP-3 in Drake and measure what happens.

The robot is not welded: it stands on a floor with friction, starts at rest in
the plan's start posture (support sole at the origin, flat), and its joints
track the plan with inverse-dynamics feed-forward plus PD feedback, saturated
at the URDF effort limits (see ``sim_scene``). Everything reported is measured
in the simulation, not taken from the plan: support-foot tilt and slip, the
centre of pressure from the support foot's contact forces, the toe velocity
when the ball contact starts, the ball's exit velocity and where the ball goes.
This module runs the simulation and records every step; the report and its
impact model are built in ``sim_report``, the contact forces are summed in
``sim_contacts``.

Frames and units: the plan's support-sole world (x forward, y left, z up); m,
s, rad (angles in the report in deg where the name says so), kg, N.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from drakevia._io import atomic_write_text
from drakevia.errors import DrakeviaError, InputError, SchemaError
from drakevia.sim.report import (
    FALL_DEVIATION_DEG,
    FALL_HEIGHT_RATIO,
    FALL_SOLE_TILT_DEG,
    SimulationReport,
    build_report,
)
from drakevia.sim.scene import SceneSpec
from drakevia.sim.settings import SimSettings

__all__ = ["export_html", "simulate", "simulate_file"]

DEFAULT_SCENE = SceneSpec()  # frozen, so safe as a default
MAX_EXTRA_S = 3.0            # duration_s=None: follow the ball at most this long after tf + settle


def simulate_file(path: str | Path, **kwargs: Any) -> SimulationReport:
    """Load a KickPlan JSON (SchemaError on a bad file) and simulate it; ``kwargs`` go to simulate()."""
    from drakevia.planning.results import KickPlan

    return simulate(KickPlan.load(path), **kwargs)


def simulate(plan, scene: SceneSpec | None = None, with_obstacle: bool = True, time_step_s: float | None = None,
             duration_s: float | None = None, settings: SimSettings | None = None,
             trace: dict | None = None, meshcat=None, ball_shift=None) -> SimulationReport:
    """Simulate ``plan`` (a KickPlan) in ``scene``; see the module docstring.

    Args:
        plan: the kick to play (KickPlan; schema checked by KickPlan.load/from_dict).
        scene: ball mass, goal and obstacle (SceneSpec); None = scaled to the plan's robot and ball
            (``scene_for_plan``: ``SceneSpec()`` for HOAP-3).
        with_obstacle: place the obstacle (scene.obstacle_distance_m must not be None).
        time_step_s: the discrete plant's step in s; None keeps ``settings.time_step_s`` (1 ms).
        duration_s: simulated time in s; None runs tf + settings.settle_s, then on until the
            ball's outcome is decided (at most MAX_EXTRA_S more).
        settings: contact, gains and model settings; None = scaled to the robot (``settings_for_plan``:
            ``SimSettings()`` for HOAP-3).
        trace: if a dict is given, it is filled with the per-step records (numpy arrays keyed by
            name: "t", "sole_p", "ball_p", "q_err", "support_w", ...), for plots and debugging.
        meshcat: a pydrake Meshcat: the run is recorded there as an animation (see export_html).
        ball_shift: a ``drakevia.sim.online.BallShift``: the ball moves during the run and the
            controller re-plans on-line (or, with ``replan=False``, keeps the plan); see that module.
    """
    from dataclasses import replace

    from drakevia.planning.results import KickPlan

    if not isinstance(plan, KickPlan):
        raise InputError("plan", type(plan).__name__, "a KickPlan (load one with KickPlan.load(path))")
    if scene is None:
        from drakevia.sim.scene import scene_for_plan

        scene = scene_for_plan(plan)
    if not isinstance(scene, SceneSpec):
        raise InputError("scene", type(scene).__name__, "a SceneSpec")
    if settings is None:
        from drakevia.sim.settings import settings_for_plan

        settings = settings_for_plan(plan, scene.ball_mass_kg)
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
    from drakevia.sim.online import BallShift

    if ball_shift is not None and not isinstance(ball_shift, BallShift):
        raise InputError("ball_shift", type(ball_shift).__name__, "a BallShift or None")
    return _run(plan, scene, with_obstacle, settings, duration_s, trace, meshcat, ball_shift)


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
    """(pelvis, torso) frames from the plan's robot config; the floating base's frame twice without one."""
    from drakevia.sim.diagram import _floating_base

    base = _floating_base(sim.plant, sim.robot)
    try:
        from drakevia.model.config import RobotConfig
        cfg = RobotConfig.from_yaml(plan.robot_config) if plan.robot_config else None
    except (DrakeviaError, OSError):  # an unreadable config only costs the torso measurement
        cfg = None
    if cfg is None:
        return base.body_frame(), base.body_frame()
    get = sim.plant.GetFrameByName  # a config's pelvis and torso may be frames (with its own axes), not bodies
    return get(cfg.pelvis_body, sim.robot), get(cfg.torso_body, sim.robot)


def _rolling_hook(plant, sim, settings: SimSettings):
    """The applied-force port and a function (context, floor normal force) -> the ball's
    rolling-resistance wrench list (``drakevia.sim.rolling``); (None, None) without it."""
    if settings.ball_rolling_resistance <= 0:
        return None, None
    from pydrake.multibody.math import SpatialForce
    from pydrake.multibody.plant import ExternallyAppliedSpatialForce

    from drakevia.sim.rolling import (
        ROLLING_SLIP_M_S,
        rolling_resistance_moment,
        slip_velocity,
    )

    ball = sim.ball
    mass = ball.default_mass()
    radius = sim.ball_radius_m
    inertia_ratio = float(ball.default_rotational_inertia().get_moments()[0]) / (mass * radius**2)

    def force(pctx, normal_force_n: float) -> list:
        velocity = ball.EvalSpatialVelocityInWorld(pctx)
        omega = velocity.rotational()
        rolling = np.linalg.norm(slip_velocity(velocity.translational(), omega, radius)) < ROLLING_SLIP_M_S
        moment = rolling_resistance_moment(omega, float(normal_force_n) if rolling else 0.0,
                                           settings.ball_rolling_resistance, radius, mass, inertia_ratio,
                                           settings.time_step_s)
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = ball.index()
        applied.p_BoBq_B = np.zeros(3)
        applied.F_Bq_W = SpatialForce(moment, np.zeros(3))
        return [applied]
    return plant.get_applied_spatial_force_input_port(), force


def _run(plan, scene: SceneSpec, with_obstacle: bool, settings: SimSettings,
         duration_s: float | None, trace: dict | None, meshcat=None, ball_shift=None) -> SimulationReport:
    import time as _time

    from pydrake.systems.analysis import Simulator

    from drakevia.sim.contacts import effective_mass_kg, geometry_roles, tally_contacts
    from drakevia.sim.diagram import build_scene, set_initial_state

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
    # On-line re-planning (drakevia.sim.online): the ball moves at ball_shift.t_s.
    original, events, shift_model = plan, [], None
    if ball_shift is not None and ball_shift.replan:
        from drakevia.model.loading import load_model
        shift_model = load_model(plan.kick_spec().robot)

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
    roll_port, roll_force = _rolling_hook(plant, sim, settings)
    tally = None  # the previous step's contacts (the rolling resistance's floor force)
    simulator = Simulator(sim.diagram, context)
    if sim.visualizer is not None:
        sim.visualizer.StartRecording(False)
    simulator.Initialize()
    for k in range(n_steps + 1):
        if ball_shift is not None and not events and k > 0 and times[k - 1] >= ball_shift.t_s - 1e-12:
            from drakevia.sim.online import apply_ball_shift
            v_index = np.array([j.velocity_start() for j in joints])
            plan, event = apply_ball_shift(ball_shift, sim, pctx, plan, times[k - 1], (q_index, v_index), shift_model)
            events.append(event)
            q_des[k:], qd_des[k:], tau_ff[k:] = _references(plan, times[k:])
            if settings.feedforward == "none":
                tau_ff[k:] = 0.0
        if k > 0:
            desired_port.FixValue(pctx, np.r_[q_des[k, order], qd_des[k, order]])
            actuation_port.FixValue(pctx, tau_ff[k, order])
            if roll_force is not None and tally is not None:
                roll_port.FixValue(pctx, roll_force(pctx, tally.get("ball", "floor")[2]))
            simulator.AdvanceTo(times[k])
        else:
            desired_port.FixValue(pctx, np.r_[q_des[0, order], qd_des[0, order]])
            actuation_port.FixValue(pctx, tau_ff[0, order])
        X_sole = sole.CalcPoseInWorld(pctx)
        X_pelvis = pelvis.CalcPoseInWorld(pctx)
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
        X_SP = plant.CalcRelativeTransform(scratch, sole, pelvis)
        rec["pelvis_dev"].append(float(np.degrees(
            X_SP.rotation().InvertAndCompose(X_pelvis.rotation()).ToAngleAxis().angle())))
        rec["pelvis_plan_z"].append(X_SP.translation()[2])
        rec["torso_tilt"].append(_tilt_deg(torso.CalcPoseInWorld(pctx).rotation().matrix()))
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
    report = build_report(plan, scene, with_obstacle, settings, sim, arrays, first_contact, fall_time, outcome,
                          crossing, touched_obstacle, (x0, x1, y0, y1), r_ball, effective_mass_kg, pctx,
                          _time.perf_counter() - wall0)
    if ball_shift is None:
        return report
    from dataclasses import replace as _replace

    from drakevia.sim.online import online_summary
    return _replace(report, online=online_summary(ball_shift, original, events, arrays, report.impact))
