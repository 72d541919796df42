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

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .errors import InputError, ModelError
from .scene import SceneSpec

__all__ = ["GOAL_POST_M", "SimScene", "SimSettings", "build_scene", "set_initial_state"]

GOAL_POST_M = 0.02  # square section of the goal posts and bar (m)
SOLE_GRID = (4, 3)  # contact points along x and y of each sole box's bottom face, corners included
SOLE_POINT_RADIUS_M = 1e-4  # radius of those contact spheres (lowest points on the sole; tiny, so a tilted
#                              foot does not reach below its real corners)


@dataclass(frozen=True)
class SimSettings:
    """Simulation settings (SI units).

    time_step_s: the discrete plant's step.
    discrete_contact_approximation: SAP variant ("lagged": Hunt-Crossley
        dissipation for point contact, which the ball's restitution uses).
    kp_nm_rad / kd_nm_s_rad: PD gains of the support leg's and the torso's joints. 300 N m/rad
        (a 0.01 rad error asks for 3 N m, the typical effort limit) and kd / kp = 20 ms; the
        ground-kick landing rocks the robot onto a sole edge at 200-400 N m/rad with kd / kp
        = 10 ms, not with 20 ms over 250-350 N m/rad.
    kick_kp_nm_rad / kick_kd_nm_s_rad: PD gains of the kicking leg's joints (between the
        pelvis and the toe's body).
    feedforward: "plan" (the plan's inverse-dynamics torques, interpolated) or "none".
    floor_friction: Coulomb friction of the soles on the floor (rubber on a hard floor).
    ball_friction: friction of the ball with the floor, the foot, the goal and the obstacle.
    sole_stiffness_n_m: total normal stiffness of one sole's contact-point grid on the floor
        (1e7 N/m: about 0.01 mm sinking under the robot's weight).
    sole_dissipation_s_m: Hunt-Crossley dissipation of the sole points.
    floor_stiffness_n_m: the floor's own point stiffness (in series with each contact's; stiff).
    ball_stiffness_n_m: point-contact stiffness of the ball (a hollow plastic ball).
    ball_dissipation_s_m: Hunt-Crossley dissipation of the ball's contacts.
    robot_stiffness_n_m / robot_dissipation_s_m: point-contact stiffness and dissipation
        of the robot's and the static boxes' geometry (stiff; the ball's softness dominates).
    obstacle_stiffness_n_m / obstacle_dissipation_s_m: the obstacle is a padded barrier (soft and
        strongly dissipative: a blocked ball stops at it instead of bouncing back into the robot).
    restitution: e of the simple impact model that the report compares with.
    settle_s: simulated time after the plan ends (robot standing still, ball rolling).
    cop_margin_m: the CoP counts as inside the support sole when at least this far from
        every edge (a CoP on an edge means the foot is rotating about it).
    """

    time_step_s: float = 1e-3
    discrete_contact_approximation: str = "lagged"
    kp_nm_rad: float = 300.0
    kd_nm_s_rad: float = 6.0
    kick_kp_nm_rad: float = 300.0
    kick_kd_nm_s_rad: float = 6.0
    feedforward: str = "plan"
    floor_friction: float = 1.0
    ball_friction: float = 0.4
    sole_stiffness_n_m: float = 1.0e7
    sole_dissipation_s_m: float = 2.0
    floor_stiffness_n_m: float = 1.0e9
    ball_stiffness_n_m: float = 2.0e4
    ball_dissipation_s_m: float = 0.3
    robot_stiffness_n_m: float = 1.0e6
    robot_dissipation_s_m: float = 1.0
    obstacle_stiffness_n_m: float = 2.0e4
    obstacle_dissipation_s_m: float = 10.0
    restitution: float = 0.6
    settle_s: float = 0.5
    cop_margin_m: float = 1e-3

    def __post_init__(self) -> None:
        if not (isinstance(self.time_step_s, (int, float)) and 1e-5 <= self.time_step_s <= 5e-3):
            raise InputError("time_step_s", self.time_step_s, "a step in [1e-5, 5e-3] s")
        if self.discrete_contact_approximation not in ("sap", "similar", "lagged"):
            raise InputError("discrete_contact_approximation", self.discrete_contact_approximation,
                             "'sap', 'similar' or 'lagged' (PD actuators need the SAP solver)")
        if self.feedforward not in ("plan", "none"):
            raise InputError("feedforward", self.feedforward, "'plan' or 'none'")
        for name in ("kp_nm_rad", "kd_nm_s_rad", "kick_kp_nm_rad", "kick_kd_nm_s_rad", "ball_dissipation_s_m", "robot_dissipation_s_m", "sole_dissipation_s_m", "settle_s",
                     "obstacle_dissipation_s_m",
                     "cop_margin_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 <= value < 1e9):
                raise InputError(name, value, "a finite non-negative number")
        for name in ("floor_friction", "ball_friction", "sole_stiffness_n_m", "floor_stiffness_n_m", "obstacle_stiffness_n_m", "ball_stiffness_n_m",
                     "robot_stiffness_n_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value < 1e12):
                raise InputError(name, value, "a finite positive number")
        if not (isinstance(self.restitution, (int, float)) and 0 <= self.restitution <= 1):
            raise InputError("restitution", self.restitution, "a coefficient in [0, 1]")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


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
        plant.WeldFrames(parent, child, RigidTransform(RotationMatrix(AngleAxis(angle, axis))))


def _sole_grid(X_BG, box, radius: float) -> list[np.ndarray]:
    """Sphere centres (body frame) on a SOLE_GRID over the box's bottom face, lowest points on that face."""
    nx, ny = SOLE_GRID
    xs = np.linspace(-box.width() / 2, box.width() / 2, nx)
    ys = np.linspace(-box.depth() / 2, box.depth() / 2, ny)
    z = -box.height() / 2 + radius
    return [X_BG.multiply(np.array([x, y, z])) for x in xs for y in ys]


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


def build_scene(plan, scene: SceneSpec, with_obstacle: bool, settings: SimSettings, meshcat=None) -> SimScene:
    """Build the diagram for ``plan`` (a KickPlan) in ``scene``; finalized, not yet simulated.

    With a ``meshcat``, a MeshcatVisualizer (illustration geometry, 60 Hz) is added to the diagram.
    """
    from pydrake.geometry import Box, HalfSpace, RoleAssign, Sphere
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import PdControllerGains, SpatialInertia
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=settings.time_step_s, contact_model="point",
                                  discrete_contact_approximation=settings.discrete_contact_approximation)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    try:
        (robot,) = Parser(plant).AddModels(str(plan.urdf))
    except RuntimeError as exc:  # Drake's parser message
        raise ModelError(f"cannot load URDF {plan.urdf!r} named by the plan: {exc}") from None
    controlled = list(plan.joint_names)
    _weld_held_joints(plant, controlled, plan.held_joint_positions_rad)
    for frame in (plan.support_frame, plan.toe_frame):
        if not plant.HasFrameNamed(frame, robot):
            raise ModelError(f"frame {frame!r} named by the plan is not in {plan.urdf}")

    # Robot geometry: point-contact properties everywhere; each foot's sole box stands on a grid of
    # small spheres (its floor contact), the box itself touches the ball but not the floor.
    inspector = scene_graph.model_inspector()
    source = plant.get_source_id()
    support_body = plant.GetFrameByName(plan.support_frame, robot).body()
    toe_body = plant.GetFrameByName(plan.toe_frame, robot).body()
    feet = {support_body.index(): "support_foot", toe_body.index(): "kicking_foot"}
    # Pass 1: copy the sole boxes' poses (registering geometry invalidates the id references Drake returns).
    boxes = []
    for index in feet:
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            shape = inspector.GetShape(gid)
            if isinstance(shape, Box):
                boxes.append((index, RigidTransform(inspector.GetPoseInFrame(gid)),
                              Box(shape.width(), shape.depth(), shape.height())))
    if not any(index == support_body.index() for index, _, _ in boxes):
        raise ModelError(f"the support foot body {support_body.name()!r} has no collision box")
    sphere_props = _point_props(settings.sole_stiffness_n_m / SOLE_GRID[0] / SOLE_GRID[1],
                                settings.sole_dissipation_s_m, settings.floor_friction)
    count = 0
    for index, X_BG, box in boxes:
        for point in _sole_grid(X_BG, box, SOLE_POINT_RADIUS_M):
            plant.RegisterCollisionGeometry(plant.get_body(index), RigidTransform(point),
                                            Sphere(SOLE_POINT_RADIUS_M), f"sole_point_{count}", sphere_props)
            count += 1
    # Pass 2: roles and point-contact properties for every robot geometry.
    geometry: dict[str, set] = {"support_foot": set(), "kicking_foot": set(), "robot": set(), "sole_points": set(),
                                "sole_boxes": set()}
    for body_index in plant.GetBodyIndices(robot):
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(body_index)):
            geometry["robot"].add(gid)
            if body_index in feet:
                geometry[feet[body_index]].add(gid)
            if isinstance(inspector.GetShape(gid), Sphere):
                geometry["sole_points"].add(gid)
                continue
            if body_index in feet and isinstance(inspector.GetShape(gid), Box):
                geometry["sole_boxes"].add(gid)
            scene_graph.AssignRole(source, gid, _point_props(settings.robot_stiffness_n_m,
                                                             settings.robot_dissipation_s_m, settings.floor_friction),
                                   RoleAssign.kReplace)

    world = plant.world_body()
    floor_props = _point_props(settings.floor_stiffness_n_m, settings.robot_dissipation_s_m, settings.floor_friction)
    geometry["floor"] = {plant.RegisterCollisionGeometry(world, RigidTransform(), HalfSpace(), "floor",
                                                         floor_props)}

    # The ball: a free hollow sphere resting on the floor.
    centre = np.asarray(plan.ball["centre_m"], dtype=float)
    radius = float(plan.ball["radius_m"])
    ball_instance = plant.AddModelInstance("ball")
    ball = plant.AddRigidBody("ball", ball_instance,
                              SpatialInertia.HollowSphereWithMass(scene.ball_mass_kg, radius))
    ball_props = _point_props(settings.ball_stiffness_n_m, settings.ball_dissipation_s_m, settings.ball_friction)
    geometry["ball"] = {plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(radius), "ball", ball_props)}
    plant.RegisterVisualGeometry(ball, RigidTransform(), Sphere(radius), "ball", [0.9, 0.5, 0.1, 1.0])

    # Goal (two posts and a bar) and the obstacle, fixed to the world, along x from the ball.
    def static_box(name: str, size, centre_xyz, role: str) -> None:
        if role == "obstacle":
            props = _point_props(settings.obstacle_stiffness_n_m, settings.obstacle_dissipation_s_m,
                                 settings.ball_friction)
        else:
            props = _point_props(settings.robot_stiffness_n_m, settings.robot_dissipation_s_m,
                                 settings.ball_friction)
        pose = RigidTransform(np.asarray(centre_xyz, dtype=float))
        geometry.setdefault(role, set()).add(
            plant.RegisterCollisionGeometry(world, pose, Box(*size), name, props))
        plant.RegisterVisualGeometry(world, pose, Box(*size), name, [0.9, 0.9, 0.9, 1.0])

    goal_x = centre[0] + scene.goal_distance_m
    goal_y = centre[1]
    post = GOAL_POST_M
    half_w = scene.goal_width_m / 2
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

    # PD-controlled actuators on the plan's joints.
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
    plant.Finalize()
    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

    manager = scene_graph.collision_filter_manager()
    manager.Apply(CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(list(geometry["sole_boxes"])), GeometrySet(list(geometry["floor"]))))
    manager.Apply(CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(list(geometry["sole_points"])),
        GeometrySet(list(geometry["ball"] | geometry.get("goal", set()) | geometry.get("obstacle", set())))))
    visualizer = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                                    MeshcatVisualizerParams(publish_period=1 / 60))
    diagram = builder.Build()
    return SimScene(visualizer=visualizer, diagram=diagram, plant=plant, scene_graph=scene_graph, robot=robot, ball=ball,
                    actuated_joints=actuated, plan_to_actuator=np.array(order), effort_limits_nm=np.array(limits),
                    geometry=geometry, ball_centre_m=centre, ball_radius_m=radius, goal_x_m=float(goal_x),
                    goal_y_m=float(goal_y), obstacle_x_m=obstacle_x, with_obstacle=with_obstacle)


