"""``load_model``: the HumanoidModel of a robot config, built once per path; robot references.

A robot reference, as a spec's ``robot:`` field or ``--robot`` gives it, is a
shipped config name (``drakevia robots`` lists them: hoap3, g1, talos, icub) or
a path to a config YAML. ``resolve_robot`` turns it into a path, resolving a
relative path against the folder of the file that names it; ``robot_reference``
turns a path back into the stable form to store (the name for a shipped config).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from drakevia.errors import InputError
from drakevia.model.config import default_robot_config_path
from drakevia.model.humanoid import HumanoidModel

__all__ = ["SHIPPED_DIR", "load_model", "resolve_robot", "robot_reference", "shipped_robots"]


SHIPPED_DIR = Path(__file__).resolve().parents[1] / "robots"  # the shipped robot configs (package data)


def shipped_robots() -> dict[str, Path]:
    """Shipped config name -> config path (HOAP-3 first, then the others by name)."""
    out = {"hoap3": default_robot_config_path()}
    out.update({p.stem: p for p in sorted(SHIPPED_DIR.glob("*.yaml"))})
    return out


def resolve_robot(ref: str | Path | None, base_dir: Path | None = None) -> Path:
    """The config path of a robot reference: None = HOAP-3; a shipped name; or a path,
    relative to ``base_dir`` (the folder of the spec that names it) or else the working directory."""
    if ref is None:
        return default_robot_config_path()
    if not isinstance(ref, (str, Path)) or not str(ref).strip():
        raise InputError("robot", ref, "a shipped robot name (drakevia robots) or a robot config path")
    shipped = shipped_robots()
    if isinstance(ref, str) and ref in shipped:
        return shipped[ref]
    path = Path(ref).expanduser()
    if not path.is_absolute():
        path = (base_dir or Path.cwd()) / path
    if not path.is_file():
        raise InputError("robot", str(ref), "a shipped robot name (" + ", ".join(shipped)
                         + ") or the path of a robot config YAML")
    return path.resolve()


def robot_reference(path: str | Path) -> str:
    """The stable reference to store for a config path: its shipped name, or its absolute path."""
    resolved = Path(path).resolve()
    for name, shipped in shipped_robots().items():
        if shipped.resolve() == resolved:
            return name
    return str(resolved)


@lru_cache(maxsize=4)
def _cached_model(path: str) -> HumanoidModel:
    return HumanoidModel.load(path)


def load_model(robot: str | Path | None = None, base_dir: Path | None = None) -> HumanoidModel:
    """The HumanoidModel of a robot reference (None: HOAP-3; a shipped name; a config path),
    cached per path."""
    return _cached_model(str(resolve_robot(robot, base_dir)))
