"""The drakevia command line: ``drakevia <command> ...`` or ``python -m drakevia``.

Every failure the user can fix (bad input, unreachable ball, failed solve)
prints one clear message on stderr and exits with status 2, with no traceback
and no output file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drakevia.errors import DrakeviaError, InputError

__all__ = ["main"]


def _spec_from_args(args: argparse.Namespace):
    from drakevia.planning.experiments import experiment_spec, is_replan
    from drakevia.planning.spec import KickSpec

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
    if args.param == "bspline":
        from drakevia.baselines.bspline import plan_bspline

        result = plan_bspline(spec, control_points=args.control_points, raise_on_failure=True)
        out = result.save(Path(args.out) / f"{spec.experiment or Path(args.config).stem}.bspline.json")
        v = result.impact_velocity_m_s
        print(f"{spec.experiment or 'kick'} (B-spline, {args.control_points} control points): V = "
              f"({v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f}) m/s, {result.solve_time_s:.2f} s, "
              f"max violation {max(result.max_violation.values()):.1e}, {result.status}")
        print(f"wrote {out}")
        return 0
    result = plan(spec)
    code = _save_and_report(result, Path(args.out) / f"{spec.experiment or Path(args.config).stem}.json")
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
    original = KickPlan.load(args.original) if args.original else _original_of(plan, Path(args.plan))
    for name, path in write_figures(plan, args.out, original=original).items():
        print(f"wrote {path}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.viz.playback import export_html, serve

    plan = KickPlan.load(args.plan)
    if args.html:
        path = export_html(plan, args.html)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, self-contained)")
    else:
        serve(plan)
    return 0


def _cmd_replan(args: argparse.Namespace) -> int:
    from drakevia.planning.experiments import experiment_spec, is_replan, replan_case
    from drakevia.planning.pipeline import plan, replan
    from drakevia.planning.results import KickPlan

    name, scale = args.experiment, args.scale
    if is_replan(name):
        case = replan_case(name)
        name, scale = case.source, scale if scale is not None else case.scale
    scale = 0.5 if scale is None else scale
    original = KickPlan.load(args.original) if args.original else plan(experiment_spec(name))
    return _save_and_report(replan(original, scale=scale), Path(args.out) / f"{original.experiment or 'kick'}'.json")


def _cmd_table1(args: argparse.Namespace) -> int:
    from drakevia.planning.table import run_table

    table, ok = run_table(Path(args.out), solver=args.solver, sip=args.sip)
    print(table)
    print(f"wrote {Path(args.out) / 'table1.md'} and one JSON per case")
    return 0 if ok else 1


def _cmd_simulate(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.sim.run import export_html, simulate

    plan = KickPlan.load(args.plan)
    options = {"with_obstacle": not args.no_obstacle, "time_step_s": args.step}
    if args.html:
        report, path = export_html(plan, args.html, **options)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, self-contained)")
    else:
        report = simulate(plan, **options)
    out = report.save(Path(args.out) / f"{Path(args.plan).stem}.sim.json")
    row = report.summary_row()
    print(", ".join(f"{k} {v}" for k, v in row.items()))
    print(f"wrote {out}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from drakevia.baselines.compare import run_comparison

    cases = tuple(c.strip() for c in args.cases.split(",") if c.strip())
    print(run_comparison(cases, Path(args.out)))
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan

    plan = KickPlan.load(args.plan)
    report = plan.check(verify_step_s=args.step)
    for family, value in report.items():
        print(f"{family:16s} {value:.3e}")
    worst = max(report.values())
    tol = plan.kick_spec().sip.tolerance
    print(f"largest violation {worst:.3e} on a {args.step * 1000:g} ms grid: "
          f"{'within' if worst <= tol else 'OUTSIDE'} tolerance {tol:g}")
    return 0 if worst <= tol else 1


def _cmd_sweep(args: argparse.Namespace) -> int:
    from drakevia.sweep.engine import RunOptions, run_sweep
    from drakevia.sweep.spec import SweepSpec

    options = RunOptions(scheduler=args.scheduler, workers=args.workers, chunk_size=args.chunk,
                         append=args.append, progress=not args.no_progress)
    report = run_sweep(SweepSpec.load(args.sweep), args.store, options)
    print(report.summary())
    for line in report.errors:
        print(f"drakevia: {line}", file=sys.stderr)
    print(f"wrote {args.store}")
    return 1 if report.lost else 0


def _cmd_map(args: argparse.Namespace) -> int:
    from drakevia.sweep.maps import write_maps

    for path in write_maps(args.store, args.out).values():
        print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drakevia", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("info", help="summarise the robot model and its standing posture")
    p.add_argument("--robot", help="robot config YAML (default: HOAP-3)")
    p.set_defaults(func=_cmd_info)
    for name, helptext in (("plan", "plan a kick (Table 1 case or --config)"),):
        p = sub.add_parser(name, help=helptext)
        p.add_argument("experiment", nargs="?", help="Table 1 case: 1-a ... 2-c")
        p.add_argument("--config", help="KickSpec YAML or JSON file")
        p.add_argument("--out", default="out", help="output directory (default: out)")
        p.add_argument("--solver", choices=("snopt", "ipopt"))
        p.add_argument("--sip", choices=("adaptive", "fixed"))
        p.add_argument("--html", help="also export the motion as a self-contained Meshcat HTML file")
        p.add_argument("--param", choices=("viapoint", "bspline"), default="viapoint",
                       help="trajectory parameterisation (default: the paper's via-points)")
        p.add_argument("--control-points", type=int, default=10, help="B-spline control points per joint")
        p.set_defaults(func=_cmd_plan)
    p = sub.add_parser("replan", help="re-plan the impact velocity only (Eq. 10)")
    p.add_argument("experiment", help="Table 1 case (1-a) or Table 2 case (1-a')")
    p.add_argument("--scale", type=float, help="impact velocity factor (default 0.5; the paper's for 1-a' ...)")
    p.add_argument("--from", dest="original", help="a saved plan JSON to re-plan instead of planning anew")
    p.add_argument("--out", default="out")
    p.set_defaults(func=_cmd_replan)
    p = sub.add_parser("table1", help="run all 12 experiments of Tables 1 and 2 and print the comparison")
    p.add_argument("--out", default="out")
    p.add_argument("--solver", choices=("snopt", "ipopt"), default="snopt")
    p.add_argument("--sip", choices=("adaptive", "fixed"), default="adaptive")
    p.set_defaults(func=_cmd_table1)
    p = sub.add_parser("plot", help="write the figures of a saved plan (toe path, ZMP, joints, torques)")
    p.add_argument("plan")
    p.add_argument("--out", default="out/figures")
    p.add_argument("--original", help="for a re-plan: its source plan (default: <source>.json beside it)")
    p.set_defaults(func=_cmd_plot)
    p = sub.add_parser("show", help="play a saved plan in Meshcat, or export it as HTML")
    p.add_argument("plan")
    p.add_argument("--html", help="write a self-contained HTML file instead of serving")
    p.set_defaults(func=_cmd_show)
    p = sub.add_parser("simulate", help="play a saved plan in Drake's contact simulation with ball, goal, obstacle")
    p.add_argument("plan")
    p.add_argument("--out", default="out", help="where <plan>.sim.json goes (default: out)")
    p.add_argument("--html", help="also write the simulated run as a self-contained Meshcat HTML file")
    p.add_argument("--no-obstacle", action="store_true", help="leave the obstacle out")
    p.add_argument("--step", type=float, default=None, help="simulation time step in s (default 1 ms)")
    p.set_defaults(func=_cmd_simulate)
    p = sub.add_parser("compare", help="via-points vs B-splines vs the paper's SLSQP pipeline, one table")
    p.add_argument("--cases", default="1-a,2-a,1-a'", help="comma-separated cases (default 1-a,2-a,1-a')")
    p.add_argument("--out", default="out/compare")
    p.set_defaults(func=_cmd_compare)
    p = sub.add_parser("check", help="re-verify a saved plan's constraints on a fine grid")
    p.add_argument("plan")
    p.add_argument("--step", type=float, default=1e-4, help="check grid step in s (default 0.1 ms)")
    p.set_defaults(func=_cmd_check)
    p = sub.add_parser("sweep", help="plan every case of a sweep file on Dask into a resumable SQLite store")
    p.add_argument("sweep", help="sweep YAML/JSON: a base KickSpec, its axes, an optional re-plan stage")
    p.add_argument("--store", required=True, help="SQLite store (created, or resumed: only missing cases run)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of an existing Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    p.add_argument("--chunk", type=int, help="cases per Dask task (default: automatic, at most 8)")
    p.add_argument("--append", action="store_true", help="add to a store made by another sweep file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)
    p = sub.add_parser("map", help="capability maps (PNG) and a Markdown summary of a sweep store")
    p.add_argument("store")
    p.add_argument("--out", default="out/map", help="output directory (default: out/map)")
    p.set_defaults(func=_cmd_map)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except DrakeviaError as exc:
        print(f"drakevia: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("drakevia: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
