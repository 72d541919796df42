"""The stages of a re-plan from the state at t0 (``drakevia.planning.online``) on the common pipeline.

- :func:`remainder_problem`: the prepare stage, the problem of the rest of the motion
  in its own clock s = t - t0 (general start conditions, the remaining via-points, the
  moved ball's task, its foot-ball rows when the spec has them);
- :func:`warm_start`: the guess stage, the original's X with Newton steps of the impact
  angles onto the moved contact point (posture kept), then one least-norm step of the
  impact velocities onto the asked toe velocity;
- :class:`FastLoop`: the loop stage, the semi-infinite loop of ``drakevia.planning.sip``
  (with the certificate for all t) started from the original's active set, with a
  small budget and a fail-fast guard; its sampled check is the 5 ms scan grid with the
  refined local maxima of every nearly active row, since the certificate, which success
  needs, proves every row between the samples;
- :func:`blocking`: what kept a failed re-plan from verifying, in global time.

Fail fast: each solve gets few SNOPT major iterations (``OnlineOptions.max_iterations``);
the first solve at the untightened limits that does not converge stops the loop (the
solver found the grid problem infeasible, a relaxation of Eq. 9 on [t0, tf], or did not
converge within the budget), unless its point already holds the grid rows to the
tolerance; and when the very first solve, at the limits tightened by the grid margin, does not
converge (the moved ball leaves less room than the margin in some limit) and the round's re-solve
at the true limits does not hold between the grid points, no second round starts
(``OnlineOptions.stop_when_tight``: such loops took 4-6 rounds to end in the fallback anyway).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.errors import InputError
from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.frame_kinematics import frame_motion, frame_on_tree
from drakevia.planning.ball_rows import ball_clearance
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.diagnosis import solver_info
from drakevia.planning.impact_rows import pose_error
from drakevia.planning.problem import Problem
from drakevia.planning.results import EQUALITY_TOLERANCE, KickPlan
from drakevia.planning.sip import SipLoop, SipResult
from drakevia.planning.task import KickTask
from drakevia.trajectory.minjerk_basis import MinJerkBasis
from drakevia.trajectory.parameterisation import ViaPointParameterisation

if TYPE_CHECKING:
    from drakevia.model.humanoid import HumanoidModel
    from drakevia.planning.spec import KickSpec

__all__ = ["FastLoop", "blocking", "remainder_problem", "warm_start"]

#: Rows kept in the first solve: those within this many active bands of their limit at X0 (SipLoop
#: keeps the same band from the second round on); the verification covers the rest.
FIRST_ROUND_BAND = 25.0

#: SNOPT's ends at an iteration limit (not a verdict on feasibility).
ITERATION_LIMIT_INFO = (31, 32)


def _start_state(plan: KickPlan, t0: float, state: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """(q, qdot, qddot) at t0 of the plan, or the given (q, qdot[, qddot]) with the plan's qddot."""
    traj = plan.trajectory()
    planned = [traj.value(t0, d)[0] for d in range(3)]
    if state is None:
        return planned[0], planned[1], planned[2], "plan"
    given = [np.asarray(s, dtype=float) for s in state]
    n = len(plan.joint_names)
    if not 2 <= len(given) <= 3 or any(s.shape != (n,) or not np.all(np.isfinite(s)) for s in given):
        raise InputError("state", [s.shape for s in given], f"(q, qdot[, qddot]), each {n} finite values")
    qdd = given[2] if len(given) == 3 else planned[2]
    return given[0], given[1], qdd, "measured"


