"""Figures of a KickPlan: toe path (paper Figs. 4 and 7), ZMP (Fig. 5), joint angles and torques.

Every function returns a ``matplotlib.figure.Figure`` built without pyplot's global
state. Lengths are drawn in cm, angles in deg, torques in N m and time in s; every
position is in the support sole frame (x forward, y left, z up, origin on the floor
under the support ankle). Importing this module does not import matplotlib.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia._io import atomic_write
from drakevia.errors import InputError, SchemaError

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from drakevia.planning.results import KickPlan

__all__ = ["CM_PER_M", "joints_figure", "toe_path_figure", "torques_figure", "write_figures", "zmp_figure"]

CM_PER_M = 100.0
FIGURE_NAMES = ("toe_path", "zmp", "joints", "torques")


# ------------------------------------------------------------------ input checks
def _samples(plan: KickPlan, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The named ``plan.samples`` arrays, checked: t_s (K,), the others (K, ...), finite."""
    samples = getattr(plan, "samples", None)
    if not isinstance(samples, dict):
        raise SchemaError("plan.samples", type(samples).__name__, "a dict of sampled arrays (a KickPlan)")
    out: dict[str, np.ndarray] = {}
    for key in ("t_s", *keys):
        if key not in samples:
            raise SchemaError(f"plan.samples.{key}", "missing", f"the sampled array {key!r}")
        try:
            arr = np.asarray(samples[key], dtype=float)
        except (TypeError, ValueError):
            raise SchemaError(f"plan.samples.{key}", "non-numeric entries", "a numeric array") from None
        if not np.all(np.isfinite(arr)):
            raise SchemaError(f"plan.samples.{key}", "non-finite entries", "finite numbers")
        out[key] = arr
    k = out["t_s"].shape
    if len(k) != 1 or k[0] < 2:
        raise SchemaError("plan.samples.t_s", f"shape {k}", "a 1-D time grid of at least 2 samples (s)")
    for key in keys:
        if out[key].ndim != 2 or out[key].shape[0] != k[0]:
            raise SchemaError(
                f"plan.samples.{key}", f"shape {out[key].shape}", f"shape ({k[0]}, ...) like t_s"
            )
    return out


def _title(plan: KickPlan, what: str) -> str:
    name = plan.experiment or "kick"
    kind = ""
    try:
        kind = f" ({plan.kick_spec().impact.kind} kick)"
    except (
        AttributeError,
        KeyError,
        TypeError,
        ValueError,
    ):  # a plan without a readable spec keeps a plain title
        kind = ""
    return f"{what}: experiment {name}{kind}"


def _figure(rows: int = 1, cols: int = 1, size: tuple[float, float] = (7.0, 4.5)) -> tuple[Figure, Any]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(rows, cols, squeeze=False)


# ---------------------------------------------------------------------- toe path
def _foot_in_toe_frame(plan: KickPlan) -> tuple[np.ndarray, np.ndarray | None]:
    """The kicking sole as a segment (2, 3) and the foot's x-z outline (4, 3) or None, in the toe frame (m).

    Read from the URDF: the toe frame's link and that link's visual box (its bottom
    face is the sole). Without them the sole is the support sole's length ending at the toe.
    """
    from drakevia.errors import ModelError
    from drakevia.model.urdf import drake_urdf_text, read_urdf

    try:
        # the toe frame as a plain-URDF marker link (folded back into a frame, as the model reads it)
        # or as Drake's <frame> extension
        text, markers = drake_urdf_text(read_urdf(Path(plan.urdf)), {}, None)
        root = ET.fromstring(text)
        if plan.toe_frame in markers:
            link_name, xyz, _ = markers[plan.toe_frame]
        else:
            frame = next(f for f in root.iter("frame") if f.get("name") == plan.toe_frame)
            link_name, xyz = frame.get("link", ""), tuple(float(v) for v in frame.get("xyz", "0 0 0").split())
        toe = np.array(xyz, dtype=float)
        link = next(x for x in root.iter("link") if x.get("name") == link_name)
        visual = link.find("visual")
        box = visual.find("geometry/box") if visual is not None else None
        if visual is None or box is None:  # no visual box: the fallback below
            raise ValueError("no visual box")
        size = np.array([float(v) for v in box.get("size", "").split()])
        origin = visual.find("origin")
        centre = np.array(
            [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        )
        lo, hi = centre - size / 2 - toe, centre + size / 2 - toe
        outline = np.array(
            [[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], lo[1], hi[2]], [lo[0], lo[1], hi[2]]]
        )
        return np.array([[lo[0], 0.0, lo[2]], [hi[0], 0.0, lo[2]]]), outline
    except (OSError, ET.ParseError, StopIteration, AttributeError, TypeError, ValueError, ModelError):
        x_lo, x_hi = plan.limits["support_sole_m"]["x"]
        return np.array([[x_lo - x_hi, 0.0, 0.0], [0.0, 0.0, 0.0]]), None