def set_initial_state(sim: SimScene, context, q_plan: np.ndarray, plan) -> None:
    """Joints at ``q_plan`` (plan order), the floating base placed so the support sole is at the origin, flat;
    the ball at its centre; everything at rest."""
    from pydrake.math import RigidTransform

    plant = sim.plant
    pctx = plant.GetMyMutableContextFromRoot(context)
    for k, name in enumerate(plan.joint_names):
        plant.GetJointByName(name, sim.robot).set_angle(pctx, float(q_plan[k]))
    base = _floating_base(plant, sim.robot)
    plant.SetFreeBodyPose(pctx, base, RigidTransform())
    X_WS = plant.GetFrameByName(plan.support_frame, sim.robot).CalcPoseInWorld(pctx)
    plant.SetFreeBodyPose(pctx, base, X_WS.inverse())
    plant.SetFreeBodyPose(pctx, sim.ball, RigidTransform(sim.ball_centre_m))
    plant.SetVelocities(pctx, np.zeros(plant.num_velocities()))


def _floating_base(plant, robot):
    bodies = [plant.get_body(i) for i in plant.GetFloatingBaseBodies()]
    for body in bodies:
        if body.model_instance() == robot:
            return body
    raise ModelError("the robot has no floating base body")


# --------------------------------------------------------------- contact tally
ROLES = ("support_foot", "kicking_foot", "robot", "floor", "ball", "goal", "obstacle")


