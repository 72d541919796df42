"""The B-spline planning problem: Eq. 9 and the least-jerk re-plan over free control points.

The decision variables are the N - 6 control points of every joint that the
standing start and end do not fix (``bspline.FIXED_PER_END`` at each end),
laid out X = [c_3 (n joints), c_4 (n), ..., c_{N-4} (n)] (rad).

q^(d)(t) is linear in X, so :class:`BsplineConstraints` (a ``GridConstraints``)
reuses every constraint family, the exact chain-rule Jacobians and the
continuous-time verification; joint extrema are exact per knot span.
:func:`plan_bspline` and :func:`replan_bspline` run the same adaptive SIP loop
(``sip.SipLoop``) on :class:`BsplineProgram`, whose impact state is the
spline's linear map at t_via; a re-plan must re-optimise every control point.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from drakevia.errors import InputError
from drakevia.model.humanoid import HumanoidModel
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.program import ViaPointProgram
from drakevia.planning.spec import KickSpec, LimitsSpec, SipSpec, SolverSpec
from drakevia.trajectory.bspline import (
    FIXED_PER_END,
    BsplineBasis,
    SplineTrajectory,
    peak_abs_jerk,
)
from drakevia.trajectory.minjerk import MinJerkBasis

__all__ = ["BsplineConstraints", "BsplinePlan", "BsplineProgram", "fit_control_points", "plan_bspline",
           "replan_bspline"]


class BsplineConstraints(GridConstraints):
    """``GridConstraints`` with X = the free control points (module docstring), every family unchanged."""

    def __init__(self, model: HumanoidModel, basis: BsplineBasis, start_q: np.ndarray, end_q: np.ndarray,
                 limits: LimitsSpec, dynamics: str = "fast") -> None:
        # The parent builds the rows and limits; its via-point basis is then replaced.
        super().__init__(model, MinJerkBasis(basis.tf, (0.5 * basis.tf,)), start_q, end_q, limits, dynamics)
        self.basis: BsplineBasis = basis  # type: ignore[assignment]
        self.m = basis.n_free
        self.n_x = self.n * self.m
        self.fixed_control = np.vstack([np.tile(start_q, (FIXED_PER_END, 1)), np.tile(end_q, (FIXED_PER_END, 1))])

    def _split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f = FIXED_PER_END
        fixed = w[:, :f] @ self.fixed_control[:f] + w[:, -f:] @ self.fixed_control[f:]
        return fixed, w[:, f:-f]

    def conditions(self, x: np.ndarray) -> np.ndarray:
        """(n, N) control points of every joint (rad) for parameters X."""
        f = FIXED_PER_END
        free = np.asarray(x, dtype=float).reshape(self.m, self.n)
        return np.vstack([self.fixed_control[:f], free, self.fixed_control[f:]]).T

    def trajectory(self, x: np.ndarray) -> SplineTrajectory:
        return SplineTrajectory(self.basis, self.conditions(x))

    def joint_maps(self, t: np.ndarray, derivative: int) -> tuple[np.ndarray, np.ndarray]:
        """q^(d)(t) = fixed (K, n) + W (K, m) @ X.reshape(m, n)."""
        return self._split(self.basis.maps(np.asarray(t, float), derivative))

    def joint_values(self, x: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        fixed, w = self.joint_maps(t, derivative)
        return fixed + w @ np.reshape(x, (self.m, self.n))

    def joint_rows(self, t: np.ndarray, joints: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles as A @ X + c; rows (k, j) for every joint, or one per (t[k], joints[k])."""
        fixed, w = self.joint_maps(np.asarray(t, float), 0)
        k_count, n = len(fixed), self.n
        if joints is None:
            a = np.zeros((k_count, n, self.m, n))
            idx = np.arange(n)
            a[:, idx, :, idx] = w[None]
            return a.reshape(k_count * n, self.n_x), fixed.reshape(-1)
        joints = np.asarray(joints, dtype=int)
        a = np.zeros((k_count, self.m, n))
        a[np.arange(k_count), :, joints] = w
        return a.reshape(k_count, self.n_x), fixed[np.arange(k_count), joints]

    def _chain(self, js: np.ndarray, t: np.ndarray) -> np.ndarray:
        n, k_count = self.n, len(t)
        out = np.zeros((k_count, js.shape[1], self.m, n))
        for d in range(3):
            _, w = self.joint_maps(t, d)
            out += np.einsum("krj,ki->krij", js[:, :, d * n:(d + 1) * n], w)
        return out.reshape(k_count, js.shape[1], self.n_x)

    def jerk_quadratic(self) -> tuple[np.ndarray, np.ndarray]:
        """Total Eq. A1 jerk as X'HX/2 + g'X + const (exact)."""
        f = FIXED_PER_END
        gram = self.basis.jerk_gram()
        free = np.arange(f, self.basis.n_control - f)
        fixed = np.r_[np.arange(f), np.arange(self.basis.n_control - f, self.basis.n_control)]
        hess = np.kron(gram[np.ix_(free, free)], np.eye(self.n))
        lin = (gram[np.ix_(free, fixed)] @ self.fixed_control).reshape(-1)
        return hess, lin

    def state_maps(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q_fixed (n,), Wq (m,), qd_fixed (n,), Wqd (m,)) at one time: the impact state's linear maps."""
        fq, wq = self.joint_maps(np.array([t_s]), 0)
        fv, wv = self.joint_maps(np.array([t_s]), 1)
        return fq[0], wq[0], fv[0], wv[0]


