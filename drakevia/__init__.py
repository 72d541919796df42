"""drakevia: via-point whole-body motion planning for humanoid robots on Drake.

Importing the package is cheap: Drake is loaded only when a model is built.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from .errors import (DrakeviaError, InputError, ModelError, PlanningError, PostureError,
                     SchemaError, UnreachableError)

__version__ = "0.1.0"

_LAZY = {
    "HumanoidModel": "robot",
    "InverseDynamics": "robot",
    "RobotConfig": "robot_config",
    "MinJerkBasis": "trajectory",
    "ViaPointTrajectory": "trajectory",
    "standing_posture": "standing",
    "KickSpec": "spec",
    "KickPlan": "results",
    "plan": "planner",
    "replan": "planner",
    "load_model": "planner",
    "experiment_spec": "experiments",
    "BatchDynamics": "fast_dynamics",
    "simulate": "simulate",
    "SceneSpec": "scene",
}

__all__ = [
    "DrakeviaError", "InputError", "ModelError", "PlanningError", "PostureError",
    "SchemaError", "UnreachableError", *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'drakevia' has no attribute {name!r}")
