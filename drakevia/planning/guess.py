"""The automatic initial guess: inverse kinematics of the impact pose, then a gentle toe velocity.

theta_via: joint angles, closest to the standing posture, that put the kicking
toe at P_d with posture R_d, keep the CoM over the shrunk support rectangle
(static balance), the flying sole above the floor and every joint within its
limits. thetadot_via: the least-norm joint rates giving a modest toe velocity
in the kick's direction. If no such pose exists the ball is out of reach, and
the error says how far the toe can reach.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from drakevia.errors import InputError, UnreachableError
from drakevia.model.humanoid import HumanoidModel
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.problem import Problem
from drakevia.planning.task import KickTask, rotation_error
from drakevia.trajectory.parameterisation import ViaPointParameterisation

__all__ = ["clearance_continuation", "given_guess", "impact_guess", "initial_guess", "reach_distance_m"]

GUESS_TOE_SPEED_M_S = 0.5


def _static_program(model: HumanoidModel, cons: GridConstraints, q_ref: np.ndarray) -> tuple[Any, np.ndarray]:
    from pydrake.solvers import MathematicalProgram

    cfg = model.config
    # Untyped: pydrake's stubs spell arrays ndarray[float64, ...] (a dtype where numpy has the shape).
    prog: Any = MathematicalProgram()
    q = prog.NewContinuousVariables(model.n, "q")
    prog.AddBoundingBoxConstraint(*model.position_limits_rad.T, q)
    rect = cons.zmp_rect
    prog.AddConstraint(lambda z: model.com(z)[:2], [rect.x_m[0], rect.y_m[0]], [rect.x_m[1], rect.y_m[1]],
                       q, description="CoM over the support sole")
    corners = np.array(cfg.kicking_rectangle.corners_m())
    prog.AddConstraint(lambda z: model.points_in_world(cfg.kicking_sole_frame, corners, z)[:, 2],
                       np.zeros(len(corners)), np.full(len(corners), np.inf), q,
                       description="sole above floor")
    prog.SetInitialGuess(q, q_ref)
    return prog, q


def _solve(prog: Any) -> Any:
    from pydrake.solvers import SnoptSolver, SolverOptions

    options = SolverOptions()
    options.SetOption(SnoptSolver.id(), "Major feasibility tolerance", 1e-10)
    options.SetOption(SnoptSolver.id(), "Major iterations limit", 300)
    return SnoptSolver().Solve(prog, None, options)


def reach_distance_m(model: HumanoidModel, cons: GridConstraints, task: KickTask, q_ref: np.ndarray) -> float:
    """Largest ball distance d (m) at which the toe can reach the contact point statically."""
    prog, q = _static_program(model, cons, q_ref)
    target = task.toe_position_m
    prog.AddConstraint(lambda z: model.frame_pose(task.toe_frame, z)[0][1:] - target[1:],
                       np.zeros(2), np.zeros(2), q)
    prog.AddConstraint(lambda z: rotation_error(model.frame_pose(task.toe_frame, z)[1], task.toe_rotation),
                       np.zeros(3), np.zeros(3), q)
    prog.AddCost(lambda z: -model.frame_pose(task.toe_frame, z)[0][0], q)
    result = _solve(prog)
    x_max = float(model.frame_pose(task.toe_frame, result.GetSolution(q))[0][0])
    if not result.is_success():
        return float("nan")
    return x_max - task.support_toe_x_m + (task.ball_centre_m[0] - task.toe_position_m[0])


def initial_guess(problem: Problem) -> np.ndarray:
    """X0 = [theta_via, thetadot_via] per via-point; raises UnreachableError if P_d, R_d cannot be met."""
    param = problem.param
    if not isinstance(param, ViaPointParameterisation):
        raise InputError("parameterisation", type(param).__name__,
                         "via-points (fit other bases to this guess)")
    q_imp, qd_imp = impact_guess(problem)
    x = np.zeros(param.n_x)
    spec, start = problem.spec, problem.start_q
    for i, t_i in enumerate(spec.via_times_s):
        if i == spec.impact_index:
            x[param.angle_slice(i)], x[param.velocity_slice(i)] = q_imp, qd_imp
        else:  # other via-points: on the straight blend between start, impact and end
            t_impact = spec.via_times_s[spec.impact_index]
            x[param.angle_slice(i)] = start + (q_imp - start) * min(t_i / t_impact, 1)
    return x


def impact_guess(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """(q, qdot) at the impact: the IK pose closest to the start, and a gentle toe velocity."""
    model, cons, task, spec = problem.model, problem.cons, problem.task, problem.spec
    start = problem.start_q
    prog, q = _static_program(model, cons, start)
    prog.AddConstraint(lambda z: model.frame_pose(task.toe_frame, z)[0] - task.toe_position_m,
                       np.zeros(3), np.zeros(3), q, description="toe position")
    prog.AddConstraint(lambda z: rotation_error(model.frame_pose(task.toe_frame, z)[1], task.toe_rotation),
                       np.zeros(3), np.zeros(3), q, description="toe posture")
    prog.AddQuadraticErrorCost(np.eye(model.n), start, q)
    result = _solve(prog)
    q_imp = result.GetSolution(q)
    p, rot = model.frame_pose(task.toe_frame, q_imp)
    miss = max(float(np.abs(p - task.toe_position_m).max()),
               float(np.abs(rotation_error(rot, task.toe_rotation)).max()))
    if not result.is_success() or miss > 1e-6:
        d = spec.ball.distance_m
        reach = reach_distance_m(model, cons, task, start)
        reach_text = (f"reach about {reach * 100:.1f} cm" if np.isfinite(reach)
                      else "no balanced pose reaches it")
        raise UnreachableError(
            f"ball at d = {d * 100:.1f} cm is out of reach of the kicking toe ({reach_text} for a ball "
            f"{spec.ball.height_m * 100:.1f} cm high and a foot angle of {spec.impact.foot_angle_deg:g} deg; "
            f"the best balanced pose misses by {miss * 1000:.1f} mm)")
    direction = np.array([1.0, 0.0, 0.0 if task.kind == "ground" else 0.25])
    jac = model.translational_jacobian(task.toe_frame, q_imp)
    qd_imp = np.linalg.pinv(jac) @ (GUESS_TOE_SPEED_M_S * direction / np.linalg.norm(direction))
    return q_imp, qd_imp


def given_guess(initial_x: Any) -> Callable[[Problem], np.ndarray]:
    """The guess stage of a warm start: X0 = ``initial_x`` (e.g. a neighbouring case's solution).

    The returned stage checks ``initial_x`` against the problem's layout of X, and that the
    ball is within reach (the inverse kinematics of :func:`impact_guess`, a few per cent of a
    plan), so that an out-of-reach ball fails as it does from the automatic guess.

    Raises:
        InputError: (when the stage runs) ``initial_x`` is not ``param.n_x`` finite numbers.
        UnreachableError: (when the stage runs) the toe cannot reach the contact pose.
    """
    try:
        x0 = np.array(initial_x, dtype=float)
    except (TypeError, ValueError):
        x0 = np.full(0, np.nan)

    def guess(problem: Problem) -> np.ndarray:
        n = problem.param.n_x
        if x0.shape != (n,) or not np.isfinite(x0).all():
            shown = f"{x0.size} numbers" + ("" if np.isfinite(x0).all() else ", not all finite")
            raise InputError("initial_x", shown, f"{n} finite numbers, X in this problem's layout "
                             f"({len(problem.spec.via_times_s)} via-points x (angles, rates))")
        impact_guess(problem)  # raises UnreachableError, naming the reach, for a ball out of reach
        return x0.copy()

    return guess


def clearance_continuation(spec: Any, model: Any, plan_fn: Callable[..., Any]) -> np.ndarray | None:
    """A start for ``spec`` from its own optimum without the floor clearance (a continuation in
    ``limits.foot_clearance_m``), or None when ``spec`` has none or that plan fails.

    Why: with the real foot, Table 1's 2-b (the ball at 8.5 cm, met 45 deg below its equator by
    the top of the 12 mm sole, the toe 1.8 mm above the floor) drew every automatic start
    (four toe velocities, the neighbours' optima) to one point, V = (1.369, 0, 0.137) m/s, whose
    landing corners stay 0.7-60 um inside the floor near tf while SNOPT reports the program
    infeasible; from the optimum without the clearance (whose sole already clears the floor but
    at lift-off, touch-down and around the impact) it converges in a few rounds (measured: 0.033 m).
    """
    if spec.limits.foot_clearance_m == 0.0:
        return None
    import dataclasses

    free = spec.replace(limits=dataclasses.replace(spec.limits, foot_clearance_m=0.0))
    first = plan_fn(free, model, raise_on_failure=False)
    return first.x() if first.success else None
