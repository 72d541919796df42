"""Capability maps of a sweep store: heat maps of what the robot can kick, and of plan time.

The maps run over the sweep's first two numeric axes that vary (e.g. ball distance and
lateral position); every other varying input (the kick kind first) makes its own
panel. A cell's colour is the kick's objective, V_x (m/s) for a ground kick and the
flight distance 2 V_x V_z / g (m) for an air kick; an infeasible case is a hatched
grey cell; a case not in the store is white.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np

from drakevia._io import atomic_write, atomic_write_text
from drakevia.errors import InputError

__all__ = ["MapAxes", "map_axes", "write_maps"]

LABELS = {"ground": "V_x at impact (m/s)", "air": "2 V_x V_z / g (m)"}


class MapAxes:
    """Which inputs a map draws: ``x`` and ``y`` columns, and the ``panels`` columns that split it."""

    def __init__(self, x: str, y: str | None, panels: list[str]) -> None:
        self.x, self.y, self.panels = x, y, panels


def map_axes(frame: Any, columns: list[str]) -> MapAxes:
    """The first two varying numeric inputs are the map's axes; other varying inputs split panels."""
    varying = [c for c in columns if c in frame and frame[c].nunique(dropna=False) > 1]
    # Fields that follow the kick kind (its foot and contact angles) add no panel of their own.
    linked = {c for c in varying if c != "impact.kind" and frame.groupby("kind")[c].nunique().max() == 1
              and frame["kind"].nunique() > 1}
    numeric = [c for c in varying if c not in linked and c != "impact.kind"
               and np.issubdtype(frame[c].dtype, np.number)]
    if not numeric:
        raise InputError("store", "no numeric axis varies", "a sweep with at least one numeric axis to map")
    x, y = numeric[0], numeric[1] if len(numeric) > 1 else None
    panels = ["kind", *(c for c in varying if c not in (x, y) and c not in linked and c != "impact.kind")]
    return MapAxes(x, y, panels)


def _edges(values: np.ndarray) -> np.ndarray:
    if len(values) == 1:
        if values[0] == 0:
            return np.array([values[0] - 0.5, values[0] + 0.5])
        return values[0] * np.array([0.95, 1.05])
    mid = (values[1:] + values[:-1]) / 2
    return np.r_[2 * values[0] - mid[0], mid, 2 * values[-1] - mid[-1]]


def _grid(frame: Any, axes: MapAxes, column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x values, y values, the column on the grid, success on the grid: 1, 0 or nan = missing)."""
    xs = np.sort(frame[axes.x].unique()).astype(float)
    ys = np.sort(frame[axes.y].unique()).astype(float) if axes.y else np.zeros(1)
    z = np.full((len(ys), len(xs)), np.nan)
    ok = np.full_like(z, np.nan)
    for _, row in frame.iterrows():
        i = int(np.searchsorted(ys, row[axes.y])) if axes.y else 0
        j = int(np.searchsorted(xs, row[axes.x]))
        z[i, j] = row[column] if row["success"] or column == "solve_time_s" else np.nan
        ok[i, j] = float(row["success"])
    return xs, ys, z, ok


def _panels(frame: Any, axes: MapAxes) -> list[tuple[str, Any]]:
    keys = axes.panels
    out = []
    for values, part in frame.groupby(keys, sort=True):
        values = values if isinstance(values, tuple) else (values,)
        title = ", ".join(f"{k} = {v}" if k != "kind" else f"{v} kick" for k, v in zip(keys, values))
        out.append((title, part))
    return out[:12]


def _unit(column: str | None) -> tuple[float, str]:
    """Lengths in m are drawn in cm."""
    if column is None:
        return 1.0, ""
    return (100.0, f"{column} (cm)") if column.endswith("_m") else (1.0, column)


def _draw(fig: Any, frame: Any, axes: MapAxes, column: str, label_of: Callable[[Any], str]) -> None:
    from matplotlib.patches import Patch, Rectangle

    panels = _panels(frame, axes)
    cols = min(len(panels), 2)
    grid = fig.subplots(int(np.ceil(len(panels) / cols)), cols, squeeze=False)
    for ax in grid.flat[len(panels):]:
        ax.set_visible(False)
    (sx, xlabel), (sy, ylabel) = _unit(axes.x), _unit(axes.y)
    for ax, (title, part) in zip(grid.flat, panels):
        xs, ys, z, ok = _grid(part, axes, column)
        ex, ey = _edges(xs) * sx, _edges(ys) * sy
        mesh = ax.pcolormesh(ex, ey, np.ma.masked_invalid(z), cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax, label=label_of(part))
        for i, j in zip(*np.nonzero(ok == 0)):
            ax.add_patch(Rectangle((ex[j], ey[i]), ex[j + 1] - ex[j], ey[i + 1] - ey[i],
                                   facecolor="0.8", edgecolor="0.4", hatch="xx", lw=0.5))
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        if axes.y is None:
            ax.set_yticks([])
        ax.set_title(title, fontsize=9)
        ax.legend(handles=[Patch(facecolor="0.8", edgecolor="0.4", hatch="xx", label="infeasible")],
                  loc="upper right", fontsize=7, framealpha=0.8)


def _figure(n_panels: int) -> Any:
    from matplotlib.figure import Figure

    cols = min(n_panels, 2)
    rows = int(np.ceil(n_panels / cols))
    return Figure(figsize=(5.2 * cols, 3.8 * rows), layout="constrained")


def _saver(fig: Any) -> Callable[[IO], None]:
    return lambda fh: fig.savefig(fh, format="png", dpi=110)


def _meta_columns(store: Path) -> list[str]:
    con = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True)
    try:
        return json.loads(con.execute("SELECT value FROM meta WHERE key = 'columns'").fetchone()[0])
    finally:
        con.close()


def write_maps(store: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """Write capability.png (objective), plan_time.png and summary.md for a sweep store.

    Everything is drawn before any file is written; each file is written atomically.
    Returns {name: path}.
    """
    from drakevia.sweep.store import load
    from drakevia.sweep.summary import summary_markdown

    store, out = Path(store), Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("--out", out, "a directory (or a path where one can be created), not a file")
    frame = load(store)
    plans = frame[frame["stage"] == "plan"]
    if plans.empty:
        raise InputError("store", str(store), "a sweep store with at least one planned case")
    columns = _meta_columns(store)
    axes = map_axes(plans, columns)
    n = len(_panels(plans, axes))
    capability, timing = _figure(n), _figure(n)
    _draw(capability, plans, axes, "objective", lambda part: LABELS.get(part["kind"].iloc[0], "objective"))
    capability.suptitle(f"What the robot can kick: {len(plans)} plans, hatched = infeasible")
    _draw(timing, plans, axes, "solve_time_s", lambda part: "plan time (s)")
    timing.suptitle("Plan time (s), every case (hatched = infeasible)")
    text = summary_markdown(frame, axes)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for name, fig in (("capability", capability), ("plan_time", timing)):
        paths[name] = atomic_write(out / f"{name}.png", _saver(fig), binary=True)
    paths["summary"] = atomic_write_text(out / "summary.md", text)
    return paths
