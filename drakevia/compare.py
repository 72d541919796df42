"""Via-point versus B-spline, adaptive SIP versus the paper's fixed-grid SQP, on the same kicks.

``run_comparison`` plans every case with every method in one process, checks
every result on a 0.1 ms grid (``GridConstraints.verify``: grid plus refined
local maxima, exact joint extrema), and returns a Markdown report: machine,
table, a minimum-jerk check at equal via-point state, and what the numbers say
about the paper's Discussion claims (a) fewer parameters make re-planning
cheaper, (b) via-point minimum-jerk motions are smoother than B-splines. The
claim statements are computed from the measured rows, never written by hand.

Methods: ``viapoint`` (drakevia.planner.plan/replan: adaptive SIP, SNOPT; its
re-plan is Eq. 10, velocities only, plus the all-X re-plan as a reference),
``viapoint-fixed`` (the same on the paper's fixed 5 ms grid), ``bspline``
(B-spline control points, adaptive SIP, SNOPT; one row per control-point
count), ``slsqp-fd`` / ``slsqp-exact`` (the paper's pipeline, drakevia.slsqp).
Each timing is the wall time of the whole call (initial guess included).
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError

__all__ = ["METHODS", "Row", "equal_state_jerk", "machine_info", "render", "replan_from_state", "run_comparison",
           "through_state"]

METHODS = ("viapoint", "viapoint-fixed", "bspline", "slsqp-fd", "slsqp-exact")
CHECK_STEP_S = 1e-4


@dataclass(frozen=True)
class Row:
    """One (method, case) measurement. Times s, violation in its family's unit, jerk rad^2/s^5, rad/s^3."""

    method: str
    label: str
    case: str
    success: bool
    status: str
    time_s: float
    iterations: int
    f_evals: int
    grad_evals: int
    n_vars: int
    velocity_m_s: list[float]
    objective: str
    violation: float
    worst_family: str
    eq_error: float
    jerk: float
    peak_jerk: float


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


def _check(result: Any, model: Any) -> tuple[float, str, float, float]:
    """(largest violation on the 0.1 ms grid, its family, total jerk, peak |jerk|) of a plan."""
    from .bspline import BsplineBasis, BsplineConstraints, BsplinePlan, peak_abs_jerk
    from .constraints import GridConstraints

    spec = result.kick_spec()
    traj = result.trajectory()
    if isinstance(result, BsplinePlan):
        ctrl = np.asarray(result.control_points_rad)
        basis = BsplineBasis(result.tf, result.n_control, result.order)
        cons = BsplineConstraints(model, basis, ctrl[:, 0], ctrl[:, -1], spec.limits, "fast")
        breaks = basis.breaks
    else:
        cons = GridConstraints(model, traj.basis, np.array(result.start_positions_rad),
                               np.array(result.end_positions_rad), spec.limits, "fast")
        breaks = traj.basis.breaks
    t = np.linspace(0.0, result.tf, round(result.tf / CHECK_STEP_S) + 1)
    report = cons.verify(result.x(), t).report
    family = max(report, key=report.get)
    return report[family], family, float(traj.jerk_cost().sum()), peak_abs_jerk(traj, breaks)


