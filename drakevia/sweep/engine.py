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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from drakevia._io import check_output_file
from drakevia.errors import InputError
from drakevia.sweep.cases import PlanCase, expand, sweep_id
from drakevia.sweep.collect import Collector, SweepReport
from drakevia.sweep.spec import SweepSpec
from drakevia.sweep.store import Store
from drakevia.sweep.worker import Task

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


@contextlib.contextmanager
def _client(options: RunOptions) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    if options.scheduler:
        if options.workers is not None:
            raise InputError("--workers", options.workers,
                             "no --workers with --scheduler (the cluster has its own)")
        try:
            client = Client(options.scheduler, timeout=options.connect_timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:  # ValueError: a malformed address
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
    warm = options.warm_start or sweep.warm_start
    if warm and options.chunk_size not in (None, 1):
        raise InputError("--chunk", options.chunk_size, "1 or none with warm starts (each plan is submitted "
                         "alone, once its nearest neighbour may be solved)")
    cases = expand(sweep)
    sid = sweep_id(cases)
    path = Path(store_path)
    if not path.exists():  # before a cluster starts: a store that cannot be created fails now
        check_output_file(store_path, "--store")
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
            if tasks and warm:
                from drakevia.sweep.warm import run_warm

                report.chunk_size = 1
                collector = Collector(client, store, sweep.keep_samples, report, options.progress)
                run_warm(collector, cases, tasks)
            elif tasks:
                size = options.chunk_size or max(1, min(8, math.ceil(len(tasks) / (16 * report.threads))))
                report.chunk_size = size
                collector = Collector(client, store, sweep.keep_samples, report, options.progress)
                collector.run([collector.submit(chunk) for chunk in _chunks(tasks, size)])
        finally:
            store.close()
    return report
