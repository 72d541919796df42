"""Plan and re-plan times side by side with the previous release, and their growth with m.

Two long-lived workers (``bench/_plan_worker.py``) run in two Python
environments: this checkout, and the previous release installed into its own
virtual environment (``--prev-python``, default /work/venv-prev/bin/python; see
docs/benchmarks.md). Every request goes to both, alternating which goes first,
so each ratio is measured under the same machine load. Printed: per case the
median (and worst) wall time of each, the ratio, V and the largest verified
violation of each; then the medians over Tables 1 and 2; then plan time against
the number of via-points m (the impact at the last via-point), and against the robot (the
shipped robots' example kicks); with ``--online``, the re-plans from the state at t0 of
bench_online (t0 = 0.1, 0.3, 0.5 s, the ball moved by -1, 0, +1 cm in x and y: 27 per case, each
once per worker, alternating) from each case's plan made with its spec's solver.
Run: python bench/bench_speed.py [--runs 5] [--cases 1-a,1-a'] [--via 1,2,3] [--robots g1,talos,icub]
[--this-solver sqp] [--prev-solver sqp] [--prev-python ...] [--prev-path ...] [--online 1-a,2-a]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent


class Worker:
    """One planning environment behind a pipe."""

    def __init__(self, label: str, python: str, pythonpath: str | None, solver: str | None = None) -> None:
        env = dict(os.environ)
        env.pop("PYTHONPATH", None)
        if pythonpath:
            env["PYTHONPATH"] = pythonpath
        self.label = label
        self.proc = subprocess.Popen([python, str(HERE / "_plan_worker.py"), *([solver] if solver else [])],
                                     stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env)

    def ask(self, request: str) -> dict[str, Any]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(request + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        return json.loads(line) if line else {"error": "worker exited"}

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.write("quit\n")
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


def _measure(workers: list[Worker], request: str, runs: int) -> list[list[dict[str, Any]]]:
    """``runs`` answers per worker, the order of the workers alternating from run to run."""
    answers: list[list[dict[str, Any]]] = [[] for _ in workers]
    for run in range(runs):
        order = range(len(workers)) if run % 2 == 0 else reversed(range(len(workers)))
        for i in order:
            answers[i].append(workers[i].ask(request))
    return answers


def _cell(answers: list[dict[str, Any]]) -> tuple[str, float | None, float | None]:
    """Table cells of one worker's answers, its median wall time and median CPU time."""
    times = [a["time_s"] for a in answers if "time_s" in a]
    if not times:
        return f"error: {answers[0].get('error', '?')[:60]} | - | - | - | - | -", None, None
    last = answers[-1]
    v = ", ".join(f"{c:.3f}" for c in last["v_m_s"])
    med, cpu = statistics.median(times), statistics.median(a["cpu_s"] for a in answers if "cpu_s" in a)
    ok = "ok" if all(a.get("success") for a in answers) else "FAILED"
    return (f"{med:.3f} | {max(times):.3f} | {cpu:.3f} | {last['rounds']} | ({v}) | {last['violation']:.1e} {ok}",
            med, cpu)


def _ratio(cells: list[tuple[str, float | None, float | None]], index: int) -> str:
    """prev / this of the median wall (index 1) or CPU (index 2) time."""
    if len(cells) < 2 or not cells[0][index] or not cells[1][index]:
        return "-"
    return f"{cells[1][index] / cells[0][index]:.2f}"  # type: ignore[operator]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--cases", default=None, help="comma-separated (default: all of Tables 1 and 2)")
    parser.add_argument("--via", default="1,2,3", help="via-point counts of the scaling table ('' to skip)")
    parser.add_argument("--via-case", default="1-a")
    parser.add_argument("--robots", default="g1,talos,icub", help="shipped robots of the scaling table ('' to skip)")
    parser.add_argument("--prev-python", default="/work/venv-prev/bin/python")
    parser.add_argument("--prev-path", default=None,
                        help="checkout of the previous release put first on its PYTHONPATH (where the venv's "
                             "site-packages also see this checkout's editable install)")
    parser.add_argument("--this-solver", default=None, choices=("snopt", "sqp", "ipopt"),
                        help="the solver of this checkout's plans (default: the spec's, SNOPT)")
    parser.add_argument("--prev-solver", default=None, choices=("snopt", "sqp", "ipopt"),
                        help="the solver of the previous release's plans (default: its spec's; sqp needs 0.4.0+)")
    parser.add_argument("--online", default="", help="cases of the re-plans from a state (e.g. 1-a,2-a)")
    args = parser.parse_args()
    sys.path.insert(0, str(HERE.parent))
    from drakevia.planning.experiments import experiment_names

    workers = [Worker("this", sys.executable, str(HERE.parent), args.this_solver)]
    if Path(args.prev_python).exists():
        workers.append(Worker("prev", args.prev_python, args.prev_path, args.prev_solver))
    for w in workers:
        print(f"# {w.label}: {w.ask('where')['drakevia']}")
    if args.online:
        _online_table(workers, args.online.split(","))
    names = [] if args.cases == "" else args.cases.split(",") if args.cases else experiment_names()
    if names:
        _case_tables(workers, names, args.runs)
    if args.via:
        print(f"\n## Scaling: plan time of {args.via_case} against via-points m (impact at the last)\n")
        print("| m | vars | " + " | ".join(f"{w.label} median (s) | {w.label} worst (s) | {w.label} CPU (s) | "
                                          f"{w.label} rounds | {w.label} V (m/s) | {w.label} violation"
                                          for w in workers) + " | prev / this CPU |")
        print("|---" * (3 + 6 * len(workers)) + "|")
        for m in (int(s) for s in args.via.split(",")):
            cells = [_cell(a) for a in _measure(workers, f"via {m} {args.via_case}", args.runs)]
            print(f"| {m} | {26 * m} | " + " | ".join(c for c, _, _ in cells) + f" | {_ratio(cells, 2)} |",
                  flush=True)
    if args.robots:
        _robot_table(workers, args.robots.split(","), args.runs)
    for w in workers:
        w.close()


