"""Re-planning in mid-kick (issue 17, part 2): wall time of replan_from_state, new beside old.

For 1-a and 2-a, the ball moved by dx, dy in {-1, 0, +1} cm at t0 in {0.1, 0.3, 0.5} s
(27 re-plans per case), each timed once from a warm process (the model loaded
once). Each re-plan runs with the current code and, right after it in the same
process (so under the same load), with the code of a git ref (``--baseline``,
default ``main``: its ``drakevia/planning/online.py`` loaded as a module beside
the current one; ``--baseline none`` skips it). Prints per case and code the
median and worst wall time, how many re-plans verified (the rest returned the
fallback, the original plan), how many carry a proven certificate, the median SIP
rounds, SNOPT major iterations and grid evaluations with the Jacobian of the
verified ones (work that the load of the machine does not change), and the
largest verified violation. Target (issue 17): median <= 50 ms on
this 2-core machine.
Run: python bench/bench_online.py [--cases 1-a 2-a] [--t0 0.1 0.3 0.5] [--baseline main]
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

from drakevia.model.loading import load_model
from drakevia.planning.experiments import experiment_spec
from drakevia.planning.online import OnlineOptions, replan_from_state
from drakevia.planning.pipeline import plan


def baseline_module(ref: str) -> ModuleType:
    """``drakevia/planning/online.py`` of git ref ``ref``, imported as ``online_baseline``."""
    root = Path(__file__).resolve().parent.parent
    source = subprocess.run(["git", "-C", str(root), "show", f"{ref}:drakevia/planning/online.py"],
                            check=True, capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp(prefix="drakevia_bench_")) / "online_baseline.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("online_baseline", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["online_baseline"] = module
    spec.loader.exec_module(module)
    return module


def _row(name: str, code: str, runs: list[tuple[float, object]]) -> str:
    times = [t for t, _ in runs]
    ok = [r for _, r in runs if r.success]  # type: ignore[attr-defined]
    certified = sum(1 for r in ok if r.certificate is not None and r.certificate.proven)  # type: ignore[attr-defined]
    rounds = statistics.median([r.sip_rounds for r in ok]) if ok else float("nan")  # type: ignore[attr-defined]
    worst = max((max(r.max_violation.values()) for r in ok), default=0.0)  # type: ignore[attr-defined]
    # the work, which the load of the machine does not change: SNOPT major iterations and grid
    # evaluations with the Jacobian, summed over a re-plan's solves (a fallback reports the original's)
    work = [(r.iterations, r.evaluations["gradient"]) for _, r in runs if r.success]  # type: ignore[attr-defined]
    its = statistics.median([w[0] for w in work]) if work else float("nan")
    grads = statistics.median([w[1] for w in work]) if work else float("nan")
    fail = [t for t, r in runs if not r.success]  # type: ignore[attr-defined]
    fail_ms = f"{1e3 * statistics.median(fail):.0f}" if fail else "-"
    return (f"| {name} | {code} | {len(times)} | {len(ok)} | {certified} | {1e3 * statistics.median(times):.0f} "
            f"| {1e3 * max(times):.0f} | {fail_ms} | {rounds} | {its} | {grads} | {worst:.1e} |")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", nargs="+", default=["1-a", "2-a"])
    parser.add_argument("--t0", nargs="+", type=float, default=[0.1, 0.3, 0.5])
    parser.add_argument("--shifts", nargs="+", type=float, default=[-0.01, 0.0, 0.01])
    parser.add_argument("--baseline", default="main", help="git ref of the old code, or 'none'")
    parser.add_argument("--max-iterations", type=int, default=None, help="OnlineOptions.max_iterations")
    parser.add_argument("--max-rounds", type=int, default=None, help="OnlineOptions.max_rounds")
    args = parser.parse_args()
    budget = {k: v for k, v in (("max_iterations", args.max_iterations), ("max_rounds", args.max_rounds))
              if v is not None}
    options = OnlineOptions(**budget)
    old = None if args.baseline == "none" else baseline_module(args.baseline)
    model = load_model()
    rows = []
    for name in args.cases:
        original = plan(experiment_spec(name), model)
        replan_from_state(original, 0.3, (0.0, 0.0), model=model)  # warm caches once per case
        new_runs: list[tuple[float, object]] = []
        old_runs: list[tuple[float, object]] = []
        for t0, dx, dy in itertools.product(args.t0, args.shifts, args.shifts):
            for runs, fn in ((new_runs, replan_from_state), (old_runs, old and old.replan_from_state)):
                if fn is None:
                    continue
                extra = {"options": options} if fn is replan_from_state else {}
                start = time.perf_counter()
                result = fn(original, t0, (dx, dy), model=model, **extra)
                runs.append((time.perf_counter() - start, result))
            result = new_runs[-1][1]
            if not result.success:  # type: ignore[attr-defined]
                print(f"  {name} t0 = {t0} s, ball ({dx:+.2f}, {dy:+.2f}) m: fallback "
                      f"({new_runs[-1][0] * 1e3:.0f} ms); {'; '.join(result.replan['blocking'][:2])}",  # type: ignore[attr-defined]
                      flush=True)
        rows.append(_row(name, "new", new_runs))
        if old_runs:
            rows.append(_row(name, f"old ({args.baseline})", old_runs))
    print("| case | code | re-plans | verified | certified | median (ms) | worst (ms) | median of the "
          "fallbacks (ms) | median SIP rounds | median SNOPT iterations | median gradient evaluations "
          "| largest violation |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
