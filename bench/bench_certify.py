"""Certificate cost on the twelve plans of Tables 1 and 2 (``drakevia table1 --out DIR``).

For each saved plan: median wall time and median CPU time (process time: what the
certificate costs on a quiet core, since the machine is shared) of ``certify`` (the
constraints are rebuilt once, outside the timing, as plan() has them at hand),
intervals, passes, whether it is proven, and the cost relative to the plan's own solve
time. The load average is printed before and after. Targets: median
<= 50 ms per plan, <= 20 ms per re-plan, never over 0.2 s.
Run: python bench/bench_certify.py DIR [--degree 2] [--initial 64] [--batch 40] [--split 4] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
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
    parser.add_argument("--batch", type=int, default=CertifyOptions.batch)
    parser.add_argument("--split", type=int, default=CertifyOptions.split)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    model = load_model()
    rows, times, cpus = [], {"plan": [], "re-plan": []}, {"plan": [], "re-plan": []}
    print("load average (1, 5, 15 min): {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    print(f"{'case':6s} {'kind':8s} {'wall ms':>8s} {'cpu ms':>7s} {'intervals':>9s} {'passes':>6s} "
          f"{'proven':>6s} {'plan s':>7s} {'ratio':>6s}")
    for path in sorted(Path(args.plans).glob("*.json")):
        kick = KickPlan.load(path)
        cons = prepare_problem(kick.kick_spec(), model).cons
        opt = CertifyOptions(degree=args.degree, initial_intervals=args.initial, batch=args.batch, split=args.split,
                             feasibility=kick.kick_spec().sip.tolerance)
        x = kick.x()
        cert = certify(cons, x, opt)
        wall = median_time(lambda c=cons, x=x, o=opt: certify(c, x, o), repeats=args.repeats)
        cpu = []
        for _ in range(args.repeats):
            t0 = time.process_time()
            certify(cons, x, opt)
            cpu.append(time.process_time() - t0)
        kind = "re-plan" if is_replan(kick.experiment or path.stem) else "plan"
        times[kind].append(wall)
        cpus[kind].append(statistics.median(cpu))
        rows.append(wall)
        print(f"{path.stem:6s} {kind:8s} {1e3 * wall:8.1f} {1e3 * statistics.median(cpu):7.1f} "
              f"{cert.intervals:9d} {cert.rounds:6d} {cert.proven!s:>6s} {kick.solve_time_s:7.2f} "
              f"{wall / kick.solve_time_s:6.1%}")
    for kind, ts in times.items():
        if ts:
            print(f"median per {kind}: wall {1e3 * statistics.median(ts):.1f} ms "
                  f"(max {1e3 * max(ts):.1f} ms), cpu {1e3 * statistics.median(cpus[kind]):.1f} ms "
                  f"(max {1e3 * max(cpus[kind]):.1f} ms)")
    print(f"largest wall: {1e3 * max(rows):.1f} ms")
    print("load average (1, 5, 15 min): {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))


if __name__ == "__main__":
    main()
