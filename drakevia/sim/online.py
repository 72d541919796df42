"""On-line re-planning in the simulated loop: the ball moves during the run, the controller re-plans.

``simulate(plan, ball_shift=BallShift(dx_m, dy_m, t_s))`` moves the ball by (dx, dy)
on the floor at time t_s of the run. With ``replan`` the controller then re-plans
once, on the event, from the state it measures at that step (the joints' q and
qdot; qddot from the plan: it is not measured) with
:func:`drakevia.planning.online.replan_from_state`, and switches its references
(q, qdot and the feed-forward torque) to the new trajectory from the next step
on. Without ``replan`` it keeps playing the original plan.

The report's ``online`` entry has each re-plan's wall time, the intended contact
point on the moved ball and how far from it the toe was at the planned impact
time (measured in the simulation), and the contact point measured on the ball.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from drakevia.errors import InputError

__all__ = ["BallShift", "apply_ball_shift", "online_summary", "parse_ball_shift"]


@dataclass(frozen=True)
class BallShift:
    """The ball moved by (dx_m, dy_m) on the floor at t_s of the run (m, s).

    Attributes:
        replan: re-plan on the event (else keep playing the original plan).
        state: "measured" (the simulated joints' q, qdot at t_s) or "plan" (the plan's state at t_s).
        speed_scale: the toe speed asked of the re-plan, a factor of the original's.
    """

    dx_m: float
    dy_m: float
    t_s: float
    replan: bool = True
    state: str = "measured"
    speed_scale: float = 0.9

    def __post_init__(self) -> None:
        for name in ("dx_m", "dy_m", "t_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise InputError(f"ball_shift.{name}", value, "a finite number")
        if abs(self.dx_m) > 0.2 or abs(self.dy_m) > 0.2:
            raise InputError("ball_shift", (self.dx_m, self.dy_m), "a shift of at most 0.2 m in x and y")
        if self.t_s <= 0:
            raise InputError("ball_shift.t_s", self.t_s, "a time > 0 s in the run")
        if self.state not in ("measured", "plan"):
            raise InputError("ball_shift.state", self.state, "'measured' or 'plan'")


def parse_ball_shift(text: str, tf: float | None = None) -> BallShift:
    """'dx,dy@t' (m, m, s) -> BallShift, t in (0, tf] (any t > 0 without ``tf``); InputError naming
    ``--ball-shift`` and the text otherwise."""
    try:
        shift, at = text.split("@")
        dx, dy = (float(v) for v in shift.split(","))
        t = float(at)
    except (ValueError, AttributeError):
        raise InputError("--ball-shift", text, "dx,dy@t in m, m and s, e.g. 0.01,0@0.3") from None
    if tf is not None and np.isfinite(t) and not 0.0 < t <= tf:
        raise InputError("--ball-shift", text, f"a time after @ in (0, tf = {tf:g}] s of the motion "
                         "(ball_shift.t_s)")
    try:
        return BallShift(dx, dy, t)
    except InputError as exc:
        raise InputError("--ball-shift", text, f"{exc.expected} ({exc.field})") from None


def apply_ball_shift(shift: BallShift, sim: Any, pctx: Any, plan: Any, t_s: float, joint_index: tuple,
                     model: Any) -> tuple[Any, dict[str, Any]]:
    """Move the ball in the running context; re-plan if asked. Returns (the plan to follow, the event)."""
    from pydrake.math import RigidTransform

    plant = sim.plant
    pose = sim.ball.EvalPoseInWorld(pctx)
    plant.SetFreeBodyPose(pctx, sim.ball, RigidTransform(pose.rotation(),
                                                         pose.translation() + [shift.dx_m, shift.dy_m, 0.0]))
    event: dict[str, Any] = {"t_s": float(t_s), "replanned": False}
    if not shift.replan:
        return plan, event
    if t_s >= plan.tf:
        event["note"] = "the ball moved after the motion ended: nothing to re-plan"
        return plan, event
    from drakevia.planning.online import OnlineOptions, replan_from_state

    q_index, v_index = joint_index
    state = None
    if shift.state == "measured":
        state = (plant.GetPositions(pctx)[q_index], plant.GetVelocities(pctx)[v_index])
    wall = time.perf_counter()
    new = replan_from_state(plan, float(t_s), (shift.dx_m, shift.dy_m), state=state, model=model,
                            options=OnlineOptions(speed_scale=shift.speed_scale))
    event.update(replanned=True, wall_time_s=time.perf_counter() - wall, success=bool(new.success),
                 status=new.status, blocking=list((new.replan or {}).get("blocking", [])))
    return new, event


def online_summary(shift: BallShift, original: Any, events: list[dict[str, Any]], r: dict[str, np.ndarray],
                   impact: dict[str, Any]) -> dict[str, Any]:
    """The report's ``online`` entry from the run's records ``r`` and its impact summary."""
    target = np.asarray(original.impact["target_position_m"]) + [shift.dx_m, shift.dy_m, 0.0]
    t_imp = float(original.t_via[original.kick_spec().impact_index])
    toe = np.array([np.interp(t_imp, r["t"], r["toe_p"][:, i]) for i in range(3)])
    out: dict[str, Any] = {
        "ball_shift": asdict(shift), "replans": events,
        "intended_contact_point_m": target.tolist(), "planned_impact_time_s": t_imp,
        "toe_position_at_planned_impact_m": toe.tolist(),
        "impact_position_error_m": float(np.linalg.norm(toe - target)),
        "error_rule": "distance of the simulated toe (at the planned impact time) from the contact point "
                      "on the moved ball that the plan intends"}
    if impact.get("detected"):
        out["contact_point_error_m"] = float(np.linalg.norm(np.asarray(impact["contact_point_m"]) - target))
    return out
