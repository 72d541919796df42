"""The semi-infinite loop (Eq. 9 on a finite grid, refined until it holds in continuous time).

Semi-infinite handling:
- ``fixed``: every constraint on one uniform grid (the paper's 5 ms), solved by
  exchange over that grid's points.
- ``adaptive``: solve on a coarse grid, evaluate every constraint on the
  verification grid, add the local maxima of the violation (and the exact
  extrema times of violated joint trajectories), re-solve warm-started; stop
  when the largest violation on the verification grid is within tolerance.

``SipLoop`` drives any program with the ``ViaPointProgram.solve`` signature
(the via-point program, and the B-spline one of ``drakevia.baselines.bspline``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from drakevia import progress
from drakevia.planning.constraints import GridConstraints, Verification
from drakevia.planning.independent_rows import independent_rows
from drakevia.planning.program import ProgramOutcome, ViaPointProgram
from drakevia.planning.spec import SipSpec, SolverSpec
from drakevia.planning.velocity_limits import fixed_velocity_check, velocity_windows

__all__ = ["SCAN_STRIDE", "SipLoop", "SipResult", "uniform_grid"]

SCAN_STRIDE = 5  # the between-rounds scan's step, in verification steps (1 ms -> 5 ms)


@dataclass(frozen=True)
class SipResult:
    """What a semi-infinite loop (or any solve stage of a pipeline) hands on to the result.

    Attributes:
        x: the full X of the last round.
        rounds: solve rounds (SIP rounds; 1 for a single solve).
        outcomes: every solver run, in order.
        verification: the continuous-time check of ``x``.
        criterion: the loop's own feasibility measure (the continuous-time violation,
            or the violation on a fixed grid's points).
        grid_points: the size of the last round's grid.
        certificate: the proof for all t of ``x`` (``drakevia.certify.Certificate``), when the
            loop was given a certifier.
    """

    x: np.ndarray
    rounds: int
    outcomes: list[ProgramOutcome]
    verification: Verification
    criterion: float
    grid_points: int
    certificate: Any = None


def _local_maxima(slack: np.ndarray, floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sample, column) indices of the interior local maxima of each column above ``floor``."""
    mid = slack[1:-1]
    hit = (mid > floor) & (mid >= slack[:-2]) & (mid >= slack[2:])
    k, col = np.nonzero(hit)
    return k + 1, col


def uniform_grid(tf: float, step: float, interior: bool) -> np.ndarray:
    """Times (s) of a uniform grid over [0, tf] with about ``step`` spacing; without
    the end points when ``interior``."""
    count = max(round(tf / step), 1)
    t = np.linspace(0.0, tf, count + 1)
    return t[1:-1] if interior else t


