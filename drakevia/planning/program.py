"""The via-point MathematicalProgram: decision variables X (or a part of it), one solve.

Decision variables are the free entries of X = {theta_via, thetadot_via}; a
re-plan fixes the via-point angles and frees only the velocities (Eq. 10).
Constraints: joint limits as linear constraints at given times; every other
family as one vector constraint over the grid whose exact Jacobian comes from
``GridConstraints``; the impact equalities; and the cost.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from drakevia._interrupt import solver_call
from drakevia.model.eigen import eigen
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.impact_rows import ImpactRows, as_autodiff, linear_map
from drakevia.planning.kinematics_memo import KinematicsMemo
from drakevia.planning.outcome import ProgramOutcome
from drakevia.planning.solver_setup import major_iterations, openmp_threads, solver_settings
from drakevia.planning.spec import SolverSpec
from drakevia.planning.task import KickTask
from drakevia.planning.velocity_limits import add_velocity_rows

if TYPE_CHECKING:
    from drakevia.model.humanoid import HumanoidModel

__all__ = ["GridRequest", "ProgramOutcome", "ViaPointProgram"]


@dataclass(frozen=True)
class GridRequest:
    """What one solve puts on the program (times in s).

    Attributes:
        grid_t: times of the nonlinear rows.
        joint_pairs: (times, joint indices) of single joint-limit rows; an index j + n is
            joint j's rate limit (``planning.velocity_limits``).
        rows: (K, r) mask of the nonlinear rows kept (None: all).
        joint_grid_t: times of the every-joint limit rows (None: ``grid_t``).
        margin: every limit but the foot height tightened by this (each family's unit).
        feasibility: the solver's own constraint tolerance (each row's unit; for
            Ipopt, a fraction of the row's scale).
    """

    grid_t: np.ndarray
    joint_pairs: tuple[np.ndarray, np.ndarray]
    rows: np.ndarray | None = None
    joint_grid_t: np.ndarray | None = None
    margin: float = 0.0
    feasibility: float = 1e-9


class ViaPointProgram:
    """Eq. 9 (``target_velocity_m_s`` None) or Eq. 10 (a target impact velocity, least total jerk).

    The program works on any parameterisation of X (``cons.param``): the via-points
    of the paper, or B-spline control points.

    Args:
        cons: the grid constraint evaluator (its ``param`` lays out X).
        task: the kick task (impact equalities and objective).
        x_ref: full X; entries not in ``free`` stay at these values.
        free: boolean mask over X of the decision variables.
        target_velocity_m_s: for a re-plan, the toe velocity to hit exactly; the
            cost is then the total jerk (Eq. A1) of the motion.
        jerk_quadratic: the total jerk as (H, g) (default: the parameterisation's).
    """

    def __init__(self, cons: GridConstraints, task: KickTask, x_ref: np.ndarray, free: np.ndarray,
                 target_velocity_m_s: np.ndarray | None = None,
                 jerk_quadratic: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        self.cons, self.task = cons, task
        self.x_ref = np.asarray(x_ref, dtype=float).copy()
        self.free = np.asarray(free, dtype=bool)
        self.n_free = int(self.free.sum())
        self.target_velocity = None if target_velocity_m_s is None else np.asarray(target_velocity_m_s, float)
        if self.target_velocity is not None and jerk_quadratic is None:
            jerk_quadratic = cons.param.jerk_quadratic()
        self.jerk_quadratic = jerk_quadratic
        self.counts = {"constraint": 0, "gradient": 0}
        self.fast_jacobians: dict[int, Any] = {}  # generic-constraint index -> float (values, Jacobian)
        self.fast_costs: dict[int, Any] = {}  # generic-cost index -> float (value, gradient)
        self._floats: ImpactRows | None = None
        self.sqp_state: Any = None  # drakevia's SQP: its quasi-Newton model, carried from solve to solve
        self.step_limit = 2.0  # the SQP's step box, x max(1, |x|) per variable (solver.options may set it)

    # ---------------------------------------------------------------- helpers
    def full_x(self, x_free: np.ndarray) -> np.ndarray:
        """X with the free entries set to ``x_free``."""
        x = self.x_ref.copy()
        x[self.free] = x_free
        return x

    def _embed_ad(self, x_free: np.ndarray) -> np.ndarray:
        """Full X as AutoDiffXd with derivatives w.r.t. the free variables."""
        from pydrake.autodiffutils import (
            ExtractGradient,
            ExtractValue,
            InitializeAutoDiff,
        )

        value = self.full_x(ExtractValue(x_free).ravel())
        grad = np.zeros((len(value), self.n_free))
        grad[self.free] = ExtractGradient(x_free)
        return InitializeAutoDiff(eigen(value), eigen(grad)).ravel()

    def _grid_function(self, t: np.ndarray, rows: np.ndarray, scale: np.ndarray) -> Callable[[Any], Any]:
        """The grid rows selected by ``rows`` (K, r), each divided by its ``scale`` (r,)."""
        from pydrake.autodiffutils import (
            ExtractGradient,
            ExtractValue,
            InitializeAutoDiff,
        )

        keep = rows.ravel()
        inv = 1.0 / np.tile(scale, len(t))[keep]

        def values_and_jacobian(x_free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """The rows and their Jacobian in floats (drakevia's SQP calls this, not the AutoDiffXd path)."""
            self.counts["gradient"] += 1
            gv = self.cons.evaluate(self.full_x(x_free), t, gradient=True, free=self.free)
            assert gv.jacobians is not None
            jac = self._in_variables(gv.jacobians.reshape(-1, self.cons.n_x)[keep][:, self.free])
            return gv.values.ravel()[keep] * inv, jac * inv[:, None]

        def grid(x_free: np.ndarray) -> np.ndarray:
            if x_free.dtype == object:
                values, jac = values_and_jacobian(ExtractValue(x_free).ravel())
                return InitializeAutoDiff(eigen(values), eigen(jac @ ExtractGradient(x_free))).ravel()
            self.counts["constraint"] += 1
            return self.cons.evaluate(self.full_x(x_free), t, gradient=False).values.ravel()[keep] * inv
        grid.values_and_jacobian = values_and_jacobian  # type: ignore[attr-defined]
        return grid

    def _in_variables(self, jac_x_free: np.ndarray) -> np.ndarray:
        """The Jacobian in the program's decision variables of rows whose d/dX_free is ``jac_x_free``
        (the same here; a re-plan from a state solves in scaled variables: ``planning.online_scaled``)."""
        return jac_x_free

    def impact_state(self, x_free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, qdot) at the impact for the free variables (float or AutoDiffXd)."""
        x = self._embed_ad(x_free) if x_free.dtype == object else self.full_x(x_free)
        return self.cons.param.impact_state(x)

    # ------------------------------------------------------------------ build
    def _add_joint_limits(self, prog: Any, xv: Any, req: GridRequest) -> None:
        """Joint limits: exact linear constraints in X."""
        cons, model = self.cons, self.cons.model
        joint_grid_t = np.asarray(req.grid_t if req.joint_grid_t is None else req.joint_grid_t, dtype=float)
        a, c = cons.joint_rows(joint_grid_t)
        lo = np.tile(model.position_limits_rad[:, 0], len(joint_grid_t))
        hi = np.tile(model.position_limits_rad[:, 1], len(joint_grid_t))
        times, joints = req.joint_pairs
        angle = np.asarray(joints) < model.n  # indices >= n are joint rates (planning.velocity_limits)
        times, joints = np.asarray(times)[angle], np.asarray(joints)[angle]
        if len(times):
            a2, c2 = cons.joint_rows(times, joints)
            a, c = np.vstack([a, a2]), np.concatenate([c, c2])
            lo = np.concatenate([lo, model.position_limits_rad[joints, 0]])
            hi = np.concatenate([hi, model.position_limits_rad[joints, 1]])
        lo, hi = lo + req.margin, hi - req.margin
        shift = c + a[:, ~self.free] @ self.x_ref[~self.free]
        prog.AddLinearConstraint(a[:, self.free], lo - shift, hi - shift, xv).evaluator().set_description(
            "joint limits")

    def _add_grid(self, prog: Any, xv: Any, req: GridRequest, solver: SolverSpec) -> None:
        """Every nonlinear family on the grid, as one vector constraint with its exact Jacobian."""
        cons = self.cons
        k = len(req.grid_t)
        # The flying sole touches the floor at t = 0 and tf by construction, so its
        # height rows keep their true bound; every other row is tightened.
        row_margin = req.margin * (np.array(cons.row_family) != "foot_height_m")
        rows = np.ones((k, cons.r), bool) if req.rows is None else np.asarray(req.rows, bool)
        keep = rows.ravel()
        # Ipopt's barrier steps and its quasi-Newton model depend on the rows' relative
        # sizes (torques ~ 5 N m, heights ~ 1 cm): it sees every row divided by its scale
        # (the limit span, or 1 cm / the minimum force). SNOPT scales for itself.
        scale = cons.row_scale if solver.name == "ipopt" else np.ones(cons.r)
        function = self._grid_function(np.asarray(req.grid_t, float), rows, scale)
        # drakevia's SQP reads the grid rows' float Jacobian directly (planning.sqp_solve)
        index = len(prog.generic_constraints())
        self.fast_jacobians[index] = getattr(function, "values_and_jacobian", None)
        prog.AddConstraint(function,
                           np.tile((cons.lb + row_margin) / scale, k)[keep],
                           np.tile((cons.ub - row_margin) / scale, k)[keep], xv,
                           description="grid: torque, ZMP, force, height, clearance")

    def _impact_rows(self) -> ImpactRows:
        """The impact rows in floats (``planning.impact_rows``), built once per program."""
        if self._floats is None:
            self._floats = ImpactRows(self.cons.model, self.task, self.impact_state,
                                      linear_map(self.impact_state, self.n_free))
        return self._floats

    def _add_impact(self, prog: Any, xv: Any) -> None:
        """The impact equalities and the cost: Eq. 9's objective, or Eq. 10's target and total jerk.

        Every row is computed in floats with its exact Jacobian (``planning.impact_rows``): the SQP
        reads them as such (``fast_jacobians``, ``fast_costs``), SNOPT and Ipopt as AutoDiffXd built
        from them (``as_autodiff``); only the ball-speed objective stays on Drake's AutoDiffXd plant.
        """
        # KickTask reads only frame_pose and frame_velocity of its model, which the memo
        # provides with the model's signatures and answers; it stands in for the model (floats).
        model, task = cast("HumanoidModel", KinematicsMemo(self.cons.model)), self.task
        rows = self._impact_rows

        def add(fn: Callable[[Any], Any], fast: Any, lo: np.ndarray, hi: np.ndarray, description: str
                ) -> None:
            self.fast_jacobians[len(prog.generic_constraints())] = fast
            prog.AddConstraint(lambda z: as_autodiff(fn, fast, z), lo, hi, xv, description=description)

        if self.target_velocity is None:
            size = 6 + len(task.fixed_velocity_axes)
            add(lambda z: task.residual(model, *self.impact_state(z)), lambda z: rows().residual(z),
                np.zeros(size), np.zeros(size), "impact pose and velocity")
            axes = list(task.forward_axes)
            add(lambda z: model.frame_velocity(task.toe_frame, *self.impact_state(z))[1][axes],
                lambda z: rows().velocity(z, axes), np.zeros(len(axes)), np.full(len(axes), np.inf),
                "kick forward (and up)")
            self._add_objective(prog, xv, model)
            return
        target = self.target_velocity
        if (self.free & self.cons.param.impact_angle_mask()).any():  # angles free: the toe pose must hold
            add(lambda z: task.residual(model, *self.impact_state(z))[:6], lambda z: rows().pose(z),
                np.zeros(6), np.zeros(6), "impact pose")
        add(lambda z: model.frame_velocity(task.toe_frame, *self.impact_state(z))[1] - target,
            lambda z: rows().velocity(z, minus=target), np.zeros(3), np.zeros(3), "impact velocity")
        assert self.jerk_quadratic is not None
        hess, lin = self.jerk_quadratic
        h = hess[np.ix_(self.free, self.free)]
        g = hess[np.ix_(self.free, ~self.free)] @ self.x_ref[~self.free] + lin[self.free]
        prog.AddQuadraticCost(h, g, xv).evaluator().set_description("total jerk")

    def _add_objective(self, prog: Any, xv: Any, model: Any) -> None:
        """Eq. 9's cost: minus the objective (the toe's, or the ball's launch: no float path)."""
        task = self.task

        def plain(z: Any) -> Any:
            return task.cost(model, *self.impact_state(z))

        if task.ball_objective is not None:
            prog.AddCost(plain, xv, description="impact objective")
            return

        def fast(z: np.ndarray) -> tuple[float, np.ndarray]:
            return self._impact_rows().cost(z)

        self.fast_costs[len(prog.generic_costs())] = fast
        prog.AddCost(lambda z: as_autodiff(plain, fast, z, scalar=True), xv, description="impact objective")

    # ------------------------------------------------------------------ solve
    def solve(self, grid_t: np.ndarray, joint_pairs: tuple[np.ndarray, np.ndarray], x_init: np.ndarray,
              solver: SolverSpec, margin: float = 0.0, rows: np.ndarray | None = None,
              joint_grid_t: np.ndarray | None = None, feasibility: float = 1e-9,
              handback: float = 0.0) -> ProgramOutcome:
        """Solve with the nonlinear families on ``grid_t`` (only the rows selected by the
        (K, r) mask ``rows``, default all), every joint limit on ``joint_grid_t``
        (default ``grid_t``) and single joints at the (time, joint) ``joint_pairs``
        (see :class:`GridRequest`). A failed SQP solve whose rows are violated by at most
        ``handback`` (each row's unit) is returned as it ended, not handed to SNOPT: the caller
        re-solves such a point at a looser tolerance (``SipLoop``)."""
        from pydrake.solvers import MathematicalProgram

        req = GridRequest(np.asarray(grid_t, float), joint_pairs, rows, joint_grid_t, margin, feasibility)
        prog = MathematicalProgram()
        xv = prog.NewContinuousVariables(self.n_free, "X")
        self.fast_jacobians, self.fast_costs = {}, {}  # filled by the builders for this program
        self._add_joint_limits(prog, xv, req)
        add_velocity_rows(prog, xv, self.cons, self.free, self.x_ref,  # with limits.joint_velocity
                          req.grid_t if req.joint_grid_t is None else req.joint_grid_t, req.joint_pairs,
                          req.margin)
        self._add_grid(prog, xv, req, solver)
        self._add_impact(prog, xv)
        return self._run_solver(prog, xv, x_init, solver, feasibility, tightened=req.margin > 0.0,
                                handback=handback)

    def _run_solver(self, prog: Any, xv: Any, x_init: np.ndarray, solver: SolverSpec,
                    feasibility: float, tightened: bool = False, handback: float = 0.0) -> ProgramOutcome:
        if solver.name == "sqp":
            from drakevia.planning.sqp_solve import solve_with_sqp

            return solve_with_sqp(self, prog, xv, x_init, solver, feasibility, fallback=not tightened,
                                  handback=handback)
        return self.run_engine(prog, xv, x_init, solver, feasibility)

    def run_engine(self, prog: Any, xv: Any, x_init: np.ndarray, solver: SolverSpec,
                   feasibility: float) -> ProgramOutcome:
        """Solve ``prog`` with SNOPT or Ipopt through Drake."""
        from pydrake.solvers import (
            CommonSolverOption,
            IpoptSolver,
            SnoptSolver,
            SolverOptions,
        )

        engine = SnoptSolver() if solver.name == "snopt" else IpoptSolver()
        options = SolverOptions()
        for key, value in solver_settings(solver, feasibility).items():
            options.SetOption(engine.id(), key, value)
        self.counts = {"constraint": 0, "gradient": 0}
        # Neither solver's details carry an iteration count: read it from its print file.
        fd, log = tempfile.mkstemp(prefix="drakevia_solver_", suffix=".txt")
        os.close(fd)
        options.SetOption(CommonSolverOption.kPrintFileName, log)
        start = time.perf_counter()
        try:
            with openmp_threads(1 if solver.name == "ipopt" else None):
                x0 = eigen(np.asarray(x_init, float)[self.free])
                result = solver_call(lambda: engine.Solve(prog, x0, options))
            elapsed = time.perf_counter() - start
            iterations = major_iterations(Path(log).read_text(errors="replace"))
        finally:
            Path(log).unlink(missing_ok=True)
        details = result.get_solver_details()
        # SNOPT info 41 ("current point cannot be improved") at a point that the
        # caller then verifies is feasible is a converged answer within rounding.
        info = getattr(details, "info", None)
        converged = bool(result.is_success()) or (solver.name == "snopt" and info == 41)
        code = getattr(details, "info", getattr(details, "status", ""))
        return ProgramOutcome(self.full_x(result.GetSolution(xv)), converged,
                              f"{result.get_solution_result().name} (info {code})",
                              elapsed, iterations, self.counts["constraint"], self.counts["gradient"])
