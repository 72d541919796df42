"""One bench environment: plans on request, answers one JSON line per request.

Run by ``bench/bench_speed.py`` once per Python environment (this checkout, and
the previous release in its own virtual environment), so that both are timed
case by case under the same machine load. Requests on stdin, one per line:
``plan NAME``, ``replan NAME`` (Table 2; its source plan must have been made),
``via M NAME`` (NAME with M via-points, the impact at the last), ``robot NAME KIND`` (a
shipped robot's example kick, ``drakevia.robots.example_kick``), ``source NAME`` (NAME planned with
its spec's own solver, the plan a re-plan from a state starts from, as in bench_online),
``online NAME T0 DX DY`` (``replan_from_state`` of that plan at T0 s toward the ball moved by DX, DY m)
and ``quit``.
Only the planning call is timed (the model is loaded once, before the first). An argument names
the solver of every plan (``sqp``, ``snopt``, ``ipopt``; default: the spec's); a re-plan keeps its
source plan's.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

import numpy as np

from drakevia.model.loading import load_model
from drakevia.planning.experiments import experiment_spec, replan_case
from drakevia.planning.pipeline import plan, replan

SOLVER = sys.argv[1] if len(sys.argv) > 1 else None


def _solved_by(spec: Any) -> Any:
    """``spec`` with the worker's solver (module docstring)."""
    import dataclasses

    return spec if SOLVER is None else spec.replace(solver=dataclasses.replace(spec.solver, name=SOLVER))


def _via_spec(m: int, name: str) -> Any:
    """``name`` with ``m`` via-points evenly spread on (0, t_impact], the impact at the last."""
    spec = experiment_spec(name)
    t_imp = spec.via_times_s[spec.impact_index]
    times = tuple(float(t) for t in np.linspace(t_imp / m, t_imp, m))
    return _solved_by(spec.replace(via_times_s=times, impact_index=m - 1))


def _summary(result: Any, wall_s: float) -> dict[str, Any]:
    return {"time_s": wall_s, "success": bool(result.success),
            "v_m_s": [float(c) for c in result.impact_velocity_m_s],
            "violation": float(max(result.max_violation.values())), "rounds": int(result.sip_rounds),
            "grid_points": int(result.grid_points), "gradient_evaluations": int(result.evaluations["gradient"])}


def _robot_plan(name: str, kind: str, models: dict[str, Any]) -> Any:
    """A shipped robot's example kick, planned on its own model (loaded once, untimed)."""
    from drakevia.robots import example_kick

    return plan(_solved_by(example_kick(name, kind)), models[name], raise_on_failure=False)


def main() -> None:
    model = load_model()
    plans: dict[str, Any] = {}
    sources: dict[str, Any] = {}  # plans with their spec's solver, for the re-plans from a state
    models: dict[str, Any] = {}
    for line in sys.stdin:
        words = line.split()
        if not words or words[0] == "quit":
            break
        if words[0] == "where":
            import drakevia
            print(json.dumps({"drakevia": drakevia.__file__}), flush=True)
            continue
        try:
            if words[0] == "robot" and words[1] not in models:
                models[words[1]] = load_model(words[1])
            start, cpu = time.perf_counter(), time.process_time()
            if words[0] == "plan":
                result = plans[words[1]] = plan(_solved_by(experiment_spec(words[1])), model,
                                                raise_on_failure=False)
            elif words[0] == "replan":
                case = replan_case(words[1])
                result = replan(plans[case.source], scale=case.scale, model=model, name=words[1])
            elif words[0] == "source":
                result = sources[words[1]] = plan(experiment_spec(words[1]), model)
            elif words[0] == "online":
                from drakevia.planning.online import replan_from_state

                t0, dx, dy = (float(w) for w in words[2:5])
                result = replan_from_state(sources[words[1]], t0, (dx, dy), model=model)
            elif words[0] == "robot":
                result = _robot_plan(words[1], words[2], models)
            else:
                result = plan(_via_spec(int(words[1]), words[2]), model, raise_on_failure=False)
            answer = _summary(result, time.perf_counter() - start)
            answer["cpu_s"] = time.process_time() - cpu
        except Exception as exc:  # noqa: BLE001 - a bench reports every failure and goes on
            answer = {"error": f"{type(exc).__name__}: {exc}"}
        print(json.dumps(answer), flush=True)


if __name__ == "__main__":
    main()
