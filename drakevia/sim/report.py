"""SimulationReport: what one simulated kick did, and how it is built from the run's records.

Every number is measured in the simulation, not taken from the plan: support-foot
tilt and slip, the centre of pressure from the support foot's contact forces, the
toe velocity when the ball contact starts, the ball's exit velocity and where the
ball goes. ``drakevia.sim.report_build.build_report`` turns the per-step records of
``simulate`` (see its ``trace``) into the report; the report is versioned JSON (``save`` / ``load``).

The exit velocity is compared with a simple impact model: with u the contact
normal into the ball, the foot's effective mass at the contact point is
m_eff = 1 / (u^T J M^-1 J^T u) (whole-body mass matrix of the floating robot,
joints free) and v_ball = (1 + e) m_eff / (m_eff + m_ball) (u . V_toe) u.

Frames and units: the plan's support-sole world (x forward, y left, z up); m,
s, rad (angles in the report in deg where the name says so), kg, N.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from drakevia._io import atomic_write
from drakevia.errors import SchemaError

__all__ = ["FALL_DEVIATION_DEG", "FALL_HEIGHT_RATIO", "FALL_SOLE_TILT_DEG", "REPORT_SCHEMA_VERSION",
           "SimulationReport"]

REPORT_SCHEMA_VERSION = 1
FALL_DEVIATION_DEG = 20.0    # pelvis orientation this far from the plan's counts as a fall
FALL_SOLE_TILT_DEG = 10.0    # so does a support sole tilted this much
FALL_HEIGHT_RATIO = 0.7      # or a pelvis lower than this fraction of the plan's pelvis height
MIN_SUPPORT_FORCE_N = 1.0    # the CoP is evaluated only while the support foot carries more than this


@dataclass(frozen=True)
class SimulationReport:
    """What one simulated kick did; every number is measured in the simulation.

    Fields (units in names): ``fell``; ``support_tilt_deg_max`` (angle of the
    support sole's normal from vertical); ``support_slip_m_max`` (horizontal
    displacement of the support sole origin from its start); ``cop_inside_sole``
    (the CoP of the support foot's floor contact stayed in the support rectangle
    with at least ``cop.min_margin_m`` > 0); ``toe_velocity_at_impact_m_s`` (toe
    frame velocity just before the first ball contact, None without contact);
    ``ball_velocity_after_impact_m_s`` (when the foot contact ends);
    ``ball_velocity_model_m_s`` (the impact model); ``ball_outcome`` ("goal",
    "blocked_by_obstacle" or "missed"); ``impact`` (time, normal, m_eff, e, implied e);
    ``pelvis`` / ``torso`` extremes; ``cop`` summary and a 10 ms trace;
    ``tracking`` (joint errors, saturation); ``ball`` (trajectory summary);
    ``scene``; ``settings``; ``plan`` (experiment, plan's impact velocity); ``swing_floor`` (the
    kicking foot's lift-off, touch-down and any floor contact in between,
    ``report_build.swing_floor_summary``; None in reports saved before it).
    """

    schema_version: int
    experiment: str | None
    kick_kind: str
    with_obstacle: bool
    duration_s: float
    wall_time_s: float
    fell: bool
    fall_time_s: float | None
    support_tilt_deg_max: float
    support_slip_m_max: float
    cop_inside_sole: bool
    toe_velocity_at_impact_m_s: list[float] | None
    ball_velocity_after_impact_m_s: list[float] | None
    ball_velocity_model_m_s: list[float] | None
    ball_outcome: str
    impact: dict[str, Any]
    pelvis: dict[str, Any]
    torso: dict[str, Any]
    cop: dict[str, Any]
    tracking: dict[str, Any]
    ball: dict[str, Any]
    scene: dict[str, Any]
    settings: dict[str, Any]
    plan: dict[str, Any]
    notes: list[str] = field(default_factory=list)
    online: dict[str, Any] | None = None  # the ball moved during the run: drakevia.sim.online
    swing_floor: dict[str, Any] | None = None  # the kicking foot's floor contacts (report_build)

    def to_dict(self) -> dict[str, Any]:
        """The report as a JSON-ready dict (the saved format)."""
        return asdict(self)

    def save(self, path: str | Path) -> Path:
        """Write JSON atomically (a temporary file renamed into place)."""
        return atomic_write(path, lambda fh: json.dump(self.to_dict(), fh, indent=1, allow_nan=False))

    @classmethod
    def load(cls, path: str | Path) -> SimulationReport:
        """Read a report written by ``save`` (SchemaError on a bad or foreign file)."""
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise SchemaError("simulation report", Path(path), f"a readable JSON file ({exc})") from None
        if not isinstance(data, dict) or data.get("schema_version") != REPORT_SCHEMA_VERSION:
            raise SchemaError(
                "schema_version",
                data.get("schema_version") if isinstance(data, dict) else None,
                f"{REPORT_SCHEMA_VERSION} (this drakevia's SimulationReport format)",
            )
        try:
            return cls(**data)
        except TypeError as exc:
            raise SchemaError(
                "simulation report", str(path), f"every SimulationReport field ({exc})"
            ) from None

    def summary_row(self) -> dict[str, Any]:
        """The headline numbers (for tables)."""
        def speed(v: list[float] | None) -> float | None:
            return None if v is None else float(np.linalg.norm(v))
        return {
            "experiment": self.experiment,
            "kick": self.kick_kind,
            "obstacle": self.with_obstacle,
            "fell": self.fell,
            "tilt_deg": self.support_tilt_deg_max,
            "slip_mm": 1e3 * self.support_slip_m_max,
            "cop_inside": self.cop_inside_sole,
            "cop_margin_mm": 1e3 * self.cop["min_margin_m"],
            "toe_v": self.toe_velocity_at_impact_m_s,
            "ball_v": self.ball_velocity_after_impact_m_s,
            "model_v": self.ball_velocity_model_m_s,
            "ball_speed": speed(self.ball_velocity_after_impact_m_s),
            "model_speed": speed(self.ball_velocity_model_m_s),
            "outcome": self.ball_outcome,
            "swing_floor_contact": None if self.swing_floor is None
            else self.swing_floor["contact_away_from_ends"],
        }
