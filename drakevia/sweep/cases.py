"""From a sweep to its cases: the product (or list) of inputs, each a validated, hashed KickSpec.

A case's key is the SHA-256 of its full spec (and, for a re-plan, its scale) together
with ``drakevia.__version__``: the same kick planned by the same drakevia has the same
key in any sweep, and a new version computes its rows anew.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Any

from drakevia.errors import InputError, short_repr
from drakevia.sweep.spec import SweepSpec

__all__ = ["PlanCase", "ReplanCase", "case_key", "expand", "sweep_id"]


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def case_key(spec: dict[str, Any], scale: float | None = None) -> str:
    """The store key of a plan (``scale`` None) or of its re-plan at ``scale``."""
    import drakevia

    payload = {"drakevia": drakevia.__version__, "spec": spec,
               "stage": "plan" if scale is None else "replan", "scale": scale}
    return hashlib.sha256(_canonical(payload).encode()).hexdigest()


@dataclass(frozen=True)
class ReplanCase:
    """A re-plan (Eq. 10) of a PlanCase's plan at ``scale`` x its impact velocity."""

    key: str
    scale: float


@dataclass(frozen=True)
class PlanCase:
    """One plan of the sweep: its index, inputs (dotted name -> value), full spec and re-plans.

    Everything is plain data, so that a case pickles to any Dask worker.
    """

    index: int
    key: str
    inputs: dict[str, Any]
    spec: dict[str, Any]
    replans: tuple[ReplanCase, ...] = ()

    @property
    def keys(self) -> tuple[str, ...]:
        """The store keys of this case: its plan's, then its re-plans' in order."""
        return (self.key, *(r.key for r in self.replans))

    def label(self) -> str:
        """The case's inputs as ``name=value, ...``, for error messages."""
        return ", ".join(f"{k}={short_repr(v, 40)}" for k, v in self.inputs.items())


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    head, _, tail = dotted.partition(".")
    if tail:
        data[head] = dict(data[head])
        data[head][tail] = value
    else:
        data[head] = value


def _inputs(sweep: SweepSpec) -> list[dict[str, Any]]:
    if sweep.cases is not None:
        return [dict(c) for c in sweep.cases]
    out = []
    for combo in itertools.product(*(axis.values for axis in sweep.axes)):
        inputs: dict[str, Any] = {}
        for axis, point in zip(sweep.axes, combo):
            inputs.update(zip(axis.names, point))
        out.append(inputs)
    return out


def _no_goal(spec: Any) -> None:
    """A sweep's cases are planned as the strongest kick (``planning.plan``): a ball goal would be
    ignored, so it is refused."""
    for name in ("target", "launch", "obstacle"):
        value = getattr(spec.ball, name)
        if value is not None:
            raise InputError(f"ball.{name}", dataclasses.asdict(value), "none in a sweep (its cases plan the "
                             "strongest kick; a goal is aimed at by drakevia plan --config)")


def expand(sweep: SweepSpec) -> list[PlanCase]:
    """Every case of the sweep, validated by KickSpec before anything runs.

    Raises:
        InputError: the sweep has no case, or a case's spec is invalid (the message names
            the case and the field).
    """
    from drakevia.planning.clearance import check_clock
    from drakevia.planning.spec import KickSpec

    all_inputs = _inputs(sweep)
    if not all_inputs:
        raise InputError("axes" if sweep.cases is None else "cases", "no cases",
                         "at least one case (every axis needs at least one value)")
    cases, seen = [], set()
    for i, inputs in enumerate(all_inputs):
        data = copy.deepcopy(sweep.base)
        for name, value in inputs.items():
            _set(data, name, value)
        case = PlanCase(i, "", inputs, {})
        try:
            kick = KickSpec.from_dict(data)
            check_clock(kick)  # what prepare_problem refuses, refused before anything runs
            _no_goal(kick)
            spec = kick.to_dict()
        except InputError as exc:
            raise InputError(f"case {i} ({case.label()}): {exc.field}", exc.value, exc.expected) from None
        except TypeError as exc:  # e.g. a mapping where a number belongs
            raise InputError(f"case {i} ({case.label()})", inputs,
                             f"values the spec accepts ({exc})") from None
        spec = json.loads(_canonical(spec))  # tuples -> lists: the form a KickPlan stores
        key = case_key(spec)
        if key in seen:
            raise InputError(f"case {i} ({case.label()})", "a repeat", "each case once")
        seen.add(key)
        replans = tuple(ReplanCase(case_key(spec, s), s) for s in sweep.replan_scales)
        cases.append(PlanCase(i, key, inputs, spec, replans))
    return cases


def sweep_id(cases: list[PlanCase]) -> str:
    """The identity of a sweep: a hash of its case keys (not of the file's formatting)."""
    return hashlib.sha256("\n".join(sorted(k for c in cases for k in c.keys)).encode()).hexdigest()[:16]
