"""Meshcat scene and animation of a KickPlan (the paper's Fig. 3): robot, ball, goal and obstacle.

The robot is the plan's URDF (its visual geometry) with the support sole welded to
the world at identity, so Meshcat's world is the support sole frame of every
drakevia result: origin on the floor under the support ankle, x forward, y left,
z up, lengths in m and times in s. The ball, goal and obstacle are Meshcat shapes
to scale (:class:`~drakevia.sim.scene.SceneSpec`). Importing this module does not
import Drake; every Drake import is inside a function.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drakevia._io import atomic_write_text
from drakevia.errors import InputError, SchemaError
from drakevia.model.eigen import eigen
from drakevia.model.humanoid import GRAVITY_M_S2  # one gravity for the whole package
from drakevia.planning.results import KickPlan
from drakevia.sim.scene import SceneSpec, scene_for_plan

__all__ = [
    "GRAVITY_M_S2",
    "BallFlight",
    "KickAnimation",
    "KickScene",
    "animate",
    "build_scene",
    "export_html",
    "serve",
]

PREFIX = "/drakevia"
BALL_PATH = f"{PREFIX}/ball"
GOAL_POST_RADIUS_M = 0.005  # chosen: the paper gives no goal dimensions


@dataclass(frozen=True)
class BallFlight:
    """The ball after impact as a mass point, until its centre reaches the goal line.

    Simplification: the launch velocity is the kicking toe's velocity at impact
    (``plan.impact["velocity_m_s"]``); no impulse exchange, restitution, spin, drag
    or collision with the obstacle is modelled. A ground kick rolls along the floor
    (centre height fixed, the toe's z velocity dropped). An air kick follows the
    parabola under g = 9.81 m/s^2; if it comes down before the goal line it rolls on
    along the floor at its horizontal velocity (no bounce, no friction).

    Attributes: start_m (3,) ball centre at rest, m; velocity_m_s (3,) launch
    velocity; t_impact_s; kind "ground" or "air"; radius_m; goal_x_m, the x of the goal line.
    """

    start_m: np.ndarray
    velocity_m_s: np.ndarray
    t_impact_s: float
    kind: str
    radius_m: float
    goal_x_m: float

    @classmethod
    def from_plan(cls, plan: KickPlan, scene: SceneSpec | None = None) -> BallFlight:
        """The ball's flight after the impact of ``plan`` in ``scene`` (None: scaled to the plan)."""
        scene = scene or scene_for_plan(plan)
        spec = plan.kick_spec()
        v = np.asarray(plan.impact["velocity_m_s"], dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)) or v[0] <= 0:
            raise InputError("plan.impact.velocity_m_s", plan.impact["velocity_m_s"],
                             "a finite toe velocity with x > 0 m/s, which sends the ball toward the goal")
        start = np.asarray(plan.ball["centre_m"], dtype=float)
        if spec.impact.kind != "air":
            v = np.array([v[0], v[1], 0.0])
        return cls(start, v, float(plan.t_via[spec.impact_index]), spec.impact.kind,
                   float(plan.ball["radius_m"]), float(start[0] + scene.goal_distance_m))

    @property
    def t_goal_s(self) -> float:
        """Time (s) at which the ball centre reaches the goal line."""
        return self.t_impact_s + (self.goal_x_m - self.start_m[0]) / self.velocity_m_s[0]

    def positions(self, t_s: Any) -> np.ndarray:
        """Ball centre (K, 3) in m at times t_s (s): at rest before impact, held at the goal line after."""
        dt = np.clip(
            np.asarray(t_s, dtype=float).reshape(-1) - self.t_impact_s, 0.0, self.t_goal_s - self.t_impact_s
        )
        p = self.start_m + dt[:, None] * self.velocity_m_s
        if self.kind == "air":
            p[:, 2] = np.maximum(p[:, 2] - 0.5 * GRAVITY_M_S2 * dt ** 2, self.radius_m)
        return p


@dataclass
class KickScene:
    """A built Drake diagram (plant + SceneGraph + MeshcatVisualizer) and the Meshcat it draws on."""

    plan: KickPlan
    scene: SceneSpec
    meshcat: Any
    diagram: Any
    context: Any
    plant: Any
    plant_context: Any
    visualizer: Any
    fps: float
    q_index: np.ndarray  # plant position index of each of plan.joint_names
    q_default: np.ndarray  # full plant positions with the held joints at their angles (rad)

    def set_joint_positions(self, q_rad: Any) -> None:
        """Set the controlled joints (rad, plan.joint_names order); the others stay held."""
        q = self.q_default.copy()
        q[self.q_index] = np.asarray(q_rad, dtype=float)
        self.plant.SetPositions(self.plant_context, q)

    def publish(self) -> None:
        """Publish the current state to Meshcat."""
        self.visualizer.ForcedPublish(self.visualizer.GetMyContextFromRoot(self.context))


@dataclass(frozen=True)
class KickAnimation:
    """What :func:`animate` recorded: frame times (K,) s, joint angles (K, n) rad, ball centres (K, 3) m."""

    times_s: np.ndarray
    q_rad: np.ndarray
    ball_m: np.ndarray
    fps: float
    flight: BallFlight | None


