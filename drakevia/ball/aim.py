"""The aiming loop of ``drakevia.ball.target`` (its module docstring) and the best reachable direction.

Best reachable direction. Where the kick direction psi cannot be planned (the
optimiser fails, or the strongest kick falls short of the goal), the failure
is reported with its cause first and the largest reachable |psi'| <= |psi| of
the same sign: a bisection over psi' in [0, psi] (psi' = 0 is tried first; if
it fails too, no direction is reachable), each step one plan, stopping when the
bracket is ``resolution_deg`` wide. The bisection assumes that the reachable
directions form an interval around 0, which is what the kinematics give
(turning the foot further from straight ahead needs more hip yaw and ankle roll).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drakevia.ball.target import LAUNCH_MODELS, Goal, TargetPlan, _path, end_goal
from drakevia.errors import DrakeviaError, UnreachableError

__all__ = ["best_reachable_direction", "plan_to_goal", "plan_to_target"]

_FIELDS = {"end": "ball.target", "speed": "ball.launch", "clear": "ball.obstacle"}


def _strongest(spec, psi: float, model):
    from drakevia.planning.pipeline import plan

    return plan(spec.replace(impact=dataclasses.replace(spec.impact, direction_deg=psi)), model)


def best_reachable_direction(spec, psi_deg: float, model, accept=None, resolution_deg: float = 1.0,
                             max_plans: int = 8) -> tuple[float | None, int]:
    """(the reachable direction nearest ``psi_deg`` towards 0, or None; plans made): a bisection over
    psi (module docstring). ``accept(plan) -> bool`` adds a condition on the strongest kick."""
    def ok(psi: float) -> bool:
        try:
            kick = _strongest(spec, psi, model)
        except DrakeviaError:
            return False
        return accept is None or bool(accept(kick))

    plans = 1
    if not ok(0.0):
        return None, plans
    lo, hi = 0.0, float(psi_deg)
    while abs(hi - lo) > resolution_deg and plans < max_plans:
        mid = 0.5 * (lo + hi)
        plans += 1
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo, plans


def _unreachable(spec, goal: Goal, psi: float, cause: str, model, accept) -> UnreachableError:
    best, plans = best_reachable_direction(spec, psi, model, accept)
    where = ("no direction is reachable (0 deg fails too)" if best is None else
             f"the best reachable direction is {best:+.1f} deg (bisection towards 0, {plans} plans)")
    field = _FIELDS[goal.kind]
    return UnreachableError(f"{field}: direction {goal.direction_deg:+.1f} deg is not reachable: {cause}; "
                            f"{where}")


def _reach(goal: Goal, path, centre, radius: float) -> str | None:
    """Why the strongest kick cannot meet the goal (None: it can)."""
    got, want = goal.measure(path, centre, radius), goal.wanted(centre, path, radius)
    if got >= want:
        return None
    if goal.kind == "end":
        return (f"{want**2:.3f} m from the ball is beyond the strongest {path.kind} kick "
                f"(it reaches {got**2:.3f} m)")
    if goal.kind == "speed":
        return f"a launch at {want:.3f} m/s is beyond the strongest kick's {got:.3f} m/s"
    return (f"the strongest kick launches at {path.speed_m_s:.3f} m/s where clearing the obstacle needs "
            f"{path.speed_m_s**2 / got:.3f} m/s")


def plan_to_goal(spec, goal: Goal, settings=None, model=None, tolerance: float = 0.01,
                 max_iterations: int = 5, direction_tolerance_deg: float = 0.5,
                 launch_model: str = "simulation", direction_passes: int = 2) -> TargetPlan:
    """Plan ``spec``'s kick for ``goal`` (``drakevia.ball.target`` module docstring).

    settings: the SimSettings of the simulation the ball model is matched to (None: defaults).
    tolerance: relative, on the goal's measure (so about twice that on a travel distance).
    direction_passes: with the "simulation" launch model, how many times the whole loop may run, psi
    corrected each time by the simulated launch's bearing error where it exceeds
    ``direction_tolerance_deg`` (the impulse model does not see every sideways push of the simulated
    contact: on HOAP-3's real foot at theta_f = theta_b = 45 deg the ball went 4.2 deg right of its aim)."""
    from drakevia.errors import InputError
    from drakevia.model.loading import load_model
    from drakevia.sim.settings import SimSettings

    if launch_model not in LAUNCH_MODELS:
        raise InputError("launch_model", launch_model, "one of " + ", ".join(LAUNCH_MODELS))
    if abs(goal.direction_deg) > 45.0:
        raise InputError(_FIELDS[goal.kind], f"direction {goal.direction_deg:+.1f} deg",
                         "a goal within 45 deg of straight ahead (impact.direction_deg's range)")
    settings = settings or SimSettings()
    model = model or load_model(spec.robot)
    psi, start, done = goal.direction_deg, None, None
    for _ in range(max(1, direction_passes)):
        try:
            strongest, full, centre, psi = _strongest_towards(spec, goal, psi, (model, settings),
                                                              direction_tolerance_deg, done is not None)
            cause = _reach(goal, full, centre, spec.ball.radius)
            if cause is not None and done is not None:
                raise UnreachableError(cause)  # kept below: no bisection for a pass that is dropped
            if cause is not None:
                def accept(kick) -> bool:
                    return _reach(goal, _path(kick, model, settings, "impulse"), centre,
                                  spec.ball.radius) is None
                raise _unreachable(spec, goal, psi, cause, model, accept)
            kick, path, scale, k = _fit(goal, strongest, full, centre, spec.ball.radius, (model, settings),
                                        launch_model, (tolerance, max_iterations), start)
        except DrakeviaError:
            if done is None:
                raise
            break  # the corrected direction does not plan: keep the previous pass
        error = _aim_error(goal, path, centre)
        if done is None or abs(error) < abs(done[0]):  # a pass that aims worse is not kept
            done = (error, strongest, centre, kick, path, scale, k)
        start = scale
        if launch_model != "simulation" or abs(error) <= direction_tolerance_deg:
            break
        psi += error
    assert done is not None
    _, strongest, centre, kick, path, scale, k = done
    _check_obstacle(spec, goal, path, centre)
    target = goal.target_m if goal.target_m is not None else path.end_m
    return TargetPlan(kick, path, strongest, np.asarray(target, dtype=float), scale, k, goal)


def _strongest_towards(spec, goal: Goal, psi: float, models: tuple, tolerance_deg: float, fixed: bool):
    """(the strongest kick, its impulse-model path, the ball centre, the psi it was planned at): psi
    corrected once by the impulse model's bearing error where that exceeds ``tolerance_deg`` (not when
    ``fixed``: psi was already corrected by the simulation's, and a failure is raised as it is)."""
    model, settings = models
    passes = 1 if fixed else 2
    for attempt in range(passes):
        try:
            strongest = _strongest(spec, psi, model)
        except DrakeviaError as exc:
            if fixed:
                raise
            raise _unreachable(spec, goal, psi, str(exc).splitlines()[0], model, None) from exc
        centre = np.asarray(strongest.ball["centre_m"], dtype=float)
        full = _path(strongest, model, settings, "impulse")  # the strongest kick may not stand in Drake
        error = _aim_error(goal, full, centre)
        if abs(error) <= tolerance_deg or attempt == passes - 1:
            break
        psi += error
    return strongest, full, centre, psi


def _fit(goal: Goal, strongest, full, centre, radius: float, models: tuple, launch_model: str,
         limits: tuple[float, int], scale: float | None = None):
    """(kick, path, scale, re-plans): the Eq. 10 re-plan of ``strongest`` whose ball meets the goal's
    measure within ``limits[0]`` (relative), in at most ``limits[1]`` re-plans (the secant step of the
    ``drakevia.ball.target`` docstring), from ``scale`` (None: the strongest kick's impulse-model ratio)."""
    from drakevia.planning.pipeline import replan

    model, settings = models
    tolerance, max_iterations = limits
    ratio = goal.wanted(centre, full, radius) / goal.measure(full, centre, radius)
    scale = ratio if scale is None else scale
    path, kick, k = full, strongest, 0
    cleared: tuple | None = None  # "clear": the least kick seen that clears (ratio <= 1), its state
    checked = launch_model == "impulse"  # the strongest kick judged by the launch model itself
    for k in range(1, max_iterations + 1):
        kick, scale = _replan(replan, strongest, scale, model)
        path = _path(kick, model, settings, launch_model)
        ratio = goal.wanted(centre, path, radius) / goal.measure(path, centre, radius)
        if goal.kind == "clear" and ratio <= 1.0 and (cleared is None or ratio > cleared[0]):
            cleared = (ratio, kick, path, scale, k)
        if abs(ratio - 1) <= tolerance:
            break
        scale *= ratio
        if scale > 1.0:
            if not checked:
                _beyond_strongest(goal, strongest, centre, radius, models, launch_model)
                checked = True
            scale = 1.0
    if abs(ratio - 1) > 3 * tolerance and cleared is not None:
        # The simulated launch scatters by a few per cent with the foot's speed (the follow-through
        # can touch the ball again), so the secant steps may not settle: an obstacle goal is met by
        # any kick that clears it, and the least of those seen is the answer.
        ratio, kick, path, scale, k = cleared
    elif abs(ratio - 1) > 3 * tolerance:
        raise UnreachableError(
            f"{_FIELDS[goal.kind]}: the kick's ball did not follow its impact speed ({max_iterations} "
            f"re-plans, measure off by {ratio - 1:+.1%}): the simulated foot meets the ball otherwise than "
            "planned (the follow-through catching the ball again after t_via: limits.follow_through_s "
            "avoids it; or a toe-contact air kick's front face first: impact.contact: surface with "
            "limits.ball_clearance avoids that)")
    return kick, path, scale, k


def _beyond_strongest(goal: Goal, strongest, centre, radius: float, models: tuple, launch_model: str) -> None:
    """UnreachableError where the goal needs more than the strongest kick as ``launch_model`` sees it
    (the reach check judged it by the impulse model, which can be high: +9% in launch speed on HOAP-3's
    real-foot air kicks at theta_f = theta_b = 30 deg)."""
    model, settings = models
    path = _path(strongest, model, settings, launch_model)
    got, want = goal.measure(path, centre, radius), goal.wanted(centre, path, radius)
    if got < want:
        raise UnreachableError(f"{_FIELDS[goal.kind]}: {_reach(goal, path, centre, radius)} in the "
                               f"{launch_model} launch model (the impulse model put it within reach)")


def _check_obstacle(spec, goal: Goal, path, centre) -> None:
    """UnreachableError where a goal other than "clear" passes the spec's obstacle too low."""
    obstacle = spec.ball.obstacle
    if obstacle is not None and goal.kind != "clear":
        top = path.height_at_m(centre, obstacle.distance_m, spec.ball.radius)
        if top < obstacle.height_m + obstacle.margin_m - 1e-3:
            raise UnreachableError(
                f"ball.obstacle: the kick for {goal.kind!r} passes {obstacle.distance_m:.3f} m with the "
                f"ball's lowest point {top:.3f} m high, below {obstacle.height_m:.3f} m + the margin "
                f"{obstacle.margin_m:.3f} m")


_NUDGE = (1.0, 0.98, 1.02)


def _replan(replan, strongest, scale: float, model, nudge: tuple[float, ...] = _NUDGE):
    """Eq. 10 at ``scale``; where the SIP loop fails there (a re-plan's leg clearance not proven at some
    scales), at the scale nudged by 2% either way (the goal loop corrects the scale afterwards); then
    with the via-point angles free too (``replan(free_angles=True)``: a surface-contact air kick slowed
    with its angles kept brings the foot into the ball before t_via, its foot-ball rows infeasible)."""
    first: DrakeviaError | None = None
    for factor, free in [(f, False) for f in nudge] + [(1.0, True)]:
        try:
            used = min(scale * factor, 2.0)
            return replan(strongest, scale=used, model=model, free_angles=free), used
        except DrakeviaError as exc:
            first = first or exc
    assert first is not None
    raise first


def _bearing(path, centre) -> float:
    """The direction (deg) of the ball's travel: to its end point."""
    d = path.end_m[:2] - np.asarray(centre)[:2]
    return math.degrees(math.atan2(d[1], d[0]))


def _aim_error(goal: Goal, path, centre) -> float:
    """The goal's direction minus the ball's bearing, wrapped to [-180, 180) deg."""
    return (goal.direction_deg - _bearing(path, centre) + 180.0) % 360.0 - 180.0


def plan_to_target(spec, target_xy_m, settings=None, model=None, **kwargs) -> TargetPlan:
    """Plan ``spec``'s kick so that the ball ends at ``target_xy_m`` (support-sole world, m):
    ``plan_to_goal`` with an "end" goal (keyword arguments as there)."""
    from drakevia.model.loading import load_model

    model = model or load_model(spec.robot)
    return plan_to_goal(spec, end_goal(spec, target_xy_m, model), settings, model, **kwargs)
