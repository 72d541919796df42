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
    connect_timeout_s: how long to wait for the scheduler and its first worker.
    """

    scheduler: str | None = None
    workers: int | None = None
    chunk_size: int | None = None
    append: bool = False
    progress: bool = True
    connect_timeout_s: float = 60.0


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
                f"worker threads, chunks of {self.chunk_size}"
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
            client.wait_for_workers(1, timeout=options.connect_timeout_s)
            yield client
        return
    n = options.workers if options.workers is not None else (os.cpu_count() or 1)
    if not isinstance(n, int) or n < 1:
        raise InputError("--workers", n, "a whole number >= 1")
    with (LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                       dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR) as cluster,
          Client(cluster) as client):
        yield client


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
            if tasks:
                size = options.chunk_size or max(1, min(8, math.ceil(len(tasks) / (16 * report.threads))))
                report.chunk_size = size
                _submit_and_store(client, store, _chunks(tasks, size), sweep.keep_samples, report,
                                  options.progress)
        finally:
            store.close()
    return report


# ``client`` is a distributed.Client: Any, since dask is imported only inside the functions that use it.
def _submit_and_store(client: Any, store: Store, chunks: list[list[Task]], keep: bool, report: SweepReport,
                      progress: bool) -> None:
    from distributed import as_completed
    from tqdm import tqdm

    todo = sum(len(t.todo) for chunk in chunks for t in chunk)
    start = time.perf_counter()
    futures = {client.submit(run_chunk, chunk, keep, pure=False,
                             key=f"drakevia-sweep-{report.sweep}-{i}"): chunk
               for i, chunk in enumerate(chunks)}
    bar = tqdm(total=todo, unit="case", disable=not progress, dynamic_ncols=True, smoothing=0.1)
    try:
        remaining = todo
        for future in as_completed(futures):
            chunk = futures.pop(future)
            try:
                rows = future.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker or a lost cluster: cases stay missing
                n = sum(len(t.todo) for t in chunk)
                report.lost += n
                report.errors.append(f"{n} cases lost: {type(exc).__name__}: {exc}")
                remaining -= n
                bar.update(n)
                continue
            report.written += store.add(rows, report.sweep)
            report.failed += sum(not r["success"] for r in rows)
            report.busy_s += sum(r["wall_s"] for r in rows)
            remaining -= len(rows)
            bar.set_postfix(done=report.written, failed=report.failed, running=min(remaining, report.threads),
                            refresh=False)
            bar.update(len(rows))
    finally:
        bar.close()
        for future in futures:
            future.cancel()
    report.wall_s = time.perf_counter() - start
