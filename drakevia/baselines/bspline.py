"""The B-spline planning problem: Eq. 9 and the least-jerk re-plan over free control points.

The decision variables are the N - 6 control points of every joint that the
standing start and end do not fix (``bspline.FIXED_PER_END`` at each end),
laid out X = [c_3 (n joints), c_4 (n), ..., c_{N-4} (n)] (rad): the
:class:`~drakevia.trajectory.parameterisation.BsplineParameterisation`.

q^(d)(t) is linear in X, so the same ``GridConstraints`` (every constraint family,
the exact chain-rule Jacobians, the continuous-time verification), the same
``ViaPointProgram`` (its impact state is the spline's linear map at t_via) and the
same pipeline (``drakevia.planning.pipeline.run_pipeline``) plan it; only the
parameterisation and the result differ. A re-plan re-optimises every control point.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.errors import InputError, PlanningError
from drakevia.model.humanoid import HumanoidModel
from drakevia.planning.build import impact_summary
from drakevia.planning.pipeline import Pipeline, check_scale, run_pipeline
from drakevia.planning.problem import ParameterisationFactory, Problem, via_points
from drakevia.planning.program import ViaPointProgram
from drakevia.planning.sip import SipResult
from drakevia.planning.spec import KickSpec, SipSpec, SolverSpec
from drakevia.trajectory.bspline import (
    FIXED_PER_END,
    BsplineBasis,
    SplineTrajectory,
    peak_abs_jerk,
)
from drakevia.trajectory.parameterisation import (
    BsplineParameterisation,
    JointTrajectory,
)

if TYPE_CHECKING:
    from drakevia.planning.constraints import GridConstraints

__all__ = ["BsplinePlan", "b_splines", "fit_control_points", "plan_bspline", "replan_bspline"]


def b_splines(control_points: int, order: int = 6) -> ParameterisationFactory:
    """A parameterisation factory (``prepare_problem``): clamped B-splines with ``control_points``
    control points per joint, through the spec's impact time."""
    def factory(spec: KickSpec, start_q: np.ndarray, end_q: np.ndarray) -> BsplineParameterisation:
        basis = BsplineBasis(spec.tf_s, control_points, order)
        return BsplineParameterisation(basis, start_q, end_q, spec.via_times_s[spec.impact_index])
    return factory


@dataclass(frozen=True)
class BsplinePlan:
    """A B-spline kick plan or re-plan, with the effort, impact and violation fields of a KickPlan.

    ``control_points_rad`` is (n, N); ``objective`` is the maximised impact quantity (V_x in m/s for a
    ground kick, 2 V_x V_z / g in m for an air kick), ``cost`` the minimised one (-objective, or
    the total jerk of a re-plan), ``jerk_cost`` the exact Eq. A1 total (rad^2/s^5) and
    ``peak_jerk_rad_s3`` the largest |q'''| of any joint.
    """

    experiment: str | None
    success: bool
    status: str
    solve_time_s: float
    iterations: int
    sip_rounds: int
    grid_points: int
    evaluations: dict[str, int]
    decision_variables: int
    n_control: int
    order: int
    tf: float
    t_via: float
    joint_names: list[str]
    control_points_rad: list[list[float]]
    impact: dict[str, Any]
    objective: float
    cost: float
    jerk_cost: float
    peak_jerk_rad_s3: float
    max_violation: dict[str, float]
    spec: dict[str, Any]
    guess: str
    replan: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)

    def kick_spec(self) -> KickSpec:
        """The spec this plan was made from."""
        return KickSpec.from_dict(self.spec)

    @property
    def impact_velocity_m_s(self) -> np.ndarray:
        """(3,) toe velocity at the impact, m/s."""
        return np.asarray(self.impact["velocity_m_s"])

    def x(self) -> np.ndarray:
        """The free control points X (rad), ordered [c_3 (n), ..., c_{N-4} (n)]."""
        c = np.asarray(self.control_points_rad)
        return c[:, FIXED_PER_END:-FIXED_PER_END].T.reshape(-1).copy()

    def trajectory(self) -> SplineTrajectory:
        """The exact B-spline joint trajectories."""
        return SplineTrajectory(BsplineBasis(self.tf, self.n_control, self.order),
                                np.asarray(self.control_points_rad))

    def to_dict(self) -> dict[str, Any]:
        """Every field as plain JSON-able data (``dataclasses.asdict``)."""
        return asdict(self)

    def save(self, path: str | Path) -> Path:
        """Write the plan as JSON (parent folders created); returns the path."""
        from drakevia._io import atomic_write_text

        return atomic_write_text(path, json.dumps(self.to_dict(), separators=(",", ":"), allow_nan=False))

    def failure_error(self, cons: GridConstraints, viol: np.ndarray) -> PlanningError:
        """A PlanningError naming the violated families and the impact errors."""
        return PlanningError(f"B-spline planning of {self.experiment or 'the kick'} failed ({self.status})",
                             self.max_violation,
                             [f"impact {k} = {self.impact[k]:.3g}" for k in
                              ("position_error_m", "rotation_error_deg", "velocity_error_m_s")])


