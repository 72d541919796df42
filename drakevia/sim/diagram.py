"""The simulated kicking scene: a floating HOAP-3 on a floor, a ball, a goal and an obstacle.

Built as a discrete Drake ``MultibodyPlant`` (SAP solver) inside a diagram with
its ``SceneGraph``. Frames: the plan's support-sole world (origin under the
support ankle on the floor, x forward, y left, z up; m, rad, s, kg, N).

Contact: point contact (SAP, Hunt-Crossley dissipation via the "lagged"
approximation) for every pair. Each sole box of the URDF stands on the floor
through a grid of small spheres on its bottom face (corners included), so the
floor's pressure can move anywhere over the real sole rectangle and the foot
has its true torsional friction; the box itself touches the ball, not the
floor. (Drake's hydroelastic box is too coarse for this: its contact patch
puts the force at four face centroids, a diamond well inside the sole.)

Joints that the plan does not control are welded at their held angles; the
controlled joints get Drake's PD-controlled joint actuators, whose total
torque (feed-forward + PD) is clamped to the URDF effort limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from drakevia.errors import InputError, ModelError
from drakevia.model.eigen import eigen
from drakevia.sim.robot_geometry import (
    SOLE_GRID,
    box_points,
    chain_neighbours,
    missing_foot_boxes,
    plan_config,
    rectangle_points,
    self_collision_pairs,
    welded_group,
)
from drakevia.sim.scene import SceneSpec
from drakevia.sim.settings import SimSettings

__all__ = ["GOAL_POST_M", "SOLE_GRID", "SimScene", "build_scene"]

GOAL_POST_M = 0.02  # square section of the goal posts and bar (m)
SOLE_POINT_RADIUS_M = 1e-4  # radius of those contact spheres (lowest points on the sole; tiny, so a tilted
#                              foot does not reach below its real corners)


@dataclass
class SimScene:
    """Handles into the built diagram (all Drake objects) and the scene's numbers.

    Attributes: diagram, plant, scene_graph, robot (model instance), ball body,
    actuated joint names in actuator order, ``plan_to_actuator`` (index of each
    actuator's joint in the plan's joint order), geometry-id sets per role,
    the goal line x and the goal's y centre, obstacle faces (m).
    """

    diagram: Any
    plant: Any
    scene_graph: Any
    robot: Any
    ball: Any
    actuated_joints: list[str]
    plan_to_actuator: np.ndarray
    effort_limits_nm: np.ndarray
    geometry: dict[str, set]
    ball_centre_m: np.ndarray
    ball_radius_m: float
    goal_x_m: float
    goal_y_m: float
    obstacle_x_m: tuple[float, float] | None
    with_obstacle: bool
    visualizer: Any = None


def _point_props(stiffness: float, dissipation: float, friction: float):
    from pydrake.geometry import AddContactMaterial, ProximityProperties
    from pydrake.multibody.plant import CoulombFriction

    props = ProximityProperties()
    AddContactMaterial(dissipation=dissipation, point_stiffness=stiffness,
                       friction=CoulombFriction(friction, friction), properties=props)
    return props


def _weld_held_joints(plant, controlled: list[str], held: dict[str, float]) -> None:
    """Remove every 1-dof joint not in ``controlled`` (and its actuator) and weld it at its held angle."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RigidTransform, RotationMatrix

    names = {plant.get_joint(i).name() for i in plant.GetJointIndices()}
    missing = [j for j in controlled if j not in names]
    if missing:
        raise ModelError(f"controlled joints {missing} of the plan are not in the URDF")
    for index in list(plant.GetJointIndices()):
        joint = plant.get_joint(index)
        if joint.num_positions() != 1 or joint.name() in controlled:
            continue
        angle = float(held.get(joint.name(), 0.0))
        axis = np.asarray(joint.revolute_axis(), dtype=float)
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        for actuator_index in list(plant.GetJointActuatorIndices()):
            if plant.get_joint_actuator(actuator_index).joint().index() == index:
                plant.RemoveJointActuator(plant.get_joint_actuator(actuator_index))
        plant.RemoveJoint(joint)
        plant.WeldFrames(parent, child, RigidTransform(RotationMatrix(AngleAxis(angle, eigen(axis)))))


