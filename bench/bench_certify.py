"""Certificate cost on the twelve plans of Tables 1 and 2 (``drakevia table1 --out DIR``).

For each saved plan: median wall time of ``certify`` (the problem is rebuilt once,
outside the timing, as plan() has it at hand), intervals, passes, whether it is
proven, and the cost relative to the plan's own solve time. Targets: median
<= 50 ms per plan, <= 20 ms per re-plan, never over 0.2 s.
Run: python bench/bench_certify.py DIR [--degree 2] [--initial 64] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _timing import median_time

from drakevia.certify import CertifyOptions, certify
from drakevia.model.loading import load_model
from drakevia.planning.experiments import is_replan
from drakevia.planning.pipeline import prepare_problem
from drakevia.planning.results import KickPlan


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("plans", help="directory of plan JSON files (drakevia table1 --out DIR)")
    parser.add_argument("--degree", type=int, default=CertifyOptions.degree)
    parser.add_argument("--initial", type=int, default=CertifyOptions.initial_intervals)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    model = load_model()
    rows, times = [], {"plan": [], "re-plan": []}
    print(f"{'case':6s} {'kind':8s} {'certify ms':>10s} {'intervals':>9s} {'passes':>6s} {'proven':>6s} "
          f"{'plan s':>7s} {'ratio':>6s}")
    for path in sorted(Path(args.plans).glob("*.json")):
        kick = KickPlan.load(path)
        cons = prepare_problem(kick.kick_spec(), model).cons
        opt = CertifyOptions(degree=args.degree, initial_intervals=args.initial,
                             feasibility=kick.kick_spec().sip.tolerance)
        x = kick.x()
        cert = certify(cons, x, opt)
        wall = median_time(lambda c=cons, x=x, o=opt: certify(c, x, o), repeats=args.repeats)
        kind = "re-plan" if is_replan(kick.experiment or path.stem) else "plan"
        times[kind].append(wall)
        rows.append(wall)
        print(f"{path.stem:6s} {kind:8s} {1e3 * wall:10.1f} {cert.intervals:9d} {cert.rounds:6d} "
              f"{cert.proven!s:>6s} {kick.solve_time_s:7.2f} {wall / kick.solve_time_s:6.1%}")
    for kind, ts in times.items():
        if ts:
            print(f"median per {kind}: {1e3 * statistics.median(ts):.1f} ms (max {1e3 * max(ts):.1f} ms)")
    print(f"largest: {1e3 * max(rows):.1f} ms")


if __name__ == "__main__":
    main()
