"""What a Dask worker runs: plain cases in, plain result rows out.

A worker process receives PlanCases (dicts and strings only: a Drake
MathematicalProgram does not pickle), builds its model once (``load_model`` is cached
per robot path in each process) and returns one row per plan and re-plan. A case that
fails to plan, or raises, is a row with its reason; it never stops the sweep.
"""

from __future__ import annotations

import dataclasses
import json
import os
import socket
import threading
import time
import zlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from drakevia.model.humanoid import GRAVITY_M_S2
from drakevia.sweep.cases import PlanCase

if TYPE_CHECKING:
    from drakevia.planning.results import KickPlan

__all__ = ["Task", "objective", "run_task"]

# The cached model (Drake contexts) is shared by a process's threads: a worker started with
# several threads plans one case at a time. Start workers with --nthreads 1 and scale by processes.
_ONE_AT_A_TIME = threading.Lock()


@dataclass(frozen=True)
class Task:
    """One case to run: ``todo`` the keys still missing from the store; ``source_plan`` the
    stored plan (zlib-compressed JSON) when only its re-plans are missing; ``warm_from`` and
    ``warm_x`` the key and X of the solved neighbour to warm-start the plan from (None: cold)."""

    case: PlanCase
    todo: frozenset[str]
    source_plan: bytes | None = None
    warm_from: str | None = None
    warm_x: tuple[float, ...] | None = None


class _Skipped(Exception):
    def __str__(self) -> str:
        return "not re-planned: the plan failed"


def objective(kind: str, velocity: list[float]) -> float:
    """Eq. 23 / 24: V_x of a ground kick (m/s), 2 V_x V_z / g of an air kick (m)."""
    return float(velocity[0]) if kind == "ground" else 2.0 * velocity[0] * velocity[2] / GRAVITY_M_S2


def _pack(plan_dict: dict[str, Any], keep_samples: bool) -> bytes:
    """The plan JSON, zlib level 1 (a tenth of level 6's time for 7% more bytes)."""
    if not keep_samples:
        plan_dict = {**plan_dict, "samples": {}}
    return zlib.compress(json.dumps(plan_dict, separators=(",", ":"), allow_nan=False).encode(), 1)


def _plan_dict(kick: KickPlan) -> dict[str, Any]:
    """KickPlan.to_dict without its deep copy: the fields already hold plain JSON values, but for the
    certificate (a dataclass, written as KickPlan.to_dict writes it)."""
    out = {f.name: getattr(kick, f.name) for f in dataclasses.fields(kick)}
    if out.get("certificate") is not None:
        out["certificate"] = dataclasses.asdict(out["certificate"])
    return out


def _reason(kick: KickPlan) -> str | None:
    if kick.success:
        return None
    worst = {k: f"{v:.2g}" for k, v in kick.max_violation.items() if v > kick.kick_spec().sip.tolerance}
    impact = {k: f"{kick.impact[k]:.2g}"
              for k in ("position_error_m", "rotation_error_deg", "velocity_error_m_s")
              if kick.impact.get(k, 0.0) > 1e-6}
    parts = [f"solver {kick.status}"]
    limit = kick.spec.get("solver", {}).get("time_limit_s")
    if limit is not None and kick.solve_time_s > limit:
        parts.append(f"stopped by solver.time_limit_s = {limit:g} s after {kick.sip_rounds} SIP rounds")
    if worst:
        parts.append(f"violations {worst}")
    if impact:
        parts.append(f"impact errors {impact}")
    return "; ".join(parts)


