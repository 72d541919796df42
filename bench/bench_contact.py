"""First foot-ball touch and swing-floor contact in Drake for every Table 1 and Table 2 case (issue 15).

Each case is planned with issue 15's foot model (``impact.contact: surface``,
``limits.ball_clearance: true``, ``limits.foot_clearance_m: 0.005``; Table 2 by
Eq. 10 from its ball-aware source) and simulated in Drake without the obstacle
until tf. Printed per case: the simulated first touch (the box-sphere distance on
the simulated states, ``ball.measure.simulated_first_touch``) minus t_via, the
toe's tracking lag along its velocity 2 ms before t_via, the kicking leg's
saturated share of the last 50 ms before t_via, and the swing foot's floor
contact (``SimulationReport.swing_floor``). Acceptance (issue 15): |touch - t_via|
<= 1 ms, no swing-floor contact away from the ends. Run:
    python bench/bench_contact.py [--cases 1-a 2-a] [--dt 0.001] [--plans DIR]
    python bench/bench_contact.py --diagnose 2-a    # the lag's cause: controller variants on one plan
About 4 s per case at 1 ms on 2 cores (plus the planning).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

TOUCH_S = 1e-3


def ball_aware_spec(name: str, clearance_m: float = 0.005, follow_through_s: float = 0.0):
    """The Table 1 case's spec with issue 15's foot model (what the defaults become)."""
    from drakevia.planning.experiments import experiment_spec

    spec = experiment_spec(name)
    return spec.replace(impact=dataclasses.replace(spec.impact, contact="surface"),
                        limits=dataclasses.replace(spec.limits, ball_clearance=True, foot_clearance_m=clearance_m,
                                                   follow_through_s=follow_through_s))


#: (swing clearance m, clearance ramp s) tried in turn: the issue's 5 mm first (with its rests and the impact
#: window down to limits.impact_clearance_m: the air kicks' impact pose puts the sole's front corners 1.8 mm
#: above the floor); 2-b' (Eq. 10 from 2-b) plans only at 1 mm over 0.4 s ramps.
CLEARANCES = ((0.005, 0.2), (0.001, 0.4), (0.0, 0.2))


def _plan(name: str, model, follow_through_s: float, first: int = 0):
    """(plan, level): the case planned ball-aware with the first of ``CLEARANCES[first:]`` that plans
    (the others' failures said on stdout)."""
    from drakevia import plan
    from drakevia.errors import PlanningError

    for k in range(first, len(CLEARANCES)):
        clearance, ramp = CLEARANCES[k]
        spec = ball_aware_spec(name, clearance, follow_through_s)
        spec = spec.replace(limits=dataclasses.replace(spec.limits, clearance_ramp_s=ramp))
        try:
            return plan(spec, model), k
        except PlanningError as exc:
            if k == len(CLEARANCES) - 1:
                raise
            print(f"{name}: not planned with {clearance * 1e3:g} mm of swing clearance, ramp {ramp:g} s "
                  f"({str(exc).splitlines()[0][:100]}...)", flush=True)
    raise AssertionError("unreachable")


def plans_for(names: list[str], plan_dir: Path | None, model, follow_through_s: float = 0.0) -> dict[str, Any]:
    """Plans of ``names``: loaded from ``plan_dir/<case>.json`` or planned ball-aware (Table 2 by Eq. 10 from
    its source at the first clearance level where both plan)."""
    from drakevia import KickPlan, replan
    from drakevia.errors import PlanningError
    from drakevia.planning.experiments import is_replan, replan_case

    out: dict[str, Any] = {}
    levels: dict[str, int] = {}
    for name in names:
        if plan_dir is not None:
            out[name] = KickPlan.load(plan_dir / f"{name}.json")
            continue
        if not is_replan(name):
            out[name], levels[name] = _plan(name, model, follow_through_s)
            continue
        case = replan_case(name)
        level = levels.get(case.source, 0)
        while True:
            source, level = _plan(case.source, model, follow_through_s, level)
            for free in (False, True):  # Eq. 10, then with the via-point angles free too
                try:
                    out[name] = replan(source, scale=case.scale, model=model, name=name, free_angles=free)
                    break
                except PlanningError as exc:
                    print(f"{name}: not re-planned from its source at {CLEARANCES[level][0] * 1e3:g} mm"
                          f"{' (angles free)' if free else ''} ({str(exc).splitlines()[0][:90]}...)", flush=True)
            if name in out or level == len(CLEARANCES) - 1:
                out.setdefault(name, None)
                break
            level += 1
    return out


def toe_lag_s(plan, trace: dict, model, before_s: float = 2e-3) -> float:
    """How far (s) the simulated toe trails the planned one along its velocity, ``before_s`` before t_via."""
    k = int(np.searchsorted(trace["t"], plan.t_via[0] - before_s))
    q_plan = plan.trajectory().value(np.array([trace["t"][k]]))[0]
    toe_plan = model.frame_pose(model.config.kicking_toe_frame, q_plan)[0]
    v = trace["toe_v"][k]
    return -float((trace["toe_p"][k] - toe_plan) @ v) / float(v @ v)


def saturation(plan, trace: dict, report, window_s: float = 0.05) -> dict[str, float]:
    """Per actuated joint: the share of steps in the ``window_s`` before t_via with |u| at the effort limit."""
    limits = np.array(list(report.settings["effort_limits_nm"].values()))
    names = list(report.settings["effort_limits_nm"])
    t = trace["t"]
    inside = (t > plan.t_via[0] - window_s) & (t <= plan.t_via[0])
    sat = (np.abs(trace["u"][inside]) >= 0.999 * limits).mean(axis=0)
    return dict(zip(names, sat.tolist()))


def measure(plan, model, settings, duration_s: float | None = None) -> dict[str, Any]:
    """Simulate ``plan`` (no obstacle) until tf (or ``duration_s``): touch, lag, saturation, swing floor."""
    from drakevia.ball.measure import simulated_first_touch
    from drakevia.sim.run import simulate

    trace: dict = {}
    report = simulate(plan, with_obstacle=False, settings=settings, trace=trace,
                      duration_s=duration_s or plan.tf + 0.1)
    touch = simulated_first_touch(plan, trace, settings, model)
    sat = saturation(plan, trace, report)
    return {"touch_s": None if touch is None else touch - plan.t_via[0], "lag_s": toe_lag_s(plan, trace, model),
            "saturated": sat, "swing": report.swing_floor, "report": report, "trace": trace}


def _ms(v: float | None) -> str:
    return "none" if v is None else f"{v * 1e3:+.2f}"


def table(names: list[str], plans: dict[str, Any], model, settings) -> int:
    """Print the acceptance table; returns the number of failing cases."""
    print(f"time step {settings.time_step_s * 1e3:g} ms; acceptance: |first touch - t_via| <= 1 ms, no swing-sole "
          "floor contact away from the ends")
    print("| case | clearance (mm, ramp s) | t_via (s) | first touch - t_via (ms) | toe lag (ms) "
          "| kicking leg saturated (max share) | lift-off (s) | touch-down (s) | swing contacts | ok |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    failures = 0
    for name in names:
        plan = plans[name]
        if plan is None:
            print(f"| {name} | not planned |")
            failures += 1
            continue
        m = measure(plan, model, settings)
        swing = m["swing"]
        worst = max(m["saturated"].items(), key=lambda kv: kv[1])
        ok = m["touch_s"] is not None and abs(m["touch_s"]) <= TOUCH_S and not swing["contact_away_from_ends"]
        failures += not ok
        lift, land = swing["lift_off_s"], swing["touch_down_s"]
        contacts = "; ".join(f"{c['start_s']:.3f}-{c['end_s']:.3f} s ({c['max_force_n']:.1f} N)"
                             for c in swing["swing_contacts"]) or "none"
        limits = plan.kick_spec().limits
        print(f"| {name} | {limits.foot_clearance_m * 1e3:g}, {limits.clearance_ramp_s:g} "
              f"| {plan.t_via[0]:.3f} | {_ms(m['touch_s'])} | {m['lag_s'] * 1e3:+.2f} "
              f"| {worst[0]} {worst[1]:.2f} | {'-' if lift is None else f'{lift:.3f}'} "
              f"| {'-' if land is None else f'{land:.3f}'} | {contacts} | {'yes' if ok else 'NO'} |", flush=True)
    print(f"{len(names) - failures} of {len(names)} cases meet both")
    return failures


def diagnose(name: str, model, dt: float) -> None:
    """The first-touch delay of one case under controller variants that isolate each candidate cause."""
    from unittest import mock

    import drakevia.sim.diagram as diagram
    from drakevia.sim.settings import SimSettings

    (plan,) = plans_for([name], None, model).values()
    base = SimSettings(time_step_s=dt)
    real_pd = diagram._pd_actuators

    def unlimited(plant, robot, plan_, settings):
        for index in plant.GetJointActuatorIndices():
            plant.get_joint_actuator(index).set_effort_limit(1e4)
        names, order, limits = real_pd(plant, robot, plan_, settings)
        return names, order, limits

    import drakevia.sim.run as run
    from drakevia.sim.references import references

    def step_start(plan_, times):  # tau at the step's start, qd at its middle: what the step integrates
        q, _, _ = references(plan_, times)
        _, qd, _ = references(plan_, np.maximum(times - dt / 2, 0.0))
        _, _, tau = references(plan_, np.maximum(times - dt, 0.0))
        return q, qd, tau

    real_filter = diagram._filter_collisions

    def no_swing_floor(plant, scene_graph, robot, plan_, config, geometry):
        """The kicking foot's sole points never touch the floor (the swing skims it otherwise)."""
        from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

        real_filter(plant, scene_graph, robot, plan_, config, geometry)
        kicking = list(geometry["sole_points"] & geometry["kicking_foot"])
        scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeBetween(
            GeometrySet(kicking), GeometrySet(list(geometry["floor"]))))

    stiff = dict(kp_nm_rad=1200.0, kd_nm_s_rad=24.0, kick_kp_nm_rad=1200.0, kick_kd_nm_s_rad=24.0)
    variants = [("default", base, None), ("effort limits 1e4 N m (no saturation)", base, unlimited),
                ("tau(t_k-1), qd(t_k-1/2) over step k", base, "step_start"),
                ("all gains x4", dataclasses.replace(base, **stiff), None),
                ("no kicking-foot floor contact", base, "no_swing_floor"),
                ("no feed-forward", dataclasses.replace(base, feedforward="none"), None)]
    t_via = plan.t_via[0]
    plan_tau = np.asarray(plan.samples["tau_nm"])
    t_s = np.asarray(plan.samples["t_s"])
    near = (t_s > t_via - 0.05) & (t_s <= t_via)
    share = np.abs(plan_tau[near]) / (model.effort_limits_nm * 1.0)
    print(f"{name}: t_via {t_via:.3f} s; the plan's |tau| / effort over the last 50 ms: max "
          + ", ".join(f"{j} {v:.3f}" for j, v in zip(model.joint_names, share.max(axis=0)) if v > 0.9))
    print("| variant | first touch - t_via (ms) | toe lag (ms) | kicking leg saturated (max share, 50 ms) "
          "| swing-floor contacts |")
    print("|---|---|---|---|---|")
    for label, settings, pd in variants:
        refs = step_start if pd == "step_start" else references
        pd_hook = pd if callable(pd) else real_pd
        filter_hook = no_swing_floor if pd == "no_swing_floor" else real_filter
        with mock.patch.object(diagram, "_pd_actuators", pd_hook), mock.patch.object(run, "references", refs), \
                mock.patch.object(diagram, "_filter_collisions", filter_hook):
            m = measure(plan, model, settings, duration_s=t_via + 0.02)
        worst = max(m["saturated"].items(), key=lambda kv: kv[1])
        contacts = "; ".join(f"{c['start_s']:.3f}-{c['end_s']:.3f} s ({c['max_force_n']:.0f} N)"
                             for c in m["swing"]["swing_contacts"]) or "none"
        print(f"| {label} | {_ms(m['touch_s'])} | {m['lag_s'] * 1e3:+.2f} | {worst[0]} {worst[1]:.2f} "
              f"| {contacts} |", flush=True)


def main() -> None:
    from drakevia.model.loading import load_model
    from drakevia.planning.experiments import experiment_names
    from drakevia.sim.settings import SimSettings

    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", nargs="*", default=None)
    parser.add_argument("--dt", type=float, default=1e-3, help="simulation time step (s)")
    parser.add_argument("--plans", type=Path, default=None, help="directory of <case>.json plans")
    parser.add_argument("--diagnose", default=None, help="one case: the first-touch delay's cause")
    parser.add_argument("--from-level", type=int, default=0, help="start at CLEARANCES[k] (1: skip 5 mm)")
    args = parser.parse_args()
    global CLEARANCES
    CLEARANCES = CLEARANCES[args.from_level:]
    model = load_model()
    if args.diagnose:
        diagnose(args.diagnose, model, args.dt)
        return
    names = args.cases or experiment_names()
    plans = plans_for(names, args.plans, model)
    raise SystemExit(1 if table(names, plans, model, SimSettings(time_step_s=args.dt)) else 0)


if __name__ == "__main__":
    main()
