"""Warm starts: each plan starts from the X of its nearest solved neighbour.

Distances are Euclidean in the axes' normalised space: every numeric input is divided
by its range over the sweep, and a case is a neighbour only of cases with the same
non-numeric inputs (an air kick never starts from a ground kick). The client grows the
solved region outwards: while a worker is free it submits the pending case nearest to
a solved plan, with that plan's X; a case with no solved neighbour yet starts cold,
the one farthest from every case already started first (so that the workers seed
different parts of the map). A warm start that fails is re-run cold on the worker
(``drakevia.sweep.worker``), so the stored success of a failure is a cold start's.
"""

from __future__ import annotations

import json
import zlib
from dataclasses import replace
from typing import Any

import numpy as np

from drakevia.sweep.cases import PlanCase
from drakevia.sweep.collect import Collector
from drakevia.sweep.store import Store
from drakevia.sweep.worker import Task

__all__ = ["Frontier", "run_warm", "solved_in_store"]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class Frontier:
    """The pending plans of a warm-started sweep, and their nearest solved neighbours.

    Args:
        cases: every case of the sweep (the normalisation uses all their inputs).
        tasks: the tasks still to run whose plan is missing, in the sweep's order.
    """

    def __init__(self, cases: list[PlanCase], tasks: list[Task]) -> None:
        names = list(dict.fromkeys(n for c in cases for n in c.inputs))
        self._numeric = [n for n in names if all(_is_number(c.inputs.get(n)) for c in cases)]
        self._other = [n for n in names if n not in self._numeric]
        values = np.array([[float(c.inputs[n]) for n in self._numeric] for c in cases])
        values = values.reshape(len(cases), len(self._numeric))
        span = values.max(axis=0) - values.min(axis=0) if len(cases) else np.ones(0)
        self._scale = np.where(span > 0, span, 1.0)
        self.pending = list(tasks)
        self._index = {t.case.key: k for k, t in enumerate(tasks)}
        self._xy = np.array([self._coords(t.case) for t in tasks]).reshape(len(tasks), len(self._numeric))
        self._groups: dict[str, int] = {}
        self._group = np.array([self._gid(t.case) for t in tasks], int)
        self._best = np.full(len(tasks), np.inf)  # distance to the nearest solved plan
        self._source: list[tuple[str, tuple[float, ...]] | None] = [None] * len(tasks)
        self._claim = np.full(len(tasks), np.inf)  # distance to the nearest case started or solved
        self._left = np.ones(len(tasks), bool)

    def _coords(self, case: PlanCase) -> np.ndarray:
        return np.array([float(case.inputs[n]) for n in self._numeric]) / self._scale

    def _gid(self, case: PlanCase) -> int:
        """The case's group: the cases with the same non-numeric inputs."""
        label = json.dumps([case.inputs.get(n) for n in self._other], sort_keys=True, default=str)
        return self._groups.setdefault(label, len(self._groups))

    def _distances(self, case: PlanCase) -> np.ndarray:
        d = np.linalg.norm(self._xy - self._coords(case), axis=1)
        return np.where(self._group == self._gid(case), d, np.inf)

    def solved(self, case: PlanCase, x: list[float] | tuple[float, ...]) -> None:
        """Record a solved plan: the pending cases nearer to it than to any other take its X."""
        if not len(self.pending):
            return
        d = self._distances(case)
        if case.key in self._index:  # never a case's own source
            d[self._index[case.key]] = np.inf
        nearer = d < self._best
        self._best = np.where(nearer, d, self._best)
        self._claim = np.minimum(self._claim, d)
        point = (case.key, tuple(float(v) for v in x))
        for k in np.flatnonzero(nearer):
            self._source[k] = point

    def __len__(self) -> int:
        return int(self._left.sum())

    def next(self) -> Task:
        """The next task to submit: the nearest to a solved plan (warm), else the farthest cold one."""
        if self._left.any() and np.isfinite(self._best[self._left]).any():
            k = int(np.flatnonzero(self._left)[np.argmin(self._best[self._left])])
        else:
            k = int(np.flatnonzero(self._left)[np.argmax(self._claim[self._left])])
        self._left[k] = False
        task = self.pending[k]
        self._claim = np.minimum(self._claim, self._distances(task.case))
        source = self._source[k]
        return task if source is None else replace(task, warm_from=source[0], warm_x=source[1])


def solved_in_store(store: Store, cases: list[PlanCase]) -> list[tuple[PlanCase, list[float]]]:
    """The cases of this sweep whose plan the store holds as a success, with their X."""
    ok = store.succeeded()
    out = []
    for case in cases:
        if case.key in ok:
            blob = store.plan_blob(case.key)
            if blob is not None:
                data = json.loads(zlib.decompress(blob))
                pairs = zip(data["via_positions_rad"], data["via_velocities_rad_s"])
                x = [v for q, qd in pairs for v in (*q, *qd)]  # KickPlan.x()
                out.append((case, x))
    return out


def run_warm(collector: Collector, cases: list[PlanCase], tasks: list[Task]) -> None:
    """Run ``tasks`` one case per Dask task, as many at a time as the cluster has threads, each
    new plan warm-started from the nearest plan solved so far (in the store or in this run)."""
    later = [t for t in tasks if t.case.key not in t.todo]  # only re-plans missing: nothing to warm
    frontier = Frontier(cases, [t for t in tasks if t.case.key in t.todo])
    for case, x in solved_in_store(collector.store, cases):
        frontier.solved(case, x)
    by_key = {c.key: c for c in cases}

    def on_rows(chunk: list[Task], rows: list[dict[str, Any]]) -> list[Any]:
        for row in rows:
            if row.get("x") is not None and row["key"] in by_key:
                frontier.solved(by_key[row["key"]], row["x"])
        if chunk[0].case.key not in chunk[0].todo or not len(frontier):
            return []
        return [collector.submit([frontier.next()])]  # the slot this plan freed

    slots = max(1, collector.report.threads)
    futures = [collector.submit([t]) for t in later]
    futures += [collector.submit([frontier.next()]) for _ in range(min(slots, len(frontier)))]
    collector.run(futures, total=sum(len(t.todo) for t in tasks), on_rows=on_rows)