def _plot_toe_path(ax: Any, plan: KickPlan, label: str, style: str) -> None:
    toe = _samples(plan, ("toe_position_m",))["toe_position_m"]
    if toe.shape[1] != 3:
        raise SchemaError("plan.samples.toe_position_m", f"shape {toe.shape}", "shape (K, 3) in m")
    ax.plot(toe[:, 0] * CM_PER_M, toe[:, 2] * CM_PER_M, style, label=label, gid=f"toe_path:{plan.experiment}")


def toe_path_figure(plan: KickPlan, original: KickPlan | None = None) -> Figure:
    """The kicking toe's path in the x-z plane (cm), foot posture at impact and the ball (Figs. 4, 7).

    Args:
        plan: the plan to draw (solid line).
        original: for a re-plan, its source plan, overlaid dashed (Fig. 7); its
            experiment must be the re-plan's ``replan["of"]``.
    """
    from matplotlib.patches import Circle, Polygon

    if original is not None:
        source = (plan.replan or {}).get("of")
        if not hasattr(original, "samples"):
            raise InputError("original", type(original).__name__, "a KickPlan (the re-plan's source) or None")
        if source is not None and original.experiment != source:
            raise InputError("original", original.experiment, f"the re-plan's source plan {source!r}")
    fig, axes = _figure()
    ax = axes[0, 0]
    _plot_toe_path(ax, plan, f"toe path {plan.experiment or ''}".strip(), "-")
    if original is not None:
        _plot_toe_path(ax, original, f"original path {original.experiment or ''}".strip(), "--")
    p = np.asarray(plan.impact["position_m"], dtype=float)
    rot = np.asarray(plan.impact["rotation"], dtype=float)
    sole, outline = _foot_in_toe_frame(plan)
    sole_w = (p + sole @ rot.T) * CM_PER_M
    ax.plot(sole_w[:, 0], sole_w[:, 2], "k-", lw=2.5, label="sole at impact", gid="sole_at_impact")
    if outline is not None:
        out_w = (p + outline @ rot.T) * CM_PER_M
        ax.add_patch(Polygon(out_w[:, [0, 2]], closed=True, fill=False, ec="0.3", lw=1, gid="foot_outline"))
    ax.plot([p[0] * CM_PER_M], [p[2] * CM_PER_M], "kx", ms=8, label="toe at impact", gid="toe_at_impact")
    centre, radius = np.asarray(plan.ball["centre_m"], dtype=float), float(plan.ball["radius_m"])
    ax.add_patch(Circle((centre[0] * CM_PER_M, centre[2] * CM_PER_M), radius * CM_PER_M,
                        fc="orange", ec="k", alpha=0.6, gid="ball", label="ball"))
    ax.axhline(0.0, color="0.5", lw=0.8, gid="floor")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (cm), forward from the support ankle")
    ax.set_ylabel("z (cm), up from the floor")
    ax.set_title(_title(plan, "Kicking toe path"))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return fig