def _row(method: str, label: str, case: str, result: Any, wall: float, model: Any) -> Row:
    viol, family, jerk, peak = _check(result, model)
    imp = result.impact
    vel = list(imp["velocity_m_s"])
    if result.replan is None:
        spec = result.kick_spec()
        kind = spec.impact.kind
        value = vel[0] if kind == "ground" else 2 * vel[0] * vel[2] / 9.80665
        objective = f"V_x {value:.3f} m/s" if kind == "ground" else f"2VxVz/g {value:.3f} m"
    else:
        objective = "min jerk, V = " + ", ".join(f"{v:.3f}" for v in imp["target_velocity_m_s"])
    eq = max(imp["position_error_m"], np.radians(imp["rotation_error_deg"]), imp["velocity_error_m_s"])
    return Row(method, label, case, bool(result.success), str(result.status).split(" (")[0][:40], wall, int(result.iterations),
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
    """method key -> (label, plan function of a spec)."""
    from .bspline import plan_bspline
    from .planner import plan
    from .slsqp import plan_slsqp

    def fixed(spec: Any) -> Any:
        return spec.replace(sip=dataclasses.replace(spec.sip, mode="fixed"))

    out = {"viapoint": ("via-point, adaptive SIP, SNOPT", lambda s: plan(s, model, raise_on_failure=False)),
           "viapoint-fixed": ("via-point, fixed 5 ms, SNOPT", lambda s: plan(fixed(s), model, raise_on_failure=False))}
    for n in control_points:
        out[f"bspline-{n}"] = (f"B-spline N={n}, adaptive SIP, SNOPT", lambda s, n=n: plan_bspline(s, n, model))
    out["slsqp-fd"] = ("via-point, fixed 5 ms, SLSQP FD", lambda s: plan_slsqp(s, "fd", model))
    out["slsqp-exact"] = ("via-point, fixed 5 ms, SLSQP exact", lambda s: plan_slsqp(s, "exact", model))
    return out


def _replanners(key: str, model: Any, target: np.ndarray | None) -> list[tuple[str, str, Any]]:
    """(key, label, function of (source plan, scale, name)) re-plans of one method."""
    from .bspline import replan_bspline
    from .planner import replan
    from .slsqp import replan_slsqp

    if key == "viapoint":
        return [(key, "via-point, adaptive, Eq. 10 (velocities)", lambda p, s, c: replan(p, s, model=model, name=c,
                                                                                        raise_on_failure=False)),
                ("viapoint-all", "via-point, adaptive, all X", lambda p, s, c: replan(
                    p, s, model=model, name=c, raise_on_failure=False, free_angles=True))]
    if key == "viapoint-fixed":
        return [(key, "via-point, fixed 5 ms, Eq. 10", lambda p, s, c: replan(p, s, model=model, name=c,
                                                                             raise_on_failure=False))]
    if key.startswith("bspline"):
        n = key.split("-")[1]
        out = [(key, f"B-spline N={n}, all control points", lambda p, s, c: replan_bspline(p, s, model, name=c))]
        if target is not None:
            out.append((key + "-same", f"B-spline N={n}, via-point's target", lambda p, s, c: replan_bspline(
                p, s, model, target_velocity_m_s=target, name=c)))
        return out
    grads = key.split("-")[1]
    return [(key, f"via-point, fixed 5 ms, SLSQP {grads}, Eq. 10",
             lambda p, s, c: replan_slsqp(p, s, grads, model, name=c))]


def replan_from_state(original: Any, spline: Any, target: np.ndarray, model: Any, name: str) -> Any:
    """The via-point all-X re-plan of ``original`` (a KickPlan) for ``target`` (m/s), least jerk, started
    from X = the B-spline plan ``spline``'s q, qdot at impact instead of the original's X."""
    from .planner import prepare_problem
    from .program import ViaPointProgram
    from .results import build_plan
    from .sip import SipLoop

    wall = time.perf_counter()
    spec = original.kick_spec().replace(start_q_rad=tuple(original.start_positions_rad),
                                        end_q_rad=tuple(original.end_positions_rad), experiment=name)
    model, cons, task = prepare_problem(spec, model)
    tv, traj = np.array([spline.t_via]), spline.trajectory()
    x0 = np.concatenate([traj.value(tv, 0)[0], traj.value(tv, 1)[0]])
    free = np.ones(cons.n_x, bool)
    prog = ViaPointProgram(cons, task, x0, free, spec.impact_index, target_velocity_m_s=target,
                           jerk_quadratic=cons.jerk_quadratic())
    sip = SipLoop(prog, cons, spec.sip, spec.solver)
    x, rounds, outcomes, ver, worst = sip.run(x0)
    return build_plan(spec, model, cons, task, x, outcomes, rounds, len(sip.grid), ver.report,
                      time.perf_counter() - wall, criterion=worst, replan_of=original,
                      scale=float(target[0] / original.impact_velocity_m_s[0]), target_velocity=target, free=free)


def through_state(original: Any, spline: Any, model: Any) -> tuple[float, float, str]:
    """(total jerk, largest violation on the 0.1 ms grid, its family) of the via-point trajectory with
    ``original``'s start and end and the B-spline plan ``spline``'s q, qdot at impact."""
    from .constraints import GridConstraints

    traj, spec = original.trajectory(), original.kick_spec()
    cons = GridConstraints(model, traj.basis, np.array(original.start_positions_rad),
                           np.array(original.end_positions_rad), spec.limits, "fast")
    tv, st = np.array([spline.t_via]), spline.trajectory()
    x = np.concatenate([st.value(tv, 0)[0], st.value(tv, 1)[0]])
    report = cons.verify(x, np.linspace(0.0, original.tf, round(original.tf / CHECK_STEP_S) + 1)).report
    family = max(report, key=report.get)
    return float(cons.trajectory(x).jerk_cost().sum()), report[family], family


def equal_state_jerk(result: Any, model: Any, control_points: Sequence[int] = (8, 10, 12, 16, 24)) -> dict[int, float]:
    """Least total jerk (Eq. A1) of a B-spline with the via-point plan's start, end and impact state
    q(t_via), qdot(t_via), per control-point count: an equality-constrained QP, solved exactly."""
    from .bspline import BsplineBasis, BsplineConstraints

    spec = result.kick_spec()
    t_via = result.t_via[0]
    q, v = np.asarray(result.via_positions_rad[0]), np.asarray(result.via_velocities_rad_s[0])
    out = {}
    for n_ctrl in control_points:
        cons = BsplineConstraints(model, BsplineBasis(result.tf, n_ctrl), np.array(result.start_positions_rad),
                                  np.array(result.end_positions_rad), spec.limits, "fast")
        hess, lin = cons.jerk_quadratic()
        fq, wq, fv, wv = cons.state_maps(t_via)
        a = np.vstack([np.kron(wq, np.eye(cons.n)), np.kron(wv, np.eye(cons.n))])
        b = np.concatenate([q - fq, v - fv])
        kkt = np.block([[hess, a.T], [a, np.zeros((len(b), len(b)))]])
        x = np.linalg.solve(kkt, np.concatenate([-lin, b]))[: cons.n_x]
        out[n_ctrl] = float(cons.trajectory(x).jerk_cost().sum())
    return out


def run_comparison(cases: Sequence[str] = ("1-a", "2-a", "1-a'"), out_dir: str | Path | None = None,
                   methods: Sequence[str] = METHODS, control_points: Sequence[int] = (8, 10),
                   repeats: int = 1) -> str:
    """Run every method on every case; return the Markdown report (also written to ``out_dir``
    as comparison.md with rows.json, if given). Re-plan cases (like 1-a') re-plan each method's own
    plan of the source case (planned untimed first if the source is not itself a case). Each time
    is the median over ``repeats`` calls, after one untimed warm-up plan (imports, first solves)."""
    from .experiments import experiment_spec, is_replan, replan_case
    from .planner import load_model

    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        raise InputError("methods", unknown, "some of " + ", ".join(METHODS))
    model = load_model()
    from .planner import plan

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
                if rkey.endswith("-same"):  # the via-point all-X re-plan started from the spline's impact state
                    n = rkey.split("-")[1]
                    vsrc = source("viapoint", rc.source)
                    through[rkey] = through_state(vsrc, result, model)
                    again, wall = _timed(replan_from_state, (vsrc, result, target, model, case), repeats)
                    rows.append(_row(f"viapoint-from-{n}", f"via-point, all X, from B-spline N={n}'s impact state",
                                     case, again, wall, model))
    doc = render(rows, equal_state, machine_info(), cases, control_points, repeats, through)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "comparison.md").write_text(doc)
        (out / "rows.json").write_text(json.dumps([dataclasses.asdict(r) for r in rows], indent=1))
    return doc


