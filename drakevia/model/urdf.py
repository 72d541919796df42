"""Reading a robot's URDF without editing it: its joints and links, and the text Drake parses.

A robot's own URDF is never changed on disk. ``UrdfInfo`` reads the names,
types, limits and ``<mimic>`` tags that the robot config is checked against.
``drake_urdf_text`` derives the text that Drake parses from it, in memory:

- ``package://`` URIs become absolute paths through the config's ``packages``
  (a wheel such as example-robot-data ships no package.xml that Drake's
  package map could find);
- ``<mimic>`` tags are dropped: every mimic joint is held (welded), at
  ``multiplier * parent + offset`` when its parent is held too (the config
  check refuses a mimic joint that is controlled or follows a controlled one);
- meshes are kept, converted or replaced as ``geometry`` asks (see
  ``drakevia.model.meshes``): planning parses no geometry at all.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from drakevia.errors import ModelError

__all__ = ["JointInfo", "UrdfInfo", "read_urdf", "resolve_uri"]

MOVING_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class JointInfo:
    """One URDF joint: type, parent and child links, limits (None when absent) and mimic."""

    name: str
    type: str
    parent: str
    child: str
    effort: float | None
    velocity: float | None
    mimic: tuple[str, float, float] | None  # (joint, multiplier, offset)


@dataclass(frozen=True)
class UrdfInfo:
    """The names a robot config may refer to, read from the URDF text."""

    path: Path
    robot_name: str
    links: tuple[str, ...]  # links and Drake <frame> extension elements (both name frames)
    joints: dict[str, JointInfo]
    has_transmission: frozenset[str]

    @property
    def moving_joints(self) -> tuple[str, ...]:
        """The names of the joints that move (not fixed), in file order."""
        return tuple(n for n, j in self.joints.items() if j.type in MOVING_TYPES)

    def parent_joint_of(self, link: str) -> JointInfo | None:
        """The joint whose child is ``link``; None for the root."""
        for joint in self.joints.values():
            if joint.child == link:
                return joint
        return None


def _float_attr(element: ET.Element | None, name: str) -> float | None:
    if element is None or element.get(name) is None:
        return None
    try:
        value = float(element.get(name, ""))
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _link_of(joint: ET.Element, tag: str) -> str:
    """The ``link`` attribute of a joint's <parent> or <child> ("" when absent)."""
    element = joint.find(tag)
    return str(element.get("link", "")) if element is not None else ""


def _parse(path: Path) -> ET.Element:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ModelError(f"cannot read URDF {str(path)!r}: {exc.strerror}") from None
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ModelError(f"URDF {str(path)!r} is not valid XML: {exc}") from None
    if root.tag != "robot":
        raise ModelError(f"URDF {str(path)!r} has root element <{root.tag}>, expected <robot>")
    return root


def read_urdf(path: Path) -> UrdfInfo:
    """The links, joints (with limits and mimic tags) and transmitted joints of a URDF file."""
    root = _parse(path)
    links = tuple(str(e.get("name")) for e in root.findall("link"))
    links += tuple(str(e.get("name")) for e in root.findall("frame"))
    joints: dict[str, JointInfo] = {}
    for element in root.findall("joint"):
        limit = element.find("limit")
        mimic = element.find("mimic")
        mimic_info = None
        if mimic is not None:
            mimic_info = (str(mimic.get("joint")), _float_attr(mimic, "multiplier") or 1.0,
                          _float_attr(mimic, "offset") or 0.0)
        name = str(element.get("name"))
        joints[name] = JointInfo(
            name=name, type=str(element.get("type")),
            parent=_link_of(element, "parent"), child=_link_of(element, "child"),
            effort=_float_attr(limit, "effort"), velocity=_float_attr(limit, "velocity"), mimic=mimic_info)
    transmitted = set()
    for transmission in root.iter("transmission"):
        for joint in transmission.findall("joint"):
            transmitted.add(str(joint.get("name")))
    return UrdfInfo(path=path, robot_name=str(root.get("name", path.stem)), links=links, joints=joints,
                    has_transmission=frozenset(transmitted))


