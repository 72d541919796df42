"""The predicted ball path of a KickPlan (issue 15): top and side views, the target, a re-plan's original.

The path is ``drakevia.ball.target.ball_path``: the impulse model's launch with
the simulation's contact (``drakevia.ball.calibrate.simulated_ball_model``; for
a kick planned for a ball goal, the launch of its Drake contact simulation),
then the ballistic flight (air kick, to its first landing) or the slide and
roll to a stop (ground kick, rolling resistance c_rr). Lengths in cm, in the
support-sole world. Importing this module does not import matplotlib.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.errors import UnreachableError
from drakevia.model.eigen import eigen

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["ball_path_figure", "predicted_ball_path"]


def predicted_ball_path(plan: Any, model: Any = None, settings: Any = None) -> Any:
    """The predicted BallPath of ``plan`` (None if the foot never touches the ball): from the impulse
    model's launch, or, for a kick planned for a ball goal, from its contact simulation's
    (``drakevia.ball.target``)."""
    from drakevia.ball.target import _path
    from drakevia.model.loading import load_model
    from drakevia.sim.settings import SimSettings

    spec = plan.kick_spec()
    model = model or load_model(spec.robot)
    ball = spec.ball
    # A kick planned for a goal was aimed with the contact simulation's launch: show that path.
    aimed = any(x is not None for x in (ball.target, ball.launch, ball.obstacle))
    try:
        return _path(plan, model, settings or SimSettings(), "simulation" if aimed else "impulse")
    except UnreachableError:
        return None


def _draw(axes: Any, path: Any, label: str, style: str) -> None:
    cm = 100.0 * path.path_m
    end = 100.0 * path.end_m
    for ax, (i, j) in zip(axes, ((0, 1), (0, 2))):
        ax.plot(cm[:, i], cm[:, j], style, lw=1.5, label=label)
        ax.plot(end[i], end[j], "o", color=ax.lines[-1].get_color(), ms=5)


def ball_path_figure(plan: Any, original: Any = None, model: Any = None, settings: Any = None) -> Figure:
    """Top (x-y) and side (x-z) views of the predicted ball path, the target, and a re-plan's original."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    fig = Figure(figsize=(9.0, 4.5), layout="constrained")
    top, side = fig.subplots(1, 2)
    centre, radius = (
        100.0 * np.asarray(plan.ball["centre_m"], dtype=float),
        100.0 * float(plan.ball["radius_m"]),
    )
    for ax, (i, j) in zip((top, side), ((0, 1), (0, 2))):
        ax.add_patch(Circle((centre[i], centre[j]), radius, fc="orange", ec="k", alpha=0.5))
    if original is not None:
        first = predicted_ball_path(original, model, settings)
        if first is not None:
            _draw((top, side), first, f"original {original.experiment or ''}".strip(), "--")
    path = predicted_ball_path(plan, model, settings)
    if path is not None:
        _draw((top, side), path, f"{plan.experiment or 'kick'}: launch {path.speed_m_s:.2f} m/s "
              f"({path.source})", "-")
    target = plan.kick_spec().ball.target
    if target is not None:
        top.plot(100.0 * target.x_m, 100.0 * target.y_m, "*", ms=12, color="red", label="target")
        side.plot(100.0 * target.x_m, radius, "*", ms=12, color="red")
    side.axhline(0.0, color="k", lw=0.8)
    top.set(xlabel="x (cm)", ylabel="y (cm)", title="Predicted ball path, top view", aspect="equal")
    side.set(xlabel="x (cm)", ylabel="z (cm)", title="side view", aspect="equal")
    top.legend(fontsize=8)
    return fig


def draw_ball_prediction(plan: Any, meshcat: Any, prefix: str, original: Any = None) -> None:
    """Draw the predicted ball path (orange), a re-plan's original path (grey) and the target (red)
    into a Meshcat scene under ``prefix``; a plan whose prediction fails draws none."""
    from pydrake.geometry import Rgba, Sphere
    from pydrake.math import RigidTransform, RollPitchYaw

    from drakevia.errors import DrakeviaError

    for name, which, rgba in (
        ("ball_prediction", plan, Rgba(1.0, 0.5, 0.0, 0.9)),
        ("ball_prediction_original", original, Rgba(0.5, 0.5, 0.5, 0.9)),
    ):
        if which is None:
            continue
        try:
            path = predicted_ball_path(which)
        except DrakeviaError:
            path = None
        if path is not None:
            meshcat.SetLine(f"{prefix}/{name}", path.path_m.T, 2.0, rgba)
    target = plan.kick_spec().ball.target
    if target is not None:
        meshcat.SetObject(f"{prefix}/ball_target", Sphere(0.01), Rgba(0.9, 0.1, 0.1, 1.0))
        meshcat.SetTransform(
            f"{prefix}/ball_target",
            RigidTransform(
                RollPitchYaw(0.0, 0.0, 0.0), eigen(np.asarray([target.x_m, target.y_m, 0.005], dtype=float))
            ),
        )
