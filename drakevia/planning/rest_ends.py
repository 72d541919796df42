"""Limits that the motion's two ends break for every X: refused before anything is solved.

Eq. 3 runs every joint from rest in the start posture to rest in the end posture, so at t = 0 and
t = tf the robot's state (q, qdot = 0, qddot = 0) is the same whatever the via-points are: the
constraint rows there are fixed numbers. A row violated at an end makes the whole program
infeasible; the solver would search for minutes and fail (``limits.torque_fraction: 0.2`` on
HOAP-3, whose standing posture needs 0.84 of left_hip_roll's effort limit, ran past 120 s). Here
it is one evaluation of two samples and a clear error that names the limit.
"""

from __future__ import annotations

import numpy as np

from drakevia.errors import InputError, PlanningError
from drakevia.planning.diagnosis import FAMILY_UNITS
from drakevia.planning.problem import Problem

__all__ = ["check_rest_ends"]


def check_rest_ends(problem: Problem) -> None:
    """Raise when a limit is violated at t = 0 or tf beyond ``sip.tolerance``: an InputError naming
    ``limits.torque_fraction`` and the fraction the posture needs for the torque rows, a
    PlanningError naming the row, its excess and the end for any other row."""
    cons, spec = problem.cons, problem.spec
    ends = np.array([0.0, cons.tf])
    values = cons.evaluate(np.zeros(problem.param.n_x), ends, gradient=False).values
    slack = cons.slack(values)
    tol = spec.sip.tolerance
    if slack.max() <= tol:
        return
    family = np.array(cons.row_family)
    torque = family == "torque_nm"
    if (slack[:, torque] > tol).any():
        effort = cons.torque_limit_nm / spec.limits.torque_fraction
        need = np.abs(values[:, torque]) / effort[None, :]
        k, j = np.unravel_index(int(np.argmax(need)), need.shape)
        joint = cons.row_names[int(np.nonzero(torque)[0][j])]
        raise InputError("limits.torque_fraction", spec.limits.torque_fraction,
                         f"at least {need[k, j]:.4g}: at rest in its {('start', 'end')[k]} posture "
                         f"(t = {ends[k]:g} s, the same for every X) the robot needs {need[k, j]:.4g} "
                         f"of the effort limit at {joint.replace('torque ', '')}")
    k, c = np.unravel_index(int(np.argmax(slack)), slack.shape)
    unit = FAMILY_UNITS.get(cons.row_family[c], "")
    raise PlanningError(f"planning {spec.experiment or 'the kick'} is infeasible for every X: at rest in "
                        f"its {('start', 'end')[k]} posture (t = {ends[k]:g} s) {cons.row_names[c]} is "
                        f"{slack[k, c]:.3g} {unit} beyond its limit",
                        {cons.row_family[c]: float(slack[k, c])})
