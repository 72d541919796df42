"""plan() and replan(): the paper's SIP (Eq. 9) and partial re-planning (Eq. 10).

Semi-infinite handling:
- ``fixed``: every constraint on one uniform grid (the paper's 5 ms).
- ``adaptive``: solve on a coarse grid, evaluate every constraint on the
  verification grid, add the local maxima of the violation (and the exact
  extrema times of violated joint trajectories), re-solve warm-started; stop
  when the largest violation on the verification grid is within tolerance.
"""

from __future__ import annotations

import time
from functools import lru_cache
from pathlib import Path

import numpy as np

from .constraints import GridConstraints
from .errors import InputError
from .guess import initial_guess
from .program import ViaPointProgram
from .results import KickPlan, build_plan
from .robot import HumanoidModel
from .spec import KickSpec, SipSpec, SolverSpec
from .standing import standing_posture
from .task import KickTask
from .trajectory import MinJerkBasis

__all__ = ["load_model", "plan", "replan"]


@lru_cache(maxsize=4)
def _cached_model(path: str) -> HumanoidModel:
    return HumanoidModel.load(path)


def load_model(robot: str | Path | None = None) -> HumanoidModel:
    """The HumanoidModel of a robot config path (None: HOAP-3), cached per path."""
    from .robot_config import default_robot_config_path

    return _cached_model(str(Path(robot).resolve() if robot else default_robot_config_path()))


