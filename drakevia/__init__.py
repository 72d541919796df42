"""drakevia: via-point whole-body motion planning for humanoid robots on Drake.

The documented entry point::

    from drakevia import plan, replan, KickSpec, simulate
    kick = plan(KickSpec())

Importing the package is cheap: every name below is loaded on first use, and
Drake, matplotlib and Meshcat only when a feature needs them.
"""

from __future__ import annotations

from drakevia._lazy import lazy_attributes
from drakevia.errors import (
    DrakeviaError,
    InputError,
    ModelError,
    PlanningError,
    PostureError,
    SchemaError,
    UnreachableError,
)

__version__ = "0.5.3"

_LAZY = {
    # planning
    "plan": "planning.pipeline",
    "replan": "planning.pipeline",
    "replan_from_state": "planning.online",
    "JoinedKickPlan": "planning.joined",
    "prepare_problem": "planning.problem",
    "Problem": "planning.problem",
    "KickSpec": "planning.spec",
    "BallSpec": "planning.spec",
    "ImpactSpec": "planning.spec",
    "LimitsSpec": "planning.spec",
    "SipSpec": "planning.spec",
    "SolverSpec": "planning.spec",
    "KickPlan": "planning.results",
    "experiment_spec": "planning.experiments",
    # model
    "load_model": "model.loading",
    "HumanoidModel": "model.humanoid",
    "InverseDynamics": "model.humanoid",
    "RobotConfig": "model.config",
    "standing_posture": "model.standing",
    "BatchDynamics": "model.batch_dynamics",
    # trajectory
    "MinJerkBasis": "trajectory.minjerk",
    "ViaPointParameterisation": "trajectory.parameterisation",
    "BsplineParameterisation": "trajectory.parameterisation",
    "ViaPointTrajectory": "trajectory.minjerk",
    # simulation
    "simulate": "sim.run",
    "SimSettings": "sim.settings",
    "SceneSpec": "sim.scene",
}

__all__ = [
    "DrakeviaError", "InputError", "ModelError", "PlanningError", "PostureError",
    "SchemaError", "UnreachableError", "__version__", *_LAZY,
]


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