# ------------------------------------------------------------------------------------ report
def _fmt(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}" if abs(x) < 1e5 else f"{x:.3e}"


def _table(rows: Sequence[Row]) -> list[str]:
    head = ("| method | case | ok | solver status | time (s) | iters | f evals | ∇ evals | vars | V at impact (m/s) "
            "| objective | max violation, 0.1 ms grid | impact eq. error | jerk cost (Eq. A1) | peak jerk (rad/s³) |")
    lines = [head, "|" + "---|" * 15]
    for r in rows:
        v = ", ".join(f"{c:.3f}" for c in r.velocity_m_s)
        lines.append(f"| {r.label} | {r.case} | {'yes' if r.success else 'no'} | {r.status} | {r.time_s:.2f} | {r.iterations} | "
                     f"{r.f_evals} | {r.grad_evals} | {r.n_vars} | ({v}) | {r.objective} | "
                     f"{r.violation:.1e} ({r.worst_family}) | {r.eq_error:.1e} | {r.jerk:.4g} | {r.peak_jerk:.4g} |")
    return lines


def _find(rows: Sequence[Row], method: str, case: str) -> Row | None:
    return next((r for r in rows if r.method == method and r.case == case), None)


def _claim_a(rows: Sequence[Row], cases: Sequence[str], control_points: Sequence[int]) -> list[str]:
    from .experiments import is_replan, replan_case

    out = []
    for case in (c for c in cases if is_replan(c)):
        src = replan_case(case).source
        via, via_all = _find(rows, "viapoint", case), _find(rows, "viapoint-all", case)
        splines = [r for n in control_points if (r := _find(rows, f"bspline-{n}", case))]
        if via is None:
            continue
        plan = _find(rows, "viapoint", src)
        plans = [r for n in control_points if (r := _find(rows, f"bspline-{n}", src))]
        if plan and plans:
            out.append(f"- **{src}, plan size.** Via-point X: {plan.n_vars} variables; B-spline: "
                       + ", ".join(f"{r.n_vars} (N={r.method.split('-')[1]})" for r in plans)
                       + ". A B-spline of as few parameters exists (N = 8: two free points per joint, as many as "
                       "one via-point's angle and velocity), so for the plan itself "
                       "'fewer parameters' is a matter of the chosen N, not of the parameterisation.")
        ratio = f" ({via.time_s / plan.time_s:.2f} x its plan's {plan.time_s:.2f} s)" if plan else ""
        out.append(f"- **{case}, decision variables.** The via-point re-plan (Eq. 10) optimises {via.n_vars} "
                   f"velocities; re-optimising all of X takes {via_all.n_vars if via_all else '-'}; the B-spline "
                   f"re-plan must re-optimise every free control point: "
                   + ", ".join(f"{r.n_vars} (N={r.method.split('-')[1]})" for r in splines) + ".")
        text = (f"- **{case}, re-plan time.** Via-point Eq. 10: {via.time_s:.2f} s{ratio}, "
                f"{via.grad_evals} gradient evaluations")
        if via_all:
            text += f"; via-point all X: {via_all.time_s:.2f} s"
        for r in splines:
            text += f"; {r.label.split(',')[0]}: {r.time_s:.2f} s ({r.grad_evals} gradient evaluations)"
        faster = [r for r in splines if r.time_s <= via.time_s]
        text += (". The claim holds here: the velocity-only re-plan is the fastest re-plan"
                 if not faster and (via_all is None or via_all.time_s > via.time_s) else
                 ". The claim does not hold against " + ", ".join(r.label for r in faster) +
                 (" / the all-X re-plan" if via_all and via_all.time_s <= via.time_s else ""))
        out.append(text + ".")
        same_n = [r for r in splines if r.n_vars == (via_all.n_vars if via_all else -1)]
        if via_all and same_n:
            r = same_n[0]
            out.append(f"- **Parameter count versus parameterisation.** At equal size ({r.n_vars} variables) the "
                       f"via-point all-X re-plan took {via_all.time_s:.2f} s and the {r.label.split(',')[0]} "
                       f"re-plan {r.time_s:.2f} s: the saving of Eq. 10 comes from freeing fewer variables "
                       f"({via.time_s:.2f} s), which a B-spline cannot do because no subset of its coefficients "
                       f"is 'the velocity at impact'.")
        for key in ("slsqp-exact", "slsqp-fd", "viapoint-fixed"):
            rp, pl = _find(rows, key, case), _find(rows, key, src)
            if rp and pl:
                out.append(f"- {rp.label.split(', Eq')[0]}: plan {pl.time_s:.2f} s, Eq. 10 re-plan {rp.time_s:.2f} s "
                           f"({rp.time_s / pl.time_s:.2f} x; the paper's fmincon: 99.51 / 572.05 s = 0.17 x).")
    return out or ["- No re-plan case was run, so claim (a) was not measured."]