# ---------------------------------------------------------------------------- ZMP
def zmp_figure(plan: KickPlan) -> Figure:
    """ZMP x and y (cm) against time (s) with the sole's limits (dash-dot) and the margin limits (dashed),
    Fig. 5."""
    s = _samples(plan, ("zmp_m",))
    if s["zmp_m"].shape[1] != 2:
        raise SchemaError("plan.samples.zmp_m", f"shape {s['zmp_m'].shape}", "shape (K, 2) in m")
    fig, axes = _figure(1, 2, (9.0, 3.8))
    for col, axis in enumerate("xy"):
        ax = axes[0, col]
        ax.plot(s["t_s"], s["zmp_m"][:, col] * CM_PER_M, "b-", label="planned ZMP", gid=f"zmp_{axis}")
        for key, style, what in (("support_sole_m", "-.", "support sole"),
                                 ("zmp_m", "--", "optimisation (margin)")):
            for k, bound in enumerate(plan.limits[key][axis]):
                ax.axhline(float(bound) * CM_PER_M, color="r", ls=style, lw=1,
                           label=f"{what} limits" if k == 0 else "_nolegend_", gid=f"{key}_{axis}_{k}")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"ZMP {axis} (cm)")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="lower left", fontsize=8)
    fig.suptitle(_title(plan, "Planned ZMP"))
    return fig


# ---------------------------------------------------------------- joints, torques
def _joint_grid(plan: KickPlan, key: str, limits_key: str, scale: float, unit: str, what: str) -> Figure:
    s = _samples(plan, (key,))
    names = list(plan.joint_names)
    if s[key].shape[1] != len(names):
        raise SchemaError(
            f"plan.samples.{key}", f"shape {s[key].shape}", f"one column per joint ({len(names)})"
        )
    cols = 4
    rows = -(-len(names) // cols)
    fig, axes = _figure(rows, cols, (12.0, 2.2 * rows + 0.6))
    for k, ax in enumerate(axes.flat):
        if k >= len(names):
            ax.set_visible(False)
            continue
        name = names[k]
        ax.plot(s["t_s"], s[key][:, k] * scale, "b-", lw=1, gid=f"{key}:{name}")
        for j, bound in enumerate(plan.limits[limits_key].get(name, [])):
            ax.axhline(float(bound) * scale, color="r", ls="--", lw=1, gid=f"limit:{name}:{j}")
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(unit, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
        if k >= len(names) - cols:
            ax.set_xlabel("time (s)", fontsize=8)
    fig.suptitle(_title(plan, what) + " (dashed: limits)")
    return fig


def joints_figure(plan: KickPlan) -> Figure:
    """Each controlled joint's angle (deg) against time (s), with its position limits (dashed)."""
    return _joint_grid(plan, "q_rad", "joint_rad", float(np.degrees(1.0)), "angle (deg)", "Joint angles")


def torques_figure(plan: KickPlan) -> Figure:
    """Each controlled joint's torque (N m) against time (s), with its torque limits (dashed)."""
    return _joint_grid(plan, "tau_nm", "torque_nm", 1.0, "torque (N m)", "Joint torques")


# ------------------------------------------------------------------------ writing
def write_figures(plan: KickPlan, out_dir: str | Path, original: KickPlan | None = None,
                  ball: bool = False) -> dict[str, Path]:
    """Write toe_path.png, zmp.png, joints.png and torques.png into ``out_dir`` (created if needed);
    with ``ball`` also ball_path.png (``drakevia.viz.ball_figure``: the predicted ball path, the target).

    Every figure is drawn before any file is written and each file is written to a
    temporary name and renamed, so a failure leaves no partial or missing-half output.
    Returns {figure name: path}.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("out_dir", out, "a directory (or a path where one can be created), not a file")
    figures = {"toe_path": toe_path_figure(plan, original), "zmp": zmp_figure(plan),
               "joints": joints_figure(plan), "torques": torques_figure(plan)}
    if ball:
        from drakevia.viz.ball_figure import ball_path_figure

        figures["ball_path"] = ball_path_figure(plan, original)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError("out_dir", out, f"a directory that can be created ({exc.strerror})") from None
    paths: dict[str, Path] = {}
    for name, fig in figures.items():
        paths[name] = atomic_write(out / f"{name}.png", lambda fh: fig.savefig(fh, format="png", dpi=110),
                                   binary=True)
    return paths