def _check_fps(fps: Any) -> float:
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not 1 <= fps <= 1000:
        raise InputError("fps", fps, "a frame rate in [1, 1000] frames per second")
    return float(fps)


def _scene_shapes(plan: KickPlan, scene: SceneSpec, meshcat: Any, original: Any = None) -> None:
    """Pitch, ball, goal (posts and crossbar), the obstacle for air kicks, toe path, the predicted ball
    path(s) (a re-plan's ``original`` too); camera."""
    from pydrake.geometry import Box, Cylinder, Rgba, Sphere
    from pydrake.math import RigidTransform, RollPitchYaw

    from drakevia.viz.ball_figure import draw_ball_prediction

    c, r = np.asarray(plan.ball["centre_m"], dtype=float), float(plan.ball["radius_m"])
    gx, w, h, pr = c[0] + scene.goal_distance_m, scene.goal_width_m, scene.goal_height_m, GOAL_POST_RADIUS_M

    def put(name: str, shape: Any, rgba: Any, xyz: Any, rpy: Any = (0.0, 0.0, 0.0)) -> None:
        meshcat.SetObject(f"{PREFIX}/{name}", shape, rgba)
        meshcat.SetTransform(
            f"{PREFIX}/{name}", RigidTransform(RollPitchYaw(*rpy), eigen(np.asarray(xyz, dtype=float)))
        )

    k = scene.goal_distance_m / SceneSpec().goal_distance_m  # the scene's scale (1 for HOAP-3's)
    meshcat.SetProperty("/Grid", "visible", False)
    x0, x1 = -0.3 * k, gx + 0.3 * k
    put("pitch", Box(x1 - x0, 1.2 * k, 0.002), Rgba(0.35, 0.62, 0.35, 1.0), [(x0 + x1) / 2, c[1], -0.0015])
    meshcat.SetLine(
        f"{PREFIX}/goal/line",
        np.array([[gx, c[1] - w / 2, 0.0005], [gx, c[1] + w / 2, 0.0005]]).T,
        3.0,
        Rgba(1, 1, 1, 1),
    )
    white = Rgba(0.95, 0.95, 0.95, 1.0)
    for side, sign in (("left", 1.0), ("right", -1.0)):
        put(
            f"goal/{side}_post",
            Cylinder(pr, h + 2 * pr),
            white,
            [gx, c[1] + sign * (w / 2 + pr), (h + 2 * pr) / 2],
        )
    put("goal/crossbar", Cylinder(pr, w + 4 * pr), white, [gx, c[1], h + pr], (math.pi / 2, 0.0, 0.0))
    if plan.kick_spec().impact.kind == "air" and scene.obstacle_distance_m is not None:
        t = scene.obstacle_thickness_m
        put("obstacle", Box(t, scene.obstacle_width_m, scene.obstacle_height_m), Rgba(0.7, 0.3, 0.2, 1.0),
            [c[0] + scene.obstacle_distance_m + t / 2, c[1], scene.obstacle_height_m / 2])
    put("ball", Sphere(r), Rgba(1.0, 0.5, 0.0, 1.0), c)
    toe = np.asarray(plan.samples.get("toe_position_m", []), dtype=float)
    if toe.ndim == 2 and toe.shape[1] == 3:
        meshcat.SetLine(f"{PREFIX}/toe_path", toe[::5].T, 2.0, Rgba(0.1, 0.3, 0.9, 1.0))
    draw_ball_prediction(plan, meshcat, PREFIX, original)  # issue 15: predicted ball path(s), target
    mid = gx / 2
    meshcat.SetCameraPose(np.array([mid, c[1] - 1.1 * k, 0.45 * k]), np.array([mid, c[1], 0.1 * k]))


def build_scene(plan: KickPlan, scene: SceneSpec | None = None, meshcat: Any = None,
                fps: float = 60.0, original: Any = None) -> KickScene:
    """Build the robot (URDF visual geometry) with a MeshcatVisualizer, and draw the ball, goal and obstacle.

    Args:
        plan: the kick; the robot stands in its start posture.
        scene: goal and obstacle dimensions (default SceneSpec()); the obstacle is drawn for air kicks only.
        meshcat: a ``pydrake.geometry.Meshcat`` to draw on (default: a new one on localhost).
        fps: frames per second of recordings made through this scene's visualizer.
        original: for a re-plan, its source plan: its predicted ball path is drawn too (grey).
    """
    from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from drakevia.model.robot_plant import add_plan_robot

    fps = _check_fps(fps)
    scene = scene or scene_for_plan(plan)
    if not Path(plan.urdf).is_file():
        raise SchemaError("plan.urdf", Path(plan.urdf),
                          "an existing URDF file (the robot the plan was made for)")
    meshcat = meshcat if meshcat is not None else Meshcat()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    add_plan_robot(plant, plan)  # meshes Drake cannot draw are converted (STL, DAE -> OBJ)
    if not plant.HasFrameNamed(plan.support_frame):
        raise SchemaError("plan.support_frame", plan.support_frame, f"a frame of {Path(plan.urdf).name}")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(plan.support_frame), RigidTransform())
    plant.Finalize()
    params = MeshcatVisualizerParams()
    params.publish_period = 1.0 / fps
    meshcat.Delete(PREFIX)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    q_default = plant.GetPositions(plant_context)
    for name, angle in plan.held_joint_positions_rad.items():
        if plant.HasJointNamed(name):
            q_default[plant.GetJointByName(name).position_start()] = float(angle)
    missing = [j for j in plan.joint_names if not plant.HasJointNamed(j)]
    if missing:
        raise SchemaError("plan.joint_names", missing, f"joints of {Path(plan.urdf).name}")
    q_index = np.array([plant.GetJointByName(j).position_start() for j in plan.joint_names])
    kick = KickScene(plan, scene, meshcat, diagram, context, plant, plant_context, visualizer, fps, q_index,
                     q_default)
    _scene_shapes(plan, scene, meshcat, original)
    kick.set_joint_positions(plan.start_positions_rad)
    kick.publish()
    return kick


