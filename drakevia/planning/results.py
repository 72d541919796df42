"""KickPlan: the result of plan()/replan(), as versioned JSON that can check itself.

Every frame shares one origin: the support sole's origin (under its ankle, on
the floor), x forward, y left, z up. Units are in the field names (SI).
"""

from __future__ import annotations

import json
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from drakevia._io import atomic_write
from drakevia.errors import PlanningError, SchemaError
from drakevia.model.humanoid import zmp_from_wrench
from drakevia.trajectory.parameterisation import ViaPointParameterisation

if TYPE_CHECKING:
    from drakevia.planning.problem import Problem
    from drakevia.planning.sip import SipResult

__all__ = ["SCHEMA_VERSION", "KickPlan", "ReplanInfo", "build_plan"]

SCHEMA_VERSION = 1
EQUALITY_TOLERANCE = 1e-6  # m, sin(rad), m/s at the impact


@dataclass(frozen=True)
class KickPlan:
    """A planned (or re-planned) kick; see the module docstring for the frame."""

    SCHEMA: ClassVar[int] = SCHEMA_VERSION  # a motion re-planned mid-kick is version 2 (planning.joined)
    schema_version: int
    experiment: str | None
    success: bool
    solver: str
    status: str
    solve_time_s: float
    iterations: int
    grid_points: int
    sip_rounds: int
    sip_mode: str
    evaluations: dict[str, int]
    decision_variables: int
    tf: float
    t_via: list[float]
    joint_names: list[str]
    urdf: str
    robot_config: str
    support_frame: str
    toe_frame: str
    held_joint_positions_rad: dict[str, float]
    start_positions_rad: list[float]
    end_positions_rad: list[float]
    via_positions_rad: list[list[float]]
    via_velocities_rad_s: list[list[float]]
    impact: dict[str, Any]
    cost: float
    max_violation: dict[str, float]
    limits: dict[str, Any]
    ball: dict[str, Any]
    spec: dict[str, Any]
    samples: dict[str, list]
    replan: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)

    # ------------------------------------------------------------ accessors
    def kick_spec(self):
        from drakevia.planning.spec import KickSpec
        return KickSpec.from_dict(self.spec)

    def x(self) -> np.ndarray:
        """The via-point parameters X = [theta_1, thetadot_1, ...] (rad, rad/s)."""
        return np.concatenate([np.r_[q, v] for q, v in zip(self.via_positions_rad, self.via_velocities_rad_s)])

    @property
    def impact_velocity_m_s(self) -> np.ndarray:
        return np.asarray(self.impact["velocity_m_s"])

    def trajectory(self):
        """The exact minimum-jerk joint trajectories (a ViaPointTrajectory)."""
        from drakevia.trajectory.minjerk import (
            MinJerkBasis,
            ViaPointTrajectory,
            condition_vector,
        )

        basis = MinJerkBasis(self.tf, tuple(self.t_via))
        return ViaPointTrajectory(basis, condition_vector(
            basis, self.start_positions_rad, self.end_positions_rad,
            np.array(self.via_positions_rad), np.array(self.via_velocities_rad_s)))

    def parameterisation(self) -> ViaPointParameterisation:
        """The via-point parameterisation that X lives in (this plan's times and boundary postures)."""
        return ViaPointParameterisation(self.trajectory().basis, np.array(self.start_positions_rad),
                                        np.array(self.end_positions_rad), self.kick_spec().impact_index)

    # ------------------------------------------------------------------- I/O
    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def save(self, path: str | Path) -> Path:
        """Write JSON atomically (a temporary file renamed into place: never a partial file)."""
        return atomic_write(path, lambda fh: json.dump(self.to_dict(), fh, separators=(",", ":"),
                                                       allow_nan=False))

    @classmethod
    def load(cls, path: str | Path) -> "KickPlan":
        path = Path(path)
        if not path.is_file():
            raise SchemaError("plan file", str(path), "an existing KickPlan JSON file")
        try:
            data = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise SchemaError("plan file", str(path), f"valid JSON ({exc})") from None
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "KickPlan":
        if not isinstance(data, dict):
            raise SchemaError("plan", type(data).__name__, "a JSON object")
        version = data.get("schema_version")
        if cls is KickPlan and version == 2:  # re-planned from the state at t0: two pieces
            from drakevia.planning.joined import JoinedKickPlan
            return JoinedKickPlan.from_dict(data)
        if version != cls.SCHEMA:
            raise SchemaError("schema_version", version, f"{cls.SCHEMA} (this drakevia's KickPlan format)")
        names = set(cls.__dataclass_fields__)
        required = {f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING}
        missing = sorted(required - set(data))
        if missing:
            raise SchemaError("plan", f"missing fields {missing}", "every KickPlan field")
        unknown = sorted(set(data) - names)
        if unknown:
            raise SchemaError("plan", f"unknown fields {unknown}", "only KickPlan fields")
        return cls(**data)

    # ----------------------------------------------------------------- check
    def check(self, verify_step_s: float = 1e-4, model=None) -> dict[str, float]:
        """Re-evaluate every constraint from X on a grid of ``verify_step_s`` (finer than the
        planner's) and the joint limits exactly; returns the largest violation per family."""
        from drakevia.model.loading import load_model
        from drakevia.planning.constraints import GridConstraints

        spec = self.kick_spec()
        model = model or load_model(spec.robot)
        cons = GridConstraints(model, self.parameterisation(), spec.limits, dynamics="drake")
        t = np.linspace(0.0, self.tf, int(round(self.tf / verify_step_s)) + 1)
        return cons.verify(self.x(), t).report

    def failure_error(self, cons, viol: np.ndarray) -> PlanningError:
        """A PlanningError naming what is violated, by how much and when (verification grid)."""
        details = []
        t = np.asarray(self.samples["t_s"])
        for col in np.argsort(viol.max(axis=0))[::-1][:6]:
            if viol[:, col].max() <= 0:
                break
            k = int(np.argmax(viol[:, col]))
            bad = t[viol[:, col] > 0]
            details.append(f"{cons.row_names[col]}: exceeded by {viol[k, col]:.3g} at t = {t[k]:.3f} s "
                           f"(violated on {bad.min():.3f}..{bad.max():.3f} s)")
        if self.max_violation.get("joint_rad", 0) > 0:
            details.append(f"joint limits: exceeded by {self.max_violation['joint_rad']:.3g} rad")
        for key in ("position_error_m", "rotation_error_deg", "velocity_error_m_s"):
            if key in self.impact and self.impact[key] > EQUALITY_TOLERANCE:
                details.append(f"impact {key} = {self.impact[key]:.3g}")
        worst = {k: v for k, v in self.max_violation.items() if v > 0}
        return PlanningError(f"planning {self.experiment or 'the kick'} failed ({self.solver}: {self.status}); "
                             f"largest violations {worst}", self.max_violation, details)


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


