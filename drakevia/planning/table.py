"""``drakevia table1``: all twelve experiments of Tables 1 and 2 beside the paper's values."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path

from drakevia import progress
from drakevia._interrupt import is_interrupt
from drakevia._io import atomic_write_text
from drakevia.errors import DrakeviaError
from drakevia.planning.experiments import (
    experiment_names,
    experiment_spec,
    is_replan,
    paper_row,
    replan_case,
)

__all__ = ["run_table"]


def _fmt_v(v: Iterable[float]) -> str:
    return "(" + ", ".join(f"{c:.2f}" for c in v) + ")"


def run_table(out: Path, solver: str = "snopt", sip: str = "adaptive",
              foot: str = "paper") -> tuple[str, bool]:
    """Plan 1-a ... 2-c, re-plan 1-a' ... 2-c', write one JSON per case and table1.md.

    ``foot``: "paper" (the default: the paper's toe point, no clearance) or "real" (issue 15's
    foot model, a KickSpec's defaults; ``experiment_spec``). Returns the Markdown table and
    whether every case succeeded.
    """
    from drakevia._coerce import choice
    from drakevia.planning.spec import FOOT_MODELS

    choice("foot", foot, FOOT_MODELS)  # an unknown foot model fails before anything is planned
    from drakevia.model.loading import load_model
    from drakevia.planning.pipeline import plan, replan

    model = load_model()
    rows, plans, ok = [], {}, True
    header = ("| case | kick | d (cm) | V ours (m/s) | V paper (m/s) | time ours (s) | time paper (s) "
              "| SIP rounds | grid pts | grad evals | max violation | status |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|")
    names = experiment_names()
    interrupted = False
    for number, name in enumerate(names, 1):
        paper = paper_row(name)
        progress.report(f"table1: case {name} ({number} of {len(names)})")
        try:
            if not is_replan(name):
                spec = experiment_spec(name, foot=foot)
                spec = spec.replace(solver=replace(spec.solver, name=solver), sip=replace(spec.sip, mode=sip))
                result = plan(spec, model)
                plans[name] = result
                kick, d = spec.impact.kind, spec.ball.distance_m * 100
            else:
                case = replan_case(name)
                if case.source not in plans:
                    raise DrakeviaError(f"{name}: its source {case.source} did not plan")
                result = replan(plans[case.source], scale=case.scale, model=model, name=name)
                kick = f"re-plan x{case.scale:.2f}"
                d = plans[case.source].kick_spec().ball.distance_m * 100
            result.save(out / f"{name}.json")
            worst = max(result.max_violation.values())
            rows.append(f"| {name} | {kick} | {d:.1f} | {_fmt_v(result.impact_velocity_m_s)} | "
                        f"{_fmt_v(paper['reported_V'])} | {result.solve_time_s:.2f} | "
                        f"{paper['reported_time_s']:.2f} | "
                        f"{result.sip_rounds} | {result.grid_points} | {result.evaluations['gradient']} | "
                        f"{worst:.1e} | {result.status} |")
        except DrakeviaError as exc:
            ok = False
            first = str(exc).splitlines()[0]
            rows.append(f"| {name} | | | failed | {_fmt_v(paper['reported_V'])} | | "
                        f"{paper['reported_time_s']:.2f} | | | | | {first} |")
        except (KeyboardInterrupt, RuntimeError) as exc:
            if not is_interrupt(exc):
                raise
            interrupted, ok = True, False
            rows.extend(f"| {rest} | | | not run (interrupted) | | | | | | | | |"
                        for rest in names[number - 1:])
            break
    table = header + "\n" + "\n".join(rows) + "\n"
    status = (f"**INCOMPLETE: interrupted (Ctrl-C) during case {names[number - 1]}; {number - 1} of "
              f"{len(names)} cases ran.**\n\n" if interrupted else "")
    text = (f"# Tables 1 and 2: drakevia ({solver}, {sip} SIP, {foot} foot) beside the paper\n\n" + status +
            "Velocities are the kicking toe's at impact; violations are the largest of any constraint "
            "family on the verification grid, in its unit. The paper's times are MATLAB fmincon on "
            "its 2013 hardware.\n\n" + table)
    atomic_write_text(out / "table1.md", text)
    if interrupted:
        raise KeyboardInterrupt
    return table, ok