class BsplineProgram(ViaPointProgram):
    """``ViaPointProgram`` whose impact state q(t_via), qdot(t_via) is the B-spline's linear map of X."""

    def __init__(self, cons: BsplineConstraints, task: Any, x_ref: np.ndarray, t_via_s: float,
                 target_velocity_m_s: np.ndarray | None = None,
                 jerk_quadratic: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        # Every control point is free (the B-spline has no velocity-only subset).
        super().__init__(cons, task, x_ref, np.ones(cons.n_x, bool), 0, target_velocity_m_s, jerk_quadratic)
        self._maps = cons.state_maps(t_via_s)

    def _impact_state(self, x_free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = self._embed_ad(x_free) if x_free.dtype == object else self.full_x(x_free)
        fq, wq, fv, wv = self._maps
        ctrl = np.reshape(x, (self.cons.m, self.cons.n))
        return fq + wq @ ctrl, fv + wv @ ctrl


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
        return KickSpec.from_dict(self.spec)

    @property
    def impact_velocity_m_s(self) -> np.ndarray:
        return np.asarray(self.impact["velocity_m_s"])

    def x(self) -> np.ndarray:
        """The free control points X (rad), ordered [c_3 (n), ..., c_{N-4} (n)]."""
        c = np.asarray(self.control_points_rad)
        return c[:, FIXED_PER_END:-FIXED_PER_END].T.reshape(-1).copy()

    def trajectory(self) -> SplineTrajectory:
        return SplineTrajectory(BsplineBasis(self.tf, self.n_control, self.order), np.asarray(self.control_points_rad))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def save(self, path: Any) -> Any:
        """Write the plan as JSON (parent folders created); returns the path."""

        from drakevia._io import atomic_write_text

        return atomic_write_text(path, json.dumps(self.to_dict(), separators=(",", ":"), allow_nan=False))


def fit_control_points(cons: BsplineConstraints, reference: Any, t_via_s: float, samples: int = 301) -> np.ndarray:
    """X of the spline closest in least squares (on ``samples`` times) to ``reference`` (anything with
    ``value(t, d)``), with q and qdot at t_via matched exactly where the free points allow (N - 6 >= 2)."""
    t = np.linspace(0.0, cons.basis.tf, samples)
    fixed, w = cons.joint_maps(t, 0)
    rhs = reference.value(t, 0) - fixed
    if cons.m < 2:
        return np.linalg.lstsq(w, rhs, rcond=None)[0].reshape(-1)
    fq, wq, fv, wv = cons.state_maps(t_via_s)
    tv = np.array([t_via_s])
    a = np.vstack([wq, wv])
    b = np.vstack([reference.value(tv, 0)[0] - fq, reference.value(tv, 1)[0] - fv])
    kkt = np.block([[w.T @ w, a.T], [a, np.zeros((2, 2))]])
    sol = np.linalg.lstsq(kkt, np.vstack([w.T @ rhs, b]), rcond=None)[0]
    return sol[: cons.m].reshape(-1)


def _impact(model: HumanoidModel, task: Any, q: np.ndarray, v: np.ndarray,
            target: np.ndarray | None) -> dict[str, Any]:
    p, rot = model.frame_pose(task.toe_frame, q)
    _, vel = model.frame_velocity(task.toe_frame, q, v)
    rel = task.toe_rotation.T @ rot
    angle = float(np.degrees(np.arccos(np.clip((np.trace(rel) - 1) / 2, -1, 1))))
    out = {"position_m": p.tolist(), "velocity_m_s": vel.tolist(), "target_position_m": task.toe_position_m.tolist(),
           "position_error_m": float(np.linalg.norm(p - task.toe_position_m)), "rotation_error_deg": angle}
    if target is None:
        out["velocity_error_m_s"] = float(np.abs(vel[list(task.fixed_velocity_axes)]).max())
    else:
        out["target_velocity_m_s"] = np.asarray(target).tolist()
        out["velocity_error_m_s"] = float(np.abs(vel - target).max())
    return out


def _run(spec: KickSpec, model: HumanoidModel, task: Any, cons: BsplineConstraints, prog: BsplineProgram,
         x0: np.ndarray, wall: float, guess: str, target: np.ndarray | None,
         replan: dict[str, Any] | None, raise_on_failure: bool) -> BsplinePlan:
    from drakevia.errors import PlanningError
    from drakevia.planning.results import EQUALITY_TOLERANCE
    from drakevia.planning.sip import SipLoop

    sip = SipLoop(prog, cons, spec.sip, spec.solver)
    x, rounds, outcomes, ver, worst = sip.run(x0)
    t_via = spec.via_times_s[spec.impact_index]
    q, v = prog._impact_state(x)
    impact = _impact(model, task, q, v, target)
    _, vel = model.frame_velocity(task.toe_frame, q, v)
    traj = cons.trajectory(x)
    objective = float(task.objective(vel))
    total_jerk = float(traj.jerk_cost().sum())
    success = bool(worst <= spec.sip.tolerance
                   and max(impact["position_error_m"], np.radians(impact["rotation_error_deg"]),
                           impact["velocity_error_m_s"]) <= EQUALITY_TOLERANCE)
    result = BsplinePlan(
        experiment=spec.experiment, success=success, status=outcomes[-1].status,
        solve_time_s=time.perf_counter() - wall, iterations=int(sum(o.iterations for o in outcomes)),
        sip_rounds=int(rounds), grid_points=len(sip.grid),
        evaluations={"constraint": int(sum(o.constraint_evaluations for o in outcomes)),
                     "gradient": int(sum(o.gradient_evaluations for o in outcomes))},
        decision_variables=int(cons.n_x), n_control=cons.basis.n_control, order=cons.basis.order,
        tf=cons.basis.tf, t_via=float(t_via), joint_names=list(model.joint_names),
        control_points_rad=cons.conditions(x).tolist(), impact=impact, objective=objective,
        cost=-objective if target is None else total_jerk, jerk_cost=total_jerk,
        peak_jerk_rad_s3=peak_abs_jerk(traj, cons.basis.breaks),
        max_violation={k: float(val) for k, val in ver.report.items()},
        spec=json.loads(json.dumps(spec.to_dict())), guess=guess, replan=replan)
    if raise_on_failure and not success:
        raise PlanningError(f"B-spline planning of {spec.experiment or 'the kick'} failed ({result.status})",
                            result.max_violation, [f"impact {k} = {impact[k]:.3g}" for k in
                                                   ("position_error_m", "rotation_error_deg", "velocity_error_m_s")])
    return result


def _constraints(spec: KickSpec, model: HumanoidModel | None, control_points: int, order: int):
    from drakevia.planning.pipeline import prepare_problem

    model, vcons, task = prepare_problem(spec, model)
    basis = BsplineBasis(spec.tf_s, control_points, order)
    cons = BsplineConstraints(model, basis, vcons.boundary[:, 0], vcons.boundary[:, 3], spec.limits,
                              spec.solver.dynamics)
    return model, vcons, task, cons


def plan_bspline(spec: KickSpec, control_points: int = 10, model: HumanoidModel | None = None,
                 guess: str | np.ndarray = "ik", order: int = 6, raise_on_failure: bool = False) -> BsplinePlan:
    """Plan the kick of ``spec`` (Eq. 9's constraints and objective) over B-spline control points.

    ``guess``: "ik" fits the spline to the via-point planner's own initial guess (inverse kinematics
    of the impact pose, a cold start; the default), "viapoint" to the via-point plan of the same
    spec (a warm start; that plan's time is not counted), or a via-point X to fit. The fit is
    part of the timed call.
    """
    from drakevia.planning.guess import initial_guess
    from drakevia.planning.pipeline import plan

    if spec.impact_index != 0 or len(spec.via_times_s) != 1:
        raise InputError("via_times_s", list(spec.via_times_s), "one via-point (the impact) for the B-spline planner")
    if isinstance(guess, str) and guess == "viapoint":
        x_via, label = plan(spec, model, raise_on_failure=False).x(), "viapoint"
    elif isinstance(guess, str) and guess == "ik":
        x_via, label = None, "ik"
    elif isinstance(guess, str):
        raise InputError("guess", guess, "'ik', 'viapoint' or a via-point X")
    else:
        x_via, label = np.asarray(guess, float), "given"
    wall = time.perf_counter()
    model, vcons, task, cons = _constraints(spec, model, control_points, order)
    if x_via is None:
        x_via = initial_guess(model, vcons, task, spec)
    t_via = spec.via_times_s[0]
    x0 = fit_control_points(cons, vcons.trajectory(x_via), t_via)
    prog = BsplineProgram(cons, task, x0, t_via)
    return _run(spec, model, task, cons, prog, x0, wall, label, None, None, raise_on_failure)


def replan_bspline(original: BsplinePlan, scale: float = 0.5, model: HumanoidModel | None = None,
                   sip: SipSpec | None = None, solver: SolverSpec | None = None,
                   target_velocity_m_s: np.ndarray | None = None, name: str | None = None,
                   raise_on_failure: bool = False) -> BsplinePlan:
    """Re-plan a B-spline kick for ``scale`` x its impact velocity (or ``target_velocity_m_s``), with the
    least total jerk (Eq. A1), the toe pose held. Every control point is re-optimised (a B-spline
    coefficient has no velocity meaning); warm-started from the original control points."""
    if not (np.isfinite(scale) and 0.0 < scale <= 2.0):
        raise InputError("scale", scale, "a factor in (0, 2] of the original impact velocity")
    spec = original.kick_spec()
    spec = spec.replace(sip=sip or spec.sip, solver=solver or spec.solver,
                        experiment=name or (f"{spec.experiment}'" if spec.experiment else None))
    wall = time.perf_counter()
    model, _, task, cons = _constraints(spec, model, original.n_control, original.order)
    target = (scale * original.impact_velocity_m_s if target_velocity_m_s is None
              else np.asarray(target_velocity_m_s, float))
    x0 = original.x()
    prog = BsplineProgram(cons, task, x0, original.t_via, target_velocity_m_s=target,
                          jerk_quadratic=cons.jerk_quadratic())
    info = {"of": original.experiment, "scale": scale, "original_velocity_m_s": list(original.impact["velocity_m_s"]),
            "free": "all"}
    return _run(spec, model, task, cons, prog, x0, wall, "original", target, info, raise_on_failure)
