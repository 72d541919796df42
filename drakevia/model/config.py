"""The robot config: every robot-specific name and number the code needs.

A config is a small YAML file next to the URDF (see
``models/hoap3_urdf/hoap3_robot.yaml``). Nothing in drakevia hard-codes a robot
name; a new humanoid needs a URDF and one of these files.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from drakevia.errors import InputError, ModelError

__all__ = ["ClearancePair", "RobotConfig", "SoleRectangle", "default_robot_config_path"]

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

    def shrunk(self, margin_m: float) -> "SoleRectangle":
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
class RobotConfig:
    """Names and nominal values for one humanoid; see ``hoap3_robot.yaml``."""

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
    kicking_sole_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pelvis_drop_m: float = 0.015
    clearance: tuple[ClearancePair, ...] = ()
    source: Path | None = None

    @property
    def support_rectangle(self) -> SoleRectangle:
        return self.sole_rectangles_m[self.support_sole_frame]

    @property
    def kicking_rectangle(self) -> SoleRectangle:
        return self.sole_rectangles_m[self.kicking_sole_frame]

    @property
    def kicking_side_sign(self) -> float:
        """-1 when the kicking foot stands on the -y side (a right-foot kick), else +1."""
        return -1.0 if self.kicking_sole_position_m[1] < 0 else 1.0

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "RobotConfig":
        """Load a config; ``None`` loads the shipped HOAP-3 config."""
        path = Path(path) if path is not None else default_robot_config_path()
        if not path.is_file():
            raise ModelError(f"robot config {str(path)!r} does not exist")
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ModelError(f"robot config {str(path)!r} is not valid YAML: {exc}") from None
        if not isinstance(data, dict):
            raise InputError(f"{path.name}", type(data).__name__, "a mapping of config fields")
        return cls.from_dict(data, base_dir=path.parent, source=path)

    @classmethod
    def from_dict(cls, data: dict[str, Any], base_dir: Path, source: Path | None = None
                  ) -> "RobotConfig":
        def need(key: str) -> Any:
            if key not in data:
                raise InputError(f"robot config field {key!r}", None, "a value (field missing)")
            return data[key]

        urdf = (base_dir / str(need("urdf"))).resolve()
        if not urdf.is_file():
            raise ModelError(f"URDF {str(urdf)!r} named by the robot config does not exist")
        joints = tuple(str(j) for j in need("controlled_joints"))
        if len(set(joints)) != len(joints) or not joints:
            raise InputError("controlled_joints", list(joints), "a non-empty list of distinct names")
        held = {str(k): float(v) for k, v in (data.get("held_joint_positions_rad") or {}).items()}
        for name, value in held.items():
            if not math.isfinite(value):
                raise InputError(f"held_joint_positions_rad[{name!r}]", value, "a finite angle")
        rects = {}
        for frame, rect in (need("sole_rectangles_m") or {}).items():
            x, y = tuple(map(float, rect["x"])), tuple(map(float, rect["y"]))
            if not (x[0] < x[1] and y[0] < y[1]):
                raise InputError(f"sole_rectangles_m[{frame!r}]", rect, "x and y as [min, max], min < max")
            rects[str(frame)] = SoleRectangle(x, y)
        standing = data.get("standing") or {}
        pairs = tuple(
            ClearancePair(str(p["name"]), str(p["kicking"][0]), tuple(map(float, p["kicking"][1])),
                          str(p["support"][0]), tuple(map(float, p["support"][1])),
                          float(p["min_gap_m"]))
            for p in (data.get("clearance") or []))
        config = cls(
            name=str(data.get("name", urdf.stem)), urdf=urdf,
            support_sole_frame=str(need("support_sole_frame")),
            kicking_sole_frame=str(need("kicking_sole_frame")),
            kicking_toe_frame=str(need("kicking_toe_frame")),
            pelvis_body=str(need("pelvis_body")), torso_body=str(need("torso_body")),
            controlled_joints=joints, held_joint_positions_rad=held, sole_rectangles_m=rects,
            kicking_sole_position_m=tuple(map(float, standing.get("kicking_sole_position_m",
                                                                   (0.0, 0.0, 0.0)))),
            pelvis_drop_m=float(standing.get("pelvis_drop_m", 0.015)),
            clearance=pairs, source=source)
        for frame in (config.support_sole_frame, config.kicking_sole_frame):
            if frame not in rects:
                raise InputError("sole_rectangles_m", sorted(rects), f"an entry for {frame!r}")
        return config