def fit_control_points(param: BsplineParameterisation, reference: JointTrajectory, t_via_s: float,
                       samples: int = 301) -> np.ndarray:
    """X of the spline closest in least squares (on ``samples`` times) to ``reference``, with q and
    qdot at t_via matched exactly where the free points allow (N - 6 >= 2)."""
    t = np.linspace(0.0, param.tf, samples)
    fixed, w = param.maps(t, 0)
    rhs = reference.value(t, 0) - fixed
    if param.p < 2:
        return np.linalg.lstsq(w, rhs, rcond=None)[0].reshape(-1)
    fq, wq, fv, wv = param.state_maps(t_via_s)
    tv = np.array([t_via_s])
    a = np.vstack([wq, wv])
    b = np.vstack([reference.value(tv, 0)[0] - fq, reference.value(tv, 1)[0] - fv])
    kkt = np.block([[w.T @ w, a.T], [a, np.zeros((2, 2))]])
    sol = np.linalg.lstsq(kkt, np.vstack([w.T @ rhs, b]), rcond=None)[0]
    return sol[: param.p].reshape(-1)


def _finisher(guess: str, target: np.ndarray | None, replan: dict[str, Any] | None) -> Any:
    """The pipeline's last stage for a B-spline run: a BsplinePlan."""
    from drakevia.planning.results import EQUALITY_TOLERANCE

    def finish(problem: Problem, result: SipResult, wall_s: float) -> BsplinePlan:
        spec, model, param, x = problem.spec, problem.model, problem.param, result.x
        assert isinstance(param, BsplineParameterisation)
        impact = impact_summary(problem, x, target)
        _, vel = model.frame_velocity(problem.task.toe_frame, *param.impact_state(x))
        traj = param.trajectory(x)
        objective = float(problem.task.objective(vel))
        total_jerk = float(traj.jerk_cost().sum())
        success = bool(result.criterion <= spec.sip.tolerance
                       and max(impact["position_error_m"], np.radians(impact["rotation_error_deg"]),
                               impact["velocity_error_m_s"]) <= EQUALITY_TOLERANCE)
        outcomes = result.outcomes
        return BsplinePlan(
            experiment=spec.experiment, success=success, status=outcomes[-1].status, solve_time_s=wall_s,
            iterations=int(sum(o.iterations for o in outcomes)), sip_rounds=int(result.rounds),
            grid_points=result.grid_points,
            evaluations={"constraint": int(sum(o.constraint_evaluations for o in outcomes)),
                         "gradient": int(sum(o.gradient_evaluations for o in outcomes))},
            decision_variables=int(param.n_x), n_control=param.basis.n_control, order=param.basis.order,
            tf=param.tf, t_via=float(param.impact_time_s), joint_names=list(model.joint_names),
            control_points_rad=param.conditions(x).tolist(), impact=impact, objective=objective,
            cost=-objective if target is None else total_jerk, jerk_cost=total_jerk,
            peak_jerk_rad_s3=peak_abs_jerk(traj, param.basis.breaks),
            max_violation={k: float(val) for k, val in result.verification.report.items()},
            spec=json.loads(json.dumps(spec.to_dict())), guess=guess, replan=replan)
    return finish


