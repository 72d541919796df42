"""build_plan: a KickPlan from a solved problem (the last stage of the via-point pipelines)."""

from __future__ import annotations

import gc
import json
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.humanoid import zmp_from_wrench
from drakevia.planning.constraints import GridValues
from drakevia.planning.diagnosis import SNOPT_STATUS_SOLVERS, TRUSTED_SNOPT_INFO, solver_failure, solver_info
from drakevia.planning.results import EQUALITY_TOLERANCE, SCHEMA_VERSION, KickPlan
from drakevia.trajectory.parameterisation import ViaPointParameterisation

if TYPE_CHECKING:
    from drakevia.planning.problem import Problem
    from drakevia.planning.sip import SipResult

__all__ = ["ReplanInfo", "build_plan", "impact_summary"]


@dataclass(frozen=True)
class ReplanInfo:
    """What a re-plan adds to ``build_plan``: the plan it re-plans and what it asked for.

    Attributes:
        of: the original plan.
        scale: the impact velocity asked, as a factor of the original's.
        target_velocity_m_s: the toe velocity asked at the impact.
        free: the mask over X of the re-optimised entries.
    """

    of: KickPlan
    scale: float
    target_velocity_m_s: np.ndarray
    free: np.ndarray


def impact_summary(problem: Problem, x: np.ndarray, target: np.ndarray | None) -> dict[str, Any]:
    """The toe's pose and velocity at the impact of X against the task (a plan's ``impact``).

    ``target``: a re-plan's toe velocity (m/s); None for a plan, whose fixed velocity axes
    (along the kick heading) are then what ``velocity_error_m_s`` measures.
    """
    model, task = problem.model, problem.task
    q_imp, v_imp = problem.param.impact_state(x)
    p, rot = model.frame_pose(task.toe_frame, q_imp)
    _, vel = model.frame_velocity(task.toe_frame, q_imp, v_imp)
    rel = task.toe_rotation.T @ rot
    angle_deg = float(np.degrees(np.arccos(np.clip((np.trace(rel) - 1) / 2, -1, 1))))
    impact = {"position_m": p.tolist(), "rotation": rot.tolist(), "velocity_m_s": vel.tolist(),
              "target_position_m": task.toe_position_m.tolist(),
              "target_rotation": task.toe_rotation.tolist(),
              "position_error_m": float(np.linalg.norm(p - task.toe_position_m)),
              "rotation_error_deg": angle_deg}
    if target is None:
        impact["fixed_velocity_axes"] = list(task.fixed_velocity_axes)
        along_heading = task.heading.T @ vel
        impact["velocity_error_m_s"] = float(np.abs(along_heading[list(task.fixed_velocity_axes)]).max())
    else:
        impact["target_velocity_m_s"] = np.asarray(target).tolist()
        impact["velocity_error_m_s"] = float(np.abs(vel - target).max())
    return impact


def _impact_summary(problem: Problem, x: np.ndarray,
                    target: np.ndarray | None) -> tuple[dict[str, Any], float]:
    """The impact summary and the cost of X: Eq. 9's objective, or a re-plan's total jerk."""
    impact = impact_summary(problem, x, target)
    if target is None:
        return impact, float(problem.task.cost(problem.model, *problem.param.impact_state(x)))
    hess, lin = problem.param.jerk_quadratic()
    return impact, float(0.5 * x @ hess @ x + lin @ x)


