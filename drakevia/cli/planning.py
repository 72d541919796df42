"""The planning commands: info, robots, plan, replan, table1, check."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from drakevia._io import check_output_dir, check_output_file, safe_name
from drakevia.cli.args import ROBOT_HELP, number, positive, whole
from drakevia.errors import DrakeviaError, InputError

if TYPE_CHECKING:
    from drakevia.planning.results import KickPlan
    from drakevia.planning.spec import KickSpec

__all__ = ["add_commands"]


def _spec_from_args(args: argparse.Namespace) -> KickSpec:
    from drakevia.planning.experiments import experiment_spec, is_replan
    from drakevia.planning.spec import KickSpec

    if args.config and args.experiment:
        raise InputError("experiment", args.experiment, "either a Table 1 case or --config FILE, not both")
    if args.config and getattr(args, "foot", None) is not None:
        raise InputError("--foot", args.foot, "a Table 1 case (a --config spec sets impact.contact, "
                         "limits.ball_clearance and limits.foot_clearance_m itself)")
    if args.config:
        spec = KickSpec.load(args.config)
    elif args.experiment:
        if is_replan(args.experiment):
            raise InputError("experiment", args.experiment,
                             "a Table 1 case (use 'drakevia replan' for re-plans)")
        spec = experiment_spec(args.experiment, foot=getattr(args, "foot", None) or "paper")
    else:
        raise InputError("experiment", None, "a Table 1 case such as 1-a, or --config FILE")
    if getattr(args, "robot", None):
        from drakevia.model.loading import resolve_robot, robot_reference

        spec = spec.replace(robot=robot_reference(resolve_robot(args.robot)))
    if args.solver:
        spec = spec.replace(solver=spec.solver.__class__(**{**spec.solver.__dict__, "name": args.solver}))
    if args.sip:
        spec = spec.replace(sip=spec.sip.__class__(**{**spec.sip.__dict__, "mode": args.sip}))
    return spec


def _summary(plan: KickPlan) -> str:
    v = plan.impact_velocity_m_s
    worst = max(plan.max_violation.values())
    return (f"{plan.experiment or 'kick'}: V = ({v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f}) m/s, "
            f"{plan.solve_time_s:.2f} s, {plan.sip_rounds} SIP rounds, {plan.grid_points} grid points, "
            f"{plan.evaluations['gradient']} gradient evaluations, max violation {worst:.1e}, "
            f"solver {plan.solver}: {plan.status}")


def _save_and_report(result: KickPlan, out: Path) -> int:
    result.save(out)
    print(_summary(result))
    print(f"wrote {out}")
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from drakevia.model.defaults import robot_scale
    from drakevia.model.loading import load_model
    from drakevia.model.standing import standing_posture

    model = load_model(args.robot)
    cfg = model.config
    stand = standing_posture(model)
    scale = robot_scale(model)
    print(f"robot {cfg.name}: {cfg.urdf}")
    print(f"  total mass {model.total_mass_kg:.4f} kg, {model.n} controlled joints, "
          f"{len(model.held_joint_positions_rad)} held (welded), leg length {scale.leg_length_m:.3f} m")
    print(f"  support sole {cfg.support_sole_frame!r}, kicking toe {cfg.kicking_toe_frame!r}, "
          f"{len(cfg.clearance)} clearance pairs")
    print(f"  standing CoM {stand.com_m.round(4).tolist()} m, pelvis {stand.pelvis_height_m:.4f} m")
    for name, (lo, hi), eff, vel, q in zip(model.joint_names, model.position_limits_rad,
                                           model.effort_limits_nm, model.velocity_limits_rad_s, stand.q_rad):
        print(f"  {name:22s} [{lo:+.3f}, {hi:+.3f}] rad  |tau| <= {eff:.2f} N m  |qdot| <= {vel:.2f} rad/s  "
              f"standing {q:+.4f} rad")
    return 0


def _cmd_robots(args: argparse.Namespace) -> int:
    from drakevia.model.config import RobotConfig
    from drakevia.model.loading import shipped_robots

    for name, path in shipped_robots().items():
        try:
            cfg = RobotConfig.from_yaml(path)
            where = str(cfg.urdf)
        except DrakeviaError as exc:  # e.g. the example-robot-data wheel is not installed
            where = f"unavailable: {exc}"
        print(f"{name:8s} {path}")
        print(f"         {where}")
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    from drakevia.planning.pipeline import plan

    spec = _spec_from_args(args)
    out = check_output_dir(args.out)
    if args.html:
        check_output_file(args.html, "--html")
    name = safe_name(spec.experiment or Path(args.config).stem)
    if args.param == "bspline":
        from drakevia.baselines.bspline import plan_bspline

        spline = plan_bspline(spec, control_points=args.control_points, raise_on_failure=True)
        path = spline.save(out / f"{name}.bspline.json")
        v = spline.impact_velocity_m_s
        print(f"{spec.experiment or 'kick'} (B-spline, {args.control_points} control points): V = "
              f"({v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f}) m/s, {spline.solve_time_s:.2f} s, "
              f"max violation {max(spline.max_violation.values()):.1e}, {spline.status}")
        print(f"wrote {path}")
        return 0
    _warn_ball_scale(spec)
    if any(x is not None for x in (spec.ball.target, spec.ball.launch, spec.ball.obstacle)):  # issue 15
        from drakevia.ball.aim import plan_to_goal
        from drakevia.ball.target import goal_of_spec
        from drakevia.planning.problem import prepare_problem

        goal = goal_of_spec(spec, prepare_problem(spec).task.ball_centre_m)
        assert goal is not None
        aimed = plan_to_goal(spec, goal)
        result = cast("KickPlan", aimed.plan)  # TargetPlan.plan is typed object; it holds a KickPlan
        print(f"ball {goal.kind} goal: launch {aimed.path.speed_m_s:.3f} m/s ({aimed.path.source}), "
              f"predicted to end at ({aimed.path.end_m[0]:.3f}, {aimed.path.end_m[1]:.3f}) m"
              + ("" if spec.ball.target is None else
                 f" (target ({spec.ball.target.x_m:.3f}, {spec.ball.target.y_m:.3f}) m)"))
    else:
        result = plan(spec)
    code = _save_and_report(result, out / f"{name}.json")
    if args.html:
        from drakevia.viz.playback import export_html
        print(f"wrote {export_html(result, args.html)} ({Path(args.html).stat().st_size / 1e6:.1f} MB)")
    return code


def _warn_ball_scale(spec: KickSpec) -> None:
    """One warning line on stderr when the spec's ball is far from the robot's scale."""
    from drakevia.model.defaults import robot_scale
    from drakevia.model.loading import load_model
    from drakevia.sim.scene import ball_scale_warning

    text = ball_scale_warning(robot_scale(load_model(spec.robot)).leg_length_m, spec.ball.radius)
    if text:
        print(f"drakevia: warning: {text}", file=sys.stderr)


def _replan_source(name: str, original: KickPlan) -> None:
    """Refuse a case name that is not a re-plan of the loaded plan (2-b' --from 1-a.json)."""
    from drakevia.planning.experiments import is_replan, replan_case

    source = replan_case(name).source if is_replan(name) else name
    own = original.experiment
    if own is not None and source != own and name != own:
        raise InputError("experiment", name, f"{own!r} or {own + chr(39)!r}: the --from plan is experiment "
                         f"{own!r}, and {name!r} re-plans {source!r} (give --scale for another factor)")


def _cmd_replan(args: argparse.Namespace) -> int:
    from drakevia.planning.experiments import (
        experiment_names,
        experiment_spec,
        is_replan,
        replan_case,
    )
    from drakevia.planning.pipeline import plan, replan
    from drakevia.planning.results import KickPlan

    name, scale = args.experiment, args.scale
    out = check_output_dir(args.out)
    if args.original:
        original = KickPlan.load(args.original)
        _replan_source(name, original)
    elif name not in experiment_names():
        raise InputError("experiment", name,
                         "one of " + ", ".join(experiment_names()) + " (or give --from PLAN)")
    if is_replan(name):
        case = replan_case(name)
        name, scale = case.source, scale if scale is not None else case.scale
    if args.at is None and (args.ball_dx or args.ball_dy):
        raise InputError("--ball-dx/--ball-dy", [args.ball_dx, args.ball_dy],
                         "used with --at t0 (a re-plan in mid-kick)")
    if args.at is not None:  # issue 17: re-plan the rest from the state at t0 toward the moved ball
        source = KickPlan.load(args.original) if args.original else plan(experiment_spec(name))
        return _replan_at(args, source, scale)
    scale = 0.5 if scale is None else scale
    if not args.original:
        spec = experiment_spec(name)
        if args.robot:
            from drakevia.model.loading import resolve_robot, robot_reference

            spec = spec.replace(robot=robot_reference(resolve_robot(args.robot)))
        original = plan(spec)
    result = replan(original, scale=scale)
    return _save_and_report(result, out / f"{safe_name((original.experiment or 'kick') + chr(39))}.json")


def _replan_at(args: argparse.Namespace, original: KickPlan, scale: float | None) -> int:
    """``drakevia replan CASE --at t0 --ball-dx dx``: a JoinedKickPlan, or the original as the fallback
    (exit 1)."""
    from drakevia.planning.online import OnlineOptions, replan_from_state

    options = OnlineOptions() if scale is None else OnlineOptions(speed_scale=scale)
    result = replan_from_state(original, args.at, (args.ball_dx, args.ball_dy), options=options)
    out = Path(args.out) / f"{result.experiment}.json"
    code = _save_and_report(result, out)
    if not result.success:
        assert result.replan is not None  # a mid-kick re-plan always records why it was blocked
        print("re-plan blocked by: " + "; ".join(result.replan["blocking"]))
        print(f"{out} holds the fallback: the original plan, kept (it misses the moved ball)")
        return 1
    return code


def _cmd_table1(args: argparse.Namespace) -> int:
    from drakevia.planning.table import run_table

    table, ok = run_table(check_output_dir(args.out), solver=args.solver, sip=args.sip,
                          foot=args.foot)
    print(table)
    print(f"wrote {Path(args.out) / 'table1.md'} and one JSON per case")
    return 0 if ok else 1


def _cmd_check(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.planning.spec import MAX_SAMPLES

    plan = KickPlan.load(args.plan)
    if args.step > plan.tf / 2 or plan.tf / args.step > MAX_SAMPLES:
        raise InputError("--step", args.step,
                         f"a grid step in [{plan.tf / MAX_SAMPLES:.3g}, {plan.tf / 2:g}] s "
                         f"for this {plan.tf:g} s motion")
    report = plan.check(verify_step_s=args.step)
    for family, value in report.items():
        print(f"{family:16s} {value:.3e}")
    worst = max(report.values())
    tol = plan.kick_spec().sip.tolerance
    print(f"largest violation {worst:.3e} on a {args.step * 1000:g} ms grid: "
          f"{'within' if worst <= tol else 'OUTSIDE'} tolerance {tol:g}")
    return 0 if worst <= tol else 1


def _cmd_certify(args: argparse.Namespace) -> int:
    from drakevia.certify import CertifyOptions, certify_plan
    from drakevia.planning.results import KickPlan

    plan = KickPlan.load(args.plan)
    tol = plan.kick_spec().sip.tolerance if args.feasibility is None else args.feasibility
    from drakevia.planning.joined import JoinedKickPlan, certify_pieces

    if isinstance(plan, JoinedKickPlan):  # schema 2: both pieces of a motion re-planned at t0
        pieces = certify_pieces(plan, CertifyOptions(feasibility=tol))
        for label, piece in pieces:
            print(f"{label}:\n{piece.summary()}")
        return 0 if all(piece.proven for _, piece in pieces) else 1
    cert = certify_plan(plan, CertifyOptions(feasibility=tol))
    print(cert.summary())
    return 0 if cert.proven else 1


def add_commands(sub: Any, common: argparse.ArgumentParser) -> None:
    """Add the info, robots, plan, replan, table1, check, certify subcommands to ``sub`` (their
    parsers share ``common``).

    Args:
        sub: the ``argparse._SubParsersAction`` of the top-level parser (``Any``: that class is
            private to argparse).
        common: parent parser with the options every verb shares.
    """
    p = sub.add_parser("info", help="summarise the robot model and its standing posture", parents=[common])
    p.add_argument("--robot", help=ROBOT_HELP)
    p.set_defaults(func=_cmd_info)
    p = sub.add_parser("robots", help="list the shipped robot configs (use one with --robot NAME)",
                       parents=[common])
    p.set_defaults(func=_cmd_robots)
    p = sub.add_parser("plan", help="plan a kick (Table 1 case or --config)", parents=[common])
    p.add_argument("experiment", nargs="?", help="Table 1 case: 1-a ... 2-c")
    p.add_argument("--config", help="KickSpec YAML or JSON file")
    p.add_argument("--robot", help=ROBOT_HELP + "; replaces the spec's robot")
    p.add_argument("--out", default="out", help="output directory (default: out)")
    p.add_argument("--solver", choices=("snopt", "ipopt"))
    p.add_argument("--sip", choices=("adaptive", "fixed"))
    p.add_argument("--html", help="also export the motion as a self-contained Meshcat HTML file")
    p.add_argument("--foot", choices=("paper", "real"),
                   help="with a Table 1 case: the paper's foot model (toe point, no foot-ball or floor "
                        "clearance; the default) or the real foot (issue 15: the foot's box against the "
                        "ball, 5 mm swing clearance; a --config spec's own default)")
    p.add_argument("--param", choices=("viapoint", "bspline"), default="viapoint",
                   help="trajectory parameterisation (default: the paper's via-points)")
    p.add_argument("--control-points", type=whole(4, 60), default=10,
                   help="B-spline control points per joint")
    p.set_defaults(func=_cmd_plan)
    p = sub.add_parser("replan", help="re-plan the impact velocity only (Eq. 10)", parents=[common])
    p.add_argument("experiment", help="Table 1 case (1-a) or Table 2 case (1-a')")
    p.add_argument("--scale", type=positive(1e-6, 2.0, "x the original impact velocity"),
                   help="impact velocity factor in (0, 2] (default 0.5; the paper's for 1-a' ...)")
    p.add_argument("--from", dest="original", help="a saved plan JSON to re-plan instead of planning anew")
    p.add_argument("--robot", help=ROBOT_HELP + " (when planning the source anew)")
    p.add_argument("--at", type=positive(1e-6, 100.0, "s"),
                   help="re-plan the rest of the kick from its state at this time (s)")
    p.add_argument("--ball-dx", type=number(-1.0, 1.0, "m"), default=0.0,
                   help="with --at: the ball moved this far forward (m)")
    p.add_argument("--ball-dy", type=number(-1.0, 1.0, "m"), default=0.0,
                   help="with --at: the ball moved this far left (m)")
    p.add_argument("--out", default="out")
    p.set_defaults(func=_cmd_replan)
    p = sub.add_parser("table1", help="run all 12 experiments of Tables 1 and 2 and print the comparison",
                       parents=[common])
    p.add_argument("--out", default="out")
    p.add_argument("--solver", choices=("snopt", "ipopt"), default="snopt")
    p.add_argument("--sip", choices=("adaptive", "fixed"), default="adaptive")
    p.add_argument("--foot", choices=("paper", "real"), default="paper",
                   help="the paper's foot model (toe point, no foot-ball or floor clearance; the default, "
                        "which reproduces Tables 1-2) or the real foot (issue 15; 2-b' has no feasible "
                        "Eq. 10 re-plan with it)")
    p.set_defaults(func=_cmd_table1)
    p = sub.add_parser("check", help="re-verify a saved plan's constraints on a fine grid", parents=[common])
    p.add_argument("plan")
    p.add_argument("--step", type=positive(1e-6, 100.0, "s"), default=1e-4,
                   help="check grid step in s (default 0.1 ms); at most half the motion")
    p.set_defaults(func=_cmd_check)
    p = sub.add_parser("certify", parents=[common],
                       help="prove a saved plan's limits for all t (exit 1 where one is not proven)")
    p.add_argument("plan")
    p.add_argument("--feasibility", type=number(0.0, 1.0, "in each row's unit"), default=None,
                   help="tolerance of 'proven' in each row's unit (default: the plan's sip.tolerance; "
                        "0: exact)")
    p.set_defaults(func=_cmd_certify)
