"""simulate(): play a KickPlan on a floating HOAP-3 in Drake and measure what happens.

The robot is not welded: it stands on a floor with friction, starts at rest in
the plan's start posture (support sole at the origin, flat), and its joints
track the plan with inverse-dynamics feed-forward plus PD feedback, saturated
at the URDF effort limits (see ``drakevia.sim.diagram``). Everything reported is measured
in the simulation, not taken from the plan: support-foot tilt and slip, the
centre of pressure from the support foot's contact forces, the toe velocity
when the ball contact starts, the ball's exit velocity and where the ball goes.
This module runs the simulation; each step is recorded by ``drakevia.sim.record``,
the report and its impact model are built in ``drakevia.sim.report_build``, the
contact forces are summed in ``drakevia.sim.contacts``.

Frames and units: the plan's support-sole world (x forward, y left, z up); m,
s, rad (angles in the report in deg where the name says so), kg, N.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia import progress
from drakevia._io import atomic_write_text
from drakevia.errors import DrakeviaError, InputError, SchemaError
from drakevia.sim.record import RECORD_KEYS, StepProbes, record_contacts, record_step, update_events
from drakevia.sim.references import references
from drakevia.sim.report import SimulationReport
from drakevia.sim.report_build import ReportInputs, RunEvents, build_report
from drakevia.sim.scene import SceneSpec
from drakevia.sim.settings import SimSettings

if TYPE_CHECKING:
    from drakevia.sim.diagram import SimScene

__all__ = ["export_html", "simulate", "simulate_file"]

DEFAULT_SCENE = SceneSpec()  # frozen, so safe as a default
MAX_EXTRA_S = 3.0            # duration_s=None: follow the ball at most this long after tf + settle


def simulate_file(path: str | Path, **kwargs: Any) -> SimulationReport:
    """Load a KickPlan JSON (SchemaError on a bad file) and simulate it; ``kwargs`` go to simulate()."""
    from drakevia.planning.results import KickPlan

    return simulate(KickPlan.load(path), **kwargs)


def simulate(
    plan,
    scene: SceneSpec | None = None,
    with_obstacle: bool = True,
    time_step_s: float | None = None,
    duration_s: float | None = None,
    settings: SimSettings | None = None,
    trace: dict | None = None,
    meshcat=None,
    ball_shift=None,
) -> SimulationReport:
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
        raise SchemaError(
            "plan.samples",
            f"t_s {t_s.shape}, tau_nm {tau.shape}",
            f"increasing times from 0 to tf = {plan.tf} s and finite (K, {len(plan.joint_names)}) torques",
        )
    from drakevia.sim.online import BallShift

    if ball_shift is not None and not isinstance(ball_shift, BallShift):
        raise InputError("ball_shift", type(ball_shift).__name__, "a BallShift or None")
    if ball_shift is not None and ball_shift.t_s > plan.tf:  # later, the run might end before it
        raise InputError("ball_shift.t_s", ball_shift.t_s, f"a time in (0, tf = {plan.tf:g}] s of the motion")
    return _run(plan, scene, with_obstacle, settings, duration_s, trace, meshcat, ball_shift)


def export_html(plan, path: str | Path, **kwargs: Any) -> tuple[SimulationReport, Path]:
    """Simulate ``plan`` and write the simulated run as a self-contained Meshcat HTML file
    (atomically). ``kwargs`` go to ``simulate``. Returns the report and the path."""
    from pydrake.geometry import Meshcat

    path = Path(path)
    if path.is_dir():
        raise InputError("html path", path, "a file name, not a directory")
    meshcat = Meshcat()
    report = simulate(plan, meshcat=meshcat, **kwargs)
    return report, atomic_write_text(path, meshcat.StaticHtml())


def _robot_bodies(plan: Any, sim: SimScene) -> tuple[Any, Any]:
    """(pelvis, torso) frames from the plan's robot config; the floating base's frame twice without one."""
    from drakevia.sim.initial_state import floating_base

    base = floating_base(sim.plant, sim.robot)
    try:
        from drakevia.model.config import RobotConfig
        cfg = RobotConfig.from_yaml(plan.robot_config) if plan.robot_config else None
    except (DrakeviaError, OSError):  # an unreadable config only costs the torso measurement
        cfg = None
    if cfg is None:
        return base.body_frame(), base.body_frame()
    get = (
        sim.plant.GetFrameByName
    )  # a config's pelvis and torso may be frames (with its own axes), not bodies
    return get(cfg.pelvis_body, sim.robot), get(cfg.torso_body, sim.robot)


@dataclass
class _Controls:
    """The joint references a run tracks (plan joint order), replaced from a step on after a re-plan."""

    plan: Any
    times: np.ndarray
    feedforward: bool
    q: np.ndarray = field(init=False)
    qd: np.ndarray = field(init=False)
    tau: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.q, self.qd, self.tau = references(self.plan, self.times)
        if not self.feedforward:
            self.tau = np.zeros_like(self.tau)

    def replace_from(self, k: int, plan: Any) -> None:
        """Track ``plan`` from step ``k`` on."""
        self.plan = plan
        self.q[k:], self.qd[k:], self.tau[k:] = references(plan, self.times[k:])
        if not self.feedforward:
            self.tau[k:] = 0.0


def _probes(plan: Any, sim: SimScene, pctx: Any) -> StepProbes:
    plant = sim.plant
    joints = [plant.GetJointByName(j, sim.robot) for j in plan.joint_names]
    pelvis, torso = _robot_bodies(plan, sim)
    return StepProbes(sim=sim, sole=plant.GetFrameByName(plan.support_frame, sim.robot),
                      toe=plant.GetFrameByName(plan.toe_frame, sim.robot), pelvis=pelvis, torso=torso,
                      q_index=np.array([j.position_start() for j in joints]),
                      scratch=plant.CreateDefaultContext(),  # the planned posture, support sole at the origin
                      q_scratch=plant.GetPositions(pctx).copy(),
                      net_port=plant.get_net_actuation_output_port(sim.robot),
                      n_actuated=len(sim.plan_to_actuator))


def _shift_ball(ball_shift: Any, sim: SimScene, pctx: Any, controls: _Controls, k: int,
                shift_model: Any) -> dict[str, Any]:
    """Move the ball (``drakevia.sim.online``) before step ``k`` and track the re-plan from there on."""
    from drakevia.sim.online import apply_ball_shift

    joints = [sim.plant.GetJointByName(j, sim.robot) for j in controls.plan.joint_names]
    q_index = np.array([j.position_start() for j in joints])
    v_index = np.array([j.velocity_start() for j in joints])
    plan, event = apply_ball_shift(ball_shift, sim, pctx, controls.plan, controls.times[k - 1],
                                   (q_index, v_index), shift_model)
    controls.replace_from(k, plan)
    return event


def _run(plan: Any, scene: SceneSpec, with_obstacle: bool, settings: SimSettings, duration_s: float | None,
         trace: dict | None, meshcat: Any = None, ball_shift: Any = None) -> SimulationReport:
    import time as _time

    from drakevia.sim.diagram import build_scene
    from drakevia.sim.initial_state import set_initial_state

    wall0 = _time.perf_counter()
    sim = build_scene(plan, scene, with_obstacle, settings, meshcat=meshcat)
    context = sim.diagram.CreateDefaultContext()
    set_initial_state(sim, context, np.asarray(plan.start_positions_rad, dtype=float), plan)
    base_time = plan.tf + settings.settle_s
    end_time = duration_s if duration_s is not None else base_time + MAX_EXTRA_S
    controls = _Controls(plan, settings.time_step_s * np.arange(round(end_time / settings.time_step_s) + 1),
                         settings.feedforward != "none")
    shift_model = None  # on-line re-planning (drakevia.sim.online): the ball moves at ball_shift.t_s
    if ball_shift is not None and ball_shift.replan:
        from drakevia.model.loading import load_model
        shift_model = load_model(plan.kick_spec().robot)
    rec, events, shifts = _step_loop(sim, context, controls, settings, (duration_s is None, base_time),
                                     (ball_shift, shift_model), (scene.goal_width_m / 2, scene.goal_height_m))
    arrays = {key: np.asarray(val) for key, val in rec.items()}
    if trace is not None:
        trace.update(arrays)
    if sim.visualizer is not None:
        sim.visualizer.StopRecording()
        sim.visualizer.PublishRecording()
    rect = plan.limits["support_sole_m"]
    (x0, x1), (y0, y1) = rect["x"], rect["y"]
    report = build_report(ReportInputs(plan=controls.plan, scene=scene, with_obstacle=with_obstacle,
                                       settings=settings, sim=sim, records=arrays, events=events,
                                       rect=(x0, x1, y0, y1), wall_s=_time.perf_counter() - wall0))
    if ball_shift is None:
        return report
    from dataclasses import replace as _replace

    from drakevia.sim.online import online_summary
    return _replace(report, online=online_summary(ball_shift, plan, shifts, arrays, report.impact))


def _step_loop(sim: SimScene, context: Any, controls: _Controls, settings: SimSettings,
               stop_when_decided: tuple[bool, float], shift: tuple[Any, Any],
               goal: tuple[float, float]) -> tuple[dict[str, list], RunEvents, list[dict[str, Any]]]:
    """Step the simulation, recording each step: (records, events, ball-shift events).

    ``stop_when_decided`` = (no fixed duration, the time from which the run stops once the ball's
    outcome is decided), ``shift`` = (BallShift or None, the re-planning model), ``goal`` = the goal's
    half width and height in m.
    """
    from pydrake.systems.analysis import Simulator

    from drakevia.sim.contacts import geometry_roles, tally_contacts
    from drakevia.sim.rolling import rolling_hook

    plant, dt, times = sim.plant, settings.time_step_s, controls.times
    pctx = plant.GetMyMutableContextFromRoot(context)
    roles = geometry_roles(sim)
    order = sim.plan_to_actuator
    desired_port = plant.get_desired_state_input_port(sim.robot)
    actuation_port = plant.get_actuation_input_port(sim.robot)
    contact_port = plant.get_contact_results_output_port()
    probes = _probes(controls.plan, sim, pctx)
    ball_shift, shift_model = shift
    rec: dict[str, list] = {k: [] for k in RECORD_KEYS}
    events = RunEvents()
    shifts: list[dict[str, Any]] = []  # the ball-shift events (drakevia.sim.online.apply_ball_shift)
    roll_port, roll_force = rolling_hook(plant, sim, settings)
    tally = None  # the previous step's contacts (the rolling resistance's floor force)
    simulator = Simulator(sim.diagram, context)
    if sim.visualizer is not None:
        sim.visualizer.StartRecording(False)
    simulator.Initialize()
    for k in range(len(times)):
        if ball_shift is not None and not shifts and k > 0 and times[k - 1] >= ball_shift.t_s - 1e-12:
            shifts.append(_shift_ball(ball_shift, sim, pctx, controls, k, shift_model))
        desired_port.FixValue(pctx, np.r_[controls.q[k, order], controls.qd[k, order]])
        actuation_port.FixValue(pctx, controls.tau[k, order])
        if k > 0:
            if roll_force is not None and tally is not None:
                roll_port.FixValue(pctx, roll_force(pctx, tally.get("ball", "floor")[2]))
            simulator.AdvanceTo(times[k])
        tally = tally_contacts(contact_port.Eval(pctx), roles) if k > 0 else None
        record_step(probes, pctx, rec, k, times[k], controls.q[k])
        record_contacts(rec, tally, k, events)
        update_events(events, rec, sim, goal, k, times[k - 1], dt)
        if k % 500 == 0:  # a line per 0.5 s of simulated time at the default 1 ms step (terminal only)
            progress.report(f"simulated {times[k]:.2f} s of at most {times[-1]:.2f} s")
        if events.fall_time is not None and times[k] >= events.fall_time + 0.1:
            break
        if stop_when_decided[0] and times[k] >= stop_when_decided[1]:
            speed = float(np.linalg.norm(rec["ball_v"][-1]))
            if events.outcome is not None or not events.first_contact or speed < 1e-3:
                break
    return rec, events, shifts
