"""KickPlan: the result of plan()/replan(), as versioned JSON that can check itself.

Every frame shares one origin: the support sole's origin (under its ankle, on
the floor), x forward, y left, z up. Units are in the field names (SI).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia._io import atomic_write
from drakevia.errors import PlanningError, SchemaError
from drakevia.model.humanoid import zmp_from_wrench
from drakevia.trajectory.parameterisation import ViaPointParameterisation

if TYPE_CHECKING:
    from drakevia.planning.problem import Problem
    from drakevia.planning.sip import SipResult

__all__ = ["SCHEMA_VERSION", "KickPlan", "ReplanInfo", "build_plan", "resolve_robot_reference", "robot_reference"]

SCHEMA_VERSION = 1
EQUALITY_TOLERANCE = 1e-6  # m, sin(rad), m/s at the impact
SHIPPED = ("hoap3",)  # robot references that name a shipped robot


def _sha256(path: str | Path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def _is_shipped(config: str | Path) -> bool:
    from drakevia.model.config import default_robot_config_path

    try:
        return Path(config).resolve() == default_robot_config_path().resolve()
    except Exception:  # noqa: BLE001 - a missing shipped model is simply "not shipped"
        return False


def robot_reference(config: str, urdf: str, base_dir: Path) -> tuple[str, str, str | None]:
    """Portable (robot_config, urdf, sha256) of a plan saved in ``base_dir``: "hoap3" for the
    shipped robot, else paths relative to ``base_dir`` and the config file's SHA-256.

    TODO(robots): use ``drakevia.model.loading.robot_reference`` once it lands.
    """
    if not config or _is_shipped(config):
        return SHIPPED[0], SHIPPED[0], None
    rel = lambda p: os.path.relpath(Path(p).resolve(), base_dir) if p else p
    return rel(config), rel(urdf), _sha256(config)


def resolve_robot_reference(data: dict[str, Any], base_dir: Path) -> tuple[str, str]:
    """Absolute (robot_config, urdf) paths of a plan document's references (see ``robot_reference``).

    Plans written before portable references held absolute paths: when such a path no
    longer exists and names the shipped robot's file, the shipped robot is used.
    """
    from drakevia.model.config import RobotConfig, default_robot_config_path

    ref, urdf = data["robot_config"], data["urdf"]
    shipped = default_robot_config_path()
    if ref in SHIPPED or ref == "" or (Path(ref).is_absolute() and not Path(ref).is_file()
                                       and Path(ref).name == shipped.name):
        return str(shipped), str(RobotConfig.from_yaml(shipped).urdf)
    config = Path(ref) if Path(ref).is_absolute() else (base_dir / ref).resolve()
    if not config.is_file():
        raise SchemaError("robot_config", ref, f"the robot config the plan was made for, at {config} "
                          "(relative paths are read from the plan's folder)")
    digest = data.get("robot_sha256")
    if digest is not None and _sha256(config) != digest:
        raise SchemaError("robot_config", ref, f"the robot config the plan was made for (SHA-256 "
                          f"{digest[:12]}...); {config} has changed since")
    path = Path(urdf) if Path(urdf).is_absolute() else (base_dir / urdf).resolve()
    if not path.is_file():
        path = RobotConfig.from_yaml(config).urdf
    return str(config), str(path)


@dataclass(frozen=True)
class KickPlan:
    """A planned (or re-planned) kick; see the module docstring for the frame."""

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
    robot_sha256: str | None = None
    certificate: Any = None  # drakevia.certify.Certificate (proof for all t), or None when not certified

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
        """Write JSON atomically (a temporary file renamed into place: never a partial file).

        The robot is stored by a portable reference (see ``robot_reference``): the shipped
        robot's name, or paths relative to the plan's folder plus the config's SHA-256.
        """
        path = Path(path)
        doc = self.to_dict()
        base = path.resolve().parent
        doc["robot_config"], doc["urdf"], doc["robot_sha256"] = robot_reference(self.robot_config, self.urdf, base)
        doc["spec"] = {**doc["spec"], "robot": None if doc["robot_config"] in SHIPPED else doc["robot_config"]}
        return atomic_write(path, lambda fh: json.dump(doc, fh, separators=(",", ":"), allow_nan=False))

    @classmethod
    def load(cls, path: str | Path) -> KickPlan:
        """Read and validate a whole plan file (types, shapes, finite values, samples against X,
        the robot it names); relative robot references are read from the plan's folder."""
        from drakevia.planning.spec import read_document

        path = Path(path)
        data = read_document(path, "plan file", SchemaError, "KickPlan JSON")
        return cls.from_dict(data, base_dir=path.resolve().parent)

    @classmethod
    def from_dict(cls, data: dict[str, Any], base_dir: str | Path | None = None) -> KickPlan:
        """Validate a plan document (``SchemaError`` naming the field otherwise); robot
        references resolve against ``base_dir`` (default: the working directory)."""
        from drakevia.planning.plan_schema import validate_plan

        if not isinstance(data, dict):
            raise SchemaError("plan", type(data).__name__, "a JSON object with the KickPlan fields")
        version = data.get("schema_version")
        if version != SCHEMA_VERSION or isinstance(version, bool):
            raise SchemaError("schema_version", version, f"{SCHEMA_VERSION} (this drakevia's KickPlan format)")
        names = set(cls.__dataclass_fields__)
        required = {f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING}
        missing = sorted(required - set(data))
        if missing:
            raise SchemaError("plan", f"missing fields {missing}", "every KickPlan field")
        unknown = sorted(set(data) - names)
        if unknown:
            raise SchemaError("plan", f"unknown fields {unknown}", "only KickPlan fields")
        data = validate_plan(data)
        if data.get("certificate") is not None:
            from drakevia.certify.result import Certificate
            data = {**data, "certificate": Certificate.from_dict(data["certificate"])}
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        data["robot_config"], data["urdf"] = resolve_robot_reference(data, base)
        data["spec"] = {**data["spec"], "robot": None if _is_shipped(data["robot_config"]) else data["robot_config"]}
        plan = cls(**data)
        plan._check_robot()
        return plan

    def _check_robot(self) -> None:
        """The robot config must be the one the plan was made for: its joints and frames."""
        from drakevia.errors import DrakeviaError
        from drakevia.model.config import RobotConfig

        try:
            cfg = RobotConfig.from_yaml(self.robot_config)
        except DrakeviaError as exc:
            raise SchemaError("robot_config", self.robot_config, f"a loadable robot config ({exc})") from None
        if list(cfg.controlled_joints) != list(self.joint_names):
            raise SchemaError("joint_names", self.joint_names, f"the controlled joints of {cfg.name}, "
                              f"in order: {list(cfg.controlled_joints)}")
        if self.support_frame != cfg.support_sole_frame:
            raise SchemaError("support_frame", self.support_frame, f"{cfg.support_sole_frame!r} ({cfg.name})")

    # ----------------------------------------------------------------- check
    def check(self, verify_step_s: float = 1e-4, model=None) -> dict[str, float]:
        """Re-evaluate every constraint from X on a grid of ``verify_step_s`` (finer than the
        planner's) and the joint limits exactly; returns the largest violation per family."""
        from drakevia.model.loading import load_model
        from drakevia.planning.constraints import GridConstraints

        spec = self.kick_spec()
        model = model or load_model(spec.robot)
        cons = GridConstraints(model, self.parameterisation(), spec.limits, dynamics="drake")
        t = np.linspace(0.0, self.tf, round(self.tf / verify_step_s) + 1)
        return cons.verify(self.x(), t).report

    def failure_error(self, cons, viol: np.ndarray) -> PlanningError:
        """A PlanningError that leads with the blocking condition: the solver's reason when it did
        not converge, then every violation beyond its family's tolerance, most significant first
        (violation / tolerance), with its size, unit and the times it is violated."""
        tol = self.kick_spec().sip.tolerance
        items = _violation_items(cons, viol, np.asarray(self.samples["t_s"]), tol)
        if self.max_violation.get("joint_rad", 0) > tol:
            items.append((self.max_violation["joint_rad"] / tol,
                          f"joint limits exceeded by {self.max_violation['joint_rad']:.3g} rad"))
        names = {"position_error_m": ("toe position at impact off target by", "m", 1.0),
                 "rotation_error_deg": ("foot orientation at impact off target by", "deg", np.pi / 180),
                 "velocity_error_m_s": ("impact velocity off target by", "m/s", 1.0)}
        for key, (text, unit, si) in names.items():
            value = float(self.impact.get(key, 0.0))
            if value * si > EQUALITY_TOLERANCE:  # the task itself fails: these block the kick, so they lead
                items.append((np.inf, f"{text} {value:.3g} {unit} (tolerance {EQUALITY_TOLERANCE:g})"))
        if self.certificate is not None and not self.certificate.proven:  # the proof for all t failed
            items += [(max(f.bound / tol, 1.0), f"{f.family} not proven for all t: bound {f.bound:.3g} "
                       f"{f.unit} ({f.worst_row})") for f in self.certificate.families if not f.proven]
        items.sort(key=lambda it: -it[0])
        cause = solver_failure(self.status, self.solver)
        lines = [text for _, text in items[:8]]
        solver = f"the solver {cause} ({self.solver}: {self.status})" if cause else ""
        if lines:
            lead = lines.pop(0) + (f"; {solver}" if solver else "")
        elif solver:
            v = self.impact_velocity_m_s
            lead = (f"{solver}; its last point meets every constraint within tolerance {tol:g} but is no "
                    f"converged optimum (V = ({v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f}) m/s), so it is not trusted")
        else:
            lead = "no constraint is violated beyond its tolerance (an unexplained failure)"
        return PlanningError(f"planning {self.experiment or 'the kick'} failed: {lead}", self.max_violation, lines)


