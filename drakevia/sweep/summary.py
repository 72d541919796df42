"""The Markdown summary of a sweep store: cases, success rate, best and worst case, and
where the boundary of feasibility lies (per map row, the runs of feasible values)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["feasible_runs", "summary_markdown"]


def _fmt(column: str, value: Any) -> str:
    if isinstance(value, (float, np.floating)) and column.endswith("_m"):
        return f"{value * 100:.4g} cm"
    return f"{value:.4g}" if isinstance(value, (float, np.floating)) else str(value)


def _inputs(row: Any, columns: list[str]) -> str:
    return ", ".join(f"{c} = {_fmt(c, row[c])}" for c in columns)


def feasible_runs(xs: np.ndarray, ok: np.ndarray) -> list[tuple[float, float]]:
    """Maximal runs [first, last] of consecutive feasible values along a sorted axis."""
    runs, start = [], None
    for k, good in enumerate(ok):
        if good and start is None:
            start = k
        if (not good or k == len(ok) - 1) and start is not None:
            end = k if good else k - 1
            runs.append((float(xs[start]), float(xs[end])))
            start = None
    return runs


def _boundary(plans: Any, axes: Any) -> list[str]:
    lines = []
    keys = [k for k in axes.panels]
    for values, part in plans.groupby(keys, sort=True):
        values = values if isinstance(values, tuple) else (values,)
        head = ", ".join(f"{k} = {v}" for k, v in zip(keys, values))
        rows = part.groupby(axes.y, sort=True) if axes.y else [(None, part)]
        for y, line in rows:
            line = line.sort_values(axes.x)
            xs, ok = line[axes.x].to_numpy(float), line["success"].to_numpy(bool)
            runs = feasible_runs(xs, ok)
            where = f"{head}" + (f", {axes.y} = {_fmt(axes.y, y)}" if axes.y else "")
            if not runs:
                lines.append(f"- {where}: infeasible for every {axes.x} tried")
            elif ok.all():
                lines.append(f"- {where}: feasible for every {axes.x} tried "
                             f"({_fmt(axes.x, xs[0])} to {_fmt(axes.x, xs[-1])})")
            else:
                spans = ", ".join(_fmt(axes.x, a) if a == b else f"{_fmt(axes.x, a)} to {_fmt(axes.x, b)}"
                                  for a, b in runs)
                lines.append(f"- {where}: feasible for {axes.x} in {spans} ({ok.sum()} of {len(ok)})")
    return lines


def _extremes(plans: Any, columns: list[str]) -> list[str]:
    lines = []
    for kind, part in plans.groupby("kind", sort=True):
        good = part[part["success"]]
        unit = "m/s (V_x)" if kind == "ground" else "m (2 V_x V_z / g)"
        if good.empty:
            lines.append(f"- {kind}: no feasible case")
            continue
        best, worst = good.loc[good["objective"].idxmax()], good.loc[good["objective"].idxmin()]
        lines.append(f"- {kind}, best: {best['objective']:.3f} {unit} at {_inputs(best, columns)} "
                     f"(V = {best['vx']:.3f}, {best['vy']:.3f}, {best['vz']:.3f} m/s)")
        lines.append(f"- {kind}, worst feasible: {worst['objective']:.3f} {unit} "
                     f"at {_inputs(worst, columns)}")
    return lines


def _warm_section(plans: Any, columns: list[str]) -> list[str]:
    """What the warm starts did, and every case whose success a warm start alone would have changed."""
    if "warm" not in plans or plans["warm"].isna().all():
        return []
    used, failed = plans[plans["warm"] == "used"], plans[plans["warm"] == "failed"]
    rescued = failed[failed["success"]]
    lines = ["", "## Warm starts", "",
             (f"{len(used) + len(failed)} of {len(plans)} plans started from the X of their nearest solved "
              f"neighbour; {len(used)} of them succeeded. {len(failed)} failed and were re-run cold: "
              + (f"{len(rescued)} of these succeeded cold, so a warm start alone would have changed their "
                 "success (the rows hold the cold plans):" if len(rescued) else
                 "none of these succeeded cold, so no failure was caused by a warm start."))]
    for _, row in rescued.iterrows():
        lines.append(f"- case {row['case_index']} ({_inputs(row, columns)}): warm start failed "
                     f"({row['warm_reason']}), cold start succeeded")
    lines += ["", "The stored outcome of every failure is a cold start's. A warm-started success is a "
              "verified plan, but it may be another local optimum than a cold start's (a higher or lower "
              "objective), and whether a cold start would also succeed there is not checked in the sweep "
              "(`python bench/bench_sweep.py --warm` compares whole cold and warm runs)."]
    return lines


def summary_markdown(frame: Any, axes: Any) -> str:
    """The summary of a store's rows (``drakevia.sweep.load``) for the map axes ``axes``."""
    plans, replans = frame[frame["stage"] == "plan"], frame[frame["stage"] == "replan"]
    shown = [c for c in (axes.x, axes.y) if c] + [c for c in axes.panels if c != "kind"]
    lines = ["# Capability map", "",
             (f"{len(frame)} cases: {len(plans)} plans and {len(replans)} re-plans; "
              f"{int(plans['success'].sum())} of {len(plans)} plans feasible "
              f"({100 * plans['success'].mean():.0f}%)."), ""]
    for kind, part in plans.groupby("kind", sort=True):
        t = part["solve_time_s"].dropna()
        lines.append(f"- {kind} kicks: {int(part['success'].sum())} of {len(part)} feasible; "
                     f"plan time median {t.median():.2f} s, max {t.max():.2f} s")
    lines += ["", "## Best and worst case", "", *_extremes(plans, shown)]
    lines += ["", f"## Boundary of feasibility (along {axes.x})", "", *_boundary(plans, axes)]
    failed = frame[~frame["success"]]
    if len(failed):
        lines += ["", "## Why cases failed", "", "| stage | status | cases |", "|---|---|---|"]
        for (stage, status), n in failed.groupby(["stage", "status"]).size().items():
            lines.append(f"| {stage} | {status} | {n} |")
    lines += _warm_section(plans, shown)
    if len(replans):
        lines += ["", "## Re-plans (Eq. 10)", "", "| scale | feasible | median time (s) |", "|---|---|---|"]
        for scale, part in replans.groupby("scale", sort=True):
            ran = part[part["status"] != "skipped"]
            lines.append(f"| {scale:g} | {int(part['success'].sum())} of {len(part)} "
                         f"({len(part) - len(ran)} skipped: plan failed) | "
                         f"{ran['solve_time_s'].median():.2f} |")
    return "\n".join(lines) + "\n"
