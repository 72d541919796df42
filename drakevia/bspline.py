"""The B-spline parameterisation of the kick (the baseline of the paper's Discussion).

Each joint is a clamped B-spline of ``order`` (default 6, degree 5) with
``n_control`` control points and uniform interior knots on [0, tf] (s, rad).
The first three and last three control points are the standing start and end
angles, so q, qdot and qddot match the via-point trajectory's boundary
conditions (clamped knots: q(0) = c_0, qdot(0) ~ c_1 - c_0, qddot(0) ~ c_0, c_1,
c_2). The decision variables are the other N - 6 control points of every
joint, laid out X = [c_3 (n joints), c_4 (n), ..., c_{N-4} (n)] (rad).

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
from functools import cached_property
from typing import Any

import numpy as np

from ._polynomials import critical_points_unit, falling, horner
from .constraints import GridConstraints
from .errors import InputError
from .program import ViaPointProgram
from .robot import HumanoidModel
from .spec import KickSpec, LimitsSpec, SipSpec, SolverSpec
from .trajectory import Extrema, MinJerkBasis

__all__ = ["BsplineBasis", "BsplineConstraints", "BsplinePlan", "BsplineProgram", "SplineTrajectory",
           "fit_control_points", "peak_abs_jerk", "plan_bspline", "replan_bspline"]

FIXED_PER_END = 3  # control points fixed at each end: position, zero velocity, zero acceleration


@dataclass(frozen=True)
class BsplineBasis:
    """Clamped uniform B-spline basis on [0, tf] s.

    Attributes:
        tf: duration in s (> 0).
        n_control: number of control points N per joint (>= 7, so at least one is free).
        order: spline order k (degree k - 1), 4..6.
    """

    tf: float
    n_control: int = 10
    order: int = 6

    def __post_init__(self) -> None:
        if not (np.isfinite(self.tf) and self.tf > 0):
            raise InputError("tf_s", self.tf, "a finite duration > 0 s")
        if not (4 <= int(self.order) <= 6):
            raise InputError("order", self.order, "a spline order in 4..6 (degree 3..5)")
        if not (2 * FIXED_PER_END + 1 <= int(self.n_control) <= 60):
            raise InputError("control_points", self.n_control, "a number of control points in 7..60")
        object.__setattr__(self, "tf", float(self.tf))

    @property
    def n_free(self) -> int:
        """Free control points per joint, N - 6."""
        return self.n_control - 2 * FIXED_PER_END

    @cached_property
    def breaks(self) -> np.ndarray:
        """Distinct knots [0, ..., tf] (s): the span boundaries, (N - order + 2,)."""
        return np.linspace(0.0, self.tf, self.n_control - self.order + 2)

    @cached_property
    def knots(self) -> np.ndarray:
        """Full clamped knot vector (N + order,) in s."""
        k = self.order
        return np.concatenate([np.zeros(k - 1), self.breaks, np.full(k - 1, self.tf)])

    @cached_property
    def _seg(self) -> np.ndarray:
        """(S, order, N): local coefficients in x = (t - t_s)/h_s of every basis function on span s,
        by the Cox-de Boor recursion carried out on polynomials in x."""
        k, knots, n_spans = self.order, self.knots, len(self.breaks) - 1
        out = np.zeros((n_spans, k, self.n_control))
        for s in range(n_spans):
            ts, h, span = self.breaks[s], self.breaks[s + 1] - self.breaks[s], k - 1 + s
            basis = {span: np.array([1.0])}  # degree 0: only N_span is nonzero here
            for p in range(1, k):
                nxt = {}
                for i in range(span - p, span + 1):
                    poly = np.zeros(p + 1)
                    if i in basis and knots[i + p] > knots[i]:
                        lin = np.array([ts - knots[i], h]) / (knots[i + p] - knots[i])
                        poly[: p + 1] += np.convolve(lin, basis[i])
                    if i + 1 in basis and knots[i + p + 1] > knots[i + 1]:
                        lin = np.array([knots[i + p + 1] - ts, -h]) / (knots[i + p + 1] - knots[i + 1])
                        poly[: p + 1] += np.convolve(lin, basis[i + 1])
                    nxt[i] = poly
                basis = nxt
            for i, poly in basis.items():
                out[s, :, i] = poly
        out.setflags(write=False)
        return out

    def span_index(self, t: np.ndarray) -> np.ndarray:
        """Knot span holding each time (tf in the last), (K,)."""
        return np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, len(self.breaks) - 2)

    def maps(self, t: Any, derivative: int = 0) -> np.ndarray:
        """(K, N): row k applied to a joint's control points gives d^derivative q / dt^derivative at t[k]."""
        if not (0 <= int(derivative) < self.order):
            raise InputError("derivative", derivative, f"an integer in 0..{self.order - 1}")
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.tf)
        j = self.span_index(t)
        h = np.diff(self.breaks)[j][:, None]
        x = ((t - self.breaks[j]) / h[:, 0])[:, None]
        k = np.arange(self.order)[None, :]
        d = int(derivative)
        basis = falling(k, d) * x ** np.maximum(k - d, 0) / h ** d
        return np.einsum("Kk,Kkc->Kc", basis, self._seg[j])

    def jerk_gram(self) -> np.ndarray:
        """(N, N) G with 1/2 c' G c = Eq. A1 cost of one joint with control points c (exact Gauss-Legendre)."""
        nodes, weights = np.polynomial.legendre.leggauss(self.order)
        gram = np.zeros((self.n_control, self.n_control))
        for a, b in zip(self.breaks[:-1], self.breaks[1:]):
            w3 = self.maps((a + b) / 2 + (b - a) / 2 * nodes, 3)
            gram += (w3.T * (weights * (b - a) / 2)) @ w3
        return gram