_SNOPT_INFO = {3: "could not reach the requested accuracy", 11: "found the linear constraints infeasible",
               12: "found the linear equalities infeasible", 13: "found no point meeting every constraint "
               "(nonlinear infeasibilities minimised)", 14: "found no point meeting every constraint "
               "(infeasibilities minimised)", 31: "reached its iteration limit", 32: "reached its major "
               "iteration limit (solver.max_iterations)", 33: "hit its superbasics limit",
               41: "could not improve the current point", 42: "met a singular basis",
               43: "could not satisfy the general constraints", 44: "met an ill-conditioned null-space basis"}
_RESULTS = {"kInfeasibleConstraints": "found no point meeting every constraint",
            "kIterationLimit": "reached its iteration limit (solver.max_iterations)",
            "kUnbounded": "found the problem unbounded", "kInfeasibleOrUnbounded": "found the problem "
            "infeasible or unbounded", "kSolverSpecificError": "stopped without converging",
            "kDualInfeasible": "found the dual infeasible"}
# SNOPT ends that leave a feasible, locally best point: trusted when every constraint verifies.
TRUSTED_SNOPT_INFO = (3, 41)


def _info(status: str) -> int | None:
    found = re.search(r"\(info (-?\d+)\)", status)
    return int(found.group(1)) if found else None


