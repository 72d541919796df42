"""Sweep throughput on 1 and 2 workers, the engine's overhead per case, and the example's maps.

    python bench/bench_sweep.py                       # the shipped example, 2 then 1 workers
    python bench/bench_sweep.py --workers 2 --limit 20

Each run plans the sweep into a fresh store through ``run_sweep`` (an embedded
LocalCluster of single-threaded worker processes) and prints its wall time and
throughput. Overheads:

- engine overhead per case: (wall x worker threads - time spent inside the cases) /
  cases; it includes worker start-up (importing Drake, loading the model) and the tail
  where fewer cases than workers remain;
- scheduler round trip per task: Dask's own cost, from many empty tasks on the same
  cluster, divided by the chunk size it is per case.

Warm starts (``--warm``): the ``--warm-sweep`` file (default: 40 ground kicks,
``examples/hoap3_warm_start.yaml``) planned twice into fresh stores on the same workers,
cold and ``--warm-start``; printed: the plan time and solver iterations saved, and every
case whose success differs between the two runs (in either direction).

With ``--doc`` the figures replace the sweep section of docs/benchmarks.md (between
its markers) and the maps of the first run go to ``--maps`` (``docs/figures`` puts the
pictures the section shows there)::

    python bench/bench_sweep.py --warm --maps docs/figures --doc docs/benchmarks.md
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- sweep:begin (bench/bench_sweep.py) -->", "<!-- sweep:end -->"


def _noop(x: int) -> int:
    return x


def scheduler_round_trip_s(workers: int, tasks: int = 400) -> float:
    """Median time per empty task through a LocalCluster like the sweep's (submit to result)."""
    import logging

    from distributed import Client, LocalCluster, wait

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        wait(client.map(_noop, range(20), pure=False))
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            wait(client.map(_noop, range(tasks), pure=False))
            times.append((time.perf_counter() - t0) / tasks * workers)
    return statistics.median(times)


def gaps_s(frame) -> list[float]:
    """Per worker, the idle time between one case's end and the next one's start (s)."""
    out = []
    for _, part in frame[frame["status"] != "skipped"].groupby("worker"):
        part = part.sort_values("ended_at")
        start = part["ended_at"].to_numpy() - part["wall_s"].to_numpy()
        out += list(start[1:] - part["ended_at"].to_numpy()[:-1])
    return out


def run(sweep_path: Path, workers: int, chunk: int | None, limit: int | None, store: Path,
        warm: bool = False):
    from drakevia.sweep import RunOptions, SweepSpec, run_sweep

    sweep = SweepSpec.load(sweep_path)
    if limit:
        from drakevia.sweep.cases import expand

        sweep = SweepSpec(sweep.base, (), tuple(c.inputs for c in expand(sweep)[:limit]), sweep.replan_scales,
                          sweep.keep_samples)
    load = os.getloadavg()[0]
    report = run_sweep(sweep, store, RunOptions(workers=workers, chunk_size=chunk, progress=True,
                                                warm_start=warm))
    return report, load


def _cases(frame) -> str:
    return ", ".join(str(int(i)) for i in sorted(frame["case_index"])) or "none"


