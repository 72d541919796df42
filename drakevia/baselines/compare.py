"""Via-point versus B-spline, adaptive SIP versus the paper's fixed-grid SQP, on the same kicks: the runs.

``run_comparison`` plans every case with every method in one process, checks
every result on a 0.1 ms grid (``GridConstraints.verify``: grid plus refined
local maxima, exact joint extrema), computes a minimum-jerk check at equal
via-point state, and returns the Markdown report of ``drakevia.baselines.report``.

Methods: ``viapoint`` (drakevia.planning.pipeline.plan/replan: adaptive SIP, SNOPT; its
re-plan is Eq. 10, velocities only, plus the all-X re-plan as a reference),
``viapoint-fixed`` (the same on the paper's fixed 5 ms grid), ``bspline``
(B-spline control points, adaptive SIP, SNOPT; one row per control-point
count), ``slsqp-fd`` / ``slsqp-exact`` (the paper's pipeline, drakevia.baselines.slsqp),
``kto`` (Drake's KinematicTrajectoryOptimization, drakevia.baselines.kto; plans only).
Each timing is the wall time of the whole call (initial guess included).
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from drakevia._io import atomic_write_text
from drakevia.baselines.report import Row, render
from drakevia.errors import InputError
from drakevia.model.humanoid import GRAVITY_M_S2, HumanoidModel
from drakevia.planning.results import KickPlan
from drakevia.trajectory.parameterisation import (
    BsplineParameterisation,
    ViaPointParameterisation,
)

if TYPE_CHECKING:
    from drakevia.baselines.bspline import BsplinePlan
    from drakevia.planning.pipeline import PlanResult
    from drakevia.planning.spec import KickSpec

    class _Compared(PlanResult, Protocol):
        """A plan of either method: KickPlan and BsplinePlan both record their re-plan (None for a plan)."""

        @property
        def replan(self) -> dict[str, Any] | None:
            """The re-plan's source, scale and target (None for a plan from scratch)."""
            ...

__all__ = ["METHODS", "equal_state_jerk", "machine_info", "replan_from_spline_state", "run_comparison",
           "through_state"]

METHODS = ("viapoint", "viapoint-fixed", "bspline", "slsqp-fd", "slsqp-exact", "kto")
CHECK_STEP_S = 1e-4


def machine_info() -> dict[str, str]:
    """nproc, CPU model, Python, drake, numpy and scipy versions."""
    from importlib.metadata import version

    cpu = "unknown"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                   if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    out = {"nproc": str(os.cpu_count()), "cpu": cpu, "python": platform.python_version()}
    for pkg in ("drake", "numpy", "scipy"):
        try:
            out[pkg] = version(pkg)
        except Exception:  # noqa: BLE001 - a missing package is reported, not fatal
            out[pkg] = "not installed"
    return out


def _parameterisation(result: PlanResult) -> ViaPointParameterisation | BsplineParameterisation:
    """The parameterisation that a plan's X lives in."""
    from drakevia.baselines.bspline import BsplinePlan
    from drakevia.trajectory.bspline import BsplineBasis

    if isinstance(result, BsplinePlan):
        ctrl = np.asarray(result.control_points_rad)
        basis = BsplineBasis(result.tf, result.n_control, result.order)
        return BsplineParameterisation(basis, ctrl[:, 0], ctrl[:, -1], result.t_via)
    assert isinstance(result, KickPlan)
    return result.parameterisation()


def _check(result: PlanResult, model: HumanoidModel) -> tuple[float, str, float, float]:
    """(largest violation on the 0.1 ms grid, its family, total jerk, peak |jerk|) of a plan."""
    from drakevia.planning.constraints import GridConstraints
    from drakevia.trajectory.bspline import peak_abs_jerk

    param = _parameterisation(result)
    cons = GridConstraints(model, param, result.kick_spec().limits, "fast")
    traj = param.trajectory(result.x())
    t = np.linspace(0.0, param.tf, round(param.tf / CHECK_STEP_S) + 1)
    report = cons.verify(result.x(), t).report
    family = max(report, key=report.__getitem__)
    return report[family], family, float(traj.jerk_cost().sum()), peak_abs_jerk(traj, param.basis.breaks)