def remainder_problem(plan: KickPlan, t0: float, new_spec: KickSpec, state: Any, model: HumanoidModel,
                      options: Any, solver_name: str | None = None
                      ) -> tuple[Problem, np.ndarray, dict[str, Any]]:
    """The problem of the rest of the motion (own clock; ``options``: an OnlineOptions' budget;
    ``solver_name``: its solver, None: the plan's), the original's X for it, and the switch state."""
    spec = plan.kick_spec()
    t_via = np.asarray(plan.t_via)
    keep = t_via > t0 + 1e-3
    dropped = int(np.count_nonzero(~keep))
    q0, qd0, qdd0, source = _start_state(plan, t0, state)
    span = plan.tf - t0
    basis = MinJerkBasis(span, tuple(t_via[keep] - t0))
    param = ViaPointParameterisation(basis, q0, np.array(plan.end_positions_rad), spec.impact_index - dropped,
                                     start_qd=qd0, start_qdd=qdd0)
    sip = dataclasses.replace(spec.sip, max_rounds=options.max_rounds, grid_margin=options.grid_margin)
    solver = dataclasses.replace(spec.solver, max_iterations=options.max_iterations,
                                 time_limit_s=options.time_limit_s)
    if solver_name is not None and solver_name != solver.name:  # the plan's options are its solver's
        solver = dataclasses.replace(solver, name=solver_name, options={})
    if solver.name == "snopt" and "Major optimality tolerance" not in solver.options:
        optimality = {"Major optimality tolerance": options.optimality_tolerance}
        solver = dataclasses.replace(solver, options={**solver.options, **optimality})
    local = new_spec.replace(tf_s=span, via_times_s=tuple(t_via[keep] - t0),
                             impact_index=spec.impact_index - dropped, sip=sip, solver=solver,
                             start_q_rad=tuple(q0))
    # The toe posture target comes from the standing start posture, as in the original.
    task = KickTask.from_spec(new_spec, model, np.array(plan.start_positions_rad))
    cons = GridConstraints(model, param, local.limits, local.solver.dynamics,
                           ball_clearance(local, model, task))
    cons.set_clock(t0, plan.tf)  # the clearance ramp keeps the whole motion's clock, not restarted at t0
    x_orig = plan.x()[2 * len(q0) * dropped:]
    switch = {"q_rad": q0.tolist(), "qd_rad_s": qd0.tolist(), "qdd_rad_s2": qdd0.tolist(), "source": source}
    return Problem(local, model, param, cons, task), x_orig, switch


def warm_start(problem: Problem, x: np.ndarray, target_v: np.ndarray, newton_steps: int = 3) -> np.ndarray:
    """Damped least-norm Newton steps of the impact angles onto the moved contact point (posture kept),
    then one of the impact velocities onto the asked toe velocity (the toe's exact derivatives:
    ``model.frame_kinematics``)."""
    model, task, param = problem.model, problem.task, problem.param
    assert isinstance(param, ViaPointParameterisation)
    x = x.copy()
    sa, sv = param.angle_slice(param.impact_index), param.velocity_slice(param.impact_index)
    tree = BatchDynamics.of(model).tree
    toe = frame_on_tree(tree, task.toe_frame)
    for _ in range(newton_steps):
        r0, jac = pose_error(frame_motion(tree, *toe, x[sa], x[sv]), task)
        if np.abs(r0).max() < 1e-10:
            break
        x[sa] = x[sa] - jac.T @ np.linalg.solve(jac @ jac.T + 1e-8 * np.eye(6), r0)
    motion = frame_motion(tree, *toe, x[sa], x[sv])
    jv = motion.d_velocity_v  # d(toe velocity)/d(qdot): the translational Jacobian
    x[sv] = x[sv] + jv.T @ np.linalg.solve(jv @ jv.T + 1e-8 * np.eye(3), target_v - motion.velocity_m_s)
    return x


class _Stop(Exception):
    """The loop stops (fail fast) at ``outcome``'s point, for ``reason`` (default: its solver's status)."""

    def __init__(self, outcome: Any, reason: str | None = None) -> None:
        super().__init__(reason or outcome.status)
        self.outcome, self.reason = outcome, reason or outcome.status