def _row(key: str, case: PlanCase, scale: float | None, kick: KickPlan | None, wall_s: float, keep: bool,
         error: BaseException | None = None) -> dict[str, Any]:
    row: dict[str, Any] = {"key": key, "case_index": case.index,
                           "stage": "plan" if scale is None else "replan",
                           "parent": None if scale is None else case.key, "scale": scale,
                           "kind": case.spec["impact"]["kind"], "inputs": dict(case.inputs),
                           "wall_s": wall_s, "ended_at": time.time(),
                           "worker": f"{socket.gethostname()}:{os.getpid()}"}
    if error is not None:
        row.update(success=False, status=type(error).__name__, reason=str(error).splitlines()[0][:500])
        return row
    assert kick is not None  # every caller passes an error when it has no plan
    v = [float(c) for c in kick.impact_velocity_m_s]
    row.update(success=bool(kick.success), vx=v[0], vy=v[1], vz=v[2], objective=objective(row["kind"], v),
               cost=float(kick.cost), max_violation=float(max(kick.max_violation.values())),
               violations=dict(kick.max_violation), solve_time_s=float(kick.solve_time_s),
               sip_rounds=int(kick.sip_rounds), iterations=int(kick.iterations), status=kick.status,
               reason=_reason(kick), plan=_pack(_plan_dict(kick), keep))
    if scale is None and kick.success:  # X of a solved plan: what a warm start of its neighbours needs
        row["x"] = [float(c) for c in kick.x()]
    return row


def _replan_rows(task: Task, kick: KickPlan | None, keep: bool) -> list[dict[str, Any]]:
    from drakevia import replan

    rows = []
    for rp in task.case.replans:
        if rp.key not in task.todo:
            continue
        if kick is None or not kick.success:
            rows.append({**_row(rp.key, task.case, rp.scale, None, 0.0, keep, _Skipped()),
                         "status": "skipped"})
            continue
        t0 = time.perf_counter()
        try:
            again = replan(kick, scale=rp.scale, raise_on_failure=False)
            rows.append(_row(rp.key, task.case, rp.scale, again, time.perf_counter() - t0, keep))
        except Exception as exc:  # noqa: BLE001 - a failed case is a row with its reason, not a crash
            rows.append(_row(rp.key, task.case, rp.scale, None, time.perf_counter() - t0, keep, exc))
    return rows


def run_task(task: Task, keep_samples: bool = True) -> list[dict[str, Any]]:
    """Plan one case (if its plan is missing) and its missing re-plans; one row each."""
    from drakevia import KickPlan

    case, rows, kick = task.case, [], None
    if task.source_plan is not None:
        kick = KickPlan.from_dict(json.loads(zlib.decompress(task.source_plan)))
    elif case.key in task.todo:
        t0 = time.perf_counter()
        warm: dict[str, Any] = {}
        if task.warm_x is not None:
            kick, error = _attempt(case, task.warm_x)
            if kick is not None and kick.success:
                return [{**_row(case.key, case, None, kick, time.perf_counter() - t0, keep_samples),
                         "warm": "used", "warm_from": task.warm_from},
                        *_replan_rows(task, kick, keep_samples)]
            # A warm start that fails is re-run cold: the stored outcome is the cold start's, and the
            # row says that the warm start failed (and how), so that it never hides a feasible case.
            reason = str(error).splitlines()[0][:500] if kick is None else _reason(kick)
            warm = {"warm": "failed", "warm_from": task.warm_from, "warm_s": time.perf_counter() - t0,
                    "warm_reason": f"{type(error).__name__ if kick is None else kick.status}: {reason}"}
        kick, error = _attempt(case, None)
        wall = time.perf_counter() - t0
        rows.append({**_row(case.key, case, None, kick, wall, keep_samples, error), **warm})
    return rows + _replan_rows(task, kick, keep_samples)


def _attempt(case: PlanCase, initial_x: tuple[float, ...] | None) -> tuple[KickPlan | None, Exception | None]:
    """Plan a case (cold, or warm-started from ``initial_x``): the plan, or the exception it raised."""
    from drakevia import KickSpec, load_model, plan

    try:
        spec = KickSpec.from_dict(case.spec)
        return plan(spec, load_model(spec.robot), raise_on_failure=False, initial_x=initial_x), None
    except Exception as exc:  # noqa: BLE001 - a failed case is a row with its reason, not a crash
        return None, exc


def run_chunk(tasks: list[Task], keep_samples: bool = True) -> list[dict[str, Any]]:
    """The unit submitted to Dask: several tasks, so that the scheduler's cost per case stays small."""
    rows: list[dict[str, Any]] = []
    for task in tasks:
        with _ONE_AT_A_TIME:
            rows += run_task(task, keep_samples)
    return rows
