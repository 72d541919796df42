"""Re-planning in mid-kick (issue 17, part 2): wall time of replan_from_state.

For 1-a and 2-a, the ball moved by dx, dy in {-1, 0, +1} cm at t0 in {0.1, 0.3, 0.5} s
(27 re-plans per case), each timed once from a warm process (the model loaded
once). Prints per case the median and worst wall time, how many re-plans
verified (the rest returned the fallback, the original plan), SIP rounds and
gradient evaluations, and the largest verified violation. Target (issue 17):
median <= 50 ms on this 2-core machine.
Run: python bench/bench_online.py [--cases 1-a 2-a] [--t0 0.1 0.3 0.5]
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import time

from drakevia.model.loading import load_model
from drakevia.planning.experiments import experiment_spec
from drakevia.planning.online import replan_from_state
from drakevia.planning.pipeline import plan


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", nargs="+", default=["1-a", "2-a"])
    parser.add_argument("--t0", nargs="+", type=float, default=[0.1, 0.3, 0.5])
    parser.add_argument("--shifts", nargs="+", type=float, default=[-0.01, 0.0, 0.01])
    args = parser.parse_args()
    model = load_model()
    print("| case | re-plans | verified | median (ms) | worst (ms) | median SIP rounds | median gradient evals |")
    print("|---|---|---|---|---|---|---|")
    for name in args.cases:
        original = plan(experiment_spec(name), model)
        times, ok, rounds, grads, worst_viol = [], 0, [], [], 0.0
        for t0, dx, dy in itertools.product(args.t0, args.shifts, args.shifts):
            start = time.perf_counter()
            result = replan_from_state(original, t0, (dx, dy), model=model)
            times.append(time.perf_counter() - start)
            if result.success:
                ok += 1
                rounds.append(result.sip_rounds)
                grads.append(result.evaluations["gradient"])
                worst_viol = max(worst_viol, max(result.max_violation.values()))
            else:
                print(f"  {name} t0 = {t0} s, ball ({dx:+.2f}, {dy:+.2f}) m: fallback; "
                      f"{'; '.join(result.replan['blocking'][:2])}")
        med_r = statistics.median(rounds) if rounds else float("nan")
        med_g = statistics.median(grads) if grads else float("nan")
        print(f"| {name} | {len(times)} | {ok} | {1e3 * statistics.median(times):.0f} | {1e3 * max(times):.0f} "
              f"| {med_r} | {med_g} |   (largest violation of the verified ones {worst_viol:.1e})")


if __name__ == "__main__":
    main()
