"""The robot's contact geometry in the simulation: sole contact points and self-collision filters.

- Sole points: a SOLE_GRID of tiny spheres over each sole rectangle of the robot
  config (corners included), their lowest points on the sole plane; for a plan
  without a config, over the bottom face of each foot's collision box.
- Foot shapes: a foot with no collision volume (only spheres) gets the convex hull of its
  visual mesh (or a box over its sole rectangle), so that the foot, not a link above it,
  meets the ball.
- Self-collision: pairs of links that the SRDF's ``<disable_collisions>`` names,
  pairs whose collision shapes touch, overlap or come within 5 % of the leg
  length in the plan's start posture (convex hulls at the hips, held arms beside
  the thighs, ...), and pairs at most three moving joints
  apart (through a 3-dof hip or ankle) are filtered; Drake filters the pairs
  joined by one joint itself. Leg-to-leg contact stays (the planner's
  clearance pairs keep the legs apart).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from drakevia.errors import ModelError

__all__ = [
    "SOLE_GRID",
    "box_points",
    "chain_neighbours",
    "missing_foot_boxes",
    "plan_config",
    "rectangle_points",
    "self_collision_pairs",
    "welded_group",
]

SOLE_GRID = (4, 3)  # contact points along x and y of each sole, corners included


def plan_config(plan):
    """The RobotConfig a saved plan names (None for a plan without one, or whose file is gone)."""
    from drakevia.model.config import RobotConfig

    source = getattr(plan, "robot_config", "") or ""
    if not source or not Path(source).is_file():
        return None
    return RobotConfig.from_yaml(source)


def welded_group(plant, body) -> list:
    """Indices of ``body`` and every body joined to it by weld joints (one rigid foot)."""
    group = {body.index()}
    changed = True
    while changed:
        changed = False
        for index in plant.GetJointIndices():
            joint = plant.get_joint(index)
            if joint.type_name() != "weld":
                continue
            a, b = joint.parent_body().index(), joint.child_body().index()
            if (a in group) != (b in group) and plant.world_body().index() not in (a, b):
                group |= {a, b}
                changed = True
    return sorted(group)


def _grid(x: tuple[float, float], y: tuple[float, float]) -> list[tuple[float, float]]:
    nx, ny = SOLE_GRID
    return [(float(a), float(b)) for a in np.linspace(x[0], x[1], nx) for b in np.linspace(y[0], y[1], ny)]


def rectangle_points(plant, robot, config, radius: float) -> list[tuple]:
    """(body index, sphere centre in the body frame) over both sole rectangles of ``config``."""
    out = []
    for frame_name, rect in config.sole_rectangles_m.items():
        frame = plant.GetFrameByName(frame_name, robot)
        X_BS = frame.GetFixedPoseInBodyFrame()
        for x, y in _grid(rect.x_m, rect.y_m):
            out.append((frame.body().index(), X_BS.multiply(np.array([x, y, radius]))))
    return out


def _visual_hull(plant, inspector, body_index):
    """(pose in the body, Convex) of the first visual mesh of a body that Drake can hull, or None."""
    from pydrake.geometry import Convex, Mesh, Role
    from pydrake.math import RigidTransform

    frame_id = plant.GetBodyFrameIdOrThrow(body_index)
    for gid in inspector.GetGeometries(frame_id, Role.kIllustration):
        shape = inspector.GetShape(gid)
        if isinstance(shape, Mesh) and shape.extension() in (".obj", ".gltf") and shape.source().is_path():
            scale = np.asarray(shape.scale3(), dtype=float)
            if np.allclose(scale, scale[0]):
                hull = Convex(shape.source().path(), float(scale[0]))
                return RigidTransform(inspector.GetPoseInFrame(gid)), hull
    return None


def missing_foot_boxes(plant, robot, config, inspector) -> list[tuple]:
    """(body index, pose in the body, shape) of the foot shape to add for every sole of ``config``
    whose foot (its body and the bodies welded to it) has no collision volume but spheres (the
    G1's four 5 mm corner spheres): the convex hull of the foot's visual mesh, or, where there is
    none that Drake reads, a box over the sole rectangle up to the body's origin (at least 1 cm).

    Without it nothing of the foot can touch the ball and a leg link above meets it instead.
    """
    from pydrake.geometry import Box, Sphere
    from pydrake.math import RigidTransform

    out = []
    for frame_name, rect in config.sole_rectangles_m.items():
        frame = plant.GetFrameByName(frame_name, robot)
        group = welded_group(plant, frame.body())
        if any(not isinstance(inspector.GetShape(gid), Sphere) for index in group
               for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index))):
            continue
        hull = _visual_hull(plant, inspector, frame.body().index())
        if hull is not None:
            out.append((frame.body().index(), *hull))
            continue
        X_BS = frame.GetFixedPoseInBodyFrame()
        height = max(float(-(X_BS.rotation().matrix().T @ X_BS.translation())[2]), 0.01)
        (x0, x1), (y0, y1) = rect.x_m, rect.y_m
        centre = X_BS.multiply(np.array([(x0 + x1) / 2, (y0 + y1) / 2, height / 2]))
        box = Box(x1 - x0, y1 - y0, height)
        out.append((frame.body().index(), RigidTransform(X_BS.rotation(), centre), box))
    return out


def box_points(plant, inspector, bodies, radius: float) -> list[tuple]:
    """(body index, sphere centre) over the bottom face of every collision box of ``bodies``."""
    from pydrake.geometry import Box
    from pydrake.math import RigidTransform

    out = []
    for index in bodies:
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            box = inspector.GetShape(gid)
            if not isinstance(box, Box):
                continue
            X_BG = RigidTransform(inspector.GetPoseInFrame(gid))
            z = -box.height() / 2 + radius
            for x, y in _grid((-box.width() / 2, box.width() / 2), (-box.depth() / 2, box.depth() / 2)):
                out.append((index, X_BG.multiply(np.array([x, y, z]))))
    return out


def srdf_pairs(path: Path) -> set[tuple[str, str]]:
    """The link pairs of an SRDF's ``<disable_collisions>`` elements."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"cannot read the SRDF {str(path)!r}: {exc}") from None
    return {(str(e.get("link1")), str(e.get("link2"))) for e in root.iter("disable_collisions")
            if e.get("link1") and e.get("link2")}


def standing_overlaps(plan, config, margin_m: float = 0.0) -> set[tuple[str, str]]:
    """Body pairs whose collision shapes touch, or come within ``margin_m``, in the plan's start posture."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from drakevia.model.meshes import MeshFilter
    from drakevia.model.robot_plant import add_robot

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    robot = add_robot(plant, config, MeshFilter())
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(plan.support_frame, robot), RigidTransform())
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(context)
    for name, q in zip(plan.joint_names, plan.start_positions_rad):
        plant.GetJointByName(name, robot).set_angle(pctx, float(q))
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    pairs = set()
    try:  # pairs within ``margin_m`` (a held arm beside a thigh that then swings by a few mm)
        near = [(d.id_A, d.id_B) for d in query.ComputeSignedDistancePairwiseClosestPoints(margin_m)]
    except RuntimeError:  # a shape pair without signed distance: touching pairs only
        near = [(p.id_A, p.id_B) for p in query.ComputePointPairPenetration()]
    for id_a, id_b in near:
        a = plant.GetBodyFromFrameId(inspector.GetFrameId(id_a))
        b = plant.GetBodyFromFrameId(inspector.GetFrameId(id_b))
        pairs.add((a.name(), b.name()))
    return pairs


STANDING_MARGIN_PER_LEG = 0.05  # shapes this close while standing (x leg length) are filtered
CHAIN_NEIGHBOURS = 3  # bodies at most this many moving joints apart never collide (a 3-dof hip or ankle)


def chain_neighbours(plant, robot, max_joints: int = CHAIN_NEIGHBOURS) -> set[tuple[str, str]]:
    """Body pairs of ``robot`` joined by at most ``max_joints`` moving joints (welds count 0).

    A 3-dof hip is three joints on tiny links: its thigh and the pelvis are neighbours the
    way two links on one joint are, and their (convex-hull) shapes overlap through the hip.
    """
    import heapq

    from pydrake.multibody.tree import BodyIndex

    edges: dict[int, list[tuple[int, int]]] = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.model_instance() != robot:
            continue
        a, b = int(joint.parent_body().index()), int(joint.child_body().index())
        cost = 0 if joint.num_velocities() == 0 else 1
        edges.setdefault(a, []).append((b, cost))
        edges.setdefault(b, []).append((a, cost))
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(robot)] or [
        plant.get_body(i) for i in range(plant.num_bodies()) if plant.get_body(i).model_instance() == robot]
    pairs = set()
    for body in bodies:
        dist = {int(body.index()): 0}
        heap = [(0, int(body.index()))]
        while heap:
            d, node = heapq.heappop(heap)
            for nxt, cost in edges.get(node, []):
                nd = d + cost
                if nd <= max_joints and nd < dist.get(nxt, max_joints + 1):
                    dist[nxt] = nd
                    heapq.heappush(heap, (nd, int(nxt)))
        for other in dist:
            if other != int(body.index()):
                pairs.add((body.name(), plant.get_body(BodyIndex(other)).name()))
    return pairs


def self_collision_pairs(plan, config) -> set[tuple[str, str]]:
    """The robot link pairs the simulation filters: SRDF pairs and pairs touching while standing
    (chain neighbours are filtered in ``build_scene`` from the plant itself)."""
    if config is None:
        return set()
    from drakevia.model.defaults import robot_scale
    from drakevia.model.loading import load_model

    pairs = srdf_pairs(config.srdf) if config.srdf is not None else set()
    margin = STANDING_MARGIN_PER_LEG * robot_scale(load_model(config.source)).leg_length_m
    return pairs | standing_overlaps(plan, config, margin)
