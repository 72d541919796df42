"""The peer a Drake user would pick: ``KinematicTrajectoryOptimization`` on the same kick.

Set up as a Drake user would (pydrake.planning.KinematicTrajectoryOptimization):

- the joint trajectories are one B-spline (Drake's clamped uniform knots, ``order``,
  ``control_points``) over the fixed duration tf (``AddDurationConstraint(tf, tf)``);
- the start and end postures, at rest (zero velocity and acceleration), by
  ``AddPathPositionConstraint`` / ``AddPathVelocityConstraint`` /
  ``AddPathAccelerationConstraint`` at s = 0 and 1;
- the joint limits by ``AddPositionBounds``, which hold for all t (the convex hull of
  the control points). Eq. 9 has no velocity or acceleration limits, so none are added;
- torque, ZMP, normal-force, foot-height and leg-clearance limits, which KTO cannot
  take for all t, at sampled normalised times (``sample_step_s``, the paper's 5 ms by
  default). They are one vector constraint evaluated by drakevia's vectorised
  Newton-Euler with its exact Jacobian, so that the comparison is about the formulation
  and not the evaluator (per-sample AutoDiff constraints take minutes; see
  docs/benchmarks.md);
- the toe conditions at t_via (pose, fixed velocity axes, forward) and Eq. 9's
  objective, the same functions as drakevia's program;
- SNOPT, from a fit of the control points to drakevia's own initial guess.

``plan_kto`` then measures what the samples miss: every limit on a 0.1 ms grid.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from drakevia.model.eigen import eigen
from drakevia.model.humanoid import GRAVITY_M_S2, HumanoidModel
from drakevia.planning.spec import KickSpec
from drakevia.trajectory.parameterisation import LinearParameterisation

__all__ = ["KtoResult", "kto_row", "plan_kto"]

CHECK_STEP_S = 1e-4


@dataclass(frozen=True)
class KtoResult:
    """A KTO plan of one kick and its check between the samples.

    Attributes:
        case: the experiment name.
        success: SNOPT's word.
        status: SNOPT's result and info code.
        wall_s: wall time of the whole call (set-up, guess and solve; not the check).
        velocity_m_s: toe velocity at t_via.
        objective: Eq. 9's objective (V_x in m/s, or 2 V_x V_z / g in m).
        sample_violation: largest violation on the constraint samples (each family's unit).
        violation: per family, the largest violation on the 0.1 ms grid.
        decision_variables: control-point entries (and the fixed duration).
        gradient_evaluations: evaluations of the sampled rows with the Jacobian.
    """

    case: str
    success: bool
    status: str
    wall_s: float
    velocity_m_s: np.ndarray
    objective: float
    sample_violation: float
    violation: dict[str, float] = field(default_factory=dict)
    decision_variables: int = 0
    gradient_evaluations: int = 0
    jerk: float = float("nan")
    peak_jerk: float = float("nan")

    @property
    def worst(self) -> tuple[str, float]:
        """(family, value) of the largest violation between the samples."""
        family = max(self.violation, key=self.violation.__getitem__)
        return family, self.violation[family]


class _SplineMaps(LinearParameterisation):
    """Drake's B-spline as a drakevia linear parameterisation: X = the control points, one
    per block of n (column-major ``control_points()``), times in s over [0, tf]."""

    def __init__(self, basis: Any, n: int, tf: float, start_q: np.ndarray, end_q: np.ndarray,
                 impact_time_s: float) -> None:
        from pydrake.trajectories import BsplineTrajectory

        self.n, self.p, self.tf = n, basis.num_basis_functions(), tf
        self.start_q, self.end_q, self.impact_time_s = start_q, end_q, impact_time_s
        unit = BsplineTrajectory(basis, [np.eye(self.p)[:, [i]] for i in range(self.p)])  # type: ignore[misc]
        self._curves = [unit] + [unit.MakeDerivative(d) for d in (1, 2, 3)]

    def maps(self, t: np.ndarray, derivative: int) -> tuple[np.ndarray, np.ndarray]:
        s = np.clip(np.asarray(t, float) / self.tf, 0.0, 1.0)
        w = np.array([self._curves[derivative].value(si)[:, 0] for si in s]) / self.tf ** derivative
        return np.zeros((len(s), self.n)), w.reshape(len(s), self.p)


def _fit_guess(maps: _SplineMaps, q_of_t: Any) -> np.ndarray:
    """Control points (flat X) of the least-squares fit to q_of_t on 200 times."""
    t = np.linspace(0.0, maps.tf, 200)
    _, w = maps.maps(t, 0)
    ctrl, *_ = np.linalg.lstsq(w, q_of_t(t), rcond=None)
    return ctrl.reshape(-1)


def _add_samples(prog: Any, z: Any, cons: Any, t: np.ndarray, counts: dict[str, int]) -> None:
    """Every nonlinear family at the sample times, one vector constraint with its exact Jacobian."""
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    def rows(x: np.ndarray) -> np.ndarray:
        if x.dtype == object:
            counts["gradient"] += 1
            gv = cons.evaluate(ExtractValue(x).ravel(), t, gradient=True)
            jac = gv.jacobians.reshape(-1, cons.n_x)
            return InitializeAutoDiff(gv.values.ravel(), jac @ ExtractGradient(x)).ravel()
        return cons.evaluate(x, t, gradient=False).values.ravel()

    k = len(t)
    prog.AddConstraint(rows, np.tile(cons.lb, k), np.tile(cons.ub, k), z).evaluator().set_description(
        "sampled torque, ZMP, force, height, clearance")


def _add_impact(prog: Any, z: Any, maps: _SplineMaps, model: HumanoidModel, task: Any) -> None:
    """The toe conditions at t_via and Eq. 9's objective, on the spline's state there."""
    fq, wq, fv, wv = maps.state_maps(maps.impact_time_s)

    def state(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ctrl = np.reshape(x, (maps.p, maps.n))
        return fq + wq @ ctrl, fv + wv @ ctrl

    size = 6 + len(task.fixed_velocity_axes)
    prog.AddConstraint(lambda x: task.residual(model, *state(x)), np.zeros(size), np.zeros(size), z,
                       description="impact pose and velocity")
    axes = list(task.forward_axes)
    prog.AddConstraint(lambda x: model.frame_velocity(task.toe_frame, *state(x))[1][axes],
                       np.zeros(len(axes)), np.full(len(axes), np.inf), z, description="kick forward")
    prog.AddCost(lambda x: task.cost(model, *state(x)), z, description="impact objective")


def _jerk(maps: _SplineMaps, x: np.ndarray) -> tuple[float, float]:
    """(total jerk, the integral over [0, tf] of the squared jerk summed over joints; peak |jerk|)."""
    t = np.linspace(0.0, maps.tf, 3001)
    _, w = maps.maps(t, 3)
    jerk = w @ np.reshape(x, (maps.p, maps.n))
    sq = (jerk ** 2).sum(axis=1)
    return float(np.sum(0.5 * (sq[1:] + sq[:-1]) * np.diff(t))), float(np.abs(jerk).max())


def _check(cons: Any, x: np.ndarray, tf: float) -> dict[str, float]:
    """Largest violation per family on a 0.1 ms grid (joint limits included)."""
    t = np.linspace(0.0, tf, round(tf / CHECK_STEP_S) + 1)
    out = {"joint_rad": 0.0}
    for chunk in np.array_split(t, max(len(t) // 2000, 1)):
        values = cons.evaluate(x, chunk, gradient=False).values
        for name, v in cons.family_max(values).items():
            out[name] = max(out.get(name, 0.0), v)
        q = cons.joint_values(x, chunk)
        lo, hi = cons.model.position_limits_rad.T
        out["joint_rad"] = max(out["joint_rad"], float(np.maximum(np.maximum(lo - q, q - hi), 0).max()))
    return out


def plan_kto(spec: KickSpec, model: HumanoidModel | None = None, control_points: int = 10, order: int = 4,
             sample_step_s: float = 0.005) -> KtoResult:
    """Plan ``spec`` with Drake's KinematicTrajectoryOptimization (see the module docstring)."""
    from pydrake.planning import KinematicTrajectoryOptimization
    from pydrake.solvers import SnoptSolver, SolverOptions

    from drakevia.planning.constraints import GridConstraints
    from drakevia.planning.guess import initial_guess
    from drakevia.planning.problem import prepare_problem

    start_wall = time.perf_counter()
    problem = prepare_problem(spec, model)
    model, n, tf = problem.model, problem.model.n, problem.param.tf
    kto = KinematicTrajectoryOptimization(n, control_points, order, tf)
    maps = _SplineMaps(kto.basis(), n, tf, problem.start_q, problem.end_q, problem.param.impact_time_s)
    # Only the maps-based evaluation is used (evaluate, joint_values, slack), never verify(), which
    # would need the exact trajectory object of the protocol: the check is _check's dense grid.
    cons = GridConstraints(model, cast(Any, maps), spec.limits, spec.solver.dynamics)
    prog = kto.get_mutable_prog()
    z = kto.control_points().reshape(-1, order="F")  # X[i * n + j] = control point i, joint j
    zero = np.zeros(n)
    kto.AddDurationConstraint(tf, tf)
    kto.AddPositionBounds(*model.position_limits_rad.T)
    for s, q in ((0.0, problem.start_q), (1.0, problem.end_q)):
        kto.AddPathPositionConstraint(eigen(q), eigen(q), s)
        kto.AddPathVelocityConstraint(eigen(zero), eigen(zero), s)
        kto.AddPathAccelerationConstraint(eigen(zero), eigen(zero), s)
    counts = {"gradient": 0}
    count = max(round(tf / sample_step_s), 1)
    _add_samples(prog, z, cons, np.linspace(0.0, tf, count + 1)[1:-1], counts)
    _add_impact(prog, z, maps, model, problem.task)
    x0 = initial_guess(problem)
    guess = _fit_guess(maps, lambda t: problem.cons.joint_values(x0, t))
    prog.SetInitialGuess(z, eigen(guess))
    prog.SetInitialGuess(kto.duration(), tf)
    options = SolverOptions()
    settings = {"Major feasibility tolerance": 1e-6, "Major optimality tolerance": 1e-6,
                "Major iterations limit": spec.solver.max_iterations, "Iterations limit": 100000}
    for key, value in settings.items():
        options.SetOption(SnoptSolver.id(), key, value)
    result = SnoptSolver().Solve(prog, None, options)
    wall = time.perf_counter() - start_wall
    x = np.asarray(result.GetSolution(z), float)
    q, v = maps.impact_state(x)
    vel = model.frame_velocity(problem.task.toe_frame, q, v)[1]
    objective = float(vel[0] if problem.task.kind == "ground" else 2 * vel[0] * vel[2] / GRAVITY_M_S2)
    samples = np.linspace(0.0, tf, count + 1)[1:-1]
    sample_violation = float(cons.violation(cons.evaluate(x, samples, gradient=False).values).max())
    info = getattr(result.get_solver_details(), "info", "")
    return KtoResult(spec.experiment or "custom", bool(result.is_success()),
                     f"{result.get_solution_result().name} (info {info})", wall, np.asarray(vel, float),
                     objective, sample_violation, _check(cons, x, tf), int(z.size) + 1, counts["gradient"],
                     *_jerk(maps, x))


def kto_row(case: str, model: HumanoidModel, repeats: int = 1) -> Any:
    """The ``drakevia compare`` row (drakevia.baselines.report.Row) of KTO on a Table 1 case."""
    from drakevia.baselines.report import Row
    from drakevia.planning.experiments import experiment_spec

    runs = [plan_kto(experiment_spec(case), model) for _ in range(max(repeats, 1))]
    r = runs[-1]
    family, worst = r.worst
    kind = experiment_spec(case).impact.kind
    objective = f"V_x {r.objective:.3f} m/s" if kind == "ground" else f"2VxVz/g {r.objective:.3f} m"
    return Row("kto", "Drake KTO, B-spline 10 x order 4, 5 ms samples, SNOPT", case, r.success,
               r.status.split(" (")[0][:40], float(np.median([x.wall_s for x in runs])), 0, 0,
               r.gradient_evaluations, r.decision_variables, [float(v) for v in r.velocity_m_s], objective,
               worst, family, 0.0, r.jerk, r.peak_jerk)