def _impact_summary(problem: Problem, x: np.ndarray, target: np.ndarray | None) -> tuple[dict[str, Any], float]:
    """The toe's pose and velocity at the impact against the task, and the cost of X."""
    model, task = problem.model, problem.task
    q_imp, v_imp = problem.param.impact_state(x)
    p, rot = model.frame_pose(task.toe_frame, q_imp)
    _, vel = model.frame_velocity(task.toe_frame, q_imp, v_imp)
    rel = task.toe_rotation.T @ rot
    angle_deg = float(np.degrees(np.arccos(np.clip((np.trace(rel) - 1) / 2, -1, 1))))
    impact = {"position_m": p.tolist(), "rotation": rot.tolist(), "velocity_m_s": vel.tolist(),
              "target_position_m": task.toe_position_m.tolist(), "target_rotation": task.toe_rotation.tolist(),
              "position_error_m": float(np.linalg.norm(p - task.toe_position_m)), "rotation_error_deg": angle_deg}
    if target is None:
        impact["fixed_velocity_axes"] = list(task.fixed_velocity_axes)
        impact["velocity_error_m_s"] = float(np.abs(vel[list(task.fixed_velocity_axes)]).max())
        return impact, float(task.cost(model, q_imp, v_imp))
    impact["target_velocity_m_s"] = np.asarray(target).tolist()
    impact["velocity_error_m_s"] = float(np.abs(vel - target).max())
    hess, lin = problem.param.jerk_quadratic()
    return impact, float(0.5 * x @ hess @ x + lin @ x)


def _samples(problem: Problem, x: np.ndarray) -> dict[str, list]:
    """The motion on the verification grid, rounded to 1e-10 for the JSON."""
    spec, cons, model = problem.spec, problem.cons, problem.model
    t = np.linspace(0.0, spec.tf_s, int(round(spec.tf_s / spec.sip.verify_step_s)) + 1)
    gv = cons.evaluate(x, t, gradient=False)
    samples = {"t_s": t, "q_rad": gv.q_rad, "qd_rad_s": gv.qd_rad_s, "qdd_rad_s2": gv.qdd_rad_s2,
               "tau_nm": gv.values[:, :model.n], "zmp_m": zmp_from_wrench(gv.wrench),
               "com_m": model.com(gv.q_rad), "toe_position_m": gv.points_m[:, cons.n_height - 1],
               "ground_force_n": gv.wrench[:, 3:]}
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
        notes.append(f"fixed {spec.sip.fixed_step_s * 1000:g} ms grid: feasible on its points to {criterion:.1e}; "
                     f"between them the largest violation is {max(report.values()):.1e} (max_violation)")
    if not last.success and criterion <= tol:
        notes.append(f"the solver ended with {last.status} at its own tolerance (1e-9), but the point "
                     f"verifies within sip.tolerance = {tol:g}: largest violation {criterion:.1e}")
    success = bool(criterion <= tol and impact["position_error_m"] <= EQUALITY_TOLERANCE
                   and np.radians(impact["rotation_error_deg"]) <= EQUALITY_TOLERANCE
                   and impact["velocity_error_m_s"] <= EQUALITY_TOLERANCE)
    return success, notes


def build_plan(problem: Problem, result: SipResult, wall_s: float, replan: ReplanInfo | None = None) -> KickPlan:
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
        status=outcomes[-1].status, solve_time_s=float(wall_s), iterations=int(sum(o.iterations for o in outcomes)),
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
        ball={"centre_m": task.ball_centre_m.tolist(), "radius_m": task.ball_radius_m},
        spec=json.loads(json.dumps(spec.to_dict())), samples=_samples(problem, x), replan=replan_dict, notes=notes)