def plan_bspline(spec: KickSpec, control_points: int = 10, model: HumanoidModel | None = None,
                 guess: str | np.ndarray = "ik", order: int = 6,
                 raise_on_failure: bool = False) -> BsplinePlan:
    """Plan the kick of ``spec`` (Eq. 9's constraints and objective) over B-spline control points.

    ``guess``: "ik" fits the spline to the via-point planner's own initial guess (inverse kinematics
    of the impact pose, a cold start; the default), "viapoint" to the via-point plan of the same
    spec (a warm start; that plan's time is not counted), or a via-point X to fit. The fit is
    part of the timed call.
    """
    from drakevia.planning.guess import initial_guess
    from drakevia.planning.pipeline import plan

    if spec.impact_index != 0 or len(spec.via_times_s) != 1:
        raise InputError("via_times_s", list(spec.via_times_s),
                         "one via-point (the impact) for the B-spline planner")
    if isinstance(guess, str) and guess == "viapoint":
        x_via, label = plan(spec, model, raise_on_failure=False).x(), "viapoint"
    elif isinstance(guess, str) and guess == "ik":
        x_via, label = None, "ik"
    elif isinstance(guess, str):
        raise InputError("guess", guess, "'ik', 'viapoint' or a via-point X")
    else:
        x_via, label = np.asarray(guess, float), "given"

    def fit(problem: Problem) -> np.ndarray:
        assert isinstance(problem.param, BsplineParameterisation)
        vparam = via_points(spec, problem.start_q, problem.end_q)
        vproblem = Problem(spec, problem.model, vparam, problem.cons, problem.task)
        x = initial_guess(vproblem) if x_via is None else x_via
        return fit_control_points(problem.param, vparam.trajectory(x), vparam.impact_time_s)

    def program(problem: Problem, x0: np.ndarray) -> ViaPointProgram:
        return ViaPointProgram(problem.cons, problem.task, x0, np.ones(problem.param.n_x, bool))

    return run_pipeline(Pipeline(spec, fit, program, _finisher(label, None, None), model=model,
                                 parameterisation=b_splines(control_points, order),
                                 raise_on_failure=raise_on_failure))


def replan_bspline(original: BsplinePlan, scale: float = 0.5, model: HumanoidModel | None = None,
                   sip: SipSpec | None = None, solver: SolverSpec | None = None,
                   target_velocity_m_s: np.ndarray | None = None, name: str | None = None,
                   raise_on_failure: bool = False) -> BsplinePlan:
    """Re-plan a B-spline kick for ``scale`` x its impact velocity (or ``target_velocity_m_s``), with the
    least total jerk (Eq. A1), the toe pose held. Every control point is re-optimised (a B-spline
    coefficient has no velocity meaning); warm-started from the original control points."""
    scale = check_scale(scale)
    spec = original.kick_spec()
    spec = spec.replace(sip=sip or spec.sip, solver=solver or spec.solver,
                        experiment=name or (f"{spec.experiment}'" if spec.experiment else None))
    target = (scale * original.impact_velocity_m_s if target_velocity_m_s is None
              else np.asarray(target_velocity_m_s, float))
    x0 = original.x()

    def program(problem: Problem, x: np.ndarray) -> ViaPointProgram:
        return ViaPointProgram(problem.cons, problem.task, x, np.ones(problem.param.n_x, bool),
                               target_velocity_m_s=target)

    info = {"of": original.experiment, "scale": scale,
            "original_velocity_m_s": list(original.impact["velocity_m_s"]), "free": "all"}
    return run_pipeline(Pipeline(spec, lambda problem: x0, program, _finisher("original", target, info),
                                 model=model, parameterisation=b_splines(original.n_control, original.order),
                                 raise_on_failure=raise_on_failure))