def _row(method: str, label: str, case: str, result: _Compared, wall: float, model: HumanoidModel) -> Row:
    viol, family, jerk, peak = _check(result, model)
    imp = result.impact
    vel = list(imp["velocity_m_s"])
    if result.replan is None:
        spec = result.kick_spec()
        kind = spec.impact.kind
        value = vel[0] if kind == "ground" else 2 * vel[0] * vel[2] / GRAVITY_M_S2
        objective = f"V_x {value:.3f} m/s" if kind == "ground" else f"2VxVz/g {value:.3f} m"
    else:
        objective = "min jerk, V = " + ", ".join(f"{v:.3f}" for v in imp["target_velocity_m_s"])
    eq = max(imp["position_error_m"], np.radians(imp["rotation_error_deg"]), imp["velocity_error_m_s"])
    return Row(method, label, case, bool(result.success), str(result.status).split(" (")[0][:40], wall,
               int(result.iterations),
               int(result.evaluations["constraint"]), int(result.evaluations["gradient"]),
               int(result.decision_variables), vel, objective, viol, family, float(eq), jerk, peak)


def _timed(fn: Any, args: tuple[Any, ...], repeats: int = 1) -> tuple[Any, float]:
    """(last result of fn(*args), median wall time in s over ``repeats`` calls)."""
    times, out = [], None
    for _ in range(max(repeats, 1)):
        start = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - start)
    return out, float(np.median(times))


def _planners(model: Any, control_points: Sequence[int]) -> dict[str, tuple[str, Any]]:
    """Method key -> (label, plan function of a spec)."""
    from drakevia.baselines.bspline import plan_bspline
    from drakevia.baselines.slsqp import plan_slsqp
    from drakevia.planning.pipeline import plan

    def fixed(spec: Any) -> Any:
        return spec.replace(sip=dataclasses.replace(spec.sip, mode="fixed"))

    out: dict[str, tuple[str, Callable[[KickSpec], _Compared]]] = {
        "viapoint": ("via-point, adaptive SIP, SNOPT", lambda s: plan(s, model, raise_on_failure=False)),
        "viapoint-fixed": ("via-point, fixed 5 ms, SNOPT",
                           lambda s: plan(fixed(s), model, raise_on_failure=False))}
    def spline(n: int) -> Callable[[KickSpec], _Compared]:
        return lambda s: plan_bspline(s, n, model)

    for n in control_points:
        out[f"bspline-{n}"] = (f"B-spline N={n}, adaptive SIP, SNOPT", spline(n))
    out["slsqp-fd"] = ("via-point, fixed 5 ms, SLSQP FD", lambda s: plan_slsqp(s, "fd", model))
    out["slsqp-exact"] = ("via-point, fixed 5 ms, SLSQP exact", lambda s: plan_slsqp(s, "exact", model))
    return out


def _replanners(key: str, model: Any, target: np.ndarray | None) -> list[tuple[str, str, Any]]:
    """(key, label, function of (source plan, scale, name)) re-plans of one method."""
    from drakevia.baselines.bspline import replan_bspline
    from drakevia.baselines.slsqp import replan_slsqp
    from drakevia.planning.pipeline import replan

    if key == "viapoint":
        return [(key, "via-point, adaptive, Eq. 10 (velocities)",
                 lambda p, s, c: replan(p, s, model=model, name=c, raise_on_failure=False)),
                ("viapoint-all", "via-point, adaptive, all X", lambda p, s, c: replan(
                    p, s, model=model, name=c, raise_on_failure=False, free_angles=True))]
    if key == "viapoint-fixed":
        return [(key, "via-point, fixed 5 ms, Eq. 10", lambda p, s, c: replan(p, s, model=model, name=c,
                                                                             raise_on_failure=False))]
    if key.startswith("bspline"):
        n = key.split("-")[1]
        out = [(key, f"B-spline N={n}, all control points",
                lambda p, s, c: replan_bspline(p, s, model, name=c))]
        if target is not None:
            out.append((key + "-same", f"B-spline N={n}, via-point's target", lambda p, s, c: replan_bspline(
                p, s, model, target_velocity_m_s=target, name=c)))
        return out
    grads = key.split("-")[1]
    return [(key, f"via-point, fixed 5 ms, SLSQP {grads}, Eq. 10",
             lambda p, s, c: replan_slsqp(p, s, grads, model, name=c))]


