"""The robot config: every robot-specific name and number the code needs.

A config is a small YAML file next to the URDF (see
``models/hoap3_urdf/hoap3_robot.yaml``). Nothing in drakevia hard-codes a robot
name; a new humanoid needs a URDF and one of these files.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drakevia._coerce import type_name
from drakevia.errors import InputError, ModelError
from drakevia.model.config_parts import ClearancePair, FrameSpec, SoleRectangle, resolve_config_path

__all__ = ["ClearancePair", "FrameSpec", "RobotConfig", "SoleRectangle", "default_robot_config_path",
           "resolve_config_path"]

# The models live at the top of the repository (``models/``); a wheel installs the
# same files as data under ``<prefix>/share/drakevia/models`` (pyproject data-files).
_MODEL_DIRS = (
    Path(__file__).resolve().parents[2] / "models",
    Path(sys.prefix) / "share" / "drakevia" / "models",
)


def default_robot_config_path() -> Path:
    """The HOAP-3 config shipped in ``models/hoap3_urdf`` (checkout or installed wheel)."""
    for root in _MODEL_DIRS:
        path = root / "hoap3_urdf" / "hoap3_robot.yaml"
        if path.is_file():
            return path
    raise ModelError("the HOAP-3 model files are missing: looked for hoap3_urdf/hoap3_robot.yaml in "
                     + ", ".join(str(d) for d in _MODEL_DIRS))


@dataclass(frozen=True)
class RobotConfig:
    """Names and nominal values for one humanoid; see ``hoap3_robot.yaml``.

    Every field is checked when a config is loaded (``from_yaml`` / ``from_dict``),
    against the URDF too: a name the URDF does not have is refused there, with
    the field, the value and what was expected.
    """

    name: str
    urdf: Path
    support_sole_frame: str
    kicking_sole_frame: str
    kicking_toe_frame: str
    pelvis_body: str
    torso_body: str
    controlled_joints: tuple[str, ...]
    held_joint_positions_rad: dict[str, float] = field(default_factory=dict)
    sole_rectangles_m: dict[str, SoleRectangle] = field(default_factory=dict)
    kicking_sole_position_m: tuple[float, float, float] | None = (0.0, 0.0, 0.0)
    pelvis_drop_m: float | None = 0.015
    clearance: tuple[ClearancePair, ...] = ()
    source: Path | None = None
    frames: dict[str, FrameSpec] = field(default_factory=dict)
    effort_limits_nm: dict[str, float] = field(default_factory=dict)
    velocity_limits_rad_s: dict[str, float] = field(default_factory=dict)
    packages: dict[str, Path] = field(default_factory=dict)
    srdf: Path | None = None
    pelvis_upright: bool = True

    @property
    def support_rectangle(self) -> SoleRectangle:
        """The support sole's rectangle (m, sole frame)."""
        return self.sole_rectangles_m[self.support_sole_frame]

    @property
    def kicking_rectangle(self) -> SoleRectangle:
        """The kicking sole's rectangle (m, sole frame)."""
        return self.sole_rectangles_m[self.kicking_sole_frame]

    @property
    def kicking_side_sign(self) -> float:
        """-1 when the kicking foot stands on the -y side (a right-foot kick), else +1."""
        position = self.kicking_sole_position_m
        if position is None:  # no standing block: the side comes from the sole rectangles
            return -1.0 if self.kicking_rectangle.centre_m[1] < 0 else 1.0
        return -1.0 if position[1] < 0 else 1.0

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> RobotConfig:
        """Load and check a config; ``None`` loads the shipped HOAP-3 config."""
        from drakevia._documents import read_document

        path = Path(path) if path is not None else default_robot_config_path()
        if not path.is_file():
            raise ModelError(f"robot config {str(path)!r} does not exist")
        # The one reader of every document: binary, non-UTF-8, huge, malformed files and
        # duplicate keys (which YAML would silently resolve to the last value) are refused.
        data = read_document(path, "robot config", InputError, "robot config YAML")
        if data is None:
            raise ModelError(f"robot config {str(path)!r} is empty")
        if not isinstance(data, dict):
            raise InputError(f"robot config {path.name}", type_name(data), "a mapping of config fields")
        return cls.from_dict(data, base_dir=path.parent, source=path)

    @classmethod
    def from_dict(cls, data: dict[str, Any], base_dir: Path, source: Path | None = None) -> RobotConfig:
        """Check a config document (paths relative to ``base_dir``) against its URDF."""
        from drakevia.model.config_check import parse_config

        return parse_config(cls, data, base_dir, source)
