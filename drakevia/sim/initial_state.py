"""The initial state of a simulated run: the plan's start posture, standing flat on the support sole.

Frames and units: the plan's support-sole world (x forward, y left, z up); m, rad.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.errors import ModelError
from drakevia.model.eigen import eigen

if TYPE_CHECKING:
    from drakevia.sim.diagram import SimScene

__all__ = ["floating_base", "set_initial_state"]


def set_initial_state(sim: SimScene, context: Any, q_plan: np.ndarray, plan: Any) -> None:
    """Joints at ``q_plan`` (plan order), the floating base placed so the support sole is at the origin, flat;
    the ball at its centre; everything at rest."""
    from pydrake.math import RigidTransform

    plant = sim.plant
    pctx = plant.GetMyMutableContextFromRoot(context)
    for k, name in enumerate(plan.joint_names):
        plant.GetJointByName(name, sim.robot).set_angle(pctx, float(q_plan[k]))
    base = floating_base(plant, sim.robot)
    plant.SetFreeBodyPose(pctx, base, RigidTransform())
    X_WS = plant.GetFrameByName(plan.support_frame, sim.robot).CalcPoseInWorld(pctx)
    plant.SetFreeBodyPose(pctx, base, X_WS.inverse())
    plant.SetFreeBodyPose(pctx, sim.ball, RigidTransform(eigen(sim.ball_centre_m)))
    plant.SetVelocities(pctx, np.zeros(plant.num_velocities()))


def floating_base(plant: Any, robot: Any) -> Any:
    """The robot model instance's floating base body (ModelError without one); pydrake objects as Any."""
    bodies = [plant.get_body(i) for i in plant.GetFloatingBaseBodies()]
    for body in bodies:
        if body.model_instance() == robot:
            return body
    raise ModelError("the robot has no floating base body")