def replan_from_spline_state(original: KickPlan, spline: BsplinePlan, target: np.ndarray,
                             model: HumanoidModel, name: str) -> KickPlan:
    """The via-point all-X re-plan of ``original`` for ``target`` (m/s), least jerk, started from
    X = the B-spline plan ``spline``'s q, qdot at impact instead of the original's X."""
    from drakevia.planning.build import ReplanInfo, build_plan
    from drakevia.planning.pipeline import Pipeline, run_pipeline
    from drakevia.planning.problem import Problem
    from drakevia.planning.program import ViaPointProgram
    from drakevia.planning.sip import SipResult

    spec = original.kick_spec().replace(start_q_rad=tuple(original.start_positions_rad),
                                        end_q_rad=tuple(original.end_positions_rad), experiment=name)
    tv, traj = np.array([spline.t_via]), spline.trajectory()
    x0 = np.concatenate([traj.value(tv, 0)[0], traj.value(tv, 1)[0]])
    scale = float(target[0] / original.impact_velocity_m_s[0])

    def program(problem: Problem, x: np.ndarray) -> ViaPointProgram:
        return ViaPointProgram(problem.cons, problem.task, x, np.ones(problem.param.n_x, bool),
                               target_velocity_m_s=target)

    def finish(problem: Problem, result: SipResult, wall_s: float) -> KickPlan:
        info = ReplanInfo(original, scale, target, np.ones(x0.size, bool))
        return build_plan(problem, result, wall_s, info)

    return run_pipeline(Pipeline(spec, lambda problem: x0, program, finish, model=model,
                                 raise_on_failure=False))


def through_state(original: KickPlan, spline: BsplinePlan, model: HumanoidModel) -> tuple[float, float, str]:
    """(total jerk, largest violation on the 0.1 ms grid, its family) of the via-point trajectory with
    ``original``'s start and end and the B-spline plan ``spline``'s q, qdot at impact."""
    from drakevia.planning.constraints import GridConstraints

    param = _parameterisation(original)
    cons = GridConstraints(model, param, original.kick_spec().limits, "fast")
    tv, st = np.array([spline.t_via]), spline.trajectory()
    x = np.concatenate([st.value(tv, 0)[0], st.value(tv, 1)[0]])
    report = cons.verify(x, np.linspace(0.0, original.tf, round(original.tf / CHECK_STEP_S) + 1)).report
    family = max(report, key=report.__getitem__)
    return float(param.trajectory(x).jerk_cost().sum()), report[family], family


def equal_state_jerk(result: Any, model: Any,
                     control_points: Sequence[int] = (8, 10, 12, 16, 24)) -> dict[int, float]:
    """Least total jerk (Eq. A1) of a B-spline with the via-point plan's start, end and impact state
    q(t_via), qdot(t_via), per control-point count: an equality-constrained QP, solved exactly."""
    from drakevia.trajectory.bspline import BsplineBasis

    t_via = result.t_via[0]
    q, v = np.asarray(result.via_positions_rad[0]), np.asarray(result.via_velocities_rad_s[0])
    out = {}
    for n_ctrl in control_points:
        param = BsplineParameterisation(BsplineBasis(result.tf, n_ctrl), np.array(result.start_positions_rad),
                                        np.array(result.end_positions_rad), t_via)
        hess, lin = param.jerk_quadratic()
        fq, wq, fv, wv = param.state_maps(t_via)
        a = np.vstack([np.kron(wq, np.eye(param.n)), np.kron(wv, np.eye(param.n))])
        b = np.concatenate([q - fq, v - fv])
        kkt = np.block([[hess, a.T], [a, np.zeros((len(b), len(b)))]])
        x = np.linalg.solve(kkt, np.concatenate([-lin, b]))[: param.n_x]
        out[n_ctrl] = float(param.trajectory(x).jerk_cost().sum())
    return out