class SipLoop:
    """Runs the semi-infinite loop for one program and keeps the accounting.

    ``run(x0)`` returns a :class:`SipResult`; ``grid`` holds the grid of the last round.
    ``straight_to_loose``: a tightened solve that found its rows infeasible within sip.tolerance of the
    true limits is re-solved at once with the looser feasibility (``run``); False keeps the untightened
    re-solve at the solver's own tolerance in between (the on-line loop's fail-fast guard reads its outcome).
    """

    straight_to_loose = True
    round_feasibility = 1e-9  # each round's solver tolerance, well inside the verified sip.tolerance

    def __init__(self, prog: ViaPointProgram, cons: GridConstraints, sip: SipSpec, solver: SolverSpec,
                 certifier: Callable[[np.ndarray], Any] | None = None) -> None:
        self.prog, self.cons, self.sip, self.solver = prog, cons, sip, solver
        self.certifier = certifier  # x -> Certificate (drakevia.certify), run when the loop would stop
        tf = cons.tf
        self.verify_t = uniform_grid(tf, sip.verify_step_s, interior=False)
        # Between rounds a scan on a grid SCAN_STRIDE times coarser (plus the refined maxima)
        # finds the next points to add; the full verification grid is evaluated only for a
        # point that the scan finds feasible, and its answer is the one the loop reports.
        self.scan_t = uniform_grid(tf, sip.verify_step_s * SCAN_STRIDE, interior=False)
        self.fixed = sip.mode == "fixed"
        self.grid = uniform_grid(tf, sip.coarse_step_s, interior=True)
        if self.fixed:
            # The paper's problem: every constraint at every point of one grid. It is
            # solved by exchange over that grid's points (start from a subset, add the
            # nearly active points until all of them hold), which gives the same
            # optimum as putting all points in at once, at a fraction of the cost.
            self.fixed_t = uniform_grid(tf, sip.fixed_step_s, interior=True)
            stride = max(round(sip.coarse_step_s / sip.fixed_step_s), 1)
            self.grid = self.fixed_t[stride - 1::stride]
        self.joint_pairs = (np.zeros(0), np.zeros(0, dtype=int))
        self.joint_grid = self.grid.copy()
        # SNOPT stays near its warm start, so the coarse scan's peaks are the ones it needs next.
        # Ipopt's barrier iterates roam: fed the scan's coarser peaks it wandered between rounds
        # (re-plan 2-b': 500-iteration rounds, violation 1e-2 after 5 rounds); fed the full
        # verification's it converges (3 rounds, 1e-8), and its own solves dwarf the check.
        self.scan_between_rounds = solver.active_set
        self.thinning = False  # Ipopt: thin the foot-height rows (set by the first failed solve)
        self._scan: tuple[np.ndarray, Any] | None = None  # (x, evaluation) of the last scan

    @property
    def loose_feasibility(self) -> float:
        """The looser solver tolerance, a tenth of sip.tolerance (the re-solve after a conflict at rounding
        level; every round of the on-line loop)."""
        return 0.1 * self.sip.tolerance

    def _rows(self, x: np.ndarray) -> np.ndarray:
        """After the first round only rows within 25% of their scale of a limit stay in the
        program (an exchange / active-set step); verification covers the rest.

        Measured and not kept: keeping only rows within one limit span of their limit in the
        first round and 10% afterwards cut rows x gradient evaluations by a third over Tables
        1-2, but sent the m = 3 plan of 1-a (78 variables) to violations of 5-19 between rounds,
        where this rule converges.
        """
        slack = self.cons.slack(self.cons.evaluate(x, self.grid, gradient=False).values)
        return slack > -25.0 * self.cons.active_band

    def _solve(self, x: np.ndarray, margin: float, rows: np.ndarray | None, feasibility: float,
               outcomes: list[ProgramOutcome]) -> ProgramOutcome:
        """One solve of the round's program from ``x``.

        When Ipopt fails, the failed run joins ``outcomes`` and the solve is repeated from ``x``
        with a linearly independent subset of the nearly active foot-height rows
        (``planning.independent_rows``: their near-parallel rows at lift-off and touch-down are
        what drives its multipliers up); every later solve of the loop is thinned from the start.
        """
        free = getattr(self.prog, "free", None)
        can_thin = self.solver.name == "ipopt" and free is not None and len(self.grid) > 0
        if not (can_thin and self.thinning):
            out = self.prog.solve(self.grid, self.joint_pairs, x, self.solver, margin, rows=rows,
                                  joint_grid_t=self.joint_grid, feasibility=feasibility,
                                  handback=self.sip.tolerance)
            if out.success or not can_thin:
                return out
            outcomes.append(out)
            self.thinning = True
        assert free is not None  # can_thin holds
        thin = independent_rows(self.cons, x, self.grid, free)
        return self.prog.solve(self.grid, self.joint_pairs, x, self.solver, margin,
                               rows=thin if rows is None else np.asarray(rows, bool) & thin,
                               joint_grid_t=self.joint_grid, feasibility=feasibility,
                               handback=self.sip.tolerance)

    def _grid_worst(self, x: np.ndarray) -> float:
        """The largest violation of the grid rows on the current grid (each family's unit)."""
        return float(self.cons.slack(self.cons.evaluate(x, self.grid, gradient=False).values).max())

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
        v_worst, (v_t, v_j) = fixed_velocity_check(self.cons, x, self.fixed_t)  # limits.joint_velocity
        return max(worst, v_worst), times, (np.concatenate([self.fixed_t[k], v_t]), np.concatenate([j, v_j]))

    def violations(self, x: np.ndarray, scan: bool = False):
        """Continuous-time check (grid + refined maxima) and the candidate times to add; on
        the coarser scan grid when ``scan`` (a search for points, not a verification)."""
        known = None  # the last scan of this x: its samples are part of the verification grid
        if not scan and self._scan is not None and np.array_equal(self._scan[0], x):
            known = self._scan[1]
        grid = self.scan_t if scan else self.verify_t
        ver = self.cons.verify(x, grid) if known is None else self.cons.verify(x, grid, known=known)
        if scan and ver.evaluation is not None:
            self._scan = (np.array(x, float), ver.evaluation)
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
        v_t, v_j = velocity_windows(self.cons, ver, self.joint_pairs, self.sip.verify_step_s)  # joint rates
        new_joint = (np.concatenate([new_joint[0], v_t]), np.concatenate([new_joint[1], v_j]))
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

    def run(self, x0: np.ndarray) -> SipResult:
        """Solve, verify in continuous time, refine the grid; until it holds or the budget ends."""
        x, rounds, history, relaxed = x0, 0, [], False
        outcomes: list[ProgramOutcome] = []
        started = time.perf_counter()
        while True:
            # The paper's fixed grid takes the limits as they are; the adaptive
            # exchange tightens them by grid_margin (see SipSpec).
            margin = self.sip.grid_margin if self.sip.mode == "adaptive" else 0.0
            # Active-set pruning suits SNOPT, whose iterates stay near the warm start; an
            # interior-point solver (Ipopt) roams and needs every row.
            rows = self._rows(x) if rounds and self.solver.active_set else None
            feas = self.round_feasibility
            if relaxed:  # an earlier round's limits conflicted at rounding level: start where it ended
                margin, feas = 0.0, self.loose_feasibility
            out = self._solve(x, margin, rows, feas, outcomes)
            close = not out.success and self._grid_worst(out.x) <= self.sip.tolerance
            conflict = close and self.straight_to_loose and out.status.startswith("kInfeasibleConstraints")
            if not out.success and margin > 0 and not conflict:
                # The tightened limits can conflict where the true ones do not (a
                # re-plan has few free variables): retry the round untightened.
                outcomes.append(out)
                out = self._solve(out.x, 0.0, rows, feas, outcomes)
                close = not out.success and self._grid_worst(out.x) <= self.sip.tolerance
            # A tightened solve that found its rows infeasible at a point within sip.tolerance of the true
            # limits goes straight to the looser re-solve below: the untightened one at 1e-9 failed there as
            # well (re-plan 2-b': 23 ms with the SQP, 18 with SNOPT, for nothing). Not after other failures:
            # Talos' ground kick's round 5 ended "line search failed" there, and without the untightened
            # solve every later round ran at the true limits (SNOPT took over one: 0.6 -> 4.6 s).
            if close:
                # Infeasible only at the solver's own 1e-9 (rounding level) but feasible well within
                # the verified tolerance: re-solve at a tenth of sip.tolerance so that it can converge.
                outcomes.append(out)
                out = self._solve(out.x, 0.0, rows, self.loose_feasibility, outcomes)
                # the next rounds' rows are this round's and a few more: they conflict the same way
                # (re-plan 2-b', SQP: rounds 3 and 4 each failed tightened and untightened, 80-120 ms
                # a solve, before the looser solve converged in 8 ms)
                relaxed = out.success
            outcomes.append(out)
            rounds += 1
            x = out.x
            out_of_time = (self.solver.time_limit_s is not None
                           and time.perf_counter() - started > self.solver.time_limit_s)
            if self.fixed:
                worst, peaks, joint_times = self.fixed_grid_check(x)
            else:  # between rounds a 5 ms scan finds the new points; the last check is the full grid
                ver, (peaks, joint_times) = self.violations(x, scan=self.scan_between_rounds)
                worst = max(ver.report.values())
            history.append(worst)  # early stop: the solver fails and 3 more rounds did not cut the violation
            stalled = not out.success and len(history) >= 4 and worst >= 0.9 * min(history[-4:-1])
            done = worst <= self.sip.tolerance or rounds >= self.sip.max_rounds or out_of_time or stalled
            if done and not self.fixed:  # what the loop reports is always the full verification grid
                ver, (peaks, joint_times) = self.violations(x)
                worst = max(ver.report.values())
            progress.report(f"SIP round {rounds}: {len(self.grid)} grid points, "
                            f"largest violation {worst:.2e}, {out.status}")
            if worst <= self.sip.tolerance or rounds >= self.sip.max_rounds or out_of_time or stalled:
                if self.fixed:  # report what happens between the fixed grid's points
                    ver = self.cons.verify(x, self.verify_t)
                cert = self.certifier(x) if self.certifier is not None else None
                # Where the proof for all t fails, its failing intervals' times join the grid (adaptive).
                retry = bool(cert is not None and not cert.proven and cert.failed_t_s and not self.fixed
                             and worst <= self.sip.tolerance and rounds < self.sip.max_rounds
                             and not out_of_time and not stalled)
                if not retry:
                    return SipResult(x, rounds, outcomes, ver, worst, len(self.grid), cert)
                assert cert is not None  # retry holds only with a certificate
                peaks = np.concatenate([peaks, cert.failed_t_s])
            tf = self.cons.tf
            self.grid = self._merge(self.grid, peaks, tf)
            t_new, j_new = joint_times
            inside = (t_new > 0) & (t_new < tf)
            pairs = np.unique(np.round(np.column_stack([
                np.concatenate([self.joint_pairs[0], t_new[inside]]),
                np.concatenate([self.joint_pairs[1], j_new[inside]])]), 9), axis=0)
            self.joint_pairs = (pairs[:, 0], pairs[:, 1].astype(int))