def _case_tables(workers: list[Worker], names: list[str], runs: int) -> None:
    """Plan and re-plan times of Tables 1 and 2, per case and over the cases."""
    from drakevia.planning.experiments import is_replan, replan_case

    head = " | ".join(f"{w.label} median (s) | {w.label} worst (s) | {w.label} CPU (s) | {w.label} rounds | "
                      f"{w.label} V (m/s) | {w.label} violation" for w in workers)
    print(f"\n| case | {head} | prev / this wall | prev / this CPU |  (median of {runs}, alternating)")
    print("|---" * (3 + 6 * len(workers)) + "|")
    medians: dict[str, list[list[float]]] = {"plan": [[] for _ in workers], "replan": [[] for _ in workers]}
    cpus: dict[str, list[list[float]]] = {"plan": [[] for _ in workers], "replan": [[] for _ in workers]}
    for name in names:
        if is_replan(name) and replan_case(name).source not in names:
            for w in workers:  # its source plan, untimed
                w.ask(f"plan {replan_case(name).source}")
        kind = "replan" if is_replan(name) else "plan"
        cells = [_cell(a) for a in _measure(workers, f"{kind} {name}", runs)]
        for i, (_, med, cpu) in enumerate(cells):
            if med is not None and cpu is not None:
                medians[kind][i].append(med)
                cpus[kind][i].append(cpu)
        print(f"| {name} | " + " | ".join(c for c, _, _ in cells) + f" | {_ratio(cells, 1)} | {_ratio(cells, 2)} |",
              flush=True)
    print("\n| over the cases | " + " | ".join(f"{w.label} median of medians (s) | {w.label} worst median (s) | "
                                         f"{w.label} median CPU (s) | {w.label} worst CPU (s)"
                                         for w in workers) + " |")
    print("|---" * (1 + 4 * len(workers)) + "|")
    for kind, per in medians.items():
        cells = [f"{statistics.median(m):.3f} | {max(m):.3f} | {statistics.median(c):.3f} | {max(c):.3f}"
                 if m else "- | - | - | -" for m, c in zip(per, cpus[kind])]
        print(f"| {kind} | " + " | ".join(cells) + " |")


def _online_table(workers: list[Worker], cases: list[str]) -> None:
    """replan_from_state side by side: per case the median and worst wall time of the 27, how many verified,
    the median of the fallbacks (the original kept), and the ratio of the medians."""
    import itertools

    print("\n## Re-plans from the state at t0 (t0 0.1/0.3/0.5 s, ball -1/0/+1 cm in x and y)\n")
    print("| case | " + " | ".join(f"{w.label} median (ms) | {w.label} worst (ms) | {w.label} verified | "
                                   f"{w.label} fallbacks' median (ms)" for w in workers) + " | prev / this |")
    print("|---" * (2 + 4 * len(workers)) + "|")
    for case in cases:
        for w in workers:
            w.ask(f"source {case}")
        shifts = (-0.01, 0.0, 0.01)
        runs = [_measure(workers, f"online {case} {t0} {dx} {dy}", 1)
                for t0, dx, dy in itertools.product((0.1, 0.3, 0.5), shifts, shifts)]
        medians, cells = [], []
        for i in range(len(workers)):
            answers = [r[i][0] for r in runs]
            ms = [1e3 * a["time_s"] for a in answers if "time_s" in a]
            if not ms:
                cells.append(f"error: {answers[0].get('error', '?')[:60]} | - | - | -")
                continue
            fallbacks = [1e3 * a["time_s"] for a in answers if "time_s" in a and not a["success"]]
            medians.append(statistics.median(ms))
            cells.append(f"{medians[-1]:.0f} | {max(ms):.0f} | {len(ms) - len(fallbacks)} of {len(answers)} | "
                         + (f"{statistics.median(fallbacks):.0f}" if fallbacks else "-"))
        ratio = f"{medians[1] / medians[0]:.2f}" if len(medians) == 2 else "-"
        print(f"| {case} | " + " | ".join(cells) + f" | {ratio} |", flush=True)


def _robot_table(workers: list[Worker], robots: list[str], runs: int) -> None:
    """Plan time of each shipped robot's example ground and air kick (its own n, limits, rows)."""
    print("\n## Scaling: plan time against the robot (drakevia.robots.example_kick)\n")
    print("| robot | kick | " + " | ".join(f"{w.label} median (s) | {w.label} worst (s) | {w.label} CPU (s) | "
                                         f"{w.label} rounds | {w.label} V (m/s) | {w.label} violation"
                                         for w in workers) + " | prev / this CPU |")
    print("|---" * (3 + 6 * len(workers)) + "|")
    for robot in robots:
        for kind in ("ground", "air"):
            cells = [_cell(a) for a in _measure(workers, f"robot {robot} {kind}", runs)]
            print(f"| {robot} | {kind} | " + " | ".join(c for c, _, _ in cells) + f" | {_ratio(cells, 2)} |",
                  flush=True)


if __name__ == "__main__":
    main()
