"""plan() and replan(): the paper's SIP (Eq. 9) and partial re-planning (Eq. 10), on one pipeline.

Every planner in drakevia (plan, replan, the B-spline baseline, the paper's SLSQP
pipeline) is the same four stages, run by :func:`run_pipeline`:

1. ``prepare_problem``: the model, the parameterisation of X, the rows, the task;
2. a start point X0 (``Pipeline.guess``);
3. a program over the free entries of X (``Pipeline.program``), solved by a loop
   (``Pipeline.loop``: the semi-infinite loop of ``drakevia.planning.sip`` by default);
4. the result (``Pipeline.finish``), which checks itself; a failed result raises
   when ``raise_on_failure``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar

import numpy as np

from drakevia.errors import InputError, PlanningError
from drakevia.model.humanoid import HumanoidModel
from drakevia.planning.build import ReplanInfo, build_plan
from drakevia.planning.guess import clearance_continuation, given_guess, initial_guess
from drakevia.planning.problem import (
    ParameterisationFactory,
    Problem,
    prepare_problem,
    via_points,
)
from drakevia.planning.program import ViaPointProgram
from drakevia.planning.rest_ends import check_rest_ends
from drakevia.planning.results import KickPlan
from drakevia.planning.sip import SipLoop, SipResult
from drakevia.planning.spec import KickSpec, SipSpec, SolverSpec

if TYPE_CHECKING:
    from drakevia.planning.constraints import GridConstraints

__all__ = ["Pipeline", "PlanResult", "check_scale", "plan", "prepare_problem", "replan", "run_pipeline"]


class PlanResult(Protocol):
    """What every planner's result offers (KickPlan and the B-spline baseline's BsplinePlan)."""

    # Read-only properties, so that frozen dataclasses (KickPlan, BsplinePlan) satisfy the protocol.
    @property
    def experiment(self) -> str | None:
        """The experiment's name (None for a free spec)."""
        ...

    @property
    def success(self) -> bool:
        """Whether the plan is feasible on the verification grid and reached the task."""
        ...

    @property
    def status(self) -> str:
        """The solver's status of the last round."""
        ...

    @property
    def solve_time_s(self) -> float:
        """Wall time of the whole pipeline, s."""
        ...

    @property
    def iterations(self) -> int:
        """Solver iterations summed over the rounds."""
        ...

    @property
    def sip_rounds(self) -> int:
        """Rounds of the semi-infinite loop."""
        ...

    @property
    def grid_points(self) -> int:
        """Constraint samples of the last round."""
        ...

    @property
    def evaluations(self) -> dict[str, int]:
        """Evaluation counts by kind."""
        ...

    @property
    def decision_variables(self) -> int:
        """Length of X."""
        ...

    @property
    def impact(self) -> dict[str, Any]:
        """The impact state (time, toe position and velocity, ...)."""
        ...

    @property
    def cost(self) -> float:
        """The Eq. A1 jerk cost."""
        ...

    @property
    def max_violation(self) -> dict[str, float]:
        """Worst violation per constraint family on the verification grid."""
        ...

    @property
    def impact_velocity_m_s(self) -> np.ndarray:
        """(3,) toe velocity at impact, m/s."""
        ...

    def kick_spec(self) -> KickSpec:
        """The spec that was planned."""
        ...

    def x(self) -> np.ndarray:
        """The optimised decision vector X."""
        ...

    def failure_error(self, cons: GridConstraints, viol: np.ndarray) -> PlanningError:
        """The PlanningError naming what failed, from the rows ``cons`` and their violations ``viol``."""
        ...


R = TypeVar("R", bound=PlanResult)


class Loop(Protocol):
    """A solve stage: from X0 to a :class:`SipResult`."""

    def run(self, x0: np.ndarray) -> SipResult: ...


def sip_loop(program: ViaPointProgram, problem: Problem) -> Loop:
    """The default solve stage: the semi-infinite loop of the spec's ``sip`` and ``solver``."""
    from drakevia.certify import problem_certifier

    return SipLoop(program, problem.cons, problem.spec.sip, problem.spec.solver,
                   certifier=problem_certifier(problem))  # proves the limits for all t before it stops


@dataclass(frozen=True)
class Pipeline(Generic[R]):
    """The stages of one planning run (module docstring).

    Attributes:
        spec: the request.
        guess: X0 of the problem.
        program: the program over X, given the problem and X0.
        finish: the result from the problem, the loop's result and the wall time (s).
        model: the robot (None: the spec's).
        parameterisation: the layout of X (default: the paper's via-points).
        loop: the solve stage (default: the semi-infinite loop).
        raise_on_failure: raise the result's PlanningError when it did not succeed.
        prepare: the first stage, (spec, model, parameterisation) -> Problem (default
            ``prepare_problem``; a re-plan from the state at t0 builds the rest of the motion).
    """

    spec: KickSpec
    guess: Callable[[Problem], np.ndarray]
    program: Callable[[Problem, np.ndarray], Any]
    finish: Callable[[Problem, SipResult, float], R]
    model: HumanoidModel | None = None
    parameterisation: ParameterisationFactory = via_points
    loop: Callable[[Any, Problem], Loop] = sip_loop
    raise_on_failure: bool = True
    prepare: Callable[[KickSpec, HumanoidModel | None, ParameterisationFactory], Problem] = prepare_problem


