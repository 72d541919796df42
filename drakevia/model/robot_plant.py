"""Adding a configured robot to a MultibodyPlant: the one place where a URDF becomes a Drake model.

Used by the planning model (no geometry) and by the simulation and playback
(with geometry). The robot's files are read, never edited: the config's
frames are added as Drake frames, joints that are not controlled are welded at
their held angles, and a controlled joint that has no ``<transmission>`` gets
an actuator whose effort limit is the config's ``effort_limits_nm`` entry or
the URDF's ``<limit effort>``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from drakevia.errors import ModelError
from drakevia.model.config import RobotConfig
from drakevia.model.eigen import eigen
from drakevia.model.urdf import UrdfInfo, drake_urdf_text, read_urdf

__all__ = ["add_plan_robot", "add_robot", "effort_limits", "held_angles", "velocity_limits"]


def held_angles(config: RobotConfig, info: UrdfInfo) -> dict[str, float]:
    """The angle at which every joint that is not controlled is welded (rad or m).

    A ``<mimic>`` joint follows its parent's held angle (multiplier * parent + offset)
    unless the config holds it itself; any other joint sits at its config value or 0.
    """
    out: dict[str, float] = {}
    for name in info.moving_joints:
        if name in config.controlled_joints:
            continue
        joint = info.joints[name]
        if name in config.held_joint_positions_rad:
            out[name] = config.held_joint_positions_rad[name]
        elif joint.mimic is not None:
            parent, multiplier, offset = joint.mimic
            out[name] = multiplier * config.held_joint_positions_rad.get(parent, 0.0) + offset
        else:
            out[name] = 0.0
    return out


def effort_limits(config: RobotConfig, info: UrdfInfo) -> np.ndarray:
    """Controlled joints' torque limits (N m): the config's override, else the URDF's ``<limit effort>``."""
    return np.array(
        [config.effort_limits_nm.get(j, info.joints[j].effort or 0.0) for j in config.controlled_joints]
    )


def velocity_limits(config: RobotConfig, info: UrdfInfo) -> np.ndarray:
    """Controlled joints' speed limits (rad/s): the config's override, else the URDF's ``<limit velocity>``
    (``inf`` where neither gives one, or the URDF's is 0, which URDF readers take as "not given")."""
    out = []
    for name in config.controlled_joints:
        value = config.velocity_limits_rad_s.get(name, info.joints[name].velocity)
        out.append(float(value) if value else np.inf)
    return np.array(out)


def _weld(plant, robot, angles: dict[str, float]) -> None:
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RigidTransform, RotationMatrix

    for name, angle in angles.items():
        joint = plant.GetJointByName(name, robot)
        for index in plant.GetJointActuatorIndices():
            if plant.get_joint_actuator(index).joint().index() == joint.index():
                plant.RemoveJointActuator(plant.get_joint_actuator(index))
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        if joint.type_name() == "prismatic":
            pose = RigidTransform(eigen(np.asarray(joint.translation_axis(), dtype=float) * angle))
        else:
            pose = RigidTransform(
                RotationMatrix(AngleAxis(angle, eigen(np.asarray(joint.revolute_axis(), dtype=float))))
            )
        plant.RemoveJoint(joint)
        plant.WeldFrames(parent, child, pose)


def add_robot(plant, config: RobotConfig, mesh_filter=None) -> Any:
    """Parse the config's URDF into ``plant`` (not finalized); return its model instance.

    ``mesh_filter`` is passed to ``drake_urdf_text`` (None: meshes kept as they are; a
    plant without a SceneGraph reads no geometry at all).
    """
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.tree import FixedOffsetFrame

    info = read_urdf(config.urdf)
    text, markers = drake_urdf_text(info, config.packages, mesh_filter)
    try:
        (robot,) = Parser(plant).AddModelsFromString(text, "urdf")
    except Exception as exc:  # noqa: BLE001 - Drake's parser raises RuntimeError or ValueError
        raise ModelError(f"cannot load URDF {str(config.urdf)!r}: {str(exc).splitlines()[0]}") from None
    _weld(plant, robot, held_angles(config, info))
    frames = {name: (link, xyz, rpy) for name, (link, xyz, rpy) in markers.items()}
    frames.update({name: (f.body, f.xyz_m, f.rpy_rad) for name, f in config.frames.items()})
    pending = dict(frames)
    while pending:  # a marker link may hang on another marker link
        for name, (parent, xyz, rpy) in list(pending.items()):
            if parent in pending:
                continue
            base = plant.GetFrameByName(parent, robot)
            pose = RigidTransform(RollPitchYaw(eigen(np.asarray(rpy))), eigen(np.asarray(xyz)))
            plant.AddFrame(FixedOffsetFrame(name, base, pose))
            del pending[name]
    efforts = effort_limits(config, info)
    for name, effort in zip(config.controlled_joints, efforts):
        joint = plant.GetJointByName(name, robot)
        actuator = next((plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()
                         if plant.get_joint_actuator(i).joint().index() == joint.index()), None)
        if actuator is None:
            plant.AddJointActuator(f"{name}_drakevia_actuator", joint, float(effort))
        else:
            actuator.set_effort_limit(float(effort))
    return robot


def add_plan_robot(plant, plan, with_geometry: bool = True) -> Any:
    """Add the robot a saved plan was made for: through its robot config (frames, actuators,
    held joints, mesh fallbacks), or, for a plan that names no config, its URDF as it is."""
    from pathlib import Path

    from drakevia.errors import SchemaError
    from drakevia.model.meshes import MeshFilter

    source = getattr(plan, "robot_config", "") or ""
    if source and Path(source).is_file():
        config = RobotConfig.from_yaml(source)
        meshes = MeshFilter() if with_geometry else None
        robot = add_robot(plant, config, meshes)
        if meshes is not None:
            meshes.warn(f"robot {config.name}")
        return robot
    from pydrake.multibody.parsing import Parser

    if not Path(plan.urdf).is_file():
        raise SchemaError("plan.urdf", Path(plan.urdf),
                          "an existing URDF file (the robot the plan was made for)")
    try:
        (robot,) = Parser(plant).AddModels(eigen(str(plan.urdf)))
    except RuntimeError as exc:  # Drake's parser message names the problem
        raise SchemaError(
            "plan.urdf", plan.urdf, f"a URDF that Drake can parse ({str(exc).splitlines()[0]})"
        ) from None
    return robot
