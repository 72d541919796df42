"""Run a sweep on Dask distributed: an embedded LocalCluster, or an existing scheduler.

One code path for both: the client expands and validates the cases, submits them in
chunks (``client.submit(run_chunk, ...)``), and writes each chunk's rows to the store
in one transaction as it arrives. Cases already in the store are not submitted, so a
rerun of a killed sweep computes only what is missing.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drakevia.errors import InputError
from drakevia.sweep.cases import PlanCase, expand, sweep_id
from drakevia.sweep.spec import SweepSpec
from drakevia.sweep.store import Store
from drakevia.sweep.worker import Task, run_chunk

__all__ = ["RunOptions", "SweepReport", "run_sweep"]


@dataclass(frozen=True)
class RunOptions:
    """How to run a sweep.

    scheduler: ``tcp://HOST:PORT`` of an existing Dask scheduler; None starts a LocalCluster.
    workers: LocalCluster size, one single-threaded worker process each (default: the cores).
    chunk_size: cases per Dask task (default: chosen from the cases per worker, at most 8).
    append: add this sweep's cases to a store made by another sweep.
    progress: show a progress bar on stderr.
    connect_timeout_s: how long to wait for the scheduler and its workers.
    wait_workers: with ``scheduler``, wait (up to ``connect_timeout_s``) until this many
        workers have joined before submitting (workers joining later still take cases).
    warm_start: start each plan from the X of its nearest solved neighbour
        (``drakevia.sweep.warm``); also set by the sweep file's ``warm_start: true``.
    """

    scheduler: str | None = None
    workers: int | None = None
    chunk_size: int | None = None
    append: bool = False
    progress: bool = True
    connect_timeout_s: float = 60.0
    wait_workers: int = 1
    warm_start: bool = False


@dataclass
class SweepReport:
    """What a run did. ``busy_s`` sums the in-task time of the cases computed in this run,
    so ``wall_s * threads - busy_s`` is what the engine cost beyond planning."""

    store: Path
    sweep: str
    cases: int
    already_done: int
    written: int = 0
    failed: int = 0
    lost: int = 0
    wall_s: float = 0.0
    startup_s: float = 0.0
    threads: int = 0
    chunk_size: int = 0
    busy_s: float = 0.0
    errors: list[str] = field(default_factory=list)
    workers_seen: set[str] = field(default_factory=set)
    warm_used: int = 0
    warm_failed: int = 0

    @property
    def overhead_per_case_s(self) -> float:
        """Engine time per computed case: (wall x threads - busy) / cases, in s."""
        return (self.wall_s * self.threads - self.busy_s) / max(self.written, 1)

    def summary(self) -> str:
        """One line for the terminal: cases stored, computed, failed and lost, wall time and chunking."""
        if not self.written and not self.lost:
            return f"sweep {self.sweep}: all {self.cases} cases already stored, nothing to compute"
        return (f"sweep {self.sweep}: {self.cases} cases, {self.already_done} already stored, "
                f"{self.written} computed ({self.failed} failed) in {self.wall_s:.1f} s on {self.threads} "
                f"worker threads ({len(self.workers_seen)} worker processes ran cases), "
                f"chunks of {self.chunk_size}"
                + (f"; {self.warm_used} plans warm-started, {self.warm_failed} warm starts failed and were "
                   "re-run cold" if self.warm_used or self.warm_failed else "")
                + (f"; {self.lost} lost to worker failures, rerun to complete" if self.lost else ""))


@contextlib.contextmanager
def _client(options: RunOptions) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    if options.scheduler:
        if options.workers is not None:
            raise InputError("--workers", options.workers,
                             "no --workers with --scheduler (the cluster has its own)")
        try:
            client = Client(options.scheduler, timeout=options.connect_timeout_s)
        except (OSError, TimeoutError) as exc:
            raise InputError("--scheduler", options.scheduler,
                             f"a reachable Dask scheduler such as tcp://127.0.0.1:8786 ({exc})") from None
        with client:
            _wait_for_workers(client, options)
            yield client
        return
    n = options.workers if options.workers is not None else (os.cpu_count() or 1)
    if not isinstance(n, int) or n < 1:
        raise InputError("--workers", n, "a whole number >= 1")
    with (LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                       dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR) as cluster,
          Client(cluster) as client):
        yield client


def _wait_for_workers(client: Any, options: RunOptions) -> None:
    n = options.wait_workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError("--wait-workers", n, "a whole number of workers >= 1")
    try:
        client.wait_for_workers(n, timeout=options.connect_timeout_s)
    except TimeoutError:
        have = len(client.scheduler_info().get("workers", {}))
        raise InputError("--wait-workers", n, f"at most the {have} worker(s) that joined {options.scheduler} "
                         f"within {options.connect_timeout_s:g} s (or a longer --connect-timeout)") from None


def _chunks(tasks: list[Task], size: int) -> list[list[Task]]:
    return [tasks[i: i + size] for i in range(0, len(tasks), size)]


def _pending(cases: list[PlanCase], store: Store) -> tuple[list[Task], int]:
    have = store.keys()
    tasks, done = [], 0
    for case in cases:
        todo = frozenset(k for k in case.keys if k not in have)
        done += len(case.keys) - len(todo)
        if todo:
            source = store.plan_blob(case.key) if case.key in have else None
            tasks.append(Task(case, todo, source))
    return tasks, done


def run_sweep(sweep: SweepSpec, store_path: str | Path, options: RunOptions | None = None) -> SweepReport:
    """Run every case of ``sweep`` that ``store_path`` does not hold yet.

    Raises:
        InputError: a bad sweep (no case, a field or value the spec rejects), a store of
            another sweep (without ``append``), or an unreachable scheduler; the store is
            then unchanged.
    """
    options = options or RunOptions()
    if options.chunk_size is not None and (not isinstance(options.chunk_size, int) or options.chunk_size < 1):
        raise InputError("--chunk", options.chunk_size, "a whole number of cases per task >= 1")
    cases = expand(sweep)
    sid = sweep_id(cases)
    path = Path(store_path)
    have = Store.check(path, sid, options.append) if path.exists() else set()
    report = SweepReport(path, sid, sum(len(c.keys) for c in cases), 0)
    if all(k in have for c in cases for k in c.keys):  # nothing to do: no cluster, no write
        report.already_done = report.cases
        return report
    t0 = time.perf_counter()
    with _client(options) as client:
        store = Store.open(path, sid, sweep.to_dict(), sweep.columns, append=options.append)
        try:
            tasks, report.already_done = _pending(cases, store)
            report.threads = sum(client.nthreads().values())
            report.startup_s = time.perf_counter() - t0
            if tasks and (options.warm_start or sweep.warm_start):
                from drakevia.sweep.warm import run_warm

                report.chunk_size = 1
                collector = _Collector(client, store, sweep.keep_samples, report, options.progress)
                run_warm(collector, cases, tasks)
            elif tasks:
                size = options.chunk_size or max(1, min(8, math.ceil(len(tasks) / (16 * report.threads))))
                report.chunk_size = size
                collector = _Collector(client, store, sweep.keep_samples, report, options.progress)
                collector.run([collector.submit(chunk) for chunk in _chunks(tasks, size)])
        finally:
            store.close()
    return report


class _Collector:
    """Submits chunks and stores each one's rows, in one transaction, as it arrives.

    ``client`` is a distributed.Client (Any: dask is imported only inside the functions that use it).
    """

    def __init__(self, client: Any, store: Store, keep: bool, report: SweepReport, progress: bool) -> None:
        self.client, self.store, self.keep, self.report = client, store, keep, report
        self.progress = progress
        self.futures: dict[Any, list[Task]] = {}
        self._count = 0

    def submit(self, chunk: list[Task]) -> Any:
        """Submit one chunk; returns its future."""
        future = self.client.submit(run_chunk, chunk, self.keep, pure=False,
                                    key=f"drakevia-sweep-{self.report.sweep}-{self._count}")
        self._count += 1
        self.futures[future] = chunk
        return future

    def run(self, futures: list[Any], total: int | None = None, on_rows: Any = None) -> None:
        """Store the rows of ``futures`` (and of the futures ``on_rows(rows)`` returns) as they arrive."""
        from distributed import as_completed
        from tqdm import tqdm

        report = self.report
        todo = total if total is not None else sum(len(t.todo) for f in futures for t in self.futures[f])
        start = time.perf_counter()
        bar = tqdm(total=todo, unit="case", disable=not self.progress, dynamic_ncols=True, smoothing=0.1)
        queue = as_completed(futures)
        try:
            remaining = todo
            for future in queue:
                chunk = self.futures.pop(future)
                try:
                    rows = future.result()
                except Exception as exc:  # noqa: BLE001 - KilledWorker or a lost cluster: cases stay missing
                    n = sum(len(t.todo) for t in chunk)
                    report.lost += n
                    report.errors.append(f"{n} cases lost: {type(exc).__name__}: {exc}")
                    remaining -= n
                    bar.update(n)
                    rows = []
                else:
                    self._record(rows)
                    remaining -= len(rows)
                    bar.set_postfix(done=report.written, failed=report.failed,
                                    running=min(remaining, report.threads), refresh=False)
                    bar.update(len(rows))
                for more in (on_rows(chunk, rows) if on_rows else []):
                    queue.add(more)
        finally:
            bar.close()
            for future in self.futures:
                future.cancel()
        report.wall_s = time.perf_counter() - start

    def _record(self, rows: list[dict[str, Any]]) -> None:
        report = self.report
        report.written += self.store.add(rows, report.sweep)
        report.failed += sum(not r["success"] for r in rows)
        report.busy_s += sum(r["wall_s"] for r in rows)
        report.workers_seen.update(r["worker"] for r in rows if r.get("status") != "skipped")
        report.warm_used += sum(r.get("warm") == "used" for r in rows)
        report.warm_failed += sum(r.get("warm") == "failed" for r in rows)
