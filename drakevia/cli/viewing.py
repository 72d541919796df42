"""The commands that show a saved plan: plot, show, simulate, and the comparison of planners."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from drakevia._io import check_output_dir, check_output_file, safe_name
from drakevia.cli.args import positive
from drakevia.errors import InputError

if TYPE_CHECKING:
    from drakevia.planning.results import KickPlan

__all__ = ["add_commands"]


def _original_of(plan: KickPlan, plan_path: Path) -> KickPlan | None:
    """The source plan of a re-plan, looked up beside it as <source>.json (None if absent)."""
    from drakevia.planning.results import KickPlan

    if not plan.replan or not plan.replan.get("of"):
        return None
    path = plan_path.with_name(f"{safe_name(plan.replan['of'])}.json")  # the name it was saved under
    return KickPlan.load(path) if path.is_file() else None


def _cmd_plot(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.viz.figures import write_figures

    plan = KickPlan.load(args.plan)
    check_output_dir(args.out)
    original = KickPlan.load(args.original) if args.original else _original_of(plan, Path(args.plan))
    for path in write_figures(plan, args.out, original=original, ball=args.ball).values():
        print(f"wrote {path}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.viz.playback import export_html, serve

    plan = KickPlan.load(args.plan)
    if args.html:
        check_output_file(args.html, "--html")
        path = export_html(plan, args.html, original=_original_of(plan, Path(args.plan)))
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, self-contained)")
    else:
        serve(plan)
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from drakevia.planning.results import KickPlan
    from drakevia.sim.run import export_html, simulate

    plan = KickPlan.load(args.plan)
    out = check_output_dir(args.out)
    if args.html:
        check_output_file(args.html, "--html")
    target = check_output_file(out / f"{safe_name(Path(args.plan).stem)}.sim.json", "--out")
    if args.ball_shift is not None and args.html:
        raise InputError("--html", Path(args.html),
                         "no --html with --ball-shift (its two runs are compared in the report)")
    if args.ball_shift is not None and len(args.ball_shift) > 1:
        raise InputError("--ball-shift", args.ball_shift, "one shift dx,dy@t (a run moves the ball once)")
    options = {"with_obstacle": not args.no_obstacle, "time_step_s": args.step}
    if args.scene:
        from drakevia.sim.overrides import load_overrides
        from drakevia.sim.scene import scene_for_plan
        from drakevia.sim.settings import settings_for_plan

        scene = scene_for_plan(plan)
        options["scene"], options["settings"] = load_overrides(args.scene, scene,
                                                               settings_for_plan(plan, scene.ball_mass_kg))
    if args.ball_shift is not None:
        return _simulate_shift(args.ball_shift[0], plan, options, target)
    if args.html:
        report, path = export_html(plan, args.html, **options)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, self-contained)")
    else:
        report = simulate(plan, **options)
    out = report.save(target)
    row = report.summary_row()
    print(", ".join(f"{k} {v}" for k, v in row.items()))
    print(f"wrote {out}")
    return 0


def _simulate_shift(text: str, plan: KickPlan, options: dict[str, Any], target: Path) -> int:
    """``--ball-shift dx,dy@t``: the run with on-line re-planning, and the same run without, side by
    side."""
    from dataclasses import replace

    from drakevia.sim.online import parse_ball_shift
    from drakevia.sim.run import simulate

    shift = parse_ball_shift(text, plan.tf)
    runs = {}
    for label, replan in (("with re-planning", True), ("without re-planning", False)):
        rep = simulate(plan, ball_shift=replace(shift, replan=replan), **options)
        runs[label] = rep
        o = rep.online or {}
        times = ", ".join(f"{e['wall_time_s'] * 1e3:.0f} ms ({'ok' if e['success'] else 'fallback'})"
                          for e in o.get("replans", []) if e.get("replanned"))
        print(f"{label}: outcome {rep.ball_outcome}, toe {1e3 * o['impact_position_error_m']:.2f} mm "
              f"from the moved contact point, ball velocity {rep.ball_velocity_after_impact_m_s}, "
              f"fell {rep.fell}"
              + (f", re-plan {times}" if times else ""))
    with_run, without = runs["with re-planning"], runs["without re-planning"]
    assert with_run.online is not None and without.online is not None
    summary = {k: without.online.get(k) for k in ("impact_position_error_m", "contact_point_error_m")}
    summary.update(ball_outcome=without.ball_outcome,
                   ball_velocity_after_impact_m_s=without.ball_velocity_after_impact_m_s, fell=without.fell)
    report = replace(with_run, online={**with_run.online, "without_replanning": summary})
    out = report.save(target)
    print(f"wrote {out}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from drakevia.baselines.compare import run_comparison
    from drakevia.planning.experiments import experiment_names, unknown_case

    cases = tuple(c.strip() for c in args.cases.split(",") if c.strip())
    for case in cases or ("",):
        if case not in experiment_names():
            raise unknown_case("--cases", case, "a comma-separated list of")
    print(run_comparison(cases, check_output_dir(args.out)))
    return 0


def add_commands(sub: Any, common: argparse.ArgumentParser) -> None:
    """Add the plot, show, simulate, compare subcommands to ``sub`` (their parsers share ``common``).

    Args:
        sub: the ``argparse._SubParsersAction`` of the top-level parser (``Any``: that class is
            private to argparse).
        common: parent parser with the options every verb shares.
    """
    p = sub.add_parser("plot", help="write the figures of a saved plan (toe path, ZMP, joints, torques)",
                       parents=[common])
    p.add_argument("plan")
    p.add_argument("--out", default="out/figures")
    p.add_argument("--original", help="for a re-plan: its source plan (default: <source>.json beside it)")
    p.add_argument("--ball", action="store_true", help="also ball_path.png: predicted ball path and target")
    p.set_defaults(func=_cmd_plot)
    p = sub.add_parser("show", help="play a saved plan in Meshcat, or export it as HTML", parents=[common])
    p.add_argument("plan")
    p.add_argument("--html", help="write a self-contained HTML file instead of serving")
    p.set_defaults(func=_cmd_show)
    p = sub.add_parser("simulate",
                       help="play a saved plan in Drake's contact simulation with ball, goal, obstacle",
                       parents=[common])
    p.add_argument("plan")
    p.add_argument("--out", default="out", help="where <plan>.sim.json goes (default: out)")
    p.add_argument("--html", help="also write the simulated run as a self-contained Meshcat HTML file")
    p.add_argument("--no-obstacle", action="store_true", help="leave the obstacle out")
    p.add_argument("--step", type=positive(1e-5, 5e-3, "s"), default=None,
                   help="simulation time step in s, in [1e-5, 5e-3] (default 1 ms)")
    p.add_argument("--scene", help="YAML with scene: and sim: sections overriding the robot-scaled defaults")
    p.add_argument("--ball-shift", action="append",
                   help="dx,dy@t: the ball moves (m) at t (s), t in (0, tf]; runs with on-line re-planning "
                        "and without, side by side (one shift)")
    p.set_defaults(func=_cmd_simulate)
    p = sub.add_parser("compare", help="via-points vs B-splines vs the paper's SLSQP pipeline, one table",
                       parents=[common])
    p.add_argument("--cases", default="1-a,2-a,1-a'", help="comma-separated cases (default 1-a,2-a,1-a')")
    p.add_argument("--out", default="out/compare")
    p.set_defaults(func=_cmd_compare)
