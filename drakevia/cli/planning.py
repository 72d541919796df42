"""The planning commands: info, robots, plan, replan (``cli.replanning``), table1, check, certify."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from drakevia._io import check_output_dir, check_output_file, safe_name
from drakevia.cli.args import ROBOT_HELP, number, positive, whole
from drakevia.cli.notices import warn
from drakevia.cli.output import save_and_report
from drakevia.cli.replanning import add_replan
from drakevia.errors import DrakeviaError, InputError
from drakevia.planning.solve_spec import SOLVERS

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
    if args.param == "viapoint" and args.control_points is not None:
        raise InputError("--control-points", args.control_points, "used with --param bspline")
    if args.param == "bspline":
        from drakevia.baselines.bspline import plan_bspline

        if args.html:
            raise InputError("--html", Path(args.html),
                             "no --html with --param bspline (a B-spline plan has no Meshcat playback)")
        points = 10 if args.control_points is None else args.control_points
        path = check_output_file(out / f"{name}.bspline.json", "--out")
        spline = plan_bspline(spec, control_points=points, raise_on_failure=True)
        path = spline.save(path)
        v = spline.impact_velocity_m_s
        print(f"{spec.experiment or 'kick'} (B-spline, {points} control points): V = "
              f"({v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f}) m/s, {spline.solve_time_s:.2f} s, "
              f"max violation {max(spline.max_violation.values()):.1e}, {spline.status}")
        print(f"wrote {path}")
        return 0
    path = check_output_file(out / f"{name}.json", "--out")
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
    code = save_and_report(result, path)
    if args.html:
        from drakevia.viz.playback import export_html
        print(f"wrote {export_html(result, args.html)} ({Path(args.html).stat().st_size / 1e6:.1f} MB)")
    return code


def _warn_ball_scale(spec: KickSpec) -> None:
    """A warning (``cli.notices``) when the spec's ball is far from the robot's scale."""
    from drakevia.model.defaults import robot_scale
    from drakevia.model.loading import load_model
    from drakevia.sim.scene import ball_scale_warning

    text = ball_scale_warning(robot_scale(load_model(spec.robot)).leg_length_m, spec.ball.radius)
    if text:
        warn(text)


def _cmd_table1(args: argparse.Namespace) -> int:
    from drakevia.planning.experiments import experiment_names
    from drakevia.planning.table import run_table

    out = check_output_dir(args.out)
    for name in (*experiment_names(), "table1.md"):  # every file it writes, before 12 plans
        check_output_file(out / (name if name.endswith(".md") else f"{name}.json"), "--out")
    table, ok = run_table(out, solver=args.solver, sip=args.sip, foot=args.foot)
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
    if not plan.success:  # its limits may hold, but the plan is not what was asked (e.g. the impact missed)
        print(f"the plan records a failed solve ({plan.status}): not a plan to execute")
        return 1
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
    p.add_argument("--solver", choices=SOLVERS)
    p.add_argument("--sip", choices=("adaptive", "fixed"))
    p.add_argument("--html", help="also export the motion as a self-contained Meshcat HTML file")
    p.add_argument("--foot", choices=("paper", "real"),
                   help="with a Table 1 case: the paper's foot model (toe point, no foot-ball or floor "
                        "clearance; the default) or the real foot (issue 15: the foot's box against the "
                        "ball, 5 mm swing clearance; a --config spec's own default)")
    p.add_argument("--param", choices=("viapoint", "bspline"), default="viapoint",
                   help="trajectory parameterisation (default: the paper's via-points)")
    p.add_argument("--control-points", type=whole(4, 60), default=None,
                   help="with --param bspline: control points per joint (default 10)")
    p.set_defaults(func=_cmd_plan)
    add_replan(sub, common)
    p = sub.add_parser("table1", help="run all 12 experiments of Tables 1 and 2 and print the comparison",
                       parents=[common])
    p.add_argument("--out", default="out")
    p.add_argument("--solver", choices=SOLVERS, default="snopt")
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