def animate(plan: KickPlan, meshcat: Any, fps: float = 60.0, ball_flight: bool = True,
            scene: SceneSpec | None = None) -> KickAnimation:
    """Record the kick as a Meshcat animation and publish it; returns what was recorded.

    The joints follow the plan's exact trajectory, ``plan.trajectory().value(t)`` at
    each frame time t = k / fps (not the 1 ms samples), held at the end posture after
    tf. With ``ball_flight`` the ball moves after impact as in :class:`BallFlight`
    (launch velocity = the toe velocity at impact, a simplification) and the
    recording lasts until it reaches the goal line; otherwise it ends at tf.

    Args:
        plan: the kick to show.
        meshcat: a :class:`KickScene` from :func:`build_scene` (built with the same
            fps), or a Meshcat on which one is built with ``scene``.
        fps: frames per second of the recording.
        ball_flight: move the ball after impact (see above).
        scene: the scene when ``meshcat`` is a Meshcat (None: scaled to the plan).
    """
    from pydrake.math import RigidTransform

    fps = _check_fps(fps)
    kick = meshcat if isinstance(meshcat, KickScene) else build_scene(plan, scene, meshcat, fps)
    if kick.fps != fps:
        raise InputError(
            "fps", fps, f"the frame rate the scene was built with ({kick.fps:g}, build_scene(fps=...))"
        )
    flight = BallFlight.from_plan(plan, kick.scene) if ball_flight else None
    t_end = max(plan.tf, flight.t_goal_s) if flight else plan.tf
    times = np.arange(math.ceil(t_end * fps - 1e-9) + 1) / fps
    q = plan.trajectory().value(np.minimum(times, plan.tf), 0)
    ball = flight.positions(times) if flight else np.tile(np.asarray(plan.ball["centre_m"], dtype=float),
                                                          (times.size, 1))
    vis = kick.visualizer
    vis.DeleteRecording()
    vis.StartRecording(False)
    for t, qk, bk in zip(times, q, ball):
        kick.context.SetTime(float(t))
        kick.set_joint_positions(qk)
        kick.publish()
        kick.meshcat.SetTransform(BALL_PATH, RigidTransform(bk), float(t))
    vis.StopRecording()
    vis.PublishRecording()
    if flight is not None:
        from pydrake.geometry import Rgba

        kick.meshcat.SetLine(
            f"{PREFIX}/ball_path", ball[times >= flight.t_impact_s].T, 2.0, Rgba(1, 0.5, 0, 0.8)
        )
    return KickAnimation(times, q, ball, fps, flight)


def export_html(plan: KickPlan, path: str | Path, scene: SceneSpec | None = None, fps: float = 60.0,
                original: Any = None) -> Path:
    """Build, animate and write a self-contained HTML (``meshcat.StaticHtml()``) atomically;
    returns its path."""
    from pydrake.geometry import Meshcat

    path = Path(path)
    if path.is_dir():
        raise InputError("html path", path, "a file name for the HTML, not a directory")
    if path.parent.exists() and not path.parent.is_dir():
        raise InputError("html path", path, "a file in a directory (its parent is a file)")
    meshcat = Meshcat()
    animate(plan, build_scene(plan, scene, meshcat, fps, original), fps)
    html = meshcat.StaticHtml()
    return atomic_write_text(path, html)


def serve(plan: KickPlan, scene: SceneSpec | None = None, block: bool = True, fps: float = 60.0) -> KickScene:
    """Serve the animated kick on a local Meshcat, printing its URL; with ``block`` serve until Ctrl-C."""
    from pydrake.geometry import Meshcat

    meshcat = Meshcat()
    kick = build_scene(plan, scene, meshcat, fps)
    print(f"drakevia: Meshcat at {meshcat.web_url()} (Ctrl-C to stop)", flush=True)
    animate(plan, kick, fps)
    if block:
        try:
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
    return kick