def run_comparison(cases: Sequence[str] = ("1-a", "2-a", "1-a'"), out_dir: str | Path | None = None,
                   methods: Sequence[str] = METHODS, control_points: Sequence[int] = (8, 10),
                   repeats: int = 1) -> str:
    """Run every method on every case; return the Markdown report (also written to ``out_dir``
    as comparison.md with rows.json, if given). Re-plan cases (like 1-a') re-plan each method's own
    plan of the source case (planned untimed first if the source is not itself a case). Each time
    is the median over ``repeats`` calls, after one untimed warm-up plan (imports, first solves)."""
    from drakevia.model.loading import load_model
    from drakevia.planning.experiments import experiment_spec, is_replan, replan_case

    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        raise InputError("methods", unknown, "some of " + ", ".join(METHODS))
    model = load_model()
    from drakevia.planning.pipeline import plan

    plan(experiment_spec("1-a"), model, raise_on_failure=False)  # warm-up, untimed
    planners = {k: v for k, v in _planners(model, control_points).items()
                if k in methods or (k.startswith("bspline-") and "bspline" in methods)}
    rows: list[Row] = []
    sources: dict[tuple[str, str], Any] = {}
    equal_state: dict[str, dict[int, float]] = {}
    through: dict[str, tuple[float, float, str]] = {}

    def source(key: str, name: str) -> Any:
        if (key, name) not in sources:
            sources[(key, name)] = planners[key][1](experiment_spec(name))
        return sources[(key, name)]

    for case in cases:
        if not is_replan(case):
            for key, (label, fn) in planners.items():
                result, wall = _timed(fn, (experiment_spec(case),), repeats)
                sources[(key, case)] = result
                rows.append(_row(key, label, case, result, wall, model))
            if "kto" in methods:  # Drake's KinematicTrajectoryOptimization (plans only)
                from drakevia.baselines.kto import kto_row
                rows.append(kto_row(case, model, repeats))
            if "viapoint" in planners:
                equal_state[case] = equal_state_jerk(sources[("viapoint", case)], model)
            continue
        rc = replan_case(case)
        target = None
        if "viapoint" in planners:
            target = rc.scale * source("viapoint", rc.source).impact_velocity_m_s
        for key in planners:
            src = source(key, rc.source)
            for rkey, label, fn in _replanners(key, model, target):
                result, wall = _timed(fn, (src, rc.scale, case), repeats)
                rows.append(_row(rkey, label, case, result, wall, model))
                # the via-point all-X re-plan started from the spline's impact state
                if rkey.endswith("-same"):
                    n = rkey.split("-")[1]
                    vsrc = source("viapoint", rc.source)
                    through[rkey] = through_state(vsrc, result, model)
                    again, wall = _timed(replan_from_spline_state, (vsrc, result, target, model, case),
                                         repeats)
                    rows.append(_row(f"viapoint-from-{n}",
                                     f"via-point, all X, from B-spline N={n}'s impact state",
                                     case, again, wall, model))
    doc = render(rows, equal_state, machine_info(), cases, control_points, repeats, through)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "comparison.md", doc)  # a Ctrl-C while writing leaves the old file whole
        atomic_write_text(out / "rows.json", json.dumps([dataclasses.asdict(r) for r in rows], indent=1))
    return doc
