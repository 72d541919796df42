"""The Markdown report of a comparison run (``drakevia.baselines.compare``).

``render`` lays out the machine, the results table, the least-jerk B-spline at
the via-point plan's impact state, and what the numbers say about the paper's
Discussion claims (a) fewer parameters make re-planning cheaper, (b) via-point
minimum-jerk motions are smoother than B-splines. The claim statements are
computed from the measured rows, never written by hand.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["Row", "render"]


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


def _fmt(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}" if abs(x) < 1e5 else f"{x:.3e}"


def _table(rows: Sequence[Row]) -> list[str]:
    head = ("| method | case | ok | solver status | time (s) | iters | f evals | ∇ evals | vars "
            "| V at impact (m/s) | objective | max violation, 0.1 ms grid | impact eq. error "
            "| jerk cost (Eq. A1) | peak jerk (rad/s³) |")
    lines = [head, "|" + "---|" * 15]
    for r in rows:
        v = ", ".join(f"{c:.3f}" for c in r.velocity_m_s)
        lines.append(f"| {r.label} | {r.case} | {'yes' if r.success else 'no'} | {r.status} | "
                     f"{r.time_s:.2f} | {r.iterations} | {r.f_evals} | {r.grad_evals} | {r.n_vars} | ({v}) | "
                     f"{r.objective} | "
                     f"{r.violation:.1e} ({r.worst_family}) | {r.eq_error:.1e} | {r.jerk:.4g} | "
                     f"{r.peak_jerk:.4g} |")
    return lines


def _find(rows: Sequence[Row], method: str, case: str) -> Row | None:
    return next((r for r in rows if r.method == method and r.case == case), None)


def _claim_a(rows: Sequence[Row], cases: Sequence[str], control_points: Sequence[int]) -> list[str]:
    from drakevia.planning.experiments import is_replan, replan_case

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
                       + ". A B-spline of as few parameters exists (N = 8: two free points per joint, as "
                       "many as one via-point's angle and velocity), so for the plan itself "
                       "'fewer parameters' is a matter of the chosen N, not of the parameterisation.")
        ratio = f" ({via.time_s / plan.time_s:.2f} x its plan's {plan.time_s:.2f} s)" if plan else ""
        out.append(f"- **{case}, decision variables.** The via-point re-plan (Eq. 10) optimises {via.n_vars} "
                   f"velocities; re-optimising all of X takes {via_all.n_vars if via_all else '-'}; the "
                   f"B-spline re-plan must re-optimise every free control point: "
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
            out.append(f"- **Parameter count versus parameterisation.** At equal size ({r.n_vars} variables) "
                       f"the via-point all-X re-plan took {via_all.time_s:.2f} s and the "
                       f"{r.label.split(',')[0]} re-plan {r.time_s:.2f} s: the saving of Eq. 10 comes from "
                       f"freeing fewer variables ({via.time_s:.2f} s), which a B-spline cannot do because no "
                       f"subset of its coefficients is 'the velocity at impact'.")
        for key in ("slsqp-exact", "slsqp-fd", "viapoint-fixed"):
            rp, pl = _find(rows, key, case), _find(rows, key, src)
            if rp and pl:
                out.append(f"- {rp.label.split(', Eq')[0]}: plan {pl.time_s:.2f} s, Eq. 10 re-plan "
                           f"{rp.time_s:.2f} s ({rp.time_s / pl.time_s:.2f} x; the paper's fmincon: "
                           f"99.51 / 572.05 s = 0.17 x).")
    return out or ["- No re-plan case was run, so claim (a) was not measured."]


def _claim_b(rows: Sequence[Row], cases: Sequence[str], equal_state: dict[str, dict[int, float]],
             through: dict[str, tuple[float, float, str]] | None = None) -> list[str]:
    from drakevia.planning.experiments import is_replan

    out = []
    for case in (c for c in cases if not is_replan(c)):
        via = _find(rows, "viapoint", case)
        splines = [r for r in rows if r.case == case and r.method.startswith("bspline")]
        if via is None or not splines:
            continue
        parts = [f"{r.label.split(',')[0]}: jerk {r.jerk:.4g}, peak {r.peak_jerk:.4g}, {r.objective}"
                 for r in splines]
        smoother = all(r.jerk >= via.jerk for r in splines)
        out.append(f"- **{case}, planned motions.** Via-point: jerk {via.jerk:.4g}, peak "
                   f"{via.peak_jerk:.4g} rad/s³, {via.objective}; " + "; ".join(parts) + ". " +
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
                   f"q, qdot, the least-jerk B-spline has jerk "
                   + ", ".join(f"{v:.4g} (N={n})" for n, v in table.items())
                   + f" against the via-point trajectory's {via.jerk:.4g}: at best {worst / via.jerk:.4f} x. "
                   + ("The claim holds in this sense, as theory says (the via-point trajectory is the "
                      "minimum-jerk motion through its conditions); the gap closes as N grows."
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
        line = (f"- **{case}, equal target velocity, least-jerk re-plans under the same constraints** "
                f"(jerk cost): {text}. The smoothest via-point re-plan is {best.label} ({best.jerk:.4g}). ")
        if not lower:
            line += "Every B-spline re-plan is jerkier: the claim holds here."
        else:
            line += ("The claim does not hold here: "
                     + ", ".join(f"{r.label} ({r.jerk:.4g}, {best.jerk / r.jerk:.2f} x smoother)"
                                 for r in lower)
                     + " is smoother.")
            for r in lower:
                if through and r.method in through:
                    jerk, viol, fam = through[r.method]
                    line += (f" The via-point trajectory through that B-spline's impact state has jerk "
                             f"{jerk:.4g} ({'below' if jerk <= r.jerk else 'above'} the spline's, as the "
                             f"minimum-jerk property {'says' if jerk <= r.jerk else 'would forbid'}) but "
                             f"violates the limits by {viol:.2g} ({fam}): the via-point shape between the "
                             "impact and the ends is fixed, and under active torque / ZMP limits the "
                             "spline's extra freedom buys a smoother feasible motion.")
        out.append(line)
    return out or ["- No via-point and B-spline pair was run, so claim (b) was not measured."]


def _other(rows: Sequence[Row]) -> list[str]:
    out = []
    fixed = [r for r in rows if "fixed 5 ms" in r.label]
    if fixed:
        worst = max(fixed, key=lambda r: r.violation)
        out.append(f"- **Fixed 5 ms grid.** Feasible on its own points, the paper's grid leaves violations "
                   f"between them of up to {worst.violation:.1e} ({worst.worst_family}, {worst.label}, "
                   f"{worst.case}); the adaptive rows stay within " +
                   f"{max((r.violation for r in rows if 'adaptive' in r.label), default=float('nan')):.1e}.")
    for case in dict.fromkeys(r.case for r in rows):
        plans = [r for r in rows if r.case == case and r.method in ("viapoint",) or
                 (r.case == case and r.method.startswith("bspline") and not r.method.endswith("-same"))]
        if len(plans) > 1 and "min jerk" not in plans[0].objective:
            out.append(f"- **{case}, what each parameterisation reaches** (Eq. 9's objective, all verified "
                       "feasible where ok): "
                       + "; ".join(f"{r.label.split(',')[0]} ({r.n_vars} vars): {r.objective}"
                                   f"{'' if r.success else ' (failed)'}" for r in plans)
                       + ". One via-point restricts every joint to a two-parameter minimum-jerk family; a "
                       "spline with more control points can find a stronger kick.")
        fd, ex = _find(rows, "slsqp-fd", case), _find(rows, "slsqp-exact", case)
        if fd and ex:
            out.append(f"- **{case}, SLSQP gradients.** Finite differences: {fd.f_evals} grid evaluations, "
                       f"{fd.time_s:.2f} s; exact: {ex.f_evals} value + {ex.grad_evals} Jacobian "
                       f"evaluations, {ex.time_s:.2f} s.")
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
             f"{', '.join(map(str, control_points))} control points, 3 fixed at each end; its initial guess "
             "is the least-squares fit (q, qdot at impact exact) to the via-point planner's own IK initial "
             "guess (cold start). A re-plan case re-plans each method's own plan of the source case to the "
             "paper's speed ratio times that plan's impact velocity, warm-started from it. Times are wall "
             "times of the "
             f"whole call (median of {repeats}) on a machine shared with other work. f evals / ∇ evals: grid "
             "evaluations without / with the exact Jacobian (SNOPT asks for both at once, so its f evals are "
             "0; SLSQP FD's count includes its difference quotients). Violation: largest over the families "
             "(N m, m, N, rad) of `GridConstraints.verify` on a 0.1 ms grid with refined maxima and exact "
             "joint extrema."),
             "", "## Results", ""]
    lines += _table(rows)
    if equal_state:
        ns = list(next(iter(equal_state.values())))
        lines += ["", "## Least jerk of a B-spline with the via-point plan's state at impact", "",
                  "| case | via-point jerk | " + " | ".join(f"B-spline N={n}" for n in ns) + " |",
                  "|" + "---|" * (2 + len(ns))]
        for case, table in equal_state.items():
            via = _find(rows, "viapoint", case)
            assert via is not None, f"{case}: an equal-state row without its via-point plan"
            lines.append(f"| {case} | {via.jerk:.6g} | " + " | ".join(f"{table[n]:.6g}" for n in ns) + " |")
    lines += ["", "## The paper's claims", "",
              "**(a) Via-points need fewer parameters than B-spline coefficients, "
              "so re-planning is cheaper.**",
              ""]
    lines += _claim_a(rows, cases, control_points)
    lines += ["", "**(b) Minimum-jerk via-point trajectories are smoother than B-splines.**", ""]
    lines += _claim_b(rows, cases, equal_state, through)
    other = _other(rows)
    if other:
        lines += ["", "## Other findings", ""] + other
    return "\n".join(lines) + "\n"
