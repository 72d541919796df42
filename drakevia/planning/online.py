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
Newton steps toward the moved contact point, started from the original's active
set, on a small budget; ``drakevia.planning.online_loop``). It runs on
``run_pipeline`` as plan() and replan() do, and like them the new piece carries the
certificate for all t on [t0, tf] (``certificate``, in global time; the executed
piece is the original plan's, certified with it): success needs it.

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

from drakevia import _coerce as _c
from drakevia.errors import InputError
from drakevia.model.humanoid import HumanoidModel
from drakevia.planning.build import ReplanInfo, build_plan
from drakevia.planning.online_loop import FastLoop, blocking, remainder_problem, warm_start
from drakevia.planning.problem import Problem
from drakevia.planning.results import KickPlan
from drakevia.planning.sip import SipResult
from drakevia.planning.solve_spec import SOLVERS
from drakevia.planning.spec import BallSpec, KickSpec

__all__ = ["OnlineOptions", "moved_ball", "online_name", "replan_from_state"]


@dataclass(frozen=True)
class OnlineOptions:
    """How a re-plan from the state at t0 runs.

    Attributes:
        speed_scale: the toe velocity asked at the impact, as a factor of the original's. The
            original's speed is the largest under the limits (Eq. 9), so the same speed at a
            moved ball is at (or past) the edge of feasibility: 0.9 by default.
        max_rounds: SIP rounds before it gives up (fail fast).
        max_iterations: SNOPT major iterations per solve (fail fast: a solve at the true limits that
            does not converge within them stops the loop; the fallback names what blocks).
        grid_margin: the limits tightened on the solver's grid (each family's unit; the plan's
            ``sip.grid_margin`` is 1e-4): 3e-3 lets the grid optimum hold between the grid points after
            one or two rounds instead of four or five (1-a: 0.61 -> 0.35 s at t0 = 0.3 s, ball +1 cm),
            for a slightly larger jerk; where the tightened limits conflict the round is re-solved at
            the true ones, so what is feasible does not change.
        time_limit_s: wall-time budget of the loop (checked between rounds; None: none, the rounds
            bound it: a wall-time limit makes the result depend on the load of the machine).
        min_lead_s: the impact must be at least this long after t0.
        name: the experiment name of the result (None: the original's with "@t0").
        jerk_coordinates: SNOPT steps in the coordinates where the total jerk's Hessian is the
            identity (``drakevia.planning.online_scaled``), not in X.
        margin_ramp_s: the grid margin rises from 0 at t0 (where the state is pinned) to its full
            value over this time (``JerkScaledProgram.margin_factor``); 0: constant.
        optimality_tolerance: SNOPT's major optimality tolerance for the re-plan's solves (the plan's
            is 1e-7; a plan made with the SQP is re-planned from a state with SNOPT: online_loop);
            feasibility is unchanged (1e-9).
        continue_at_iteration_limit: a solve at the true limits that ends at its iteration limit
            hands its point on to the next round (the rounds bound the work) instead of stopping the
            loop; a solve that finds its grid problem infeasible still stops it.
        iteration_budget: SNOPT major iterations of the whole loop; a solve past it that does not
            converge stops the loop (fail fast; None: the rounds alone bound it).
        stop_when_tight: when the first solve's limits tightened by ``grid_margin`` conflict (the moved
            ball leaves less room than that in some limit) and its re-solve at the true limits does not
            hold between the grid points, the loop stops after that first round (fail fast). Measured
            (bench_online, 54 re-plans of 1-a and 2-a): 18 of the 19 fallbacks started so, and none of
            the 35 verified re-plans; those fallbacks took 0.7-2.3 s (4-6 rounds) before.
        solvers: tried in turn until one verifies (each from the same warm start; the wall time counts
            them all): the SQP is the fast one, SNOPT the robust one. Of 162 re-plans of 1-a ... 2-c (t0
            0.1, 0.3, 0.5 s; the ball moved 0 or +-1 cm) SNOPT verified 8 that the SQP's loop did not: 6
            whose first SQP solve converged (the loop did not verify later), 2 whose first solve ended in
            a line search or at its iteration limit. When a loop stopped because round 1's tightened
            limits conflicted (``stop_when_tight``) and its solver found them inconsistent (its
            infeasibility verdict), no other solver is tried: SNOPT's loop found them so as well in each
            of the 51 such re-plans (60-260 ms a fallback for nothing). After a loop stopped so for
            another reason, the next solver's loop stops as soon as its own first solve finds them
            inconsistent: the re-solve at the true limits that would follow is the one already made.
            The plan's own solver options serve the solver of its name.
    """

    speed_scale: float = 0.9
    max_rounds: int = 6
    max_iterations: int = 40
    grid_margin: float = 3e-3
    time_limit_s: float | None = None
    min_lead_s: float = 0.05
    name: str | None = None
    jerk_coordinates: bool = True
    margin_ramp_s: float = 0.1
    optimality_tolerance: float = 1e-7
    continue_at_iteration_limit: bool = True
    iteration_budget: int | None = 120
    stop_when_tight: bool = True
    solvers: tuple[str, ...] = ("sqp", "snopt")

    def __post_init__(self) -> None:
        """Each field checked and coerced (a misspelt option is refused here, not deep in a solve)."""
        f = "online."
        for name, lo, hi, open_lo in (("speed_scale", 0.0, 2.0, True), ("grid_margin", 0.0, 1.0, False),
                                      ("min_lead_s", 0.0, 10.0, False), ("margin_ramp_s", 0.0, 10.0, False),
                                      ("optimality_tolerance", 0.0, 1.0, True)):
            _c.set_field(self, name, _c.number(f + name, getattr(self, name), lo, hi, open_lo=open_lo))
        for name, lo, hi in (("max_rounds", 1, 100), ("max_iterations", 1, 100_000)):
            _c.set_field(self, name, _c.integer(f + name, getattr(self, name), lo, hi))
        _c.set_field(self, "iteration_budget", _c.optional(_c.integer, f + "iteration_budget",
                                                           self.iteration_budget, 1, 10_000_000))
        _c.set_field(self, "time_limit_s", _c.optional(_c.number, f + "time_limit_s", self.time_limit_s,
                                                       0.0, 1e6, open_lo=True))
        _c.set_field(self, "name", _c.optional(_c.text, f + "name", self.name, 100))
        for name in ("jerk_coordinates", "continue_at_iteration_limit", "stop_when_tight"):
            _c.set_field(self, name, _c.boolean(f + name, getattr(self, name)))
        if (not isinstance(self.solvers, tuple) or not self.solvers
                or any(s not in SOLVERS for s in self.solvers)):
            raise InputError(f + "solvers", self.solvers, f"a non-empty tuple of {', '.join(SOLVERS)}")


def online_name(experiment: str | None, t0: float) -> str:
    """The experiment name of a re-plan from the state at ``t0`` (``1-a@0.3``), unless OnlineOptions.name."""
    return f"{experiment or 'kick'}@{t0:g}"


def moved_ball(plan: KickPlan, dx_m: float, dy_m: float) -> BallSpec:
    """The plan's ball moved by (dx, dy) m on the floor (x forward, y left)."""
    for name, value in (("ball_dx_m", dx_m), ("ball_dy_m", dy_m)):
        if (isinstance(value, bool) or not isinstance(value, (int, float, np.floating))
                or not np.isfinite(value)):
            raise InputError(name, value, "a finite shift in m")
    ball = plan.kick_spec().ball
    lateral = float(plan.ball["centre_m"][1]) if ball.lateral_m is None else ball.lateral_m
    try:
        return dataclasses.replace(ball, distance_m=ball.distance_m + float(dx_m),
                                   lateral_m=lateral + float(dy_m))
    except InputError as exc:  # the shift is what was given: name it, and what it made of the ball
        name, value = ("ball_dx_m", dx_m) if exc.field == "ball.distance_m" else ("ball_dy_m", dy_m)
        raise InputError(name, value, f"a shift that leaves the ball where it may be ({exc.field} would be "
                         f"{exc.value:g} m: {exc.expected})") from None


def _too_late(t_impact: float, t0: float, lead_s: float) -> str:
    """Why a re-plan at t0 is too late for the impact at t_impact."""
    if t0 < t_impact:
        return f"the impact at {t_impact:g} s is less than {lead_s:g} s after t0 = {t0:g} s"
    return f"the impact at {t_impact:g} s is before t0 = {t0:g} s: nothing is left to re-plan"


def _fallback(plan: KickPlan, info: dict[str, Any], reason: str, blocking: list[str],
              wall_s: float) -> KickPlan:
    """The original plan unchanged (executable from t0 on), marked as the fallback of a failed re-plan."""
    return dataclasses.replace(
        plan, success=False, status=f"fallback: kept the original plan ({reason})", solve_time_s=wall_s,
        experiment=info["name"], replan={**info, "fallback": "kept the original plan", "blocking": blocking},
        notes=[*plan.notes, (f"re-plan at t0 = {info['t0_s']:g} s failed ({reason}): {'; '.join(blocking)}; "
                             "the original plan is kept, it misses the moved ball")])


def _global_time(cert: Any, t0: float) -> Any:
    """The new piece's certificate with its unproven times in global time (t = t0 + s)."""
    if cert is None:
        return None
    return dataclasses.replace(cert, failed_t_s=tuple(t0 + t for t in cert.failed_t_s),
                               notes=(*cert.notes, f"the new piece of a re-plan at t0 = {t0:g} s: proven on "
                                      f"[t0, tf]; the executed piece [0, t0] is the original plan's"))


def _join(plan: KickPlan, local: KickPlan, t0: float, new_spec: KickSpec, switch: dict[str, Any],
          info: dict[str, Any], wall_s: float):
    """The JoinedKickPlan: the original on [0, t0], the re-plan (shifted to global time) after."""
    from drakevia.planning.joined import JOINED_SCHEMA_VERSION, JoinedKickPlan

    # the samples are JSON-ready lists: joined as lists (array round trips cost ~30 ms a re-plan)
    head = int(np.searchsorted(np.asarray(plan.samples["t_s"]), t0 - 1e-9, side="left"))
    samples = {key: list(plan.samples[key][:head]) + list(values) for key, values in local.samples.items()}
    late_t = np.round(np.asarray(local.samples["t_s"]) + t0, 10).tolist()
    samples["t_s"] = list(plan.samples["t_s"][:head]) + late_t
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
                  replan={**info, "fallback": None, "blocking": []},
                  notes=[*local.notes, f"re-planned at t0 = {t0:g} s: the new piece was checked on the "
                         "scan grid with the refined local maxima of the nearly active rows, and its "
                         "certificate proves every limit for all t in [t0, tf]"],
                  certificate=_global_time(local.certificate, t0))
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
    name = options.name or online_name(spec.experiment, t0)
    target = options.speed_scale * plan.impact_velocity_m_s
    shift = [new_ball.distance_m - spec.ball.distance_m,
             (new_ball.lateral_m or 0.0) - float(plan.ball["centre_m"][1])]
    info = {"of": plan.experiment, "from_state": True, "t0_s": t0, "name": name, "ball_shift_m": shift,
            "scale": options.speed_scale, "target_velocity_m_s": target.tolist(),
            "original_velocity_m_s": plan.impact_velocity_m_s.tolist(), "free": "all"}
    t_impact = plan.t_via[spec.impact_index]
    if t0 > t_impact - options.min_lead_s:
        return _fallback(plan, info, "too late", [_too_late(t_impact, t0, options.min_lead_s)],
                         time.perf_counter() - wall)
    result, tight = None, False
    for solver in options.solvers:  # the first that verifies; a fallback otherwise (the last one's)
        info["solvers"] = [*info.get("solvers", []), solver]
        result, stopped = _attempt(plan, t0, new_spec, state, model, options, dict(info), solver, wall, tight)
        tight |= stopped is not None
        if result.success or stopped == "infeasible":  # a proven conflict: no other solver (OnlineOptions)
            break
    assert result is not None  # OnlineOptions.solvers is never empty
    return result