@dataclass(frozen=True, eq=False)
class SplineTrajectory:
    """n joint B-splines sharing one basis; ``control`` is (n, N) in rad."""

    basis: BsplineBasis
    control: np.ndarray

    @property
    def tf(self) -> float:
        return self.basis.tf

    def value(self, t: Any, derivative: int = 0) -> np.ndarray:
        """(K, n) d^derivative q / dt^derivative (rad/s^derivative) at times t (s)."""
        return self.basis.maps(t, derivative) @ self.control.T

    def jerk_cost(self) -> np.ndarray:
        """Exact Eq. A1 cost 1/2 int q'''^2 dt per joint, (n,) rad^2/s^5."""
        return 0.5 * np.einsum("jc,cd,jd->j", self.control, self.basis.jerk_gram(), self.control)

    def extrema(self, derivative: int = 0) -> Extrema:
        """Exact min and max over [0, tf] of q^(derivative) per joint (span ends and interior critical points)."""
        k0 = self.basis.order
        d = int(derivative)
        if not (0 <= d <= k0 - 3):
            raise InputError("derivative", derivative, f"an integer in 0..{k0 - 3}")
        h = np.diff(self.basis.breaks)
        c = np.einsum("skc,nc->snk", self.basis._seg, self.control)  # (S, n, order) in x
        k = np.arange(k0 - d)
        p = c[..., d:] * falling(k + d, d) / h[:, None, None] ** d
        x = critical_points_unit(p[..., 1:] * k[1:])
        S, n = c.shape[:2]
        x = np.concatenate([np.zeros((S, n, 1)), np.ones((S, n, 1)), x], axis=-1)
        vals = horner(p, x).transpose(1, 0, 2).reshape(n, -1)
        times = (self.basis.breaks[:-1, None, None] + h[:, None, None] * x).transpose(1, 0, 2).reshape(n, -1)
        imax, imin, rows = vals.argmax(1), vals.argmin(1), np.arange(n)
        return Extrema(t_min_s=times[rows, imin], min=vals[rows, imin], t_max_s=times[rows, imax],
                       max=vals[rows, imax])

    def to_drake(self) -> Any:
        """The same spline as a ``pydrake.trajectories.BsplineTrajectory`` (n x 1 values)."""
        from pydrake.math import BsplineBasis as DrakeBasis
        from pydrake.trajectories import BsplineTrajectory

        basis = DrakeBasis(self.basis.order, list(self.basis.knots))
        return BsplineTrajectory(basis, [c.reshape(-1, 1) for c in self.control.T])


def peak_abs_jerk(trajectory: Any, breaks: np.ndarray) -> float:
    """Largest |q'''| (rad/s^3) over all joints and times of a trajectory whose jerk is quadratic
    between ``breaks`` (both parameterisations): exact vertex of the quadratic through 3 interior samples."""
    a, b = np.asarray(breaks[:-1]), np.asarray(breaks[1:])
    xs = np.array([0.25, 0.5, 0.75])
    t = (a[:, None] + (b - a)[:, None] * xs[None, :]).ravel()
    jerk = trajectory.value(t, 3).reshape(len(a), 3, -1)  # (S, 3, n)
    vander = np.vander(xs, 3, increasing=True)
    coef = np.einsum("ik,skn->sni", np.linalg.inv(vander), jerk)  # (S, n, 3) ascending in x
    vertex = np.clip(-coef[..., 1] / np.where(coef[..., 2] == 0, np.inf, 2 * coef[..., 2]), 0.0, 1.0)
    cand = np.stack([np.zeros_like(vertex), np.ones_like(vertex), vertex], axis=-1)
    return float(np.abs(horner(coef, cand)).max())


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


# ---------------------------------------------------------------------------------- planning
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

        from ._io import atomic_write_text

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
    from .errors import PlanningError
    from .sip import SipLoop
    from .results import EQUALITY_TOLERANCE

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
    from .planner import prepare_problem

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
    from .guess import initial_guess
    from .planner import plan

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