def solver_failure(status: str, solver: str = "snopt") -> str | None:
    """Why the solver did not converge, from its status text; None if it converged."""
    info = _info(status) if solver == "snopt" else None
    if status.startswith("kSolutionFound"):  # Drake maps SNOPT's info 3 (accuracy not reached) here too
        return _SNOPT_INFO[3] if info == 3 else None
    if info is not None and info in _SNOPT_INFO:
        return _SNOPT_INFO[info]
    return _RESULTS.get(status.split(" ")[0], f"ended with {status.split(' ')[0]}")


def _spans(t: np.ndarray, bad: np.ndarray, limit: int = 3) -> str:
    """The time intervals where ``bad`` holds, e.g. "0.512..0.560 s, 1.202 s"."""
    idx = np.nonzero(bad)[0]
    runs = np.split(idx, np.nonzero(np.diff(idx) > 1)[0] + 1) if len(idx) else []
    parts = [f"{t[r[0]]:.3f} s" if len(r) == 1 else f"{t[r[0]]:.3f}..{t[r[-1]]:.3f} s" for r in runs[:limit]]
    return ", ".join(parts) + (f" and {len(runs) - limit} more" if len(runs) > limit else "")


_UNITS = {"torque_nm": "N m", "zmp_m": "m", "normal_force_n": "N", "foot_height_m": "m", "leg_clearance_m": "m"}


def _violation_items(cons, viol: np.ndarray, t: np.ndarray, tol: float) -> list[tuple[float, str]]:
    """(significance, line) of every grid row violated beyond ``tol`` on the verification grid."""
    items = []
    if viol.ndim != 2 or viol.shape[0] != len(t):
        return items
    for col in range(viol.shape[1]):
        worst = float(viol[:, col].max())
        if worst <= tol:
            continue
        k = int(np.argmax(viol[:, col]))
        unit = _UNITS.get(cons.row_family[col], "")
        line = (f"{cons.row_names[col]} exceeded by {worst:.3g} {unit} at t = {t[k]:.3f} s "
                f"(beyond tolerance on {_spans(t, viol[:, col] > tol)})")
        items.append((worst / tol, line))
    return items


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
    verified = bool(criterion <= tol and impact["position_error_m"] <= EQUALITY_TOLERANCE
                    and np.radians(impact["rotation_error_deg"]) <= EQUALITY_TOLERANCE
                    and impact["velocity_error_m_s"] <= EQUALITY_TOLERANCE)
    # Success: the solver converged (or ended at a point it could not improve, which is then
    # trusted only because it verifies; the note says so) AND every constraint verifies.
    cause, info = solver_failure(last.status, spec.solver.name), _info(last.status)
    trusted = cause is None or (spec.solver.name == "snopt" and info in TRUSTED_SNOPT_INFO)
    if cause is not None and trusted and verified:
        notes.append(f"the solver ended with {last.status} (it {cause} at its own tolerance 1e-9); the point is "
                     f"trusted because every constraint verifies within sip.tolerance = {tol:g} on the "
                     f"{spec.sip.verify_step_s * 1000:g} ms verification grid with refined maxima (largest "
                     f"violation {criterion:.1e}) and the impact equalities hold to {EQUALITY_TOLERANCE:g}")
    success = bool(trusted and verified)
    cert = result.certificate
    if cert is not None and not cert.proven:  # success needs the proof for all t (adaptive mode)
        unproven = [f"{f.family} (bound {f.bound:.2e} {f.unit})" for f in cert.families if not f.proven]
        notes.append(f"not certified for all t: {', '.join(unproven)}")
        success = success and spec.sip.mode == "fixed"  # the fixed grid promises its points only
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
        spec=json.loads(json.dumps(spec.to_dict())), samples=_samples(problem, x), replan=replan_dict,
        notes=notes, certificate=result.certificate)
