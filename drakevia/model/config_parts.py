"""The parts of a robot config: sole rectangles, clearance pairs, frames given as a body plus a
pose, config-relative paths, and the config's known fields."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from drakevia.errors import InputError, ModelError
from drakevia.model import fields as F

__all__ = ["ClearancePair", "FrameSpec", "SoleRectangle", "resolve_config_path"]


@dataclass(frozen=True)
class SoleRectangle:
    """A sole outline in its sole frame, metres: x in [x_min, x_max], y in [y_min, y_max]."""

    x_m: tuple[float, float]
    y_m: tuple[float, float]

    @property
    def centre_m(self) -> tuple[float, float]:
        """The rectangle's centre (x, y) in m."""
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
