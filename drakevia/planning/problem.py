"""One kick planning problem, ready for a program: the model, the parameterisation, the rows, the task.

:func:`prepare_problem` is the first stage of every pipeline (plan, replan, the
B-spline and SLSQP baselines): it resolves the robot, the standing start and end
postures, builds the parameterisation of X and the grid constraints over it, and
the kick task (impact equalities and cost).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drakevia.errors import InputError
from drakevia.model.humanoid import HumanoidModel
from drakevia.model.loading import load_model
from drakevia.model.standing import standing_posture
from drakevia.planning.ball_rows import ball_clearance
from drakevia.planning.clearance import check_clock
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.spec import KickSpec
from drakevia.planning.task import KickTask
from drakevia.trajectory.minjerk_basis import MinJerkBasis
from drakevia.trajectory.parameterisation import (
    Parameterisation,
    ViaPointParameterisation,
)

__all__ = ["ParameterisationFactory", "Problem", "prepare_problem", "via_points"]

#: Builds the parameterisation of a spec from its start and end postures (rad).
ParameterisationFactory = Callable[[KickSpec, np.ndarray, np.ndarray], Parameterisation]


def via_points(spec: KickSpec, start_q: np.ndarray, end_q: np.ndarray) -> ViaPointParameterisation:
    """The paper's parameterisation (Eq. 3) of a spec: its via-point times, from rest to rest."""
    return ViaPointParameterisation(MinJerkBasis(spec.tf_s, spec.via_times_s), start_q, end_q,
                                    spec.impact_index)


@dataclass(frozen=True)
class Problem:
    """Everything a program needs for one spec.

    Attributes:
        spec: the request.
        model: the robot.
        param: the layout of X and its linear maps to the joint trajectories.
        cons: the semi-infinite constraint rows over X.
        task: the impact equalities and the cost.
    """

    spec: KickSpec
    model: HumanoidModel
    param: Parameterisation
    cons: GridConstraints
    task: KickTask

    @property
    def start_q(self) -> np.ndarray:
        """The start posture (rad)."""
        return self.param.start_q

    @property
    def end_q(self) -> np.ndarray:
        """The end posture (rad)."""
        return self.param.end_q


def boundary_postures(spec: KickSpec, model: HumanoidModel) -> tuple[np.ndarray, np.ndarray]:
    """The start and end postures of a spec (rad): given, or the computed standing posture."""
    stand = None
    if spec.start_q_rad is None or spec.end_q_rad is None:
        stand = standing_posture(model, spec.pelvis_drop_m).q_rad
    start = np.array(spec.start_q_rad) if spec.start_q_rad is not None else stand
    end = np.array(spec.end_q_rad) if spec.end_q_rad is not None else stand
    for name, q in (("start_q_rad", start), ("end_q_rad", end)):
        assert q is not None
        if q.shape != (model.n,):
            raise InputError(name, list(q),
                             f"{model.n} joint angles in rad, in the order {list(model.joint_names)}")
    assert start is not None and end is not None
    return start, end


def prepare_problem(spec: KickSpec, model: HumanoidModel | None = None,
                    parameterisation: ParameterisationFactory = via_points) -> Problem:
    """The model, parameterisation, grid constraints and kick task of a spec.

    The start and end postures are the standing posture by default.

    Raises:
        InputError: the swing clearance's times do not fit the motion (``planning.clearance.check_clock``).
    """
    check_clock(spec)
    model = model or load_model(spec.robot)
    start, end = boundary_postures(spec, model)
    param = parameterisation(spec, start, end)
    task = KickTask.from_spec(spec, model, start)
    cons = GridConstraints(model, param, spec.limits, spec.solver.dynamics, ball_clearance(spec, model, task))
    return Problem(spec, model, param, cons, task)