def _claim_b(rows: Sequence[Row], cases: Sequence[str], equal_state: dict[str, dict[int, float]],
             through: dict[str, tuple[float, float, str]] | None = None) -> list[str]:
    from .experiments import is_replan

    out = []
    for case in (c for c in cases if not is_replan(c)):
        via = _find(rows, "viapoint", case)
        splines = [r for r in rows if r.case == case and r.method.startswith("bspline")]
        if via is None or not splines:
            continue
        parts = [f"{r.label.split(',')[0]}: jerk {r.jerk:.4g}, peak {r.peak_jerk:.4g}, {r.objective}" for r in splines]
        smoother = all(r.jerk >= via.jerk for r in splines)
        out.append(f"- **{case}, planned motions.** Via-point: jerk {via.jerk:.4g}, peak {via.peak_jerk:.4g} rad/s³, "
                   f"{via.objective}; " + "; ".join(parts) + ". " +
                   ("Every B-spline plan is jerkier. " if smoother else
                    "Not every B-spline plan is jerkier: the claim does not hold for these plans. ") +
                   "Jerk is not Eq. 9's objective, and the B-splines reach a different impact velocity, "
                   "so this is not a like-for-like smoothness test.")
    for case, table in equal_state.items():
        via = _find(rows, "viapoint", case)
        if via is None:
            continue
        worst = min(table.values())
        out.append(f"- **{case}, equal via-point state.** Holding the via-point plan's start, end and impact "
                   f"q, qdot, the least-jerk B-spline has jerk " + ", ".join(f"{v:.4g} (N={n})" for n, v in table.items())
                   + f" against the via-point trajectory's {via.jerk:.4g}: at best {worst / via.jerk:.4f} x. "
                   + ("The claim holds in this sense, as theory says (the via-point trajectory is the minimum-jerk "
                      "motion through its conditions); the gap closes as N grows."
                      if worst >= via.jerk * (1 - 1e-9) else "The claim does not hold here."))
    for case in (c for c in cases if is_replan(c)):
        cand = [r for r in rows if r.case == case and (r.method in ("viapoint", "viapoint-all")
                                                        or r.method.startswith("viapoint-from-"))]
        same = [r for r in rows if r.case == case and r.method.endswith("-same")]
        if not (cand and same):
            continue
        best = min(cand, key=lambda r: r.jerk)
        text = "; ".join(f"{r.label}: {r.jerk:.4g}" for r in cand + same)
        lower = [r for r in same if r.jerk < best.jerk]
        line = (f"- **{case}, equal target velocity, least-jerk re-plans under the same constraints** (jerk cost): "
                f"{text}. The smoothest via-point re-plan is {best.label} ({best.jerk:.4g}). ")
        if not lower:
            line += "Every B-spline re-plan is jerkier: the claim holds here."
        else:
            line += ("The claim does not hold here: " + ", ".join(f"{r.label} ({r.jerk:.4g}, {best.jerk / r.jerk:.2f} x "
                                                              "smoother)" for r in lower) + " is smoother.")
            for r in lower:
                if through and r.method in through:
                    jerk, viol, fam = through[r.method]
                    line += (f" The via-point trajectory through that B-spline's impact state has jerk {jerk:.4g} "
                             f"({'below' if jerk <= r.jerk else 'above'} the spline's, as the minimum-jerk property "
                             f"{'says' if jerk <= r.jerk else 'would forbid'}) but violates the limits by {viol:.2g} "
                             f"({fam}): the via-point shape between the impact and the ends is fixed, and under active "
                             "torque / ZMP limits the spline's extra freedom buys a smoother feasible motion.")
        out.append(line)
    return out or ["- No via-point and B-spline pair was run, so claim (b) was not measured."]