def geometry_roles(sim: SimScene) -> dict:
    """GeometryId -> role name (feet take precedence over "robot")."""
    roles = {}
    for role in ("robot", "floor", "ball", "goal", "obstacle", "kicking_foot", "support_foot"):
        for gid in sim.geometry.get(role, ()):
            roles[gid] = role
    return roles


@dataclass
class ContactTally:
    """Contact wrenches of one step, summed per (body role, other role).

    ``wrench[(a, b)]`` is the [force (3) N; moment about the world origin (3) N m]
    that role ``b`` applies to role ``a``, world axes. ``ball_robot_normals`` are
    unit normals into the ball (one per ball-robot point contact) with their
    contact points (m).
    """

    wrench: dict
    ball_robot_normals: list

    def get(self, a: str, b: str) -> np.ndarray:
        return self.wrench.get((a, b), np.zeros(6))

    def force_on_ball_from_robot(self) -> np.ndarray:
        return sum((self.get("ball", r)[:3] for r in ("kicking_foot", "support_foot", "robot")), np.zeros(3))


def tally_contacts(results, roles: dict) -> ContactTally:
    """Sum a ContactResults into a ContactTally (point-pair and, if any, hydroelastic contacts)."""
    sums: dict = {}
    normals: list = []

    def add(a: str, b: str, f, p, torque=(0.0, 0.0, 0.0)) -> None:
        fx, fy, fz = f
        px, py, pz = p
        w = (fx, fy, fz, torque[0] + py * fz - pz * fy, torque[1] + pz * fx - px * fz,
             torque[2] + px * fy - py * fx)
        for key, sign in (((a, b), 1.0), ((b, a), -1.0)):
            acc = sums.setdefault(key, [0.0] * 6)
            for i in range(6):
                acc[i] += sign * w[i]

    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        spatial = info.F_Ac_W()  # on the body of geometry M, at the centroid
        add(roles.get(surface.id_M(), "robot"), roles.get(surface.id_N(), "robot"),
            spatial.translational(), surface.centroid(), spatial.rotational())
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        pair = info.point_pair()
        a, b = roles.get(pair.id_A, "robot"), roles.get(pair.id_B, "robot")
        point = info.contact_point()
        add(b, a, info.contact_force(), point)  # contact_force acts on B
        if "ball" in (a, b) and a != b and {a, b} & {"kicking_foot", "support_foot", "robot"}:
            n = np.asarray(pair.nhat_BA_W)  # from B into A
            normals.append((n if a == "ball" else -n, np.asarray(point)))
    return ContactTally({k: np.array(v) for k, v in sums.items()}, normals)


def effective_mass_kg(plant, context, body, point_W: np.ndarray, u: np.ndarray) -> float:
    """1 / (u^T J M^-1 J^T u) at ``point_W`` fixed on ``body`` (whole floating robot, joints free)."""
    from pydrake.multibody.tree import JacobianWrtVariable

    X_WB = body.EvalPoseInWorld(context)
    p_B = X_WB.inverse().multiply(np.asarray(point_W, dtype=float))
    jac = plant.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, body.body_frame(), p_B,
                                                  plant.world_frame(), plant.world_frame())
    mass = plant.CalcMassMatrix(context)
    row = u @ jac
    return float(1.0 / (row @ np.linalg.solve(mass, row)))
