"""plan() and replan(): the paper's SIP (Eq. 9) and partial re-planning (Eq. 10).

The semi-infinite loop itself (fixed or adaptive grid) is ``drakevia.planning.sip``.
"""

from __future__ import annotations

import time

import numpy as np

from drakevia.errors import InputError
from drakevia.model.humanoid import HumanoidModel
from drakevia.model.loading import load_model
from drakevia.model.standing import standing_posture
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.guess import initial_guess
from drakevia.planning.program import ViaPointProgram
from drakevia.planning.results import KickPlan, build_plan
from drakevia.planning.sip import SipLoop
from drakevia.planning.spec import KickSpec, SipSpec, SolverSpec
from drakevia.planning.task import KickTask
from drakevia.trajectory.minjerk import MinJerkBasis

__all__ = ["plan", "prepare_problem", "replan"]


def prepare_problem(spec: KickSpec, model: HumanoidModel | None = None):
    """The model, grid constraints and kick task of a spec (standing start/end by default)."""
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
    model, cons, task = prepare_problem(spec, model)
    x0 = initial_guess(model, cons, task, spec)
    prog = ViaPointProgram(cons, task, x0, np.ones(cons.n_x, bool), spec.impact_index)
    sip = SipLoop(prog, cons, spec.sip, spec.solver)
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
    model, cons, task = prepare_problem(spec, model)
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
    sip_run = SipLoop(prog, cons, spec.sip, spec.solver)
    x, rounds, outcomes, ver, worst = sip_run.run(x_init)
    result = build_plan(spec, model, cons, task, x, outcomes, rounds, len(sip_run.grid), ver.report,
                        time.perf_counter() - wall, criterion=worst,
                        replan_of=original, scale=scale, target_velocity=target, free=free)
    if raise_on_failure and not result.success:
        raise result.failure_error(cons, ver.grid_violation)
    return result