def run_pipeline(pipeline: Pipeline[R]) -> R:
    """Run the stages: prepare -> guess -> program -> loop -> result; the wall time covers all of it."""
    wall = time.perf_counter()
    problem = pipeline.prepare(pipeline.spec, pipeline.model, pipeline.parameterisation)
    if pipeline.prepare is prepare_problem and pipeline.parameterisation is via_points:
        check_rest_ends(problem)  # from rest to rest: the rows at t = 0 and tf are the same for every X
    x0 = pipeline.guess(problem)
    program = pipeline.program(problem, x0)
    outcome = pipeline.loop(program, problem).run(x0)
    result = pipeline.finish(problem, outcome, time.perf_counter() - wall)
    if pipeline.raise_on_failure and not result.success:
        raise result.failure_error(problem.cons, outcome.verification.grid_violation)
    return result


def check_scale(scale: Any) -> float:
    """A re-plan's velocity factor, checked: in (0, 2]."""
    if isinstance(scale, bool) or not isinstance(scale, (int, float, np.floating, np.integer)) \
            or not (np.isfinite(scale) and 0.0 < scale <= 2.0):
        raise InputError("scale", scale, "a factor in (0, 2] of the original impact velocity")
    return float(scale)


def plan(spec: KickSpec, model: HumanoidModel | None = None, raise_on_failure: bool = True,
         initial_x: Any = None) -> KickPlan:
    """Plan a kick (Eq. 9): optimise X = {theta_via, thetadot_via} of every controlled joint.

    ``initial_x`` warm-starts the solver from that X (e.g. a neighbouring kick's ``x()``)
    instead of the automatic guess; it must have this spec's layout (InputError otherwise).
    Where the automatic guess fails and the spec has a floor clearance, the plan is tried
    again from its optimum without the clearance (``guess.clearance_continuation``); its
    ``solve_time_s`` then covers all three runs.
    """
    def program(problem: Problem, x0: np.ndarray) -> ViaPointProgram:
        return ViaPointProgram(problem.cons, problem.task, x0, np.ones(problem.param.n_x, bool))

    guess = initial_guess if initial_x is None else given_guess(initial_x)
    pipe = Pipeline(spec, guess, program, build_plan, model=model, raise_on_failure=raise_on_failure)
    if initial_x is not None or spec.limits.foot_clearance_m == 0.0:
        return run_pipeline(pipe)
    failed: PlanningError | None = None
    wall = time.perf_counter()
    try:  # the automatic start; where it fails, the clearance continuation (planning.guess)
        result = run_pipeline(pipe)
        if result.success:
            return result
    except PlanningError as exc:
        failed = exc
    start = clearance_continuation(spec, model, plan)
    again = plan(spec, model, raise_on_failure=False, initial_x=start) if start is not None else None
    if again is not None and again.success:
        return dataclasses.replace(again, solve_time_s=time.perf_counter() - wall)  # all three runs
    if failed is not None:
        raise failed
    return result


def replan_spec(original: KickPlan, sip: SipSpec | None, solver: SolverSpec | None,
                name: str | None) -> KickSpec:
    """The spec of a re-plan: the original's, from its own start and end postures."""
    spec = original.kick_spec()
    return spec.replace(sip=sip or spec.sip, solver=solver or spec.solver,
                        start_q_rad=tuple(original.start_positions_rad),
                        end_q_rad=tuple(original.end_positions_rad),
                        experiment=name or (f"{spec.experiment}'" if spec.experiment else None))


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
    scale = check_scale(scale)
    x_orig = original.x()
    target = scale * np.asarray(original.impact["velocity_m_s"])

    def guess(problem: Problem) -> np.ndarray:
        x_init = x_orig.copy()
        x_init[problem.param.replan_mask(free_angles)] *= scale
        return x_init

    def program(problem: Problem, x0: np.ndarray) -> ViaPointProgram:
        free = problem.param.replan_mask(free_angles)
        return ViaPointProgram(problem.cons, problem.task, x_orig, free, target_velocity_m_s=target)

    def finish(problem: Problem, result: SipResult, wall_s: float) -> KickPlan:
        info = ReplanInfo(original, scale, target, problem.param.replan_mask(free_angles))
        return build_plan(problem, result, wall_s, info)

    spec = replan_spec(original, sip, solver, name)
    return run_pipeline(Pipeline(spec, guess, program, finish, model=model,
                                 raise_on_failure=raise_on_failure))
