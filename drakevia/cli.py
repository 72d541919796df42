"""The drakevia command line: ``drakevia <command> ...`` or ``python -m drakevia``.

Every failure the user can fix (bad input, unreachable ball, failed solve)
prints one clear message on stderr and exits with status 2, with no traceback
and no output file; every output path is checked before any work starts.
Ctrl-C exits with status 130 and leaves every file whole or absent. Long
commands print progress on a terminal (stderr), nothing when piped or --quiet.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from drakevia._io import check_output_dir, check_output_file, safe_name
from drakevia.errors import DrakeviaError, InputError

__all__ = ["main"]


def _spec_from_args(args: argparse.Namespace):
    from drakevia.planning.experiments import experiment_spec, is_replan
    from drakevia.planning.spec import KickSpec

    if args.config and args.experiment:
        raise InputError("experiment", args.experiment, "either a Table 1 case or --config FILE, not both")
    if args.config:
        spec = KickSpec.load(args.config)
    elif args.experiment:
        if is_replan(args.experiment):
            raise InputError("experiment", args.experiment, "a Table 1 case (use 'drakevia replan' for re-plans)")
        spec = experiment_spec(args.experiment)
    else:
        raise InputError("experiment", None, "a Table 1 case such as 1-a, or --config FILE")
    if args.solver:
        spec = spec.replace(solver=spec.solver.__class__(**{**spec.solver.__dict__, "name": args.solver}))
    if args.sip:
        spec = spec.replace(sip=spec.sip.__class__(**{**spec.sip.__dict__, "mode": args.sip}))
    return spec


def _summary(plan) -> str:
    v = plan.impact_velocity_m_s
    worst = max(plan.max_violation.values())
    return (f"{plan.experiment or 'kick'}: V = ({v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f}) m/s, "
            f"{plan.solve_time_s:.2f} s, {plan.sip_rounds} SIP rounds, {plan.grid_points} grid points, "
            f"{plan.evaluations['gradient']} gradient evaluations, max violation {worst:.1e}, "
            f"solver {plan.solver}: {plan.status}")


def _save_and_report(result, out: Path) -> int:
    result.save(out)
    print(_summary(result))
    print(f"wrote {out}")
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from drakevia.model.loading import load_model
    from drakevia.model.standing import standing_posture

    model = load_model(args.robot)
    cfg = model.config
    stand = standing_posture(model)
    print(f"robot {cfg.name}: {cfg.urdf}")
    print(f"  total mass {model.total_mass_kg:.4f} kg, {model.n} controlled joints, "
          f"{len(cfg.held_joint_positions_rad)} held")
    print(f"  support sole {cfg.support_sole_frame!r}, kicking toe {cfg.kicking_toe_frame!r}")
    print(f"  standing CoM {stand.com_m.round(4).tolist()} m, pelvis {stand.pelvis_height_m:.4f} m")
    for name, (lo, hi), eff, q in zip(model.joint_names, model.position_limits_rad, model.effort_limits_nm,
                                      stand.q_rad):
        print(f"  {name:22s} [{lo:+.3f}, {hi:+.3f}] rad  |tau| <= {eff:.2f} N m  standing {q:+.4f} rad")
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
    result = plan(spec)
    code = _save_and_report(result, out / f"{name}.json")
    if args.html:
        from drakevia.viz.playback import export_html
        print(f"wrote {export_html(result, args.html)} ({Path(args.html).stat().st_size / 1e6:.1f} MB)")
    return code


def _original_of(plan, plan_path: Path):
    """The source plan of a re-plan, looked up beside it as <source>.json (None if absent)."""
    from drakevia.planning.results import KickPlan

    if not plan.replan or not plan.replan.get("of"):
        return None
    path = plan_path.with_name(f"{plan.replan['of']}.json")
    return KickPlan.load(path) if path.is_file() else None


def _cmd_plot(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.viz.figures import write_figures

    plan = KickPlan.load(args.plan)
    check_output_dir(args.out)
    original = KickPlan.load(args.original) if args.original else _original_of(plan, Path(args.plan))
    for path in write_figures(plan, args.out, original=original).values():
        print(f"wrote {path}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.viz.playback import export_html, serve

    plan = KickPlan.load(args.plan)
    if args.html:
        check_output_file(args.html, "--html")
        path = export_html(plan, args.html)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, self-contained)")
    else:
        serve(plan)
    return 0


def _replan_source(name: str, original) -> None:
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
        raise InputError("experiment", name, "one of " + ", ".join(experiment_names()) + " (or give --from PLAN)")
    if is_replan(name):
        case = replan_case(name)
        name, scale = case.source, scale if scale is not None else case.scale
    scale = 0.5 if scale is None else scale
    if not args.original:
        original = plan(experiment_spec(name))
    result = replan(original, scale=scale)
    return _save_and_report(result, out / f"{safe_name((original.experiment or 'kick') + chr(39))}.json")


def _cmd_table1(args: argparse.Namespace) -> int:
    from drakevia.planning.table import run_table

    table, ok = run_table(check_output_dir(args.out), solver=args.solver, sip=args.sip)
    print(table)
    print(f"wrote {Path(args.out) / 'table1.md'} and one JSON per case")
    return 0 if ok else 1


def _cmd_simulate(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.sim.run import export_html, simulate

    plan = KickPlan.load(args.plan)
    out = check_output_dir(args.out)
    if args.html:
        check_output_file(args.html, "--html")
    options = {"with_obstacle": not args.no_obstacle, "time_step_s": args.step}
    if args.html:
        report, path = export_html(plan, args.html, **options)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, self-contained)")
    else:
        report = simulate(plan, **options)
    out = report.save(out / f"{safe_name(Path(args.plan).stem)}.sim.json")
    row = report.summary_row()
    print(", ".join(f"{k} {v}" for k, v in row.items()))
    print(f"wrote {out}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from drakevia.baselines.compare import run_comparison
    from drakevia.planning.experiments import experiment_names

    cases = tuple(c.strip() for c in args.cases.split(",") if c.strip())
    for case in cases or ("",):
        if case not in experiment_names():
            raise InputError("--cases", case, "a comma-separated list of " + ", ".join(experiment_names()))
    print(run_comparison(cases, check_output_dir(args.out)))
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.planning.spec import MAX_SAMPLES

    plan = KickPlan.load(args.plan)
    if args.step > plan.tf / 2 or plan.tf / args.step > MAX_SAMPLES:
        raise InputError("--step", args.step, f"a grid step in [{plan.tf / MAX_SAMPLES:.3g}, {plan.tf / 2:g}] s "
                         f"for this {plan.tf:g} s motion")
    report = plan.check(verify_step_s=args.step)
    for family, value in report.items():
        print(f"{family:16s} {value:.3e}")
    worst = max(report.values())
    tol = plan.kick_spec().sip.tolerance
    print(f"largest violation {worst:.3e} on a {args.step * 1000:g} ms grid: "
          f"{'within' if worst <= tol else 'OUTSIDE'} tolerance {tol:g}")
    return 0 if worst <= tol else 1


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``drakevia: error: ...``, exit 2) instead of usage dumps."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"drakevia: error: {message} (see drakevia {self.prog.split(' ', 1)[-1]} --help)\n")


def _positive(lo: float, hi: float, unit: str):
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number (expected {unit} in [{lo:g}, {hi:g}])")
        if not (math.isfinite(x) and lo <= x <= hi and x > 0):
            raise argparse.ArgumentTypeError(f"{text!r} is outside [{lo:g}, {hi:g}] {unit} (or not finite)")
        return x
    return parse


def _whole(lo: int, hi: int):
    def parse(text: str) -> int:
        try:
            k = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number in [{lo}, {hi}]")
        if not lo <= k <= hi:
            raise argparse.ArgumentTypeError(f"{text!r} is outside [{lo}, {hi}]")
        return k
    return parse


def _cmd_certify(args: argparse.Namespace) -> int:
    from drakevia.certify import CertifyOptions, certify_plan
    from drakevia.planning.results import KickPlan

    plan = KickPlan.load(args.plan)
    tol = plan.kick_spec().sip.tolerance if args.feasibility is None else args.feasibility
    cert = certify_plan(plan, CertifyOptions(feasibility=tol))
    print(cert.summary())
    return 0 if cert.proven else 1


def build_parser() -> argparse.ArgumentParser:
    common = _Parser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true",
                        help="no progress lines (they are shown on a terminal only, on stderr)")
    parser = _Parser(prog="drakevia", description=__doc__.splitlines()[0], parents=[common])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("info", help="summarise the robot model and its standing posture", parents=[common])
    p.add_argument("--robot", help="robot config YAML (default: HOAP-3)")
    p.set_defaults(func=_cmd_info)
    p = sub.add_parser("plan", help="plan a kick (Table 1 case or --config)", parents=[common])
    p.add_argument("experiment", nargs="?", help="Table 1 case: 1-a ... 2-c")
    p.add_argument("--config", help="KickSpec YAML or JSON file")
    p.add_argument("--out", default="out", help="output directory (default: out)")
    p.add_argument("--solver", choices=("snopt", "ipopt"))
    p.add_argument("--sip", choices=("adaptive", "fixed"))
    p.add_argument("--html", help="also export the motion as a self-contained Meshcat HTML file")
    p.add_argument("--param", choices=("viapoint", "bspline"), default="viapoint",
                   help="trajectory parameterisation (default: the paper's via-points)")
    p.add_argument("--control-points", type=_whole(4, 60), default=10, help="B-spline control points per joint")
    p.set_defaults(func=_cmd_plan)
    p = sub.add_parser("replan", help="re-plan the impact velocity only (Eq. 10)", parents=[common])
    p.add_argument("experiment", help="Table 1 case (1-a) or Table 2 case (1-a')")
    p.add_argument("--scale", type=_positive(1e-6, 2.0, "x the original impact velocity"),
                   help="impact velocity factor in (0, 2] (default 0.5; the paper's for 1-a' ...)")
    p.add_argument("--from", dest="original", help="a saved plan JSON to re-plan instead of planning anew")
    p.add_argument("--out", default="out")
    p.set_defaults(func=_cmd_replan)
    p = sub.add_parser("table1", help="run all 12 experiments of Tables 1 and 2 and print the comparison",
                       parents=[common])
    p.add_argument("--out", default="out")
    p.add_argument("--solver", choices=("snopt", "ipopt"), default="snopt")
    p.add_argument("--sip", choices=("adaptive", "fixed"), default="adaptive")
    p.set_defaults(func=_cmd_table1)
    p = sub.add_parser("plot", help="write the figures of a saved plan (toe path, ZMP, joints, torques)",
                       parents=[common])
    p.add_argument("plan")
    p.add_argument("--out", default="out/figures")
    p.add_argument("--original", help="for a re-plan: its source plan (default: <source>.json beside it)")
    p.set_defaults(func=_cmd_plot)
    p = sub.add_parser("show", help="play a saved plan in Meshcat, or export it as HTML", parents=[common])
    p.add_argument("plan")
    p.add_argument("--html", help="write a self-contained HTML file instead of serving")
    p.set_defaults(func=_cmd_show)
    p = sub.add_parser("simulate", help="play a saved plan in Drake's contact simulation with ball, goal, obstacle",
                       parents=[common])
    p.add_argument("plan")
    p.add_argument("--out", default="out", help="where <plan>.sim.json goes (default: out)")
    p.add_argument("--html", help="also write the simulated run as a self-contained Meshcat HTML file")
    p.add_argument("--no-obstacle", action="store_true", help="leave the obstacle out")
    p.add_argument("--step", type=_positive(1e-5, 5e-3, "s"), default=None,
                   help="simulation time step in s, in [1e-5, 5e-3] (default 1 ms)")
    p.set_defaults(func=_cmd_simulate)
    p = sub.add_parser("compare", help="via-points vs B-splines vs the paper's SLSQP pipeline, one table",
                       parents=[common])
    p.add_argument("--cases", default="1-a,2-a,1-a'", help="comma-separated cases (default 1-a,2-a,1-a')")
    p.add_argument("--out", default="out/compare")
    p.set_defaults(func=_cmd_compare)
    p = sub.add_parser("check", help="re-verify a saved plan's constraints on a fine grid", parents=[common])
    p.add_argument("plan")
    p.add_argument("--step", type=_positive(1e-6, 100.0, "s"), default=1e-4,
                   help="check grid step in s (default 0.1 ms); at most half the motion")
    p.set_defaults(func=_cmd_check)
    p = sub.add_parser("certify", parents=[common],
                       help="prove a saved plan's limits for all t (exit 1 where one is not proven)")
    p.add_argument("plan")
    p.add_argument("--feasibility", type=float, default=None,
                   help="tolerance of 'proven' in each row's unit (default: the plan's sip.tolerance; "
                        "0: exact)")
    p.set_defaults(func=_cmd_certify)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns the exit status (0 ok, 1 a check outside tolerance, 2 an error,
    130 interrupted)."""
    from drakevia import progress
    from drakevia._interrupt import handle_sigint, is_interrupt

    try:
        with handle_sigint():
            args = build_parser().parse_args(argv)
            progress.enable(False if args.quiet else None)
            return int(args.func(args))
    except DrakeviaError as exc:
        print(f"drakevia: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, RuntimeError) as exc:
        # Any solver (the planner's, the standing posture's, a baseline's) wraps a Ctrl-C
        # raised in its Python callback in a RuntimeError.
        if isinstance(exc, RuntimeError) and not is_interrupt(exc):
            raise
        print("drakevia: interrupted (Ctrl-C): stopped; every file written is complete, none half-written",
              file=sys.stderr)
        return 130
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        print(f"drakevia: error: cannot read or write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except RecursionError:
        print("drakevia: error: an input nests too deeply to read", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
