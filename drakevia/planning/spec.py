"""Problem specifications: frozen dataclasses that are also the YAML/JSON format.

A ``KickSpec`` says everything the planner needs: the robot, the timing, the
ball, the foot posture at impact, the limits, the semi-infinite-programming
(SIP) grid and the solver. ``KickSpec.from_dict`` validates every field and
names the offending one; ``to_dict`` writes the same format back.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from drakevia.errors import InputError

__all__ = ["BallSpec", "ImpactSpec", "KickSpec", "LimitsSpec", "SipSpec", "SolverSpec"]

KICKS = ("ground", "air")
SOLVERS = ("snopt", "ipopt")
SIP_MODES = ("adaptive", "fixed")


def _finite(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf,
            open_lo: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(name, value, "a number") from None
    ok = math.isfinite(x) and (x > lo if open_lo else x >= lo) and x <= hi
    if not ok:
        bracket = "(" if open_lo else "["
        raise InputError(name, value, f"a finite number in {bracket}{lo:g}, {hi:g}]")
    return x


def _choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    if value not in options:
        raise InputError(name, value, "one of " + ", ".join(repr(o) for o in options))
    return value


@dataclass(frozen=True)
class BallSpec:
    """The ball (Fig. 2). Distances in metres.

    distance_m: d, from the support foot's toe to the ball centre along x.
    height_m: h, height of the ball centre.
    lateral_m: y of the ball centre; None = in line with the kicking toe.
    radius_m: None = ``height_m`` (a ball resting on the ground).
    """

    distance_m: float = 0.065
    height_m: float = 0.035
    lateral_m: float | None = None
    radius_m: float | None = None

    def __post_init__(self) -> None:
        _finite("ball.distance_m", self.distance_m, 0.0, 2.0)
        _finite("ball.height_m", self.height_m, 0.0, 2.0, open_lo=True)
        if self.lateral_m is not None:
            _finite("ball.lateral_m", self.lateral_m, -2.0, 2.0)
        if self.radius_m is not None:
            _finite("ball.radius_m", self.radius_m, 0.0, self.height_m, open_lo=True)

    @property
    def radius(self) -> float:
        return self.height_m if self.radius_m is None else self.radius_m


@dataclass(frozen=True)
class ImpactSpec:
    """Foot posture at impact (Fig. 2) and the kind of kick.

    foot_angle_deg: theta_f, the flying foot's pitch to the horizontal, toe down.
    contact_angle_deg: theta_b, the angle below the horizontal of the line from
        the ball centre to the contact point (0 = the ball's equator).
    kind: "ground" (V_y = V_z = 0, maximise V_x) or "air" (V_y = 0, maximise 2 V_x V_z / g).
    """

    kind: str = "ground"
    foot_angle_deg: float = 0.0
    contact_angle_deg: float = 0.0

    def __post_init__(self) -> None:
        _choice("impact.kind", self.kind, KICKS)
        _finite("impact.foot_angle_deg", self.foot_angle_deg, -80.0, 80.0)
        _finite("impact.contact_angle_deg", self.contact_angle_deg, -80.0, 80.0)


@dataclass(frozen=True)
class LimitsSpec:
    """Inequality limits held for every t in [0, tf].

    torque_fraction: |tau| <= fraction x the URDF effort (the maximum torque).
    zmp_margin_m: the support rectangle shrunk by this on every side (default
        10 mm; the paper's margins were "set by trial and error", value not given).
    min_normal_force_fraction: floor normal force >= this x the robot's weight.
    foot_clearance_m: the flying sole's corners and toe stay at least this high away
        from lift-off and touch-down (where the sole stands on the floor).
    clearance_ramp_s: the clearance rises from 0 at t = 0 to ``foot_clearance_m`` over
        this time, and falls back to 0 over the same time before tf (a C2 quintic ramp).
    leg_clearance: enforce the robot config's leg-to-leg clearance pairs.
    """

    torque_fraction: float = 1.0
    zmp_margin_m: float = 0.010
    min_normal_force_fraction: float = 0.1
    foot_clearance_m: float = 0.0
    clearance_ramp_s: float = 0.2
    leg_clearance: bool = True

    def __post_init__(self) -> None:
        _finite("limits.torque_fraction", self.torque_fraction, 0.0, 10.0, open_lo=True)
        _finite("limits.zmp_margin_m", self.zmp_margin_m, 0.0, 0.5)
        _finite("limits.min_normal_force_fraction", self.min_normal_force_fraction, 0.0, 1.0)
        _finite("limits.foot_clearance_m", self.foot_clearance_m, 0.0, 0.5)
        _finite("limits.clearance_ramp_s", self.clearance_ramp_s, 0.0, 100.0, open_lo=True)


@dataclass(frozen=True)
class SipSpec:
    """Semi-infinite handling. Times in seconds, violations in each family's unit.

    mode: "adaptive" (coarse grid, then add the verification grid's worst
        points until the violation is within tolerance) or "fixed" (one grid).
    grid_margin: on the optimiser's grid every limit is tightened by this much
        (in each family's unit: N m, m, N, rad), so that the small moves of a
        maximum between rounds stay inside the true limit, which is what the
        verification checks.
    """

    mode: str = "adaptive"
    coarse_step_s: float = 0.05
    fixed_step_s: float = 0.005
    verify_step_s: float = 0.001
    tolerance: float = 1e-6
    max_rounds: int = 12
    grid_margin: float = 1e-4

    def __post_init__(self) -> None:
        _choice("sip.mode", self.mode, SIP_MODES)
        _finite("sip.coarse_step_s", self.coarse_step_s, 0.0, 10.0, open_lo=True)
        _finite("sip.fixed_step_s", self.fixed_step_s, 0.0, 10.0, open_lo=True)
        _finite("sip.verify_step_s", self.verify_step_s, 1e-5, 1.0)
        _finite("sip.tolerance", self.tolerance, 0.0, 1.0, open_lo=True)
        _finite("sip.grid_margin", self.grid_margin, 0.0, 1.0)
        if not isinstance(self.max_rounds, int) or self.max_rounds < 1:
            raise InputError("sip.max_rounds", self.max_rounds, "a whole number >= 1")


@dataclass(frozen=True)
class SolverSpec:
    """Solver choice. ``options`` are passed to the solver verbatim (SNOPT or Ipopt names)
    and override drakevia's defaults (for Ipopt: SR1 quasi-Newton updates, SPRAL with
    METIS ordering, no matching scaling, spral_nemin 1; rows scaled by their limit span).

    time_limit_s: wall-clock budget of the whole semi-infinite loop: no new
        round starts after it (the SNOPT of the pip wheel has no time-limit
        option; Ipopt also gets it as max_wall_time per solve).
    dynamics: "fast" evaluates the grid with drakevia's vectorised Newton-Euler
        pass over all samples (BatchDynamics, checked against Drake to 1e-10 by
        the tests); "drake" calls Drake's AutoDiff inverse dynamics per sample
        (DrakeGridDynamics).
    """

    name: str = "snopt"
    max_iterations: int = 500
    time_limit_s: float | None = None
    options: dict[str, Any] = field(default_factory=dict)
    dynamics: str = "fast"

    def __post_init__(self) -> None:
        _choice("solver.name", self.name, SOLVERS)
        _choice("solver.dynamics", self.dynamics, ("fast", "drake"))
        if not isinstance(self.max_iterations, int) or self.max_iterations < 1:
            raise InputError("solver.max_iterations", self.max_iterations, "a whole number >= 1")
        if self.time_limit_s is not None:
            _finite("solver.time_limit_s", self.time_limit_s, 0.0, 1e6, open_lo=True)


@dataclass(frozen=True)
class KickSpec:
    """A kick planning problem (Eq. 9). Times in s.

    robot: robot config YAML path (None = the shipped HOAP-3).
    impact_index: which via-point is the impact (the paper has one, index 0).
    start_q_rad / end_q_rad: None = the computed standing posture.
    """

    tf_s: float = 1.5
    via_times_s: tuple[float, ...] = (0.8,)
    ball: BallSpec = field(default_factory=BallSpec)
    impact: ImpactSpec = field(default_factory=ImpactSpec)
    limits: LimitsSpec = field(default_factory=LimitsSpec)
    sip: SipSpec = field(default_factory=SipSpec)
    solver: SolverSpec = field(default_factory=SolverSpec)
    robot: str | None = None
    impact_index: int = 0
    pelvis_drop_m: float | None = None
    start_q_rad: tuple[float, ...] | None = None
    end_q_rad: tuple[float, ...] | None = None
    experiment: str | None = None

    def __post_init__(self) -> None:
        tf = _finite("tf_s", self.tf_s, 0.0, 100.0, open_lo=True)
        times = tuple(self.via_times_s)
        if not times:
            raise InputError("via_times_s", list(times), "at least one via-point time")
        for i, t in enumerate(times):
            _finite(f"via_times_s[{i}]", t, 0.0, tf, open_lo=True)
            if t >= tf:
                raise InputError(f"via_times_s[{i}]", t, f"a time inside (0, {tf:g}) s")
            if i and t <= times[i - 1]:
                raise InputError(f"via_times_s[{i}]", t, f"a time after via_times_s[{i - 1}] = {times[i - 1]:g} s")
        object.__setattr__(self, "via_times_s", tuple(float(t) for t in times))
        if not (isinstance(self.impact_index, int) and 0 <= self.impact_index < len(times)):
            raise InputError("impact_index", self.impact_index, f"an index in 0..{len(times) - 1}")
        for name in ("start_q_rad", "end_q_rad"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, tuple(_finite(f"{name}[{i}]", v) for i, v in enumerate(value)))

    # ------------------------------------------------------------- (de)serialise
    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def replace(self, **changes: Any) -> "KickSpec":
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "KickSpec":
        if not isinstance(data, dict):
            raise InputError("kick spec", type(data).__name__, "a mapping of fields")
        parts = {"ball": BallSpec, "impact": ImpactSpec, "limits": LimitsSpec, "sip": SipSpec,
                 "solver": SolverSpec}
        kwargs: dict[str, Any] = {}
        known = {f.name for f in dataclasses.fields(cls)}
        for key, value in data.items():
            if key not in known:
                raise InputError(key, value, "a known field: " + ", ".join(sorted(known)))
            if key in parts:
                sub = parts[key]
                sub_known = {f.name for f in dataclasses.fields(sub)}
                if not isinstance(value, dict):
                    raise InputError(key, value, f"a mapping with fields {sorted(sub_known)}")
                for sub_key in value:
                    if sub_key not in sub_known:
                        raise InputError(f"{key}.{sub_key}", value[sub_key],
                                         "a known field: " + ", ".join(sorted(sub_known)))
                kwargs[key] = sub(**value)
            elif key == "via_times_s":
                kwargs[key] = tuple(value) if isinstance(value, (list, tuple)) else (value,)
            else:
                kwargs[key] = value
        return cls(**kwargs)

    @classmethod
    def load(cls, path: str | Path) -> "KickSpec":
        """Read a spec from a YAML or JSON file."""
        path = Path(path)
        if not path.is_file():
            raise InputError("config", str(path), "an existing YAML or JSON file")
        text = path.read_text()
        try:
            data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
        except (json.JSONDecodeError, yaml.YAMLError) as exc:
            raise InputError("config", str(path), f"valid {path.suffix[1:] or 'YAML'} ({exc})") from None
        return cls.from_dict(data or {})