def resolve_uri(uri: str, urdf_dir: Path, packages: dict[str, Path]) -> Path | None:
    """The file a mesh ``filename`` names: ``package://NAME/rest`` through ``packages``,
    ``file://`` or a plain path (relative to the URDF's folder); None if no package matches."""
    if uri.startswith("package://"):
        name, _, rest = uri[len("package://"):].partition("/")
        if name not in packages:
            return None
        return packages[name] / rest
    if uri.startswith("file://"):
        return Path(uri[len("file://"):])
    path = Path(uri)
    return path if path.is_absolute() else urdf_dir / path


def _vec3(text: str | None) -> tuple[float, float, float]:
    try:
        values = [float(v) for v in (text or "0 0 0").split()]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ModelError(f"URDF origin {text!r} is not three numbers")
    return (values[0], values[1], values[2])


def _fold_marker_links(root: ET.Element) -> dict[str, tuple[str, tuple, tuple]]:
    """Remove every bare leaf link (no inertial, visual or collision; one fixed joint to its
    parent) and return them as frames {name: (parent link, xyz, rpy)}. A massless body on a weld
    is a frame in all but name; as a frame it leaves the multibody tree (and its numerics) as
    it was."""
    parents = {_link_of(j, "parent") for j in root.findall("joint")}
    frames = {}
    for link in list(root.findall("link")):
        name = link.get("name")
        if len(link) or name in parents:
            continue
        joints = [j for j in root.findall("joint") if _link_of(j, "child") == name]
        if len(joints) != 1 or joints[0].get("type") != "fixed" or not _link_of(joints[0], "parent"):
            continue
        origin = joints[0].find("origin")
        frames[str(name)] = (_link_of(joints[0], "parent"),
                             _vec3(origin.get("xyz") if origin is not None else None),
                             _vec3(origin.get("rpy") if origin is not None else None))
        root.remove(joints[0])
        root.remove(link)
    return frames


def drake_urdf_text(info: UrdfInfo, packages: dict[str, Path], mesh_filter=None
                    ) -> tuple[str, dict[str, tuple[str, tuple, tuple]]]:
    """The URDF text Drake parses and the bare marker links taken out of it as frames.

    Mimic tags and joint friction are dropped, mesh URIs resolved to absolute paths.
    ``mesh_filter(geometry_element, mesh_element, path, kind)`` may rewrite or drop
    (return False) a mesh; ``kind`` is "visual" or "collision". Without it, every
    mesh is kept with its resolved path.
    """
    # Drake reads its URDF extensions by their literal "drake:" prefix (no namespace
    # resolution): keep that prefix when the tree is written back, or rotor inertias,
    # gear ratios and the like would silently be dropped as "ns0:..." tags.
    ET.register_namespace("drake", "http://drake.mit.edu")
    root = _parse(info.path)
    frames = _fold_marker_links(root)
    for joint in root.findall("joint"):
        for mimic in joint.findall("mimic"):
            joint.remove(mimic)
        for dynamics in joint.findall("dynamics"):  # Drake ignores joint friction, with a warning per joint
            dynamics.attrib.pop("friction", None)
    for kind in ("visual", "collision"):
        for link in root.findall("link"):
            for element in list(link.findall(kind)):
                geometry = element.find("geometry")
                mesh = geometry.find("mesh") if geometry is not None else None
                if mesh is None:
                    continue
                path = resolve_uri(str(mesh.get("filename", "")), info.path.parent, packages)
                keep = path is not None
                if keep:
                    mesh.set("filename", "file://" + str(path))
                    if mesh_filter is not None:
                        keep = mesh_filter(element, mesh, path, kind) is not False
                if not keep:
                    link.remove(element)
    return ET.tostring(root, encoding="unicode"), frames