class _Guard:
    """The program as the SIP loop sees it: its first round's solves keep only the rows near their limits
    at their start; once a solve at the tightened limits fails (they conflict: the loop re-solves at the
    true ones) the later rounds tighten by the next of ``margins`` at once (then by 0); a solve at the
    true limits that fails stops the loop unless it ended at its iteration limit (``go_on_at_limit``),
    and any failed solve does once the loop's ``budget`` of major iterations is spent; with
    ``tight_stop``, when the first solve's tightened limits conflicted, the second round does not start
    (``OnlineOptions.stop_when_tight``; module docstring); with ``tight_quit`` (a second solver's loop
    after the first one's was stopped so) the loop stops at once: the true limits' re-solve is the one
    the first loop made and found not to hold between the grid points."""

    def __init__(self, program: Any, cons: GridConstraints, tolerance: float,
                 margins: tuple[float, ...], go_on_at_limit: bool = False, budget: int | None = None,
                 tight_stop: bool = False, tight_quit: bool = False) -> None:
        self.program, self.cons, self.tolerance, self.margins = program, cons, tolerance, margins
        self.go_on_at_limit = go_on_at_limit  # an iteration-limit end hands its point to the next round
        self.budget = budget  # SNOPT major iterations of the whole loop: a failed solve past it stops it
        self.tight_stop, self.tight_quit = tight_stop, tight_quit
        # why round 1's tightened limits stopped the loop: None (they did not), "infeasible" (its solver
        # found them inconsistent), "failed" (it ended otherwise: line search, iteration limit)
        self.stopped_tight: str | None = None
        self.outcomes: list[Any] = []
        self.level = 0  # how many times the tightened limits conflicted
        self.tight_at_start = False  # the first solve's tightened limits conflicted
        self.checked = False  # the loop has checked a round's point between the grid points (_Sip)

    def _stop_tight(self, margin: float, then: str) -> None:
        proof = self.outcomes[0].status.startswith("kInfeasibleConstraints")
        self.stopped_tight = "infeasible" if proof else "failed"
        raise _Stop(self.outcomes[-1], f"the moved ball leaves less than the grid margin ({margin:g}) of "
                    f"room: round 1's tightened limits conflicted and {then}")

    def _near_active(self, grid_t: np.ndarray, x: np.ndarray) -> np.ndarray:
        slack = self.cons.slack(self.cons.evaluate(x, grid_t, gradient=False).values)
        return slack > -FIRST_ROUND_BAND * self.cons.active_band

    def solve(self, grid_t: np.ndarray, joint_pairs: Any, x_init: np.ndarray, solver: Any,
              margin: float = 0.0, rows: np.ndarray | None = None, **kwargs: Any) -> Any:
        """``ViaPointProgram.solve``, guarded (class docstring)."""
        if margin > 0.0 and self.tight_at_start and self.tight_stop and self.checked:
            # a solve after round 1's check (at the tightened limits: a new round's): round 1 re-solved at
            # the true limits and did not verify
            self._stop_tight(margin, "its solve at the true limits does not hold between the grid points")
        if rows is None and solver.active_set:
            # the first round's solves (SipLoop keeps every row in them, the untightened retry too: 825 rows
            # took 2.9 s of a 1-a fallback) keep only the rows near their limits at their start point
            rows = self._near_active(np.asarray(grid_t, float), x_init)
        if margin > 0.0 and self.level:  # the tightened limits conflicted: the later rounds tighten less
            margin = self.margins[self.level - 1] if self.level <= len(self.margins) else 0.0
        out = self.program.solve(grid_t, joint_pairs, x_init, solver, margin, rows=rows, **kwargs)
        self.tight_at_start |= not self.outcomes and margin > 0.0 and not out.success
        self.outcomes.append(out)
        if self.tight_at_start and self.tight_quit and self.tight_stop:
            self._stop_tight(margin, "so did the earlier solver's, whose solve at the true limits did not "
                             "hold between the grid points")
        self.level += int(margin > 0.0 and not out.success)
        at_limit = solver_info(out.status) in ITERATION_LIMIT_INFO
        spent = sum(o.iterations for o in self.outcomes)
        if not out.success and self.budget is not None and spent >= self.budget:
            raise _Stop(out)  # fail fast: the loop's budget is spent and this solve did not converge
        if margin == 0.0 and not out.success and not (at_limit and self.go_on_at_limit):
            worst = float(self.cons.slack(self.cons.evaluate(out.x, grid_t, gradient=False).values).max())
            if worst > self.tolerance:  # not a rounding-level failure that the loop re-solves
                raise _Stop(out)
        return out


class _Sip(SipLoop):
    """The SIP loop whose continuous-time check is done once per point and grid: with the scan grid as
    the verification grid (FastLoop) the loop's last check of a round is the scan it just made."""

    _last: tuple[tuple, Any] | None = None
    # The guard stops a loop whose round 1 conflicted at the tightened limits when the next round's
    # tightened solve starts (stop_when_tight): going straight to the looser re-solve would take every
    # later round to the true limits, past that rule (measured: 1-a's fallbacks 223 -> 1416 ms).
    straight_to_loose = False

    def violations(self, x: np.ndarray, scan: bool = False):
        grid = self.scan_t if scan else self.verify_t
        key = (np.asarray(x, float).tobytes(), grid.tobytes(), self.joint_pairs[0].tobytes(),
               self.joint_pairs[1].tobytes())
        if self._last is None or self._last[0] != key:
            self._last = (key, super().violations(x, scan))
        self.prog.checked = True  # type: ignore[attr-defined]  # the guard (FastLoop)
        return self._last[1]


