"""``scene:`` and ``sim:`` overrides of the scale-aware defaults, from a YAML document.

    scene: {ball_mass_kg: 0.43, goal_distance_m: 3.0}
    sim: {kp_nm_rad: 2500, floor_friction: 0.8}

Each key must be a field of SceneSpec / SimSettings; values are checked by those
classes (one InputError line naming ``scene.<field>`` or ``sim.<field>``).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, TypeVar

from drakevia._coerce import unknown_field
from drakevia.errors import InputError
from drakevia.sim.scene import SceneSpec
from drakevia.sim.settings import SimSettings

__all__ = ["apply_overrides", "load_overrides"]

T = TypeVar("T")


def apply_overrides(base: T, data: Any, section: str) -> T:
    """``base`` (a SceneSpec or SimSettings) with the fields in ``data`` replaced."""
    if data is None:
        return base
    if not isinstance(data, dict):
        raise InputError(section, data, "a mapping of field names to values")
    known = {f.name for f in dataclasses.fields(base)}  # type: ignore[arg-type]
    for key, value in data.items():
        if key not in known:
            raise unknown_field(f"{section}.{key}", value, known)
        if isinstance(value, bool) or not isinstance(value, (int, float, str, type(None))):
            raise InputError(f"{section}.{key}", value, "a number (or a name, for the string fields)")
    try:
        return dataclasses.replace(base, **data)  # type: ignore[type-var]
    except InputError as exc:
        raise InputError(f"{section}.{exc.field.split('.')[-1]}", exc.value, exc.expected) from None
    except TypeError as exc:  # a comparison of a string with a number inside __post_init__
        raise InputError(section, data, f"values of the right types ({exc})") from None


def load_overrides(
    path: str | Path, scene: SceneSpec, settings: SimSettings
) -> tuple[SceneSpec, SimSettings]:
    """Apply the ``scene:`` and ``sim:`` sections of a YAML file to the defaults (the file read as a
    spec file is: ``drakevia.planning.documents.read_document``)."""
    from drakevia._documents import read_document

    path = Path(path)
    if not path.is_file():
        raise InputError("--scene", path, "an existing YAML file with scene: and sim: sections")
    data = read_document(path, "--scene")
    if not isinstance(data, dict) or set(data) - {"scene", "sim"}:
        raise InputError(path.name, data, "a mapping with scene: and/or sim: sections")
    return apply_overrides(scene, data.get("scene"), "scene"), apply_overrides(
        settings, data.get("sim"), "sim"
    )