def _attempt(plan: KickPlan, t0: float, new_spec: KickSpec, state: Any, model: HumanoidModel,
             options: OnlineOptions, info: dict[str, Any], solver: str, wall: float,
             after_tight: bool) -> tuple[KickPlan, str | None]:
    """One re-plan from the state at t0 with ``solver`` on the common pipeline (replan_from_state), and
    why its loop stopped because round 1's tightened limits conflicted (None: it did not; "infeasible" or
    "failed": its first solve's end, ``_Guard.stopped_tight``). ``after_tight``: an earlier solver's loop
    stopped so; this one then stops as soon as its first solve finds them so (FastLoop)."""
    from drakevia.planning.online_scaled import scaled_program
    from drakevia.planning.pipeline import Pipeline, run_pipeline
    from drakevia.planning.program import ViaPointProgram

    spec = plan.kick_spec()
    target = np.asarray(info["target_velocity_m_s"])
    parts: dict[str, Any] = {}  # what the prepare stage hands to the later ones
    loops: list[FastLoop] = []

    def prepare(*_: Any) -> Problem:
        problem, parts["x_orig"], parts["switch"] = remainder_problem(plan, t0, new_spec, state, model,
                                                                      options, solver)
        return problem

    def guess(prob: Problem) -> np.ndarray:
        return warm_start(prob, parts["x_orig"], target)

    def program(prob: Problem, x0: np.ndarray) -> ViaPointProgram:
        free = np.ones(prob.param.n_x, bool)
        return scaled_program(prob.cons, prob.task, x0, free, target, options.jerk_coordinates,
                              options.margin_ramp_s)

    def loop(prog: Any, prob: Problem) -> FastLoop:
        loops.append(FastLoop(prog, prob, parts["x_orig"], spec.sip.grid_margin, options, after_tight))
        return loops[-1]

    def finish(prob: Problem, result: SipResult, wall_s: float) -> KickPlan:
        local = build_plan(prob, result, wall_s, ReplanInfo(plan, options.speed_scale, target,
                                                            np.ones(prob.param.n_x, bool)))
        if not local.success:
            return _fallback(plan, info, loops[-1].why or "no feasible re-plan",
                             blocking(prob, result, local, t0, loops[-1].loop.verify_t),
                             time.perf_counter() - wall)
        return _join(plan, local, t0, new_spec, parts["switch"], info, time.perf_counter() - wall)

    result = run_pipeline(Pipeline(new_spec, guess, program, finish, model=model, loop=loop,
                                   raise_on_failure=False, prepare=prepare))
    return result, loops[-1].guard.stopped_tight if loops else None