def _chain_joints(plant, body) -> set[str]:
    """Names of the joints between ``body`` and the root of its tree."""
    parent_joint = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        parent_joint[joint.child_body().index()] = joint
    names = set()
    while body.index() in parent_joint:
        joint = parent_joint[body.index()]
        names.add(joint.name())
        body = joint.parent_body()
    return names


def _add_robot(plant, plan):
    """The plan's robot in ``plant``: through its config (frames, actuators, held joints, mesh
    fallbacks) or, for a plan that names none, its URDF with the held joints welded."""
    from pydrake.multibody.parsing import Parser

    config = plan_config(plan)
    if config is not None:
        from drakevia.model.meshes import MeshFilter
        from drakevia.model.robot_plant import add_robot

        meshes = MeshFilter()
        robot = add_robot(plant, config, meshes)
        meshes.warn(f"robot {config.name}")
    else:
        try:
            (robot,) = Parser(plant).AddModels(eigen(str(plan.urdf)))
        except RuntimeError as exc:  # Drake's parser message
            raise ModelError(f"cannot load URDF {plan.urdf!r} named by the plan: {exc}") from None
        _weld_held_joints(plant, list(plan.joint_names), plan.held_joint_positions_rad)
    for frame in (plan.support_frame, plan.toe_frame):
        if not plant.HasFrameNamed(frame, robot):
            raise ModelError(f"frame {frame!r} named by the plan is not in {plan.urdf}")
    return robot, config


def _robot_contacts(plant, scene_graph, robot, plan, config, settings: SimSettings) -> dict[str, set]:
    """Point-contact properties on every robot geometry; each foot's sole stands on a grid of small
    spheres (its floor contact), the foot's own shapes touch the ball but not the floor."""
    from pydrake.geometry import RoleAssign, Sphere
    from pydrake.math import RigidTransform

    inspector = scene_graph.model_inspector()
    source = plant.get_source_id()
    support_body = plant.GetFrameByName(plan.support_frame, robot).body()
    toe_body = plant.GetFrameByName(plan.toe_frame, robot).body()
    feet = {index: "support_foot" for index in welded_group(plant, support_body)}
    feet.update({index: "kicking_foot" for index in welded_group(plant, toe_body)})
    sphere_props = _point_props(settings.sole_stiffness_n_m / SOLE_GRID[0] / SOLE_GRID[1],
                                settings.sole_dissipation_s_m, settings.floor_friction)
    if config is not None:  # the sole contacts come from the config's sole rectangles
        soles = rectangle_points(plant, robot, config, SOLE_POINT_RADIUS_M)
    else:  # a plan without a config: the grid over each foot's collision box
        soles = box_points(plant, inspector, [support_body.index(), toe_body.index()], SOLE_POINT_RADIUS_M)
        if not any(index == support_body.index() for index, _ in soles):
            raise ModelError(f"the support foot body {support_body.name()!r} has no collision box")
    for count, (index, pose, shape) in enumerate(missing_foot_boxes(plant, robot, config, inspector)
                                                 if config is not None else []):
        plant.RegisterCollisionGeometry(plant.get_body(index), pose, shape, f"foot_shape_{count}",
                                        sphere_props)
    for count, (index, point) in enumerate(soles):
        plant.RegisterCollisionGeometry(plant.get_body(index), RigidTransform(point),
                                        Sphere(SOLE_POINT_RADIUS_M), f"sole_point_{count}", sphere_props)
    geometry: dict[str, set] = {"support_foot": set(), "kicking_foot": set(), "robot": set(),
                                "sole_points": set(), "sole_boxes": set()}
    robot_props = _point_props(settings.robot_stiffness_n_m, settings.robot_dissipation_s_m,
                               settings.floor_friction)
    for body_index in plant.GetBodyIndices(robot):
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(body_index)):
            geometry["robot"].add(gid)
            if body_index in feet:
                geometry[feet[body_index]].add(gid)
            if isinstance(inspector.GetShape(gid), Sphere):
                geometry["sole_points"].add(gid)
                continue
            if body_index in feet:  # a foot's own shapes touch the ball, not the floor (its sole points do)
                geometry["sole_boxes"].add(gid)
            scene_graph.AssignRole(source, gid, robot_props, RoleAssign.kReplace)
    return geometry