def _other(rows: Sequence[Row]) -> list[str]:
    out = []
    fixed = [r for r in rows if "fixed 5 ms" in r.label]
    if fixed:
        worst = max(fixed, key=lambda r: r.violation)
        out.append(f"- **Fixed 5 ms grid.** Feasible on its own points, the paper's grid leaves violations between "
                   f"them of up to {worst.violation:.1e} ({worst.worst_family}, {worst.label}, {worst.case}); the "
                   f"adaptive rows stay within " +
                   f"{max((r.violation for r in rows if 'adaptive' in r.label), default=float('nan')):.1e}.")
    for case in dict.fromkeys(r.case for r in rows):
        plans = [r for r in rows if r.case == case and r.method in ("viapoint",) or
                 (r.case == case and r.method.startswith("bspline") and not r.method.endswith("-same"))]
        if len(plans) > 1 and "min jerk" not in plans[0].objective:
            out.append(f"- **{case}, what each parameterisation reaches** (Eq. 9's objective, all verified "
                       "feasible where ok): " + "; ".join(f"{r.label.split(',')[0]} ({r.n_vars} vars): {r.objective}"
                                                         f"{'' if r.success else ' (failed)'}" for r in plans)
                       + ". One via-point restricts every joint to a two-parameter minimum-jerk family; a spline "
                       "with more control points can find a stronger kick.")
        fd, ex = _find(rows, "slsqp-fd", case), _find(rows, "slsqp-exact", case)
        if fd and ex:
            out.append(f"- **{case}, SLSQP gradients.** Finite differences: {fd.f_evals} grid evaluations, "
                       f"{fd.time_s:.2f} s; exact: {ex.f_evals} value + {ex.grad_evals} Jacobian evaluations, "
                       f"{ex.time_s:.2f} s.")
    return out


