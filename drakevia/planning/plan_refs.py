"""Portable robot references in plan files: a shipped robot by name, any other by relative path
and content hash, so that a plan made on one machine opens on another."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

from drakevia.errors import SchemaError

__all__ = ["resolve_robot_reference", "robot_reference", "shipped_name"]


def _sha256(path: str | Path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def shipped_name(config: str | Path) -> str | None:
    """The shipped robot's name whose config this is, or None."""
    from drakevia.model.loading import shipped_robots

    try:
        resolved = Path(config).resolve()
        return next((name for name, path in shipped_robots().items() if path.resolve() == resolved), None)
    except (OSError, RuntimeError):  # a missing shipped model is simply "not shipped"
        return None


def robot_reference(config: str, urdf: str, base_dir: Path) -> tuple[str, str, str | None]:
    """Portable (robot_config, urdf, sha256) of a plan saved in ``base_dir``: a shipped robot's
    name (its files are found through the installed package), else paths relative to
    ``base_dir`` and the config file's SHA-256."""
    name = shipped_name(config) if config else "hoap3"
    if name is not None:
        return name, name, None

    def rel(p: str) -> str:
        return os.path.relpath(Path(p).resolve(), base_dir) if p else p

    return rel(config), rel(urdf), _sha256(config)


def resolve_robot_reference(data: dict[str, Any], base_dir: Path) -> tuple[str, str]:
    """Absolute (robot_config, urdf) paths of a plan document's references (see ``robot_reference``).

    Plans written before portable references held absolute paths: when such a path no
    longer exists and names the shipped robot's file, the shipped robot is used.
    """
    from drakevia.model.config import RobotConfig, default_robot_config_path
    from drakevia.model.loading import shipped_robots

    ref, urdf = data["robot_config"], data["urdf"]
    robots = shipped_robots()
    if isinstance(ref, str) and ref in robots:
        return str(robots[ref]), str(RobotConfig.from_yaml(robots[ref]).urdf)
    shipped = default_robot_config_path()
    if ref == "" or (Path(ref).is_absolute() and not Path(ref).is_file() and Path(ref).name == shipped.name):
        return str(shipped), str(RobotConfig.from_yaml(shipped).urdf)
    config = Path(ref) if Path(ref).is_absolute() else (base_dir / ref).resolve()
    if not config.is_file():
        raise SchemaError("robot_config", Path(ref), f"the robot config the plan was made for, at {config} "
                          "(relative paths are read from the plan's folder)")
    digest = data.get("robot_sha256")
    if digest is not None and _sha256(config) != digest:
        raise SchemaError("robot_config", Path(ref), f"the robot config the plan was made for (SHA-256 "
                          f"{digest[:12]}...); {config} has changed since")
    path = Path(urdf) if Path(urdf).is_absolute() else (base_dir / urdf).resolve()
    if not path.is_file():
        path = RobotConfig.from_yaml(config).urdf
    return str(config), str(path)
