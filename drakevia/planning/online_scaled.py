"""The re-plan's program in the coordinates of its jerk metric: SNOPT's quasi-Newton model starts right.

A re-plan (Eq. 10) minimises the total jerk of the motion, an exact quadratic
0.5 X'HX + g'X whose Hessian over the free entries, H_ff = L L', is positive definite
(the free via-points determine the motion). Drake hands SNOPT the cost's gradient
only, so SNOPT starts from a multiple of the identity and spends its major iterations
learning H_ff (about one per variable: 20-40 for HOAP-3's 26). In the coordinates
Y with X_free = X_c + L^-T Y the cost's Hessian is the identity: the model is right
from the first iteration, up to the constraints' own curvature. The jerk is a sum
over joints, so L is per joint and each joint-limit row still involves only one
joint's variables. Nothing else changes: the same rows, limits and tolerances, in
their own units; only the variables SNOPT steps in.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from drakevia.planning.program import ProgramOutcome, ViaPointProgram
from drakevia.planning.velocity_limits import enforced_limits

__all__ = ["JERK_STEP_LIMIT", "JerkScaledProgram", "scaled_program"]

#: The SQP's step box in Y (x max(1, |Y|) per variable; X's box is 2). Y starts at 0 (the warm start),
#: and the least-jerk optimum lies ~130 units away (1-a, t0 0.3 s, ball +1 cm: the cost falls by 8300):
#: X's box of 2 let the first solve's steps grow 2, 4, 12, 22, 28 (14 iterations; 9 at 50, the first
#: step unclipped). Re-plans from a state of 1-a and 2-a (54, bench_speed --online): the same 36 verify,
#: the verified medians ~100 / 160 -> ~95 / 125 ms.
JERK_STEP_LIMIT = 50.0


class _InY:
    """A MathematicalProgram as the base program's builders see it: their linear rows and quadratic cost,
    written in X_free, are handed on in Y, and the rows' bounds are tightened by ``tighten`` (each row's
    unit; the base builders are called with no margin); every other call passes through."""

    def __init__(self, prog: Any, owner: JerkScaledProgram, tighten: np.ndarray | float = 0.0) -> None:
        self.prog, self.owner, self.tighten = prog, owner, tighten

    def __getattr__(self, name: str) -> Any:
        return getattr(self.prog, name)

    def AddLinearConstraint(self, a: np.ndarray, lo: np.ndarray, hi: np.ndarray, xv: Any) -> Any:  # noqa: N802
        a = np.asarray(a, float)
        shift = a @ self.owner.centre
        return self.prog.AddLinearConstraint(a @ self.owner.to_x, np.asarray(lo) - shift + self.tighten,
                                             np.asarray(hi) - shift - self.tighten, xv)

    def AddConstraint(self, fn: Any, lo: np.ndarray, hi: np.ndarray, xv: Any, **kw: Any) -> Any:  # noqa: N802
        return self.prog.AddConstraint(fn, np.asarray(lo) + self.tighten, np.asarray(hi) - self.tighten, xv,
                                       **kw)

    def AddQuadraticCost(self, h: np.ndarray, g: np.ndarray, xv: Any) -> Any:  # noqa: N802
        t, c = self.owner.to_x, self.owner.centre
        return self.prog.AddQuadraticCost(t.T @ h @ t, t.T @ (h @ c + g), xv)


class JerkScaledProgram(ViaPointProgram):
    """A re-plan's :class:`ViaPointProgram` whose decision variables are Y (module docstring).

    Its ``solve`` takes and returns full X like the base program's.
    """

    def __init__(self, cons: Any, task: Any, x_ref: np.ndarray, free: np.ndarray,
                 target_velocity_m_s: np.ndarray, scaled: bool = True, margin_ramp_s: float = 0.0) -> None:
        super().__init__(cons, task, x_ref, free, target_velocity_m_s=target_velocity_m_s)
        assert self.jerk_quadratic is not None
        hess = self.jerk_quadratic[0][np.ix_(self.free, self.free)]
        chol = np.linalg.cholesky(0.5 * (hess + hess.T)) if scaled else np.eye(self.n_free)  # H_ff = L L'
        self.centre = self.x_ref[self.free].copy()
        self.to_x = np.linalg.solve(chol.T, np.eye(len(chol)))  # X_free = centre + L^-T Y
        self.to_y = chol.T
        self.margin_ramp_s = margin_ramp_s
        self.step_limit = JERK_STEP_LIMIT if scaled else self.step_limit

    def margin_factor(self, t: np.ndarray) -> np.ndarray:
        """(K,) the share of the grid margin that applies at times t of the piece: it rises linearly from 0
        at t = 0 over ``margin_ramp_s``. At t = 0 the state (q, qdot, qddot: every row's value) is pinned
        to the one the robot is in, so a row near its limit there cannot be pulled inside by a margin: a
        margin constant in time makes the tightened rounds conflict (SNOPT: infeasible in 0 iterations)
        and the loop fall back to the untightened limits, whose optima then touch them."""
        if self.margin_ramp_s <= 0.0:
            return np.ones(len(t))
        return np.clip(np.asarray(t, float) / self.margin_ramp_s, 0.0, 1.0)

    def full_x(self, x_free: np.ndarray) -> np.ndarray:
        """X for the variables Y."""
        x = self.x_ref.copy()
        x[self.free] = self.centre + self.to_x @ np.asarray(x_free, float)
        return x

    def _embed_ad(self, x_free: np.ndarray) -> np.ndarray:
        from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

        from drakevia.model.eigen import eigen

        value = self.full_x(ExtractValue(x_free).ravel())
        grad = np.zeros((len(value), self.n_free))
        grad[self.free] = self.to_x @ ExtractGradient(x_free)
        return InitializeAutoDiff(eigen(value), eigen(grad)).ravel()

    def _in_variables(self, jac_x_free: np.ndarray) -> np.ndarray:
        """d/dY of rows whose d/dX_free is ``jac_x_free``."""
        return jac_x_free @ self.to_x

    def _add_joint_limits(self, prog: Any, xv: Any, req: Any) -> None:
        n = self.cons.n
        grid_t = np.asarray(req.grid_t if req.joint_grid_t is None else req.joint_grid_t, float)
        times, joints = (np.asarray(a) for a in req.joint_pairs)
        t_rows = np.concatenate([np.repeat(grid_t, n), times[joints < n]])  # the base builder's row order
        tighten = req.margin * self.margin_factor(t_rows)
        super()._add_joint_limits(_InY(prog, self, tighten), xv, dataclasses.replace(req, margin=0.0))

    def _add_grid(self, prog: Any, xv: Any, req: Any, solver: Any) -> None:
        cons, grid_t = self.cons, np.asarray(req.grid_t, float)
        rows = np.ones((len(grid_t), cons.r), bool) if req.rows is None else np.asarray(req.rows, bool)
        scale = cons.row_scale if solver.name == "ipopt" else np.ones(cons.r)  # as the base builder's
        per_row = (np.array(cons.row_family) != "foot_height_m") / scale  # the heights keep their bound
        tighten = (req.margin * self.margin_factor(grid_t)[:, None] * per_row[None, :]).ravel()[rows.ravel()]
        super()._add_grid(_InY(prog, self, tighten), xv, dataclasses.replace(req, margin=0.0), solver)

    def _add_impact(self, prog: Any, xv: Any) -> None:
        super()._add_impact(_InY(prog, self), xv)

    def solve(self, grid_t: np.ndarray, joint_pairs: tuple[np.ndarray, np.ndarray], x_init: np.ndarray,
              solver: Any, margin: float = 0.0, rows: np.ndarray | None = None,
              joint_grid_t: np.ndarray | None = None, feasibility: float = 1e-9,
              handback: float = 0.0) -> ProgramOutcome:
        """``ViaPointProgram.solve`` from full X ``x_init``, in Y."""
        x = np.array(x_init, dtype=float)
        x[self.free] = self.to_y @ (x[self.free] - self.centre)
        return super().solve(grid_t, joint_pairs, x, solver, margin, rows=rows, joint_grid_t=joint_grid_t,
                             feasibility=feasibility, handback=handback)


def scaled_program(cons: Any, task: Any, x_ref: np.ndarray, free: np.ndarray,
                   target_velocity_m_s: np.ndarray, scaled: bool = True,
                   margin_ramp_s: float = 0.0) -> ViaPointProgram:
    """The re-plan's program: a JerkScaledProgram (in the jerk coordinates when ``scaled``; the margin
    ramped in over ``margin_ramp_s``) unless the joint-rate rows (``limits.joint_velocity``) are on,
    which a builder of their own adds in X_free: then the plain program."""
    if enforced_limits(cons) is None:
        return JerkScaledProgram(cons, task, x_ref, free, target_velocity_m_s, scaled, margin_ramp_s)
    return ViaPointProgram(cons, task, x_ref, free, target_velocity_m_s=target_velocity_m_s)
