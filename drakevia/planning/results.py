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
from drakevia.planning.diagnosis import solver_failure, violation_items
from drakevia.planning.plan_refs import resolve_robot_reference, robot_reference, shipped_name
from drakevia.trajectory.parameterisation import ViaPointParameterisation

if TYPE_CHECKING:
    from drakevia.model.humanoid import HumanoidModel
    from drakevia.planning.constraints import GridConstraints
    from drakevia.planning.spec import KickSpec
    from drakevia.trajectory.minjerk import ViaPointTrajectory

__all__ = ["EQUALITY_TOLERANCE", "SCHEMA_VERSION", "KickPlan"]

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
    certificate: Any = None  # drakevia.certify.Certificate (proof for all t), or None when not certified
    robot_sha256: str | None = None

    # ------------------------------------------------------------ accessors
    def kick_spec(self) -> KickSpec:
        """The spec this plan was made from."""
        from drakevia.planning.spec import KickSpec
        return KickSpec.from_dict(self.spec)

    def x(self) -> np.ndarray:
        """The via-point parameters X = [theta_1, thetadot_1, ...] (rad, rad/s)."""
        return np.concatenate([np.r_[q, v] for q, v in zip(self.via_positions_rad,
                                                             self.via_velocities_rad_s)])

    @property
    def impact_velocity_m_s(self) -> np.ndarray:
        """(3,) toe velocity at the impact, m/s."""
        return np.asarray(self.impact["velocity_m_s"])

    def trajectory(self) -> ViaPointTrajectory:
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
        """Every field as plain JSON-able data (``dataclasses.asdict``)."""
        return asdict(self)

    def save(self, path: str | Path) -> Path:
        """Write JSON atomically (a temporary file renamed into place: never a partial file).

        The robot is stored by a portable reference (see ``robot_reference``): the shipped
        robot's name, or paths relative to the plan's folder plus the config's SHA-256.
        """
        path = Path(path)
        doc = self.to_dict()
        base = path.resolve().parent
        doc["robot_config"], doc["urdf"], doc["robot_sha256"] = robot_reference(self.robot_config, self.urdf,
                                                                                 base)
        doc["spec"] = {**doc["spec"],
                       "robot": None if doc["robot_config"] == "hoap3" else doc["robot_config"]}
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
        # A plan's schema version names its class: 2 is a motion re-planned at t0 (planning.joined,
        # loaded with the planning package).
        later = next((c for c in cls.__subclasses__()
                      if c.SCHEMA == version and not isinstance(version, bool)), None)
        if later is not None:
            return later.from_dict(data, base_dir)
        if version != cls.SCHEMA or isinstance(version, bool):
            raise SchemaError("schema_version", version, f"{cls.SCHEMA} (this drakevia's KickPlan format)")
        names = set(cls.__dataclass_fields__)
        required = {f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING}
        missing = sorted(required - set(data))
        if missing:
            raise SchemaError("plan", f"missing fields {missing}", "every KickPlan field")
        unknown = sorted(set(data) - names)
        if unknown:
            from drakevia._coerce import did_you_mean

            raise SchemaError("plan", f"unknown fields {unknown}",
                              "only KickPlan fields" + did_you_mean(unknown[0], sorted(names)))
        data = validate_plan(data, cls.SCHEMA)
        if data.get("certificate") is not None:
            from drakevia.certify.result import Certificate

            data = {**data, "certificate": Certificate.from_dict(data["certificate"])}
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        data["robot_config"], data["urdf"] = resolve_robot_reference(data, base)
        shipped = shipped_name(data["robot_config"])
        data["spec"] = {**data["spec"],
                        "robot": None if shipped == "hoap3" else (shipped or data["robot_config"])}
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
            raise SchemaError("robot_config", Path(self.robot_config),
                              f"a loadable robot config ({exc})") from None
        if list(cfg.controlled_joints) != list(self.joint_names):
            pairs = enumerate(zip(cfg.controlled_joints, self.joint_names))
            shorter = min(len(cfg.controlled_joints), len(self.joint_names))
            first = next((i for i, (a, b) in pairs if a != b), shorter)
            joint = cfg.controlled_joints[first] if first < len(cfg.controlled_joints) else "no more joints"
            raise SchemaError("joint_names", self.joint_names, f"the {len(cfg.controlled_joints)} controlled "
                              f"joints of {cfg.name} in order (they differ first at [{first}]: {joint!r})")
        if self.support_frame != cfg.support_sole_frame:
            raise SchemaError("support_frame", self.support_frame, f"{cfg.support_sole_frame!r} ({cfg.name})")
        # simulate and show weld the held joints where the plan says: they must be the config's
        held, want = self.held_joint_positions_rad, cfg.held_joint_positions_rad
        bad = sorted(k for k in set(held) | set(want) if held.get(k) != want.get(k))
        if bad:
            raise SchemaError(f"held_joint_positions_rad.{bad[0]}", held.get(bad[0], "missing"),
                              f"{want[bad[0]]!r} rad, as {cfg.name}'s config holds it" if bad[0] in want
                              else f"no such held joint in {cfg.name}'s config")

    # ----------------------------------------------------------------- check
    def check(self, verify_step_s: float = 1e-4, model: HumanoidModel | None = None) -> dict[str, float]:
        """Re-evaluate every constraint from X on a grid of ``verify_step_s`` (finer than the
        planner's) and the joint limits exactly; returns the largest violation per family."""
        from drakevia.model.loading import load_model
        from drakevia.planning.ball_rows import ball_clearance
        from drakevia.planning.constraints import GridConstraints
        from drakevia.planning.task import KickTask

        spec = self.kick_spec()
        model = model or load_model(spec.robot)
        task = KickTask.from_spec(spec, model, np.asarray(self.start_positions_rad))
        cons = GridConstraints(model, self.parameterisation(), spec.limits, dynamics="drake",
                               ball=ball_clearance(spec, model, task))
        t = np.linspace(0.0, self.tf, round(self.tf / verify_step_s) + 1)
        return {**cons.verify(self.x(), t).report, **self.impact_record(model, cons.param, self.x())}

    def impact_record(self, model: HumanoidModel, param: Any, x: np.ndarray) -> dict[str, float]:
        """How far the recorded impact (``impact.position_m``, ``impact.velocity_m_s``) is from the
        kicking toe's position (m) and velocity (m/s) that X gives at the impact via-point: 0 up to
        rounding for a plan as saved; an edited record shows up here (``drakevia check`` then fails)."""
        toe = model.config.kicking_toe_frame
        q, v = param.impact_state(x)
        p, _ = model.frame_pose(toe, q)
        _, vel = model.frame_velocity(toe, q, v)
        return {"impact_record_m": float(np.abs(p - np.asarray(self.impact["position_m"])).max()),
                "impact_record_m_s": float(np.abs(vel - self.impact_velocity_m_s).max())}

    def failure_error(self, cons: GridConstraints, viol: np.ndarray) -> PlanningError:
        """A PlanningError that leads with the blocking condition: the solver's reason when it did
        not converge, then every violation beyond its family's tolerance, most significant first
        (violation / tolerance), with its size, unit and the times it is violated."""
        tol = self.kick_spec().sip.tolerance
        items = violation_items(cons, viol, np.asarray(self.samples["t_s"]), tol)
        if self.certificate is not None and not self.certificate.proven:  # the proof for all t failed
            items += [(max(f.bound / tol, 1.0), f"{f.family} not proven for all t: bound {f.bound:.3g} "
                       f"{f.unit} ({f.worst_row})") for f in self.certificate.families if not f.proven]
        if self.max_violation.get("joint_rad", 0) > tol:
            items.append((self.max_violation["joint_rad"] / tol,
                          f"joint limits exceeded by {self.max_violation['joint_rad']:.3g} rad"))
        if self.max_violation.get("joint_velocity_rad_s", 0) > tol:  # limits.joint_velocity
            worst_rate = self.max_violation["joint_velocity_rad_s"]
            items.append((worst_rate / tol, f"joint velocity limits exceeded by {worst_rate:.3g} rad/s"))
        names = {"position_error_m": ("toe position at impact off target by", "m", 1.0),
                 "rotation_error_deg": ("foot orientation at impact off target by", "deg", np.pi / 180),
                 "velocity_error_m_s": ("impact velocity off target by", "m/s", 1.0)}
        for key, (text, unit, si) in names.items():
            value = float(self.impact.get(key, 0.0))
            if value * si > EQUALITY_TOLERANCE:  # the task itself fails: these block the kick, so they lead
                items.append((np.inf, f"{text} {value:.3g} {unit} (tolerance {EQUALITY_TOLERANCE:g})"))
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
        budget = self._budget_spent()
        if budget and not cause:  # the loop was stopped short: that is the cause, the rows are its result
            lead = f"{budget}, with {lead}"
        return PlanningError(f"planning {self.experiment or 'the kick'} failed: {lead}", self.max_violation,
                             lines)

    def _budget_spent(self) -> str:
        """Why the semi-infinite loop stopped short, when its budget did ("" otherwise)."""
        spec = self.kick_spec()
        limit = spec.solver.time_limit_s
        if limit is not None and self.solve_time_s >= limit:
            return (f"the time budget solver.time_limit_s = {limit:g} s was spent ({self.sip_rounds} SIP "
                    f"round{'s' * (self.sip_rounds != 1)}, {self.solve_time_s:.2f} s)")
        if self.sip_rounds >= spec.sip.max_rounds:
            rounds = spec.sip.max_rounds
            return f"the SIP loop stopped at sip.max_rounds = {rounds} round{'s' * (rounds != 1)}"
        return ""
