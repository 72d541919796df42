"""What a planning command prints about the plan it wrote."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from drakevia.planning.results import KickPlan

__all__ = ["save_and_report", "summary"]


def summary(plan: KickPlan) -> str:
    """One line: the impact velocity, solve time, SIP rounds, grid, evaluations, violation and status."""
    v = plan.impact_velocity_m_s
    worst = max(plan.max_violation.values())
    return (f"{plan.experiment or 'kick'}: V = ({v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f}) m/s, "
            f"{plan.solve_time_s:.2f} s, {plan.sip_rounds} SIP rounds, {plan.grid_points} grid points, "
            f"{plan.evaluations['gradient']} gradient evaluations, max violation {worst:.1e}, "
            f"solver {plan.solver}: {plan.status}")


def save_and_report(result: KickPlan, out: Path) -> int:
    """Save ``result`` to ``out`` (atomically), print its summary and the path; returns 0."""
    result.save(out)
    print(summary(result))
    print(f"wrote {out}")
    return 0
