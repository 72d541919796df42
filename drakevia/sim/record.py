"""The per-step records of a simulated run and the events read from them.

Each step of ``drakevia.sim.run`` records the support sole's and pelvis'
poses, the toe's and the ball's motion, the joint errors, the net actuation and
the contact forces by role (``drakevia.sim.contacts``); from these the run's
events follow: the first foot-ball contact, the ball's goal-line crossing and
outcome, a fall (``drakevia.sim.report``'s fall rule).

Frames and units: the plan's support-sole world (x forward, y left, z up); m,
s, rad (tilts and deviations in deg), N.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.sim.report import FALL_DEVIATION_DEG, FALL_HEIGHT_RATIO, FALL_SOLE_TILT_DEG

if TYPE_CHECKING:
    from drakevia.sim.contacts import ContactTally
    from drakevia.sim.diagram import SimScene
    from drakevia.sim.report_build import RunEvents

__all__ = ["RECORD_KEYS", "StepProbes", "record_contacts", "record_step", "tilt_deg", "update_events"]

RECORD_KEYS = (
    "t",
    "sole_p",
    "sole_R",
    "sole_tilt",
    "sole_yaw",
    "pelvis_p",
    "pelvis_tilt",
    "pelvis_dev",
    "pelvis_plan_z",
    "torso_tilt",
    "toe_p",
    "toe_v",
    "ball_p",
    "ball_v",
    "support_w",
    "kick_floor_fz",
    "ball_robot_f",
    "ball_obstacle",
    "ball_goal",
    "other_floor",
    "q_err",
    "u",
    "x",
)
_CONTACT_KEYS = ("support_w", "kick_floor_fz", "ball_robot_f", "ball_obstacle", "ball_goal", "other_floor")


def tilt_deg(rotation: np.ndarray) -> float:
    """Angle (deg) between a frame's z axis and the world's vertical."""
    return float(np.degrees(np.arccos(np.clip(rotation[2, 2], -1.0, 1.0))))


@dataclass(frozen=True)
class StepProbes:
    """What each step reads from the plant (pydrake objects are Any: their stubs do not type these uses).

    Attributes:
        sim: the built scene.
        sole, toe, pelvis, torso: the plan's support sole and toe frames, the pelvis and torso frames.
        q_index: each plan joint's index in the plant's positions.
        scratch: a plant context for the planned posture (support sole at the origin).
        q_scratch: its position vector (the robot's other coordinates as at the start).
        net_port: the robot's net actuation output port.
        n_actuated: the number of actuators.
    """

    sim: SimScene
    sole: Any
    toe: Any
    pelvis: Any
    torso: Any
    q_index: np.ndarray
    scratch: Any
    q_scratch: np.ndarray
    net_port: Any
    n_actuated: int


def record_step(probes: StepProbes, pctx: Any, rec: dict[str, list], k: int, t: float,
                q_des: np.ndarray) -> None:
    """Append step ``k``'s kinematics (time ``t`` in s, desired joint angles ``q_des``) to ``rec``."""
    plant = probes.sim.plant
    X_sole = probes.sole.CalcPoseInWorld(pctx)
    X_pelvis = probes.pelvis.CalcPoseInWorld(pctx)
    positions = plant.GetPositions(pctx)
    rec["t"].append(t)
    rec["sole_p"].append(X_sole.translation())
    R_sole = X_sole.rotation().matrix()
    rec["sole_R"].append(R_sole)
    rec["sole_tilt"].append(tilt_deg(R_sole))
    rec["sole_yaw"].append(float(np.degrees(np.arctan2(R_sole[1, 0], R_sole[0, 0]))))
    rec["pelvis_p"].append(X_pelvis.translation())
    rec["pelvis_tilt"].append(tilt_deg(X_pelvis.rotation().matrix()))
    probes.q_scratch[probes.q_index] = q_des
    plant.SetPositions(probes.scratch, probes.q_scratch)
    X_SP = plant.CalcRelativeTransform(probes.scratch, probes.sole, probes.pelvis)
    rec["pelvis_dev"].append(float(np.degrees(
        X_SP.rotation().InvertAndCompose(X_pelvis.rotation()).ToAngleAxis().angle())))
    rec["pelvis_plan_z"].append(X_SP.translation()[2])
    rec["torso_tilt"].append(tilt_deg(probes.torso.CalcPoseInWorld(pctx).rotation().matrix()))
    rec["toe_p"].append(probes.toe.CalcPoseInWorld(pctx).translation())
    rec["toe_v"].append(probes.toe.CalcSpatialVelocityInWorld(pctx).translational())
    rec["ball_p"].append(probes.sim.ball.EvalPoseInWorld(pctx).translation())
    rec["ball_v"].append(probes.sim.ball.EvalSpatialVelocityInWorld(pctx).translational())
    rec["q_err"].append(positions[probes.q_index] - q_des)
    rec["u"].append(probes.net_port.Eval(pctx) if k > 0 else np.zeros(probes.n_actuated))
    rec["x"].append(np.r_[positions, plant.GetVelocities(pctx)])


def record_contacts(rec: dict[str, list], tally: ContactTally | None, k: int, events: RunEvents) -> None:
    """Append step ``k``'s contact forces by role to ``rec`` (zeros at k = 0); note the first ball contact."""
    if tally is None:
        for key in _CONTACT_KEYS:
            rec[key].append(
                np.zeros(6) if key == "support_w" else np.zeros(3) if key == "ball_robot_f" else 0.0
            )
        return
    rec["support_w"].append(tally.get("support_foot", "floor"))
    rec["kick_floor_fz"].append(tally.get("kicking_foot", "floor")[2])
    f_ball = tally.force_on_ball_from_robot()
    rec["ball_robot_f"].append(f_ball)
    rec["ball_obstacle"].append(float(np.linalg.norm(tally.get("ball", "obstacle")[:3])))
    rec["ball_goal"].append(float(np.linalg.norm(tally.get("ball", "goal")[:3])))
    rec["other_floor"].append(float(np.linalg.norm(tally.get("robot", "floor")[:3])))
    if not events.first_contact and np.linalg.norm(f_ball) > 0:
        events.first_contact = {"k": k, "normals": tally.ball_robot_normals}


def update_events(events: RunEvents, rec: dict[str, list], sim: SimScene, goal: tuple[float, float],
                  k: int, t_prev: float, dt: float) -> None:
    """Update the ball's outcome and the fall time after step ``k`` (previous step at ``t_prev`` s).

    Args:
        events: the run's events so far (updated in place).
        rec: the records, step ``k`` the last.
        sim: the built scene (goal line, obstacle).
        goal: the goal's half width and height in m.
        k: the step.
        t_prev: the previous step's time in s.
        dt: the step in s.
    """
    half_w, goal_height = goal
    ball_p, ball_v = rec["ball_p"][-1], rec["ball_v"][-1]
    events.touched_obstacle = events.touched_obstacle or (k > 0 and rec["ball_obstacle"][-1] > 0)
    if not events.crossing and k > 0 and rec["ball_p"][-2][0] < sim.goal_x_m <= ball_p[0]:
        a, b = rec["ball_p"][-2], ball_p
        s = (sim.goal_x_m - a[0]) / (b[0] - a[0])
        at = a + s * (b - a)
        events.crossing = {"t_s": float(t_prev + s * dt), "y_m": float(at[1]), "z_m": float(at[2])}
        inside = abs(at[1] - sim.goal_y_m) < half_w and at[2] < goal_height
        events.outcome = "goal" if inside else "missed"
    if (events.outcome is None and events.touched_obstacle and ball_v[0] < 0 and sim.obstacle_x_m is not None
            and ball_p[0] < sim.obstacle_x_m[0]):
        events.outcome = "blocked_by_obstacle"
    if events.fall_time is None and (rec["pelvis_dev"][-1] > FALL_DEVIATION_DEG
                                     or rec["sole_tilt"][-1] > FALL_SOLE_TILT_DEG
                                     or rec["pelvis_p"][-1][2] < FALL_HEIGHT_RATIO * rec["pelvis_plan_z"][-1]
                                     or (k > 0 and rec["other_floor"][-1] > 0)):
        events.fall_time = float(rec["t"][-1])
