"""Per-case differences between two ``drakevia table1 --out DIR`` runs (before and after a change).

Prints, per case: success in each, V (m/s) of each and the difference, the cost of
each (Eq. 9's objective, or a re-plan's total jerk) and its relative difference,
the largest violation of each, and a re-check of the after-plan on a 0.1 ms grid
(``GridConstraints.verify`` with refined maxima and exact joint extrema).
Run: python bench/compare_table1.py BEFORE_DIR AFTER_DIR [--no-recheck]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np


def _recheck(path: Path) -> float:
    """Largest violation of the plan in ``path`` on a 0.1 ms grid."""
    from drakevia.model.loading import load_model
    from drakevia.planning.ball_rows import ball_clearance
    from drakevia.planning.constraints import GridConstraints
    from drakevia.planning.results import KickPlan
    from drakevia.planning.task import KickTask

    plan = KickPlan.load(path)
    param, spec, model = plan.parameterisation(), plan.kick_spec(), load_model()
    task = KickTask.from_spec(spec, model, np.asarray(plan.start_positions_rad))  # the foot-ball rows' ball
    cons = GridConstraints(model, param, spec.limits, "fast", ball_clearance(spec, model, task))
    t = np.linspace(0.0, param.tf, round(param.tf / 1e-4) + 1)
    return max(cons.verify(plan.x(), t).report.values())


def _cost(d: dict[str, Any]) -> float:
    cost = d["cost"]
    return float(cost if not isinstance(cost, dict) else next(iter(cost.values())))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--no-recheck", action="store_true")
    args = parser.parse_args()
    print("| case | ok before/after | V before (m/s) | V after (m/s) | max |dV| (m/s) | cost before | cost after "
          "| rel. cost diff | rounds before/after | time before/after (s) | violation before | violation after "
          "| after on 0.1 ms |")
    print("|---" * 13 + "|")
    for path in sorted(Path(args.after).glob("*.json")):
        before_path = Path(args.before) / path.name
        if not before_path.exists():
            continue
        b, a = json.loads(before_path.read_text()), json.loads(path.read_text())
        vb, va = np.array(b["impact"]["velocity_m_s"]), np.array(a["impact"]["velocity_m_s"])
        cb, ca = _cost(b), _cost(a)
        fine = "-" if args.no_recheck else f"{_recheck(path):.1e}"
        print(f"| {a['experiment']} | {b['success']}/{a['success']} | {np.round(vb, 4).tolist()} | "
              f"{np.round(va, 4).tolist()} | {np.abs(va - vb).max():.1e} | {cb:.6g} | {ca:.6g} | "
              f"{(ca - cb) / abs(cb) if cb else 0.0:+.1e} | {b['sip_rounds']}/{a['sip_rounds']} | "
              f"{b['solve_time_s']:.2f}/{a['solve_time_s']:.2f} | {max(b['max_violation'].values()):.1e} | "
              f"{max(a['max_violation'].values()):.1e} | {fine} |", flush=True)


if __name__ == "__main__":
    main()