def warm_comparison(sweep_path: Path, workers: int, tmp: Path, keep: Path | None = None) -> list[str]:
    """Plan ``sweep_path`` cold, then warm-started, into fresh stores (in ``keep`` if given); the lines
    to print."""
    from drakevia.sweep import load as load_rows

    frames, reports = {}, {}
    for mode in ("cold", "warm"):
        store = (keep or tmp) / f"warm_comparison_{mode}.sqlite"
        store.unlink(missing_ok=True)
        reports[mode], _ = run(sweep_path, workers, None, None, store, warm=mode == "warm")
        frame = load_rows(store)
        frames[mode] = frame[frame["stage"] == "plan"].set_index("key")
    cold, warm = frames["cold"], frames["warm"].loc[frames["cold"].index]
    t_cold, t_warm = cold["wall_s"].sum(), warm["wall_s"].sum()
    it_cold, it_warm = cold["iterations"].sum(), warm["iterations"].sum()
    both = cold["success"] & warm["success"]
    # signed: the objective (V_x, or 2 V_x V_z / g) is maximised, so > 0 is a better local optimum
    signed = ((warm["objective"] - cold["objective"]) / cold["objective"].abs().clip(lower=1e-9))[both]
    rel = signed.abs()
    up, down = signed[signed > 0.01], signed[signed < -0.01]
    failed = warm[warm["warm"] == "failed"]
    label = sweep_path.relative_to(ROOT) if sweep_path.is_relative_to(ROOT) else sweep_path
    return [
        (f"warm starts (`{label}`, {len(cold)} plans, {workers} worker(s)): plan time (sum over the plans, "
         f"failed warm attempts included) cold {t_cold:.1f} s, warm {t_warm:.1f} s: "
         f"**{100 * (1 - t_warm / t_cold):.0f}% saved**; solver iterations cold {it_cold:.0f}, "
         f"warm {it_warm:.0f} ({100 * (1 - it_warm / max(it_cold, 1)):.0f}% fewer); "
         f"run wall time cold {reports['cold'].wall_s:.1f} s, warm {reports['warm'].wall_s:.1f} s; "
         f"median plan cold {cold['wall_s'].median():.2f} s, warm {warm['wall_s'].median():.2f} s"),
        (f"warm starts, outcomes: {int((warm['warm'] == 'used').sum())} plans warm-started and succeeded, "
         f"{len(failed)} warm starts failed and were re-run cold ({int(failed['success'].sum())} of them "
         f"then succeeded: cases {_cases(failed[failed['success']])}); feasible cold {int(cold['success'].sum())}, "
         f"stored feasible warm {int(warm['success'].sum())}; success only cold: cases "
         f"{_cases(cold[cold['success'] & ~warm['success']])}; only warm: cases "
         f"{_cases(cold[~cold['success'] & warm['success']])}; objective differs by more than 1% in "
         f"{int((rel > 0.01).sum())} of the {int(both.sum())} cases both solved (a different local "
         f"optimum): higher warm in {len(up)} (up to {100 * (up.max() if len(up) else 0.0):.1f}%), "
         f"lower warm in {len(down)} (down to {100 * (down.min() if len(down) else 0.0):.1f}%; cases "
         f"{_cases(cold.loc[down.index])}); median change {100 * signed.median():+.2f}%"),
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweep", default=str(ROOT / "examples" / "hoap3_capability.yaml"))
    parser.add_argument("--workers", type=int, nargs="+", default=[2, 1])
    parser.add_argument("--chunk", type=int, help="cases per task (default: the engine's choice)")
    parser.add_argument("--limit", type=int, help="only the first N plan cases")
    parser.add_argument("--keep", help="keep the first run's store here")
    parser.add_argument("--maps", help="write the first run's maps into this directory")
    parser.add_argument("--doc", help="replace the sweep section of this Markdown file (docs/benchmarks.md)")
    parser.add_argument("--warm", action="store_true", help="also compare cold and warm-started runs")
    parser.add_argument("--warm-sweep", default=str(ROOT / "examples" / "hoap3_warm_start.yaml"))
    parser.add_argument("--warm-workers", type=int, default=1, help="workers of the warm-start comparison")
    parser.add_argument("--keep-warm", help="keep the comparison's two stores in this directory")
    parser.add_argument("--no-scaling", action="store_true", help="skip the 1- vs 2-worker runs")
    args = parser.parse_args()

    lines, results, maps = [], {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for k, n in enumerate([] if args.no_scaling else args.workers):
            store = Path(tmp) / f"w{n}.sqlite"
            report, load = run(Path(args.sweep), n, args.chunk, args.limit, store)
            rt = scheduler_round_trip_s(n)
            from drakevia.sweep import load as load_rows

            frame = load_rows(store)
            results[n] = report
            gap = statistics.median(gaps_s(frame) or [float("nan")])  # nan: no worker ran two cases
            case = frame[frame["status"] != "skipped"]["wall_s"]
            line = (f"{n} worker(s): {report.written} cases ({report.failed} failed) in {report.wall_s:.1f} s "
                    f"(+{report.startup_s:.1f} s cluster start), {report.written / report.wall_s:.3f} cases/s; "
                    f"median case {case.median():.2f} s (mean {case.mean():.2f} s); "
                    f"per-case overhead: between two cases a worker idles {gap * 1000:.0f} ms (median; "
                    f"{100 * gap / case.mean():.1f}% of a mean case); "
                    f"all engine time (start-up imports, idle tail) {report.overhead_per_case_s * 1000:.0f} ms per case "
                    f"({100 * report.overhead_per_case_s / case.mean():.1f}%); "
                    f"scheduler round trip {rt * 1000:.1f} ms per empty task, chunks of {report.chunk_size} "
                    f"({100 * rt / report.chunk_size / case.mean():.2f}% of a mean case); "
                    f"load average before the run {load:.1f}")
            print(line, flush=True)
            lines.append(line)
            if k == 0:
                if args.keep:
                    shutil.copy(store, args.keep)
                if args.maps:
                    from drakevia.sweep import write_maps

                    maps = write_maps(store, args.maps)
                    for path in maps.values():
                        print(f"wrote {path}")
        if 1 in results and 2 in results:
            speedup = (results[2].written / results[2].wall_s) / (results[1].written / results[1].wall_s)
            lines.append(f"throughput 2 workers / 1 worker: **{speedup:.2f}x** (the issue asks >= 1.7x)")
            print(lines[-1])
        if args.warm:
            keep = Path(args.keep_warm) if args.keep_warm else None
            for line in warm_comparison(Path(args.warm_sweep), args.warm_workers, Path(tmp), keep):
                print(line, flush=True)
                lines.append(line)
    if args.doc:
        _update_doc(Path(args.doc), lines, args, maps)


def _map_section(doc: Path, maps: dict) -> list[str]:
    """The first run's maps as pictures (paths relative to the doc) and its summary, one level down."""
    out = []
    for name, path in maps.items():
        path = Path(path).resolve()
        if path.suffix == ".png":
            out.append(f"![{name}]({os.path.relpath(path, doc.resolve().parent)})")
        elif path.suffix == ".md":
            out += ["", *(("##" + line) if line.startswith("#") else line
                          for line in path.read_text().splitlines())]
    return out


def _update_doc(doc: Path, lines: list[str], args: argparse.Namespace, maps: dict) -> None:
    import drakevia

    text = doc.read_text() if doc.exists() else ""
    body = [BEGIN, "## Capability sweeps on Dask", "",
            (f"Generated by `python bench/bench_sweep.py{''.join(' ' + a for a in sys.argv[1:])}`: the sweep "
             f"`{Path(args.sweep).relative_to(ROOT) if Path(args.sweep).is_relative_to(ROOT) else args.sweep}`, "
             f"each run into a fresh store on an embedded LocalCluster of single-threaded worker processes."), "",
            (f"Machine: nproc {os.cpu_count()}, {platform.processor() or platform.machine()}, python "
             f"{platform.python_version()}, drakevia {drakevia.__version__}, dask/distributed "
             f"{_version('distributed')}; the load average before each run is given with it (other jobs "
             "on the machine slow a run down)."), "",
            *[f"- {line}" for line in lines], "", *_map_section(doc, maps), "", END]
    block = "\n".join(body)
    if BEGIN in text:
        text = re.sub(re.escape(BEGIN) + r".*?" + re.escape(END), lambda _: block, text, flags=re.DOTALL)
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    doc.write_text(text)
    print(f"updated {doc}")


def _version(name: str) -> str:
    from importlib.metadata import version

    return version(name)


if __name__ == "__main__":
    main()
