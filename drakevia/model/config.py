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

from drakevia.errors import InputError, ModelError
from drakevia.model import fields as F

__all__ = ["ClearancePair", "FrameSpec", "RobotConfig", "SoleRectangle", "default_robot_config_path",
           "resolve_config_path"]

# The models live at the top of the repository (``models/``); a wheel installs the
# same files as data under ``<prefix>/share/drakevia/models`` (pyproject data-files).
_MODEL_DIRS = (Path(__file__).resolve().parents[2] / "models", Path(sys.prefix) / "share" / "drakevia" / "models")


def default_robot_config_path() -> Path:
    """The HOAP-3 config shipped in ``models/hoap3_urdf`` (checkout or installed wheel)."""
    for root in _MODEL_DIRS:
        path = root / "hoap3_urdf" / "hoap3_robot.yaml"
        if path.is_file():
            return path
    raise ModelError("the HOAP-3 model files are missing: looked for hoap3_urdf/hoap3_robot.yaml in "
                     + ", ".join(str(d) for d in _MODEL_DIRS))


@dataclass(frozen=True)
class SoleRectangle:
    """A sole outline in its sole frame, metres: x in [x_min, x_max], y in [y_min, y_max]."""

    x_m: tuple[float, float]
    y_m: tuple[float, float]

    @property
    def centre_m(self) -> tuple[float, float]:
        return ((self.x_m[0] + self.x_m[1]) / 2, (self.y_m[0] + self.y_m[1]) / 2)

    def corners_m(self) -> list[tuple[float, float, float]]:
        """The four corners at sole height (z = 0), heel-right first, counter-clockwise."""
        (x0, x1), (y0, y1) = self.x_m, self.y_m
        return [(x0, y0, 0.0), (x1, y0, 0.0), (x1, y1, 0.0), (x0, y1, 0.0)]

    def shrunk(self, margin_m: float) -> SoleRectangle:
        """The rectangle with every edge moved inward by ``margin_m``."""
        if 2 * margin_m >= min(self.x_m[1] - self.x_m[0], self.y_m[1] - self.y_m[0]):
            raise InputError("zmp_margin_m", margin_m,
                             f"less than half the sole size ({self.x_m}, {self.y_m}) m")
        return SoleRectangle((self.x_m[0] + margin_m, self.x_m[1] - margin_m),
                             (self.y_m[0] + margin_m, self.y_m[1] - margin_m))


@dataclass(frozen=True)
class ClearancePair:
    """Keep a kicking-leg point at least ``min_gap_m`` to the kicking side of a support-leg point.

    Points are (frame or body name, position in that frame in metres).
    """

    name: str
    kicking_frame: str
    kicking_point_m: tuple[float, float, float]
    support_frame: str
    support_point_m: tuple[float, float, float]
    min_gap_m: float


@dataclass(frozen=True)
class FrameSpec:
    """A frame the robot config adds to the URDF's: fixed on ``body`` at ``xyz_m`` and ``rpy_rad``."""

    body: str
    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)


def resolve_config_path(field_name: str, text: Any, base_dir: Path) -> Path:
    """The file or folder a config names: relative to ``base_dir``, absolute, or
    ``dist:DISTRIBUTION/relative/path`` inside an installed Python distribution (found
    through its package metadata, wherever it is installed)."""
    text = F.string(field_name, text)
    if text.startswith("dist:"):
        from importlib import metadata

        name, _, rest = text[len("dist:"):].partition("/")
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            raise ModelError(f"{field_name} = {text!r} lives in the Python package {name!r}, which is not "
                             f"installed: pip install {name} (or drakevia[robots])") from None
        return Path(str(dist.locate_file(rest))).resolve()
    path = Path(text).expanduser()
    return (path if path.is_absolute() else base_dir / path).resolve()


_KNOWN = ("name", "urdf", "packages", "srdf", "frames", "support_sole_frame", "kicking_sole_frame",
          "kicking_toe_frame", "pelvis_body", "torso_body", "controlled_joints", "held_joint_positions_rad",
          "effort_limits_nm", "velocity_limits_rad_s", "sole_rectangles_m", "standing", "clearance")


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
        return self.sole_rectangles_m[self.support_sole_frame]

    @property
    def kicking_rectangle(self) -> SoleRectangle:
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
        import yaml

        path = Path(path) if path is not None else default_robot_config_path()
        if not path.is_file():
            raise ModelError(f"robot config {str(path)!r} does not exist")
        raw = path.read_bytes()
        if b"\0" in raw[:4096]:
            raise ModelError(f"robot config {str(path)!r} is a binary file, not YAML text")
        try:
            data = yaml.safe_load(raw.decode("utf-8"))
        except UnicodeDecodeError:
            raise ModelError(f"robot config {str(path)!r} is not UTF-8 text") from None
        except yaml.YAMLError as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ModelError(f"robot config {str(path)!r} is not valid YAML: {first}") from None
        if data is None:
            raise ModelError(f"robot config {str(path)!r} is empty")
        if not isinstance(data, dict):
            raise InputError(f"robot config {path.name}", data, "a mapping of config fields")
        return cls.from_dict(data, base_dir=path.parent, source=path)

    @classmethod
    def from_dict(cls, data: dict[str, Any], base_dir: Path, source: Path | None = None) -> RobotConfig:
        """Check a config document (paths relative to ``base_dir``) against its URDF."""
        from drakevia.model.config_check import parse_config

        return parse_config(cls, data, base_dir, source)
