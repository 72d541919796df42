"""Re-planning in mid-kick (issue 17, part 2): wall time of replan_from_state, new beside old.

For 1-a and 2-a, the ball moved by dx, dy in {-1, 0, +1} cm at t0 in {0.1, 0.3, 0.5} s
(27 re-plans per case), each timed once from a warm process (the model loaded
once). Each re-plan runs with the current code and, right after it in the same
process (so under the same load), with the code of a git ref (``--baseline``,
default ``main``: its ``drakevia/planning/online.py``, and ``online_loop.py`` where
the ref has one, loaded as modules beside the current ones; ``--baseline none``
skips it). Prints per case and code the median and worst wall time, the median
CPU time of the process (the figure that the other jobs on the machine change
least), how many re-plans verified (the rest returned the fallback, the original
plan), how many carry a proven certificate, the median SIP rounds, SNOPT major
iterations and grid evaluations with the Jacobian of the verified ones (work that
the load of the machine does not change), and the largest verified violation.
``--new-defaults`` plans and re-plans with the swing clearance and the ball's
rows on (``limits.foot_clearance_m: 0.005``, ``limits.ball_clearance: true``,
``impact.contact: surface``). ``--opt key=value`` sets an OnlineOptions field of
the current code (to measure one lever). ``--baseline-numpy`` runs the baseline's re-plans with the
numpy dynamics passes (drakevia.model.passes.numpy_passes), the code path before the C kernel. Target (issue 17): median <= 50 ms on
this 2-core machine.
Run: python bench/bench_online.py [--cases 1-a 2-a] [--t0 0.1 0.3 0.5] [--baseline main] [--baseline-numpy]
[--new-defaults]
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import dataclasses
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
from drakevia.model.passes import numpy_passes
from drakevia.planning.experiments import experiment_spec
from drakevia.planning.online import OnlineOptions, replan_from_state
from drakevia.planning.pipeline import plan
from drakevia.planning.spec import KickSpec


def _load(ref: str, path_in_repo: str, name: str) -> ModuleType | None:
    """The file ``path_in_repo`` of git ref ``ref`` imported as module ``name`` (None: not in the ref)."""
    root = Path(__file__).resolve().parent.parent
    shown = subprocess.run(["git", "-C", str(root), "show", f"{ref}:{path_in_repo}"], check=False,
                           capture_output=True, text=True)
    if shown.returncode != 0:
        return None
    path = Path(tempfile.mkdtemp(prefix="drakevia_bench_")) / f"{name}.py"
    path.write_text(shown.stdout)
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def baseline_module(ref: str) -> ModuleType:
    """``drakevia/planning/online.py`` of git ref ``ref``, imported as ``online_baseline``, with the ref's
    own ``online_loop.py`` (where it has one) in place of the current one while it is imported."""
    loop = _load(ref, "drakevia/planning/online_loop.py", "online_loop_baseline")
    current = sys.modules.get("drakevia.planning.online_loop")
    if loop is not None:
        sys.modules["drakevia.planning.online_loop"] = loop
    try:
        module = _load(ref, "drakevia/planning/online.py", "online_baseline")
    finally:
        if current is not None:
            sys.modules["drakevia.planning.online_loop"] = current
    assert module is not None, f"{ref} has no drakevia/planning/online.py"
    return module


def new_defaults(spec: KickSpec) -> KickSpec:
    """The spec with the swing clearance and the ball's rows on (module docstring)."""
    limits = dataclasses.replace(spec.limits, foot_clearance_m=0.005, ball_clearance=True)
    return spec.replace(limits=limits, impact=dataclasses.replace(spec.impact, contact="surface"))


def _row(name: str, code: str, timed: list[tuple[float, float, object]]) -> str:
    """One table row: (wall s, CPU s, result) of each re-plan."""
    cpu = statistics.median([c for _, c, _ in timed])
    runs = [(t, r) for t, _, r in timed]
    times = [t for t, _ in runs]
    ok = [r for _, r in runs if r.success]  # type: ignore[attr-defined]
    certified = len([r for r in ok if r.certificate is not None and r.certificate.proven])  # type: ignore[attr-defined]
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
            f"| {1e3 * max(times):.0f} | {1e3 * cpu:.0f} | {fail_ms} | {rounds} | {its} | {grads} | {worst:.1e} |")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", nargs="+", default=["1-a", "2-a"])
    parser.add_argument("--t0", nargs="+", type=float, default=[0.1, 0.3, 0.5])
    parser.add_argument("--shifts", nargs="+", type=float, default=[-0.01, 0.0, 0.01])
    parser.add_argument("--baseline", default="main", help="git ref of the old code, or 'none'")
    parser.add_argument("--max-iterations", type=int, default=None, help="OnlineOptions.max_iterations")
    parser.add_argument("--max-rounds", type=int, default=None, help="OnlineOptions.max_rounds")
    parser.add_argument("--new-defaults", action="store_true", help="swing clearance and ball rows on")
    parser.add_argument("--opt", nargs="*", default=[], help="OnlineOptions fields, key=value")
    parser.add_argument("--baseline-numpy", action="store_true",
                        help="the baseline's re-plans with the numpy dynamics passes (the release before the C kernel)")
    args = parser.parse_args()
    budget = {k: v for k, v in (("max_iterations", args.max_iterations), ("max_rounds", args.max_rounds))
              if v is not None}
    budget.update({k: ast.literal_eval(v) for k, v in (o.split("=", 1) for o in args.opt)})
    options = OnlineOptions(**budget)
    old = None if args.baseline == "none" else baseline_module(args.baseline)
    model = load_model()
    rows = []
    for name in args.cases:
        spec = experiment_spec(name)
        original = plan(new_defaults(spec) if args.new_defaults else spec, model)
        replan_from_state(original, 0.3, (0.0, 0.0), model=model)  # warm caches once per case
        new_runs: list[tuple[float, float, object]] = []
        old_runs: list[tuple[float, float, object]] = []
        for t0, dx, dy in itertools.product(args.t0, args.shifts, args.shifts):
            for runs, fn in ((new_runs, replan_from_state), (old_runs, old.replan_from_state if old else None)):
                if fn is None:
                    continue
                extra = {"options": options} if fn is replan_from_state else {}
                numpy = args.baseline_numpy and fn is not replan_from_state
                start, cpu = time.perf_counter(), time.process_time()
                with numpy_passes() if numpy else contextlib.nullcontext():
                    result = fn(original, t0, (dx, dy), model=model, **extra)
                runs.append((time.perf_counter() - start, time.process_time() - cpu, result))
            result = new_runs[-1][2]
            if not result.success:  # type: ignore[attr-defined]
                print(f"  {name} t0 = {t0} s, ball ({dx:+.2f}, {dy:+.2f}) m: fallback "
                      f"({new_runs[-1][0] * 1e3:.0f} ms); {'; '.join(result.replan['blocking'][:2])}",  # type: ignore[attr-defined]
                      flush=True)
        rows.append(_row(name, "new", new_runs))
        if old_runs:
            rows.append(_row(name, f"old ({args.baseline})", old_runs))
    print(f"options: {options}{'; new defaults (5 mm clearance, ball rows, surface contact)' if args.new_defaults else ''}")
    print("| case | code | re-plans | verified | certified | median (ms) | worst (ms) | median CPU (ms) "
          "| median of the fallbacks (ms) | median SIP rounds | median SNOPT iterations "
          "| median gradient evaluations | largest violation |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