def _add_world(plant, plan, scene: SceneSpec, with_obstacle: bool, settings: SimSettings,
               geometry: dict[str, set]
               ) -> tuple[Any, np.ndarray, float, float, float, tuple[float, float] | None]:
    """The floor, the ball (a free hollow sphere resting on the floor), the goal (two posts and a bar)
    and the obstacle, along x from the ball: (ball, centre, radius, goal x, goal y, obstacle x range)."""
    from pydrake.geometry import Box, HalfSpace, Sphere
    from pydrake.math import RigidTransform
    from pydrake.multibody.tree import SpatialInertia

    world = plant.world_body()
    floor_props = _point_props(settings.floor_stiffness_n_m, settings.robot_dissipation_s_m,
                               settings.floor_friction)
    geometry["floor"] = {plant.RegisterCollisionGeometry(world, RigidTransform(), HalfSpace(), "floor",
                                                         floor_props)}
    centre = np.asarray(plan.ball["centre_m"], dtype=float)
    radius = float(plan.ball["radius_m"])
    ball = plant.AddRigidBody("ball", plant.AddModelInstance("ball"),
                              SpatialInertia.HollowSphereWithMass(scene.ball_mass_kg, radius))
    ball_props = _point_props(settings.ball_stiffness_n_m, settings.ball_dissipation_s_m,
                              settings.ball_friction)
    geometry["ball"] = {plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(radius), "ball",
                                                        ball_props)}
    plant.RegisterVisualGeometry(ball, RigidTransform(), Sphere(radius), "ball", [0.9, 0.5, 0.1, 1.0])

    def static_box(name: str, size, centre_xyz, role: str) -> None:
        if role == "obstacle":
            props = _point_props(settings.obstacle_stiffness_n_m, settings.obstacle_dissipation_s_m,
                                 settings.ball_friction)
        else:
            props = _point_props(settings.robot_stiffness_n_m, settings.robot_dissipation_s_m,
                                 settings.ball_friction)
        pose = RigidTransform(eigen(np.asarray(centre_xyz, dtype=float)))
        geometry.setdefault(role, set()).add(
            plant.RegisterCollisionGeometry(world, pose, Box(*size), name, props))
        plant.RegisterVisualGeometry(world, pose, Box(*size), name, [0.9, 0.9, 0.9, 1.0])

    goal_x, goal_y = centre[0] + scene.goal_distance_m, centre[1]
    post, half_w = GOAL_POST_M, scene.goal_width_m / 2
    for side in (-1, 1):
        static_box(f"goal_post_{side:+d}", (post, post, scene.goal_height_m),
                   (goal_x + post / 2, goal_y + side * (half_w + post / 2), scene.goal_height_m / 2), "goal")
    static_box("goal_bar", (post, scene.goal_width_m + 2 * post, post),
               (goal_x + post / 2, goal_y, scene.goal_height_m + post / 2), "goal")
    obstacle_x = None
    if with_obstacle:
        if scene.obstacle_distance_m is None:
            raise InputError("scene.obstacle_distance_m", None, "a distance when with_obstacle=True")
        x0 = centre[0] + scene.obstacle_distance_m
        obstacle_x = (x0, x0 + scene.obstacle_thickness_m)
        static_box("obstacle", (scene.obstacle_thickness_m, scene.obstacle_width_m, scene.obstacle_height_m),
                   (x0 + scene.obstacle_thickness_m / 2, goal_y, scene.obstacle_height_m / 2), "obstacle")
    return ball, centre, radius, float(goal_x), float(goal_y), obstacle_x


