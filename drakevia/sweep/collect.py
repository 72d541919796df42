"""Submitting a sweep's chunks to Dask and storing their rows as they arrive; what a run did."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drakevia.sweep.store import Store
from drakevia.sweep.worker import Task, run_chunk

__all__ = ["Collector", "SweepReport"]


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



class Collector:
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
