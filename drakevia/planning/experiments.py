"""The paper's experiments as ready configs: Table 1 (1-a ... 2-c) and Table 2 (1-a' ... 2-c').

The data (``drakevia/data/table1.yaml``) is the paper's Table 1 and 2 as given in
shared/paper. A Table 2 re-plan keeps its source's via-point angles and asks
for the paper's own speed ratio, reported V'_x / V_x (about one half), times
the impact velocity of *our* plan of the source experiment.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml

from drakevia.errors import InputError
from drakevia.planning.spec import BallSpec, ImpactSpec, KickSpec, LimitsSpec, with_foot

__all__ = ["Replan", "experiment_names", "experiment_spec", "paper_row", "replan_case", "is_replan",
           "unknown_case"]

_DATA = Path(__file__).resolve().parents[1] / "data" / "table1.yaml"


@lru_cache(maxsize=1)
def _table() -> dict[str, Any]:
    return yaml.safe_load(_DATA.read_text())


@dataclass(frozen=True)
class Replan:
    """A Table 2 case: re-plan ``source`` with impact velocity ``scale`` x the source's."""

    name: str
    source: str
    scale: float


def experiment_names(include_replans: bool = True) -> list[str]:
    """The paper's Table 1 experiment names (and, by default, the Table 2 re-planning cases after them)."""
    table = _table()
    names = list(table["experiments"])
    return names + list(table["replanning"]) if include_replans else names


def is_replan(name: str) -> bool:
    """Whether ``name`` is a re-planning case of Table 2."""
    return name in _table()["replanning"]


def paper_row(name: str) -> dict[str, Any]:
    """The paper's reported values for a case (velocity in m/s, time in s)."""
    table = _table()
    row = table["experiments"].get(name) or table["replanning"].get(name)
    if row is None:
        raise unknown_case("experiment", name)
    return dict(row)


def unknown_case(field: str, name: Any, what: str = "one of", after: str = "") -> InputError:
    """The error for a case name that is none of Tables 1-2's, with the nearest one (``2-aa``: did
    you mean '2-a'?), as for an unknown key in a spec."""
    from drakevia._coerce import did_you_mean

    names = experiment_names()
    return InputError(field, name, f"{what} {', '.join(names)}{after}{did_you_mean(name, names)}")


def experiment_spec(name: str, foot: str = "paper", **overrides: Any) -> KickSpec:
    """The KickSpec of a Table 1 experiment; ``overrides`` replace top-level fields.

    ``foot``: "paper" (the default: the paper's toe point and no floor clearance, the model its
    Tables 1 and 2 report and ``drakevia table1`` reproduces) or "real" (a KickSpec's own
    defaults: the foot's collision box against the ball, no early contact, 5 mm swing
    clearance; ``drakevia.planning.spec.with_foot``; with it the re-plan 2-b' has no feasible
    point under Eq. 10, docs/table1_foot.md).
    """
    table = _table()
    if name not in table["experiments"]:
        if name in table["replanning"]:
            raise InputError("experiment", name, "a Table 1 case; re-plans go through replan_case()")
        raise unknown_case("experiment", name)
    row, common = table["experiments"][name], table["common"]
    spec = KickSpec(
        tf_s=float(common["movement_time_tf"]), via_times_s=(float(common["impact_time_tvia"]),),
        ball=BallSpec(distance_m=row["d"] / 100.0, height_m=row["h"] / 100.0),
        impact=ImpactSpec(kind=row["kick"], foot_angle_deg=float(row["theta_f"]),
                          contact_angle_deg=float(row["theta_b"])),
        # The paper's constraint set (Eq. 9): no joint-rate limit. HOAP-3's URDF says 10 rad/s for
        # every joint, but that is the URDF generator's placeholder, not the data sheet's.
        limits=LimitsSpec(joint_velocity=False),
        experiment=name)
    spec = with_foot(spec, foot)
    return spec.replace(**overrides) if overrides else spec


def replan_case(name: str) -> Replan:
    """A Table 2 re-plan: its source experiment and the paper's speed ratio."""
    table = _table()
    if name not in table["replanning"]:
        raise InputError("experiment", name, "one of " + ", ".join(table["replanning"]))
    row = table["replanning"][name]
    source = row["from"]
    scale = row["reported_V"][0] / table["experiments"][source]["reported_V"][0]
    return Replan(name, source, float(scale))
