"""Re-planning in mid-motion: the rest of a kick from the state at t0, toward a ball that moved.

The robot has executed the plan on [0, t0]. :func:`replan_from_state` keeps that
part and plans the rest: every joint follows the minimum-jerk trajectory (Eq. 3)
with general start conditions, the state of the plan at t0 (q, qdot, qddot; or a
measured q, qdot), through the remaining via-points (the impact one included) to
the same end posture at rest at tf. The new piece runs in its own clock
s = t - t0 on [0, tf - t0], with the via times shifted by t0; the joined motion
is therefore C2 at t0 by construction (the boundary conditions of the closed form).

X' = the remaining via-points' angles and velocities; the toe must meet the moved
ball's contact point in the planned posture with the toe velocity asked (the
original's, times ``speed_scale``), and among such motions the smoothest (least
total jerk of the new piece) is chosen, under every constraint of Eq. 9 on
[t0, tf] (the same semi-infinite loop, warm-started from the original's X with
one pseudo-inverse step toward the moved contact point).

When the re-plan is impossible (the ball moved too far, too late, or the loop
does not verify within its small budget) it fails fast and returns the safe
alternative: the original plan unchanged (feasible on [0, tf], so executable
from t0 on), with ``success`` False and the blocking constraint named in
``replan["blocking"]``. A caller always gets a trajectory it can execute.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from drakevia.errors import InputError
from drakevia.model.humanoid import HumanoidModel
from drakevia.planning.build import ReplanInfo, build_plan
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.problem import Problem
from drakevia.planning.results import EQUALITY_TOLERANCE, KickPlan
from drakevia.planning.sip import SipLoop, SipResult, uniform_grid
from drakevia.planning.spec import BallSpec, KickSpec
from drakevia.planning.task import KickTask, rotation_error
from drakevia.trajectory.minjerk_basis import MinJerkBasis
from drakevia.trajectory.parameterisation import ViaPointParameterisation

__all__ = ["OnlineOptions", "moved_ball", "replan_from_state"]


@dataclass(frozen=True)
class OnlineOptions:
    """How a re-plan from the state at t0 runs.

    Attributes:
        speed_scale: the toe velocity asked at the impact, as a factor of the original's. The
            original's speed is the largest under the limits (Eq. 9), so the same speed at a
            moved ball is at (or past) the edge of feasibility: 0.9 by default.
        max_rounds: SIP rounds before it gives up (fail fast).
        time_limit_s: wall-time budget of the loop (checked between rounds; None: none, the rounds
            bound it: a wall-time limit makes the result depend on the load of the machine).
        min_lead_s: the impact must be at least this long after t0.
        name: the experiment name of the result (None: the original's with "@t0").
    """

    speed_scale: float = 0.9
    max_rounds: int = 8
    time_limit_s: float | None = None
    min_lead_s: float = 0.05
    name: str | None = None


def moved_ball(plan: KickPlan, dx_m: float, dy_m: float) -> BallSpec:
    """The plan's ball moved by (dx, dy) m on the floor (x forward, y left)."""
    for name, value in (("ball_dx_m", dx_m), ("ball_dy_m", dy_m)):
        if (isinstance(value, bool) or not isinstance(value, (int, float, np.floating))
                or not np.isfinite(value)):
            raise InputError(name, value, "a finite shift in m")
    ball = plan.kick_spec().ball
    lateral = float(plan.ball["centre_m"][1]) if ball.lateral_m is None else ball.lateral_m
    return dataclasses.replace(ball, distance_m=ball.distance_m + float(dx_m),
                               lateral_m=lateral + float(dy_m))


def _start_state(plan: KickPlan, t0: float, state: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """(q, qdot, qddot) at t0 of the plan, or the given (q, qdot[, qddot]) with the plan's qddot."""
    traj = plan.trajectory()
    planned = [traj.value(t0, d)[0] for d in range(3)]
    if state is None:
        return planned[0], planned[1], planned[2], "plan"
    given = [np.asarray(s, dtype=float) for s in state]
    n = len(plan.joint_names)
    if not 2 <= len(given) <= 3 or any(s.shape != (n,) or not np.all(np.isfinite(s)) for s in given):
        raise InputError("state", [s.shape for s in given], f"(q, qdot[, qddot]), each {n} finite values")
    qdd = given[2] if len(given) == 3 else planned[2]
    return given[0], given[1], qdd, "measured"


def _remainder(plan: KickPlan, t0: float, new_spec: KickSpec, state: Any,
               model: HumanoidModel, options: OnlineOptions) -> tuple[Problem, np.ndarray, dict[str, Any]]:
    """The problem of the rest of the motion (own clock), the original's X for it, and the switch state."""
    spec = plan.kick_spec()
    t_via = np.asarray(plan.t_via)
    keep = t_via > t0 + 1e-3
    dropped = int(np.count_nonzero(~keep))
    q0, qd0, qdd0, source = _start_state(plan, t0, state)
    span = plan.tf - t0
    basis = MinJerkBasis(span, tuple(t_via[keep] - t0))
    param = ViaPointParameterisation(basis, q0, np.array(plan.end_positions_rad), spec.impact_index - dropped,
                                     start_qd=qd0, start_qdd=qdd0)
    sip = dataclasses.replace(spec.sip, max_rounds=options.max_rounds)
    solver = dataclasses.replace(spec.solver, time_limit_s=options.time_limit_s)
    local = new_spec.replace(tf_s=span, via_times_s=tuple(t_via[keep] - t0),
                             impact_index=spec.impact_index - dropped, sip=sip, solver=solver,
                             start_q_rad=tuple(q0))
    cons = GridConstraints(model, param, local.limits, local.solver.dynamics)
    # The toe posture target comes from the standing start posture, as in the original.
    task = KickTask.from_spec(new_spec, model, np.array(plan.start_positions_rad))
    x_orig = plan.x()[2 * len(q0) * dropped:]
    switch = {"q_rad": q0.tolist(), "qd_rad_s": qd0.tolist(), "qdd_rad_s2": qdd0.tolist(), "source": source}
    return Problem(local, model, param, cons, task), x_orig, switch


def _warm_start(problem: Problem, x: np.ndarray, target_v: np.ndarray) -> np.ndarray:
    """One damped pseudo-inverse step of the impact angles toward the moved contact point (posture kept),
    then of the impact velocities toward the asked toe velocity."""
    model, task, param = problem.model, problem.task, problem.param
    assert isinstance(param, ViaPointParameterisation)
    x = x.copy()
    sa, sv = param.angle_slice(param.impact_index), param.velocity_slice(param.impact_index)
    q = x[sa]

    def pose_residual(qk: np.ndarray) -> np.ndarray:
        p, rot = model.frame_pose(task.toe_frame, qk)
        return np.r_[p - task.toe_position_m, rotation_error(rot, task.toe_rotation)]

    r0, h = pose_residual(q), 1e-6
    jac = np.stack([(pose_residual(q + h * e) - r0) / h for e in np.eye(len(q))], axis=1)
    x[sa] = q - jac.T @ np.linalg.solve(jac @ jac.T + 1e-8 * np.eye(6), r0)
    jv = model.translational_jacobian(task.toe_frame, x[sa])
    _, v_now = model.frame_velocity(task.toe_frame, x[sa], x[sv])
    x[sv] = x[sv] + jv.T @ np.linalg.solve(jv @ jv.T + 1e-8 * np.eye(3), target_v - v_now)
    return x


class _Infeasible(Exception):
    """The solver proved a grid problem infeasible: the semi-infinite one is too (it has more rows)."""

    def __init__(self, outcome: Any) -> None:
        super().__init__(outcome.status)
        self.outcome = outcome


class _FailFast:
    """A program that stops the loop at the first round the solver finds infeasible with the limits
    untightened (a sound test: the grid problem is a relaxation of Eq. 9 on [t0, tf])."""

    def __init__(self, program: Any) -> None:
        self.program = program
        self.outcomes: list[Any] = []

    def solve(self, *args: Any, **kwargs: Any) -> Any:
        out = self.program.solve(*args, **kwargs)
        self.outcomes.append(out)
        margin = args[4] if len(args) > 4 else kwargs.get("margin", 0.0)
        if margin == 0.0 and "Infeasible" in out.status:
            raise _Infeasible(out)
        return out


def _run_loop(problem: Problem, program: Any, x0: np.ndarray, x_orig: np.ndarray) -> tuple[SipResult, str]:
    """The SIP loop from the original's active set; (its result, why it failed or "")."""
    guard = _FailFast(program)
    loop = SipLoop(guard, problem.cons, problem.spec.sip, problem.spec.solver)  # type: ignore[arg-type]
    loop.grid = _seed_grid(problem, loop, x_orig)
    try:
        return loop.run(x0), ""
    except _Infeasible as stop:
        x = stop.outcome.x
        ver = problem.cons.verify(x, loop.verify_t)
        worst = max(ver.report.values())
        return (SipResult(x, len(guard.outcomes), guard.outcomes, ver, worst, len(loop.grid)),
                f"infeasible: {stop.outcome.status}")


def _seed_grid(problem: Problem, loop: SipLoop, x_orig: np.ndarray) -> np.ndarray:
    """The coarse grid plus the peaks of the original motion's nearly active rows on [t0, tf]: the
    original plan's active set, so that the first round already holds the rows that bind."""
    cons = problem.cons
    t = loop.verify_t
    slack = cons.slack(cons.evaluate(x_orig, t, gradient=False).values)
    mid = slack[1:-1]
    hit = (mid > -cons.active_band) & (mid >= slack[:-2]) & (mid >= slack[2:])
    return loop._merge(loop.grid, t[1:-1][np.nonzero(hit)[0]], cons.tf)


def _blocking(problem: Problem, result: SipResult, local: KickPlan, t0: float) -> list[str]:
    """What keeps the re-plan from verifying, worst first, in global time."""
    lines = []
    imp = local.impact
    if imp["position_error_m"] > EQUALITY_TOLERANCE:
        lines.append(f"impact position: the toe ends {1e3 * imp['position_error_m']:.3g} mm "
                     f"from the moved ball's contact point")
    if np.radians(imp["rotation_error_deg"]) > EQUALITY_TOLERANCE:
        lines.append(f"impact posture: {imp['rotation_error_deg']:.3g} deg from the planned foot posture")
    if imp["velocity_error_m_s"] > EQUALITY_TOLERANCE:
        lines.append(f"impact velocity: {imp['velocity_error_m_s']:.3g} m/s from the asked toe velocity")
    cons, ver, tol = problem.cons, result.verification, problem.spec.sip.tolerance
    t = t0 + uniform_grid(cons.tf, problem.spec.sip.verify_step_s, interior=False)
    viol = ver.grid_violation
    if viol.size:
        for col in np.argsort(viol.max(axis=0))[::-1][:3]:
            if viol[:, col].max() <= tol:
                break
            k = int(np.argmax(viol[:, col]))
            lines.append(f"{cons.row_names[col]}: exceeded by {viol[k, col]:.3g} at t = {t[k]:.3f} s")
    if ver.report.get("joint_rad", 0.0) > tol:
        lines.append(f"joint limits: exceeded by {ver.report['joint_rad']:.3g} rad")
    if not lines:
        lines.append(f"the loop did not verify within {problem.spec.sip.max_rounds} rounds "
                     f"({local.status}; largest violation {max(local.max_violation.values()):.3g})")
    return lines


def _fallback(plan: KickPlan, info: dict[str, Any], reason: str, blocking: list[str],
              wall_s: float) -> KickPlan:
    """The original plan unchanged (executable from t0 on), marked as the fallback of a failed re-plan."""
    return dataclasses.replace(
        plan, success=False, status=f"fallback: kept the original plan ({reason})", solve_time_s=wall_s,
        experiment=info["name"], replan={**info, "fallback": "kept the original plan", "blocking": blocking},
        notes=[*plan.notes, (f"re-plan at t0 = {info['t0_s']:g} s failed ({reason}): {'; '.join(blocking)}; "
                             "the original plan is kept, it misses the moved ball")])


def _join(plan: KickPlan, local: KickPlan, t0: float, new_spec: KickSpec, switch: dict[str, Any],
          info: dict[str, Any], wall_s: float):
    """The JoinedKickPlan: the original on [0, t0], the re-plan (shifted to global time) after."""
    from drakevia.planning.joined import JOINED_SCHEMA_VERSION, JoinedKickPlan

    before = np.asarray(plan.samples["t_s"]) < t0 - 1e-9
    samples = {}
    for key, values in local.samples.items():
        late = np.asarray(values)
        if key == "t_s":
            late = np.round(late + t0, 10)
        samples[key] = np.asarray(plan.samples[key])[before].tolist() + late.tolist()
    dropped = len(plan.t_via) - len(local.t_via)
    executed = {"tf": plan.tf, "t_via": list(plan.t_via),
                "start_positions_rad": list(plan.start_positions_rad),
                "end_positions_rad": list(plan.end_positions_rad),
                "via_positions_rad": plan.via_positions_rad,
                "via_velocities_rad_s": plan.via_velocities_rad_s,
                "impact_index": plan.kick_spec().impact_index, "dropped_via_points": dropped}
    fields = {f.name: getattr(local, f.name) for f in dataclasses.fields(KickPlan)}
    fields.update(schema_version=JOINED_SCHEMA_VERSION, experiment=info["name"], solve_time_s=wall_s,
                  tf=plan.tf, t_via=[t + t0 for t in local.t_via],
                  start_positions_rad=list(plan.start_positions_rad),
                  spec=json.loads(json.dumps(new_spec.to_dict())), samples=samples,
                  replan={**info, "fallback": None, "blocking": []})
    return JoinedKickPlan(**fields, t0_s=t0, switch_state=switch, executed=executed)


def replan_from_state(plan: KickPlan, t0: float, ball: BallSpec | tuple[float, float] = (0.0, 0.0),
                      state: Any = None, model: HumanoidModel | None = None,
                      options: OnlineOptions | None = None) -> KickPlan:
    """Re-plan the rest of ``plan`` from its state at ``t0`` (module docstring).

    Args:
        plan: a single-piece KickPlan (from ``plan``/``replan``).
        t0: the switch time in s, in (0, tf).
        ball: the new ball (a BallSpec), or its shift (dx, dy) in m from the plan's.
        state: None (the plan's state at t0), or a measured (q, qdot[, qddot]) of the plan's joints.
        model: the robot (None: the plan's).
        options: speed asked, budget, name (OnlineOptions()).

    Returns:
        A JoinedKickPlan (schema 2: the executed piece and the new one) when the re-plan verifies;
        otherwise the original plan with ``success`` False, ``replan["fallback"]`` and
        ``replan["blocking"]`` naming what blocked.
    """
    from drakevia.model.loading import load_model
    from drakevia.planning.joined import JoinedKickPlan
    from drakevia.planning.program import ViaPointProgram

    wall = time.perf_counter()
    options = options or OnlineOptions()
    if not isinstance(plan, KickPlan) or isinstance(plan, JoinedKickPlan):
        raise InputError("plan", type(plan).__name__,
                         "a single-piece KickPlan (not one already re-planned at t0)")
    if isinstance(t0, bool) or not isinstance(t0, (int, float, np.floating)) or not 0.0 < t0 < plan.tf:
        raise InputError("t0_s", t0, f"a time in (0, {plan.tf:g}) s")
    t0 = float(t0)
    spec = plan.kick_spec()
    model = model or load_model(spec.robot)
    new_ball = ball if isinstance(ball, BallSpec) else moved_ball(plan, *ball)
    new_spec = spec.replace(ball=new_ball, start_q_rad=tuple(plan.start_positions_rad),
                            end_q_rad=tuple(plan.end_positions_rad))
    name = options.name or f"{spec.experiment or 'kick'}@{t0:g}"
    target = options.speed_scale * plan.impact_velocity_m_s
    shift = [new_ball.distance_m - spec.ball.distance_m,
             (new_ball.lateral_m or 0.0) - float(plan.ball["centre_m"][1])]
    info = {"of": plan.experiment, "from_state": True, "t0_s": t0, "name": name, "ball_shift_m": shift,
            "scale": options.speed_scale, "target_velocity_m_s": target.tolist(),
            "original_velocity_m_s": plan.impact_velocity_m_s.tolist(), "free": "all"}
    t_impact = plan.t_via[spec.impact_index]
    if t0 > t_impact - options.min_lead_s:
        late = f"the impact at {t_impact:g} s is less than {options.min_lead_s:g} s after t0 = {t0:g} s"
        return _fallback(plan, info, "too late", [late], time.perf_counter() - wall)
    problem, x_orig, switch = _remainder(plan, t0, new_spec, state, model, options)
    x0 = _warm_start(problem, x_orig, target)
    free = np.ones(problem.param.n_x, bool)
    program = ViaPointProgram(problem.cons, problem.task, x0, free, target_velocity_m_s=target)
    result, why = _run_loop(problem, program, x0, x_orig)
    local = build_plan(problem, result, time.perf_counter() - wall,
                       ReplanInfo(plan, options.speed_scale, target, free))
    if not local.success:
        return _fallback(plan, info, why or "no feasible re-plan", _blocking(problem, result, local, t0),
                         time.perf_counter() - wall)
    return _join(plan, local, t0, new_spec, switch, info, time.perf_counter() - wall)