@contextmanager
def _paused_gc() -> Iterator[None]:
    """No cyclic garbage collection within the block (restored after): thousands of fresh row lists set
    off the collector's passes over the whole heap, the Drake plants' objects included (a plan's 1 ms
    samples became lists in 7.8 ms with it, 2.4 ms without). Lists of floats hold no cycles."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _samples(problem: Problem, x: np.ndarray, checked: GridValues | None = None) -> dict[str, list]:
    """The motion on the verification grid, rounded to 1e-10 for the JSON (``checked``: the loop's
    own evaluation of that grid for this X, reused when it is one)."""
    spec, cons, model = problem.spec, problem.cons, problem.model
    t = np.linspace(0.0, spec.tf_s, int(round(spec.tf_s / spec.sip.verify_step_s)) + 1)
    same = checked is not None and checked.t_s.shape == t.shape and np.array_equal(checked.t_s, t)
    gv = checked if same and checked is not None else cons.evaluate(x, t, gradient=False)
    samples = {"t_s": t, "q_rad": gv.q_rad, "qd_rad_s": gv.qd_rad_s, "qdd_rad_s2": gv.qdd_rad_s2,
               "tau_nm": gv.values[:, :model.n], "zmp_m": zmp_from_wrench(gv.wrench),
               "com_m": BatchDynamics.of(model).com(gv.q_rad),
               "toe_position_m": gv.points_m[:, cons.n_height - 1],
               "ground_force_n": gv.wrench[:, 3:]}
    with _paused_gc():
        return {k: np.round(np.asarray(v), 10).tolist() for k, v in samples.items()}


def _limits_summary(problem: Problem) -> dict[str, Any]:
    spec, cons, model = problem.spec, problem.cons, problem.model
    cfg, rect = model.config, cons.zmp_rect
    return {"joint_rad": {j: model.position_limits_rad[k].tolist() for k, j in enumerate(model.joint_names)},
            "torque_nm": {j: [-cons.torque_limit_nm[k], cons.torque_limit_nm[k]]
                          for k, j in enumerate(model.joint_names)},
            "zmp_m": {"x": list(rect.x_m), "y": list(rect.y_m)},
            "support_sole_m": {"x": list(cfg.support_rectangle.x_m), "y": list(cfg.support_rectangle.y_m)},
            "zmp_margin_m": spec.limits.zmp_margin_m, "min_normal_force_n": cons.min_normal_force_n,
            "foot_height_min_m": spec.limits.foot_clearance_m,
            "leg_clearance_m": {pair.name: pair.min_gap_m for pair in cons.pairs}}


def _verdict(problem: Problem, result: SipResult, impact: dict[str, Any]) -> tuple[bool, list[str]]:
    """Success, and the notes that explain it."""
    spec, report = problem.spec, result.verification.report
    last, tol, criterion = result.outcomes[-1], spec.sip.tolerance, result.criterion
    notes = []
    if spec.sip.mode == "fixed":
        notes.append(f"fixed {spec.sip.fixed_step_s * 1000:g} ms grid: feasible on its points to "
                     f"{criterion:.1e}; between them the largest violation is "
                     f"{max(report.values()):.1e} (max_violation)")
    verified = bool(criterion <= tol and impact["position_error_m"] <= EQUALITY_TOLERANCE
                    and np.radians(impact["rotation_error_deg"]) <= EQUALITY_TOLERANCE
                    and impact["velocity_error_m_s"] <= EQUALITY_TOLERANCE)
    # Success: the solver converged (or ended at a point it could not improve, which is then
    # trusted only because it verifies; the note says so) AND every constraint verifies.
    cause, info = solver_failure(last.status, spec.solver.name), solver_info(last.status)
    trusted = cause is None or (spec.solver.name in SNOPT_STATUS_SOLVERS and info in TRUSTED_SNOPT_INFO)
    if cause is not None and trusted and verified:
        notes.append(f"the solver ended with {last.status} (it {cause} at its own tolerance 1e-9); the point "
                     f"is trusted because every constraint verifies within sip.tolerance = {tol:g} on the "
                     f"{spec.sip.verify_step_s * 1000:g} ms verification grid with refined maxima (largest "
                     f"violation {criterion:.1e}) and the impact equalities hold to {EQUALITY_TOLERANCE:g}")
    success = bool(trusted and verified)
    cert = result.certificate
    if cert is not None and not cert.proven:  # success needs the proof for all t (adaptive mode)
        from drakevia.certify.bound import SAMPLED_ONLY_FAMILIES

        failed = [f for f in cert.families if not f.proven]
        blocking = [f for f in failed if f.family not in SAMPLED_ONLY_FAMILIES]
        if blocking:
            unproven = [f"{f.family} (bound {f.bound:.2e} {f.unit})" for f in blocking]
            notes.append(f"not certified for all t: {', '.join(unproven)}")
            success = success and spec.sip.mode == "fixed"  # the fixed grid promises its points only
        else:
            notes.append("certified for all t except " + ", ".join(f.family for f in failed)
                         + ", which the certificate cannot enclose yet: those rows hold on the verification "
                           "grid with refined maxima only")
    return success, notes


def build_plan(problem: Problem, result: SipResult, wall_s: float,
               replan: ReplanInfo | None = None) -> KickPlan:
    """Assemble a KickPlan from a solved problem, sampling it on the verification grid.

    ``result.criterion`` is the SIP loop's own measure of feasibility: the continuous-time
    violation (adaptive) or the violation on the fixed grid's points (fixed);
    ``max_violation`` always reports the verification grid with refined maxima.
    """
    spec, model, param, task, x = problem.spec, problem.model, problem.param, problem.task, result.x
    assert isinstance(param, ViaPointParameterisation), "a KickPlan holds via-point parameters"
    cfg, outcomes = model.config, result.outcomes
    impact, cost = _impact_summary(problem, x, None if replan is None else replan.target_velocity_m_s)
    success, notes = _verdict(problem, result, impact)
    replan_dict = None
    if replan is not None:
        replan_dict = {"of": replan.of.experiment, "scale": replan.scale,
                       "original_velocity_m_s": list(replan.of.impact["velocity_m_s"]),
                       "free": "all" if replan.free.all() else "velocities"}
    return KickPlan(
        schema_version=SCHEMA_VERSION, experiment=spec.experiment, success=success, solver=spec.solver.name,
        status=outcomes[-1].status, solve_time_s=float(wall_s),
        iterations=int(sum(o.iterations for o in outcomes)),
        grid_points=int(result.grid_points), sip_rounds=int(result.rounds), sip_mode=spec.sip.mode,
        evaluations={"constraint": int(sum(o.constraint_evaluations for o in outcomes)),
                     "gradient": int(sum(o.gradient_evaluations for o in outcomes))},
        decision_variables=int(x.size if replan is None else np.count_nonzero(replan.free)),
        tf=spec.tf_s, t_via=list(spec.via_times_s), joint_names=list(model.joint_names),
        urdf=str(cfg.urdf), robot_config=str(cfg.source) if cfg.source else "",
        support_frame=cfg.support_sole_frame, toe_frame=task.toe_frame,
        held_joint_positions_rad=dict(cfg.held_joint_positions_rad),
        start_positions_rad=param.start_q.tolist(), end_positions_rad=param.end_q.tolist(),
        via_positions_rad=[x[param.angle_slice(k)].tolist() for k in range(param.m)],
        via_velocities_rad_s=[x[param.velocity_slice(k)].tolist() for k in range(param.m)],
        impact=impact, cost=cost, max_violation={k: float(v) for k, v in result.verification.report.items()},
        limits=_limits_summary(problem),
        ball={"centre_m": task.ball_centre_m.tolist(), "radius_m": task.ball_radius_m,
              **({} if task.contact_point_m is None else {
                  "contact_point_m": task.contact_point_m.tolist(),
                  "contact_normal": np.asarray(task.contact_normal).tolist()})},
        spec=json.loads(json.dumps(spec.to_dict())), replan=replan_dict,
        samples=_samples(problem, x, result.verification.evaluation), notes=notes,
        certificate=result.certificate)
