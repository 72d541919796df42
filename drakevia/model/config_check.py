"""Checking a robot config document, field by field, against its URDF.

Each failure is one line (``InputError`` for a malformed value, ``ModelError``
for a name the URDF does not have) that names the field, the value and what
was expected. The URDF is read as XML only (no Drake), so ``drakevia info``
and ``plan`` refuse the same configs, before any solver runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from drakevia.errors import InputError, ModelError
from drakevia.model import fields as F
from drakevia.model.config_parts import _KNOWN, ClearancePair, FrameSpec, SoleRectangle, resolve_config_path
from drakevia.model.urdf import MOVING_TYPES, UrdfInfo, read_urdf

__all__ = ["parse_config"]


def _frames(data: Any, info: UrdfInfo) -> dict[str, FrameSpec]:
    out = {}
    for name, spec in F.mapping("frames", data).items():
        where = f"frames.{name}"
        if name in info.links:
            raise InputError(where, name, f"a new frame name ({info.path.name} already has a link {name!r})")
        spec = F.mapping(where, spec, allow_none=False)
        unknown = set(spec) - {"body", "xyz", "rpy"}
        if unknown:
            first = min(unknown)
            raise InputError(f"{where}.{first}", spec[first], "one of body, xyz, rpy")
        body = F.string(f"{where}.body", spec.get("body"))
        if body not in info.links:
            raise ModelError(f"{where}.body = {body!r} is not a link of {info.path.name}")
        x, y, z = F.vector(f"{where}.xyz", spec.get("xyz", [0, 0, 0]), 3, "m")
        roll, pitch, yaw = F.vector(f"{where}.rpy", spec.get("rpy", [0, 0, 0]), 3, "rad")
        out[name] = FrameSpec(body, (x, y, z), (roll, pitch, yaw))
    return out


def _joint_values(field: str, data: Any, allowed: set[str], what: str, lo: float, open_lo: bool,
                  unit: str, info: UrdfInfo) -> dict[str, float]:
    out = {}
    for name, value in F.mapping(field, data).items():
        if name not in info.joints:
            raise ModelError(f"{field}[{name!r}]: {info.path.name} has no joint {name!r}")
        if name not in allowed:
            raise InputError(f"{field}[{name!r}]", name, what)
        out[name] = F.number(f"{field}[{name!r}]", value, lo, open_lo=open_lo, unit=unit)
    return out


def _check_joints(controlled: tuple[str, ...], held: dict[str, float], info: UrdfInfo) -> None:
    for i, name in enumerate(controlled):
        joint = info.joints.get(name)
        if joint is None:
            raise ModelError(f"controlled_joints[{i}] = {name!r} is not a joint of {info.path.name}")
        if joint.type not in MOVING_TYPES:
            raise InputError(f"controlled_joints[{i}]", name, f"a moving joint (it is {joint.type!r})")
        if name in held:
            raise InputError(
                f"held_joint_positions_rad[{name!r}]",
                held[name],
                "no entry: the joint is in controlled_joints (a joint is either controlled or held)",
            )
        if joint.mimic is not None:
            raise ModelError(
                f"controlled_joints[{i}] = {name!r} is a <mimic> joint of {joint.mimic[0]!r}, which "
                "drakevia does not couple: control its parent joint or leave it out (held)"
            )
    for name, joint in info.joints.items():
        if joint.mimic is not None and joint.mimic[0] in controlled:
            raise ModelError(
                f"joint {name!r} of {info.path.name} mimics the controlled joint {joint.mimic[0]!r}: "
                "drakevia does not couple joints; leave that joint out of controlled_joints"
            )


def _rectangles(data: Any, frames: set[str]) -> dict[str, SoleRectangle]:
    out = {}
    for frame, rect in F.mapping("sole_rectangles_m", data, allow_none=False).items():
        where = f"sole_rectangles_m.{frame}"
        if frame not in frames:
            raise ModelError(f"{where}: {frame!r} is neither a URDF link nor one of the config's frames")
        rect = F.mapping(where, rect, allow_none=False)
        x, y = F.vector(f"{where}.x", rect.get("x"), 2, "m"), F.vector(f"{where}.y", rect.get("y"), 2, "m")
        if not (x[0] < x[1] and y[0] < y[1]):
            raise InputError(where, rect, "x and y as [min, max] with min < max")
        out[frame] = SoleRectangle((x[0], x[1]), (y[0], y[1]))
    return out


def _clearance(data: Any, frames: set[str]) -> tuple[ClearancePair, ...]:
    if data is None:
        return ()
    if not isinstance(data, list):
        raise InputError("clearance", data, "a list of {name, kicking, support, min_gap_m} pairs")
    pairs = []
    for i, pair in enumerate(data):
        where = f"clearance[{i}]"
        pair = F.mapping(where, pair, allow_none=False)
        points = []
        for side in ("kicking", "support"):
            value = pair.get(side)
            if not isinstance(value, (list, tuple)) or len(value) != 2:
                raise InputError(f"{where}.{side}", value, "[frame or link name, [x, y, z] in m]")
            frame = F.string(f"{where}.{side}[0]", value[0])
            if frame not in frames:
                raise ModelError(f"{where}.{side}[0] = {frame!r} is neither a URDF link nor one of the "
                                 "config's frames")
            points.append((frame, F.vector(f"{where}.{side}[1]", value[1], 3, "m")))
        pairs.append(ClearancePair(F.string(f"{where}.name", pair.get("name", f"pair_{i}")), points[0][0],
                                   points[0][1], points[1][0], points[1][1],  # type: ignore[arg-type]
                                   F.number(f"{where}.min_gap_m", pair.get("min_gap_m"), 0.0, 1.0, unit="m")))
    return tuple(pairs)


def parse_config(cls, data: dict[str, Any], base_dir: Path, source: Path | None):
    """Build a RobotConfig (``cls``) from a document, checking every field."""
    data = F.mapping("robot config", data, allow_none=False)
    for key in data:
        if key not in _KNOWN:
            raise InputError(key, data[key], "a known robot config field: " + ", ".join(_KNOWN))

    def need(key: str) -> Any:
        if key not in data or data[key] is None:
            raise InputError(key, None, "a value (the field is required)")
        return data[key]

    urdf = resolve_config_path("urdf", need("urdf"), base_dir)
    if not urdf.is_file():
        raise ModelError(f"urdf = {str(urdf)!r} named by the robot config does not exist")
    packages = {}
    for name, value in F.mapping("packages", data.get("packages")).items():
        path = resolve_config_path(f"packages.{name}", value, base_dir)
        if not path.is_dir():
            raise ModelError(f"packages.{name} = {str(path)!r} is not a folder")
        packages[name] = path
    srdf = None
    if data.get("srdf") is not None:
        srdf = resolve_config_path("srdf", data["srdf"], base_dir)
        if not srdf.is_file():
            raise ModelError(f"srdf = {str(srdf)!r} named by the robot config does not exist")
    info = read_urdf(urdf)
    frames = _frames(data.get("frames"), info)
    names = set(info.links) | set(frames)
    roles = {}
    for key in ("support_sole_frame", "kicking_sole_frame", "kicking_toe_frame", "pelvis_body", "torso_body"):
        roles[key] = F.string(key, need(key))
        if roles[key] not in names:
            raise ModelError(f"{key} = {roles[key]!r} is neither a link of {info.path.name} nor one of the "
                             "config's frames")
    if roles["support_sole_frame"] == roles["kicking_sole_frame"]:
        raise InputError(
            "kicking_sole_frame", roles["kicking_sole_frame"], "a frame other than support_sole_frame"
        )
    controlled = F.string_list("controlled_joints", need("controlled_joints"))
    held = _joint_values("held_joint_positions_rad", data.get("held_joint_positions_rad"),
                         set(info.moving_joints), "a moving joint (revolute, continuous or prismatic)",
                         -1e3, False, "rad", info)
    _check_joints(controlled, held, info)
    efforts = _joint_values("effort_limits_nm", data.get("effort_limits_nm"), set(controlled),
                            "a controlled joint", 0.0, True, "N m", info)
    velocities = _joint_values("velocity_limits_rad_s", data.get("velocity_limits_rad_s"), set(controlled),
                               "a controlled joint", 0.0, True, "rad/s", info)
    for name in controlled:
        joint = info.joints[name]
        if name not in efforts and not (joint.effort and joint.effort > 0):
            raise ModelError(f"controlled joint {name!r} has no <limit effort> in {info.path.name}: give its "
                             "maximum torque in the robot config's effort_limits_nm")
    rects = _rectangles(need("sole_rectangles_m"), names)
    for key in ("support_sole_frame", "kicking_sole_frame"):
        if roles[key] not in rects:
            raise InputError("sole_rectangles_m", sorted(rects), f"an entry for {key} {roles[key]!r}")
    standing = F.mapping("standing", data.get("standing"))
    for key in standing:
        if key not in ("kicking_sole_position_m", "pelvis_drop_m", "pelvis_upright"):
            raise InputError(f"standing.{key}", standing[key],
                             "kicking_sole_position_m, pelvis_drop_m or pelvis_upright")
    upright = standing.get("pelvis_upright", True)
    if not isinstance(upright, bool):
        raise InputError("standing.pelvis_upright", upright, "true or false")
    position = standing.get("kicking_sole_position_m")
    drop = standing.get("pelvis_drop_m")
    return cls(
        name=F.string("name", data.get("name", urdf.stem)), urdf=urdf, **roles,
        controlled_joints=controlled, held_joint_positions_rad=held, sole_rectangles_m=rects,
        kicking_sole_position_m=None if position is None else F.vector(
            "standing.kicking_sole_position_m", position, 3, "m"),
        pelvis_drop_m=None if drop is None else F.number("standing.pelvis_drop_m", drop, 0.0, 1.0, unit="m"),
        clearance=_clearance(data.get("clearance"), names), source=source, frames=frames,
        effort_limits_nm=efforts, velocity_limits_rad_s=velocities, packages=packages, srdf=srdf,
        pelvis_upright=upright)