class FastLoop:
    """The loop stage of a re-plan from the state at t0 (module docstring).

    ``plan_margin``: the original plan's ``sip.grid_margin``, the tightening of the rounds after the
    re-plan's larger one conflicted; ``options``: the OnlineOptions (the guard's budget and rules);
    ``after_tight``: an earlier solver's loop of this re-plan stopped because round 1's tightened limits
    conflicted (this one then stops as soon as its own first solve finds them so). ``run(x0)`` returns
    the SipResult; ``why`` is "" when the loop ran to its end, else the reason it stopped early.
    """

    def __init__(self, program: Any, problem: Problem, x_orig: np.ndarray, plan_margin: float,
                 options: Any, after_tight: bool = False) -> None:
        from drakevia.certify import problem_certifier

        self.problem, self.x_orig, self.why = problem, x_orig, ""
        spec = problem.spec
        margins = (plan_margin,) if 0.0 < plan_margin < spec.sip.grid_margin else ()
        self.guard = _Guard(program, problem.cons, spec.sip.tolerance, margins,
                            options.continue_at_iteration_limit, options.iteration_budget,
                            options.stop_when_tight, after_tight)
        certifier = problem_certifier(problem)
        self.loop = _Sip(self.guard, problem.cons, spec.sip, spec.solver,  # type: ignore[arg-type]
                         certifier=certifier)
        self.loop.grid = self._seed_grid()
        # Each round solves to a tenth of sip.tolerance (the plan's rounds to 1e-9): the verified tolerance
        # and the impact equalities' (1e-6) still hold with room, and the last digits cost iterations
        # (1-a at t0 0.3 s, ball +1 cm: 7 + 4 SQP iterations instead of 9 + 5).
        self.loop.round_feasibility = self.loop.loose_feasibility
        from drakevia.certify.bound import SAMPLED_ONLY_FAMILIES

        if certifier is not None and not set(SAMPLED_ONLY_FAMILIES) & set(problem.cons.row_family):
            # The certificate proves every row for all t before the loop may stop: its sampled check
            # is the scan grid with the refined maxima (near the peaks), not the 1 ms grid too.
            self.loop.verify_t = self.loop.scan_t

    def _seed_grid(self) -> np.ndarray:
        """The coarse grid plus the peaks of the original motion's nearly active rows on [t0, tf]: the
        original plan's active set, so that the first round already holds the rows that bind."""
        cons, loop = self.problem.cons, self.loop
        t = loop.scan_t
        slack = cons.slack(cons.evaluate(self.x_orig, t, gradient=False).values)
        mid = slack[1:-1]
        hit = (mid > -cons.active_band) & (mid >= slack[:-2]) & (mid >= slack[2:])
        return loop._merge(loop.grid, t[1:-1][np.nonzero(hit)[0]], cons.tf)

    def run(self, x0: np.ndarray) -> SipResult:
        """The loop from X0; a stopped loop's result is its last point, verified."""
        try:
            return self.loop.run(x0)
        except _Stop as stop:
            self.why = f"stopped: {stop.reason}"
            x, outcomes = stop.outcome.x, self.guard.outcomes
            ver = self.problem.cons.verify(x, self.loop.verify_t)
            return SipResult(x, len(outcomes), outcomes, ver, max(ver.report.values()), len(self.loop.grid))


def blocking(problem: Problem, result: SipResult, local: KickPlan, t0: float, grid_t: np.ndarray
             ) -> list[str]:
    """What keeps the re-plan from verifying, worst first, in global time (``grid_t``: the times of
    the verification's grid, in the new piece's clock)."""
    lines = []
    imp = local.impact
    if imp["position_error_m"] > EQUALITY_TOLERANCE:
        lines.append(f"impact position: the toe ends {1e3 * imp['position_error_m']:.3g} mm "
                     f"from the moved ball's contact point")
    if np.radians(imp["rotation_error_deg"]) > EQUALITY_TOLERANCE:
        lines.append(f"impact posture: {imp['rotation_error_deg']:.3g} deg from the planned foot posture")
    if imp["velocity_error_m_s"] > EQUALITY_TOLERANCE:
        lines.append(f"impact velocity: {imp['velocity_error_m_s']:.3g} m/s from the asked toe velocity")
    cons, ver, tol = problem.cons, result.verification, problem.spec.sip.tolerance
    t = t0 + np.asarray(grid_t)
    viol = ver.grid_violation
    if viol.size:
        for col in np.argsort(viol.max(axis=0))[::-1][:3]:
            if viol[:, col].max() <= tol:
                break
            k = int(np.argmax(viol[:, col]))
            lines.append(f"{cons.row_names[col]}: exceeded by {viol[k, col]:.3g} at t = {t[k]:.3f} s")
    if ver.report.get("joint_rad", 0.0) > tol:
        lines.append(f"joint limits: exceeded by {ver.report['joint_rad']:.3g} rad")
    cert = result.certificate
    if cert is not None and not cert.proven:
        from drakevia.certify.bound import SAMPLED_ONLY_FAMILIES

        for f in cert.families:
            if not f.proven and f.family not in SAMPLED_ONLY_FAMILIES:
                lines.append(f"{f.family}: not proven for all t (bound {f.bound:.3g} {f.unit}, "
                             f"{f.worst_row})")
    if not lines:
        lines.append(f"the loop did not verify within {problem.spec.sip.max_rounds} rounds "
                     f"({local.status}; largest violation {max(local.max_violation.values()):.3g})")
    return lines