def render(rows: Sequence[Row], equal_state: dict[str, dict[int, float]], machine: dict[str, str],
           cases: Sequence[str], control_points: Sequence[int], repeats: int = 1,
           through: dict[str, tuple[float, float, str]] | None = None) -> str:
    """The Markdown report of a comparison run; ``through`` maps a B-spline re-plan's method key to
    (jerk, largest violation, its family) of the via-point trajectory through its impact state."""
    lines = ["# Benchmarks: via-point versus B-spline, adaptive SIP versus fixed-grid SQP", "",
             "Generated by `python bench/compare.py`; every number below was measured in that run.", "",
             "Machine: " + ", ".join(f"{k} {v}" for k, v in machine.items()) + ".", "",
             (f"Cases: {', '.join(cases)}. B-spline: order 6 (degree 5), clamped uniform knots, N = "
             f"{', '.join(map(str, control_points))} control points, 3 fixed at each end; its initial guess is the "
             "least-squares fit (q, qdot at impact exact) to the via-point planner's own IK initial guess (cold "
             "start). A re-plan case re-plans each method's own plan of the source case to the paper's speed "
             "ratio times that plan's impact velocity, warm-started from it. Times are wall times of the whole "
             f"call (median of {repeats}) on a machine shared with other work. f evals / ∇ evals: grid "
             "evaluations without / with the exact Jacobian (SNOPT asks for both at once, so its f evals are 0; "
             "SLSQP FD's count includes its difference quotients). Violation: largest over the families "
             "(N m, m, N, rad) of `GridConstraints.verify` on a 0.1 ms grid with refined maxima and exact joint "
              "extrema."),
             "", "## Results", ""]
    lines += _table(rows)
    if equal_state:
        ns = list(next(iter(equal_state.values())))
        lines += ["", "## Least jerk of a B-spline with the via-point plan's state at impact", "",
                  "| case | via-point jerk | " + " | ".join(f"B-spline N={n}" for n in ns) + " |",
                  "|" + "---|" * (2 + len(ns))]
        for case, table in equal_state.items():
            via = _find(rows, "viapoint", case)
            lines.append(f"| {case} | {via.jerk:.6g} | " + " | ".join(f"{table[n]:.6g}" for n in ns) + " |")
    lines += ["", "## The paper's claims", "",
              "**(a) Via-points need fewer parameters than B-spline coefficients, so re-planning is cheaper.**", ""]
    lines += _claim_a(rows, cases, control_points)
    lines += ["", "**(b) Minimum-jerk via-point trajectories are smoother than B-splines.**", ""]
    lines += _claim_b(rows, cases, equal_state, through)
    other = _other(rows)
    if other:
        lines += ["", "## Other findings", ""] + other
    return "\n".join(lines) + "\n"