def _local_maxima(slack: np.ndarray, floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sample, column) indices of the interior local maxima of each column above ``floor``."""
    mid = slack[1:-1]
    hit = (mid > floor) & (mid >= slack[:-2]) & (mid >= slack[2:])
    k, col = np.nonzero(hit)
    return k + 1, col


def _uniform(tf: float, step: float, interior: bool) -> np.ndarray:
    count = max(int(round(tf / step)), 1)
    t = np.linspace(0.0, tf, count + 1)
    return t[1:-1] if interior else t


class _Sip:
    """Runs the semi-infinite loop for one program and keeps the accounting."""

    def __init__(self, prog: ViaPointProgram, cons: GridConstraints, sip: SipSpec, solver: SolverSpec) -> None:
        self.prog, self.cons, self.sip, self.solver = prog, cons, sip, solver
        tf = cons.basis.tf
        self.verify_t = _uniform(tf, sip.verify_step_s, interior=False)
        self.fixed = sip.mode == "fixed"
        self.grid = _uniform(tf, sip.coarse_step_s, interior=True)
        if self.fixed:
            # The paper's problem: every constraint at every point of one grid. It is
            # solved by exchange over that grid's points (start from a subset, add the
            # nearly active points until all of them hold), which gives the same
            # optimum as putting all points in at once, at a fraction of the cost.
            self.fixed_t = _uniform(tf, sip.fixed_step_s, interior=True)
            stride = max(int(round(sip.coarse_step_s / sip.fixed_step_s)), 1)
            self.grid = self.fixed_t[stride - 1::stride]
        self.joint_pairs = (np.zeros(0), np.zeros(0, dtype=int))
        self.joint_grid = self.grid.copy()

    def _rows(self, x: np.ndarray) -> np.ndarray:
        """After the first round only rows within 25% of their scale of a limit stay in the
        program (an exchange / active-set step); verification covers the rest."""
        slack = self.cons.slack(self.cons.evaluate(x, self.grid, gradient=False).values)
        return slack > -25.0 * self.cons.active_band

    def fixed_grid_check(self, x: np.ndarray):
        """Fixed mode: worst violation on the fixed grid, its nearly active times and joint pairs."""
        slack = self.cons.slack(self.cons.evaluate(x, self.fixed_t, gradient=False).values)
        q = self.cons.joint_values(x, self.fixed_t)
        lo, hi = self.cons.model.position_limits_rad.T
        joint_slack = np.maximum(lo - q, q - hi)
        worst = max(float(slack.max()), float(joint_slack.max()))
        # Add the local maxima of the nearly active rows only: whole runs of
        # neighbouring points would give SNOPT near-parallel, degenerate rows.
        times = self.fixed_t[_local_maxima(slack, -self.cons.active_band)[0]]
        k, j = _local_maxima(joint_slack, -1e-2 * (hi - lo))
        return worst, times, (self.fixed_t[k], j)

    def violations(self, x: np.ndarray):
        """Continuous-time check (grid + refined maxima) and the candidate times to add."""
        ver = self.cons.verify(x, self.verify_t)
        ext = ver.joint_extrema
        lo, hi = self.cons.model.position_limits_rad.T
        # Joint limits are cheap linear rows: around every nearly active exact
        # extremum add a +-10 step window, so the extremum cannot slip past.
        band = 1e-2 * (hi - lo)
        near_lo, near_hi = np.nonzero(lo - ext.min > -band)[0], np.nonzero(ext.max - hi > -band)[0]
        centres = np.concatenate([ext.t_min_s[near_lo], ext.t_max_s[near_hi]])
        joints = np.concatenate([near_lo, near_hi])
        # A window is needed only where none covers the extremum yet (or it is violated).
        violated = np.concatenate([(lo - ext.min)[near_lo], (ext.max - hi)[near_hi]]) > 0
        covered = np.array([np.any((self.joint_pairs[1] == j) & (np.abs(self.joint_pairs[0] - c)
                                                                < 5 * self.sip.verify_step_s))
                            for c, j in zip(centres, joints)], dtype=bool)
        centres, joints = centres[~covered | violated], joints[~covered | violated]
        offsets = self.sip.verify_step_s * np.arange(-10, 11)
        new_joint = ((centres[:, None] + offsets[None, :]).ravel(), np.repeat(joints, len(offsets)))
        # The refined local maxima of every nearly active row (up to 6 per row,
        # worst first), violated or not: one round then catches most peaks.
        peaks = []
        for col in np.unique(ver.peak_rows):
            sel = np.nonzero(ver.peak_rows == col)[0]
            peaks.append(ver.peak_t_s[sel[np.argsort(ver.peak_slack[sel])[::-1][:6]]])
        return ver, [np.concatenate(peaks) if peaks else np.zeros(0), new_joint]

    def _merge(self, grid: np.ndarray, new: np.ndarray, tf: float) -> np.ndarray:
        """Add the new times that are not within 10 us of the grid."""
        spacing = 1e-5
        new = np.unique(new[(new > 0) & (new < tf)])
        if len(grid):
            near = np.min(np.abs(new[:, None] - grid[None, :]), axis=1) < spacing if len(new) else []
            new = new[~np.asarray(near, bool)]
        return np.sort(np.concatenate([grid, new]))

    def run(self, x0: np.ndarray):
        x, rounds, outcomes = x0, 0, []
        started = time.perf_counter()
        while True:
            # The paper's fixed grid takes the limits as they are; the adaptive
            # exchange tightens them by grid_margin (see SipSpec).
            margin = self.sip.grid_margin if self.sip.mode == "adaptive" else 0.0
            # Active-set pruning suits SNOPT, whose iterates stay near the warm start; an
            # interior-point solver (Ipopt) roams and needs every row.
            rows = self._rows(x) if rounds and self.solver.name == "snopt" else None
            feas = 1e-9  # the solver's own tolerance, well inside the verified sip.tolerance
            out = self.prog.solve(self.grid, self.joint_pairs, x, self.solver, margin, rows=rows,
                                  joint_grid_t=self.joint_grid, feasibility=feas)
            if not out.success and margin > 0:
                # The tightened limits can conflict where the true ones do not (a
                # re-plan has few free variables): retry the round untightened.
                outcomes.append(out)
                out = self.prog.solve(self.grid, self.joint_pairs, out.x, self.solver, 0.0, rows=rows,
                                      joint_grid_t=self.joint_grid, feasibility=feas)
            outcomes.append(out)
            rounds += 1
            x = out.x
            if self.fixed:
                worst, peaks, joint_times = self.fixed_grid_check(x)
            else:
                ver, (peaks, joint_times) = self.violations(x)
                worst = max(ver.report.values())
            out_of_time = (self.solver.time_limit_s is not None
                           and time.perf_counter() - started > self.solver.time_limit_s)
            if worst <= self.sip.tolerance or rounds >= self.sip.max_rounds or out_of_time:
                if self.fixed:  # report what happens between the fixed grid's points
                    ver = self.cons.verify(x, self.verify_t)
                return x, rounds, outcomes, ver, worst
            tf = self.cons.basis.tf
            self.grid = self._merge(self.grid, peaks, tf)
            t_new, j_new = joint_times
            inside = (t_new > 0) & (t_new < tf)
            pairs = np.unique(np.round(np.column_stack([
                np.concatenate([self.joint_pairs[0], t_new[inside]]),
                np.concatenate([self.joint_pairs[1], j_new[inside]])]), 9), axis=0)
            self.joint_pairs = (pairs[:, 0], pairs[:, 1].astype(int))


def _prepare(spec: KickSpec, model: HumanoidModel | None):
    model = model or load_model(spec.robot)
    if spec.start_q_rad is None or spec.end_q_rad is None:
        stand = standing_posture(model, spec.pelvis_drop_m).q_rad
    start = np.array(spec.start_q_rad) if spec.start_q_rad is not None else stand
    end = np.array(spec.end_q_rad) if spec.end_q_rad is not None else stand
    for name, q in (("start_q_rad", start), ("end_q_rad", end)):
        if q.shape != (model.n,):
            raise InputError(name, list(q), f"{model.n} joint angles in rad, in the order {list(model.joint_names)}")
    basis = MinJerkBasis(spec.tf_s, spec.via_times_s)
    cons = GridConstraints(model, basis, start, end, spec.limits, spec.solver.dynamics)
    task = KickTask.from_spec(spec, model, start)
    return model, cons, task


def plan(spec: KickSpec, model: HumanoidModel | None = None, raise_on_failure: bool = True) -> KickPlan:
    """Plan a kick (Eq. 9): optimise X = {theta_via, thetadot_via} of every controlled joint."""
    wall = time.perf_counter()
    model, cons, task = _prepare(spec, model)
    x0 = initial_guess(model, cons, task, spec)
    prog = ViaPointProgram(cons, task, x0, np.ones(cons.n_x, bool), spec.impact_index)
    sip = _Sip(prog, cons, spec.sip, spec.solver)
    x, rounds, outcomes, ver, worst = sip.run(x0)
    result = build_plan(spec, model, cons, task, x, outcomes, rounds, len(sip.grid), ver.report,
                        time.perf_counter() - wall, criterion=worst)
    if raise_on_failure and not result.success:
        raise result.failure_error(cons, ver.grid_violation)
    return result


def replan(original: KickPlan, scale: float = 0.5, sip: SipSpec | None = None,
           solver: SolverSpec | None = None, model: HumanoidModel | None = None,
           raise_on_failure: bool = True, name: str | None = None, free_angles: bool = False) -> KickPlan:
    """Partial re-planning (Eq. 10): keep theta_via, re-optimise thetadot_via only.

    ``free_angles=True`` instead re-optimises all of X (the "from scratch"
    baseline a B-spline parameterisation would need), keeping the toe pose
    equalities; the comparison shows what Eq. 10 saves.

    The impact velocity becomes ``scale`` times the original's (all three
    components); among the motions that do this under every constraint, the
    smoothest (least total jerk, Eq. A1) is chosen. Warm-started from the
    original via-point velocities scaled by ``scale``.
    """
    if not (np.isfinite(scale) and 0.0 < scale <= 2.0):
        raise InputError("scale", scale, "a factor in (0, 2] of the original impact velocity")
    spec = original.kick_spec()
    spec = spec.replace(sip=sip or spec.sip, solver=solver or spec.solver,
                        start_q_rad=tuple(original.start_positions_rad),
                        end_q_rad=tuple(original.end_positions_rad),
                        experiment=name or (f"{spec.experiment}'" if spec.experiment else None))
    wall = time.perf_counter()
    model, cons, task = _prepare(spec, model)
    x_orig = original.x()
    free = np.zeros(cons.n_x, bool)
    n = cons.n
    for i in range(cons.m):
        free[2 * n * i + n: 2 * n * (i + 1)] = True
    if free_angles:
        free[:] = True
    target = scale * np.asarray(original.impact["velocity_m_s"])
    x_init = x_orig.copy()
    x_init[free] *= scale
    prog = ViaPointProgram(cons, task, x_orig, free, spec.impact_index, target_velocity_m_s=target,
                           jerk_quadratic=cons.jerk_quadratic())
    sip_run = _Sip(prog, cons, spec.sip, spec.solver)
    x, rounds, outcomes, ver, worst = sip_run.run(x_init)
    result = build_plan(spec, model, cons, task, x, outcomes, rounds, len(sip_run.grid), ver.report,
                        time.perf_counter() - wall, criterion=worst,
                        replan_of=original, scale=scale, target_velocity=target, free=free)
    if raise_on_failure and not result.success:
        raise result.failure_error(cons, ver.grid_violation)
    return result