def _pd_actuators(plant, robot, plan, settings: SimSettings) -> tuple[list[str], list[int], list[float]]:
    """PD gains on the plan's actuated joints (the kicking leg's own): (names, plan order, effort limits)."""
    from pydrake.multibody.tree import PdControllerGains

    controlled = list(plan.joint_names)
    support_body = plant.GetFrameByName(plan.support_frame, robot).body()
    toe_body = plant.GetFrameByName(plan.toe_frame, robot).body()
    actuated, order, limits = [], [], []
    kicking = _chain_joints(plant, toe_body) - _chain_joints(plant, support_body)
    gains = PdControllerGains(p=settings.kp_nm_rad, d=settings.kd_nm_s_rad)
    kick_gains = PdControllerGains(p=settings.kick_kp_nm_rad, d=settings.kick_kd_nm_s_rad)
    for actuator_index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(actuator_index)
        if actuator.model_instance() != robot:
            continue
        name = actuator.joint().name()
        actuated.append(name)
        order.append(controlled.index(name))
        limits.append(actuator.effort_limit())
        actuator.set_controller_gains(kick_gains if name in kicking else gains)
    if sorted(actuated) != sorted(controlled):
        raise ModelError(f"the URDF actuates {sorted(actuated)}, the plan controls {sorted(controlled)}")
    return actuated, order, limits


def _filter_collisions(plant, scene_graph, robot, plan, config, geometry: dict[str, set]) -> None:
    """Sole boxes never touch the floor, sole points never the ball, goal or obstacle; self-collision
    is filtered from the SRDF, shapes touching while standing and chain neighbours."""
    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

    manager = scene_graph.collision_filter_manager()
    manager.Apply(CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(list(geometry["sole_boxes"])), GeometrySet(list(geometry["floor"]))))
    manager.Apply(CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(list(geometry["sole_points"])),
        GeometrySet(list(geometry["ball"] | geometry.get("goal", set()) | geometry.get("obstacle", set())))))
    neighbours = chain_neighbours(plant, robot) if config is not None else set()
    filtered = self_collision_pairs(plan, config) | neighbours
    for body_a, body_b in sorted(filtered):
        if not (plant.HasBodyNamed(body_a, robot) and plant.HasBodyNamed(body_b, robot)):
            continue  # an SRDF may name links of a fuller model
        set_a = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(body_a, robot))
        set_b = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(body_b, robot))
        if set_a and set_b:
            manager.Apply(CollisionFilterDeclaration().ExcludeBetween(GeometrySet(set_a), GeometrySet(set_b)))


def build_scene(plan, scene: SceneSpec, with_obstacle: bool, settings: SimSettings, meshcat=None) -> SimScene:
    """Build the diagram for ``plan`` (a KickPlan) in ``scene``; finalized, not yet simulated.

    With a ``meshcat``, a MeshcatVisualizer (illustration geometry, 60 Hz) is added to the diagram.
    """
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=settings.time_step_s, contact_model="point",
                                  discrete_contact_approximation=settings.discrete_contact_approximation)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    robot, robot_config = _add_robot(plant, plan)
    geometry = _robot_contacts(plant, scene_graph, robot, plan, robot_config, settings)
    ball, centre, radius, goal_x, goal_y, obstacle_x = _add_world(plant, plan, scene, with_obstacle, settings,
                                                                   geometry)
    actuated, order, limits = _pd_actuators(plant, robot, plan, settings)
    plant.Finalize()
    _filter_collisions(plant, scene_graph, robot, plan, robot_config, geometry)
    visualizer = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                                    MeshcatVisualizerParams(publish_period=1 / 60))
    diagram = builder.Build()
    return SimScene(visualizer=visualizer, diagram=diagram, plant=plant, scene_graph=scene_graph, robot=robot,
                    ball=ball, actuated_joints=actuated, plan_to_actuator=np.array(order),
                    effort_limits_nm=np.array(limits),
                    geometry=geometry, ball_centre_m=centre, ball_radius_m=radius, goal_x_m=goal_x,
                    goal_y_m=goal_y, obstacle_x_m=obstacle_x, with_obstacle=with_obstacle)
