"""``load_model``: the HumanoidModel of a robot config, built once per path."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from drakevia.model.config import default_robot_config_path
from drakevia.model.humanoid import HumanoidModel

__all__ = ["load_model"]


@lru_cache(maxsize=4)
def _cached_model(path: str) -> HumanoidModel:
    return HumanoidModel.load(path)


def load_model(robot: str | Path | None = None) -> HumanoidModel:
    """The HumanoidModel of a robot config path (None: HOAP-3), cached per path."""
    return _cached_model(str(Path(robot).resolve() if robot else default_robot_config_path()))
