"""The re-planning command: replan (Eq. 10 at another impact velocity, or the rest of the kick from
its state at t0 toward a moved ball)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from drakevia._io import check_output_dir, check_output_file, safe_name
from drakevia.cli.args import ROBOT_HELP, number, positive
from drakevia.cli.output import save_and_report
from drakevia.errors import InputError

if TYPE_CHECKING:
    from drakevia.planning.results import KickPlan
    from drakevia.planning.spec import KickSpec

__all__ = ["add_replan"]


def _replan_source(name: str, original: KickPlan) -> None:
    """Refuse a case name that is not a re-plan of the loaded plan (2-b' --from 1-a.json)."""
    from drakevia.planning.experiments import is_replan, replan_case

    source = replan_case(name).source if is_replan(name) else name
    own = original.experiment
    if own is not None and source != own and name != own:
        raise InputError("experiment", name, f"{own!r} or {own + chr(39)!r}: the --from plan is experiment "
                         f"{own!r}, and {name!r} re-plans {source!r} (give --scale for another factor)")


def _source_spec(args: argparse.Namespace, name: str) -> KickSpec:
    """The spec of a re-plan's source planned anew: the Table 1 case, on ``--robot`` if given."""
    from drakevia.planning.experiments import experiment_spec

    spec = experiment_spec(name)
    if args.robot:
        from drakevia.model.loading import resolve_robot, robot_reference

        spec = spec.replace(robot=robot_reference(resolve_robot(args.robot)))
    return spec


def _cmd_replan(args: argparse.Namespace) -> int:
    from drakevia.planning.experiments import experiment_names, is_replan, replan_case, unknown_case
    from drakevia.planning.pipeline import plan, replan
    from drakevia.planning.results import KickPlan

    name, scale = args.experiment, args.scale
    out = check_output_dir(args.out)
    if args.original and args.robot:
        raise InputError("--robot", args.robot, "no --robot with --from (the saved plan's robot is "
                         "re-planned)")
    if args.original:
        original = KickPlan.load(args.original)
        _replan_source(name, original)
    elif name not in experiment_names():
        raise unknown_case("experiment", name, after=" (or give --from PLAN)")
    if is_replan(name):
        case = replan_case(name)
        name, scale = case.source, scale if scale is not None else case.scale
    if args.at is None and (args.ball_dx or args.ball_dy):
        raise InputError("--ball-dx/--ball-dy", [args.ball_dx, args.ball_dy],
                         "used with --at t0 (a re-plan in mid-kick)")
    if args.at is not None:  # issue 17: re-plan the rest from the state at t0 toward the moved ball
        if args.original:
            return _replan_at(args, original, scale, out)
        source = _source_spec(args, name)
        check_output_file(_online_path(out, source.experiment, args.at), "--out")
        return _replan_at(args, plan(source), scale, out)
    scale = 0.5 if scale is None else scale
    if not args.original:
        source = _source_spec(args, name)
        check_output_file(_replan_path(out, source.experiment), "--out")
        original = plan(source)
    target = check_output_file(_replan_path(out, original.experiment), "--out")
    return save_and_report(replan(original, scale=scale), target)


def _replan_path(out: Path, experiment: str | None) -> Path:
    """Where the Eq. 10 re-plan of ``experiment`` goes (its name and a prime)."""
    return out / f"{safe_name((experiment or 'kick') + chr(39))}.json"


def _online_path(out: Path, experiment: str | None, t0: float) -> Path:
    """Where a re-plan at ``t0`` of the spec ``experiment`` goes (``planning.online``'s name for it)."""
    from drakevia.planning.online import online_name

    return out / f"{safe_name(online_name(experiment, t0))}.json"


def _replan_at(args: argparse.Namespace, original: KickPlan, scale: float | None, out: Path) -> int:
    """``drakevia replan CASE --at t0 --ball-dx dx``: a JoinedKickPlan, or the original as the fallback
    (exit 1)."""
    from drakevia.planning.online import OnlineOptions, replan_from_state

    options = OnlineOptions() if scale is None else OnlineOptions(speed_scale=scale)
    check_output_file(_online_path(out, original.kick_spec().experiment, args.at), "--out")
    try:
        result = replan_from_state(original, args.at, (args.ball_dx, args.ball_dy), options=options)
    except InputError as exc:  # the shift's own names are the flags here
        flags = {"ball_dx_m": "--ball-dx", "ball_dy_m": "--ball-dy", "t0_s": "--at"}
        if exc.field not in flags:
            raise
        raise InputError(flags[exc.field], exc.value, exc.expected) from None
    path = out / f"{safe_name(result.experiment or 'kick')}.json"
    code = save_and_report(result, path)
    if not result.success:
        assert result.replan is not None  # a mid-kick re-plan always records why it was blocked
        print("re-plan blocked by: " + "; ".join(result.replan["blocking"]))
        print(f"{path} holds the fallback: the original plan, kept (it misses the moved ball)")
        return 1
    return code


def add_replan(sub: Any, common: argparse.ArgumentParser) -> None:
    """Add the replan subcommand to ``sub`` (its parser shares ``common``)."""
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
