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

from drakevia import _coerce as _c
from drakevia.errors import InputError

__all__ = ["BallSpec", "BallTarget", "ImpactSpec", "KickSpec", "LimitsSpec", "SipSpec", "SolverSpec"]

KICKS = ("ground", "air")
CONTACTS = ("surface", "toe")
SOLVERS = ("snopt", "ipopt")
SIP_MODES = ("adaptive", "fixed")
MAX_VIA_POINTS = 20
MAX_SAMPLES = 200_000  # verification samples over [0, tf]; beyond this a check takes hours
MAX_GRID_POINTS = 20_000  # points of a coarse or fixed SIP grid
MAX_FILE_BYTES = 10_000_000


def _set(obj: Any, name: str, value: Any) -> None:
    """Store a coerced value on a frozen dataclass (in __post_init__)."""
    object.__setattr__(obj, name, value)


def _finite(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf,
            open_lo: bool = False) -> float:
    """A finite number in the interval (numeric strings such as "1e-3" accepted)."""
    return _c.number(name, value, lo, hi, open_lo=open_lo)


def _choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    return _c.choice(name, value, options)


def _option_value(name: str, value: Any) -> int | float | str:
    """A solver option value: an int, a float or a string (a numeric string becomes a number)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise InputError(name, value, "a number or a string (the solver's option value)")
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            pass
        try:
            return _c.number(name, value)
        except InputError:
            return _c.text(name, value, 200)
    if isinstance(value, float) and not math.isfinite(value):
        raise InputError(name, value, "a finite number or a string (the solver's option value)")
    return value


def resolve_robot(ref: str | None, base_dir: Path | None) -> str | None:
    """A spec's ``robot`` as a stable reference: None for HOAP-3, a shipped robot's name, or the
    absolute path of a config (a relative path is read from ``base_dir``, the folder of the file
    that names it)."""
    from drakevia.model.config import default_robot_config_path
    from drakevia.model.loading import resolve_robot as resolve_path
    from drakevia.model.loading import robot_reference

    if ref is None:
        return None
    path = resolve_path(ref, base_dir)
    if path.resolve() == default_robot_config_path().resolve():
        return None
    return robot_reference(path)


def read_document(path: str | Path, field_name: str = "config", error: type[InputError] = InputError,
                  what: str = "") -> Any:
    """The parsed YAML or JSON document of a file (JSON for ``.json``, YAML otherwise), or a
    clear ``error`` naming ``field_name`` for a missing, unreadable, binary, huge or malformed file."""
    path = Path(path)
    kind = "JSON" if path.suffix.lower() == ".json" else "YAML"
    label = kind if kind == "JSON" else (path.suffix[1:] or kind)  # "valid yaml" for a .yaml file
    if not path.is_file():
        raise error(field_name, str(path), f"an existing {what or kind} file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise error(field_name, str(path), f"a readable file ({exc.strerror})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise error(field_name, str(path), f"a file under {MAX_FILE_BYTES // 1_000_000} MB")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(field_name, str(path),
                    f"a UTF-8 text {kind} file (byte {exc.start} is not text)") from None
    if "\x00" in text:
        raise error(field_name, str(path), f"a text {kind} file (it contains NUL bytes)")
    try:
        return json.loads(text) if kind == "JSON" else yaml.safe_load(text)
    except json.JSONDecodeError as exc:
        raise error(field_name, str(path), f"valid {label} ({exc.msg} at line {exc.lineno}, "
                    f"column {exc.colno})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or type(exc).__name__
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise error(field_name, str(path), f"valid {label} ({problem}{where})") from None
    except (RecursionError, ValueError, OverflowError) as exc:
        raise error(field_name, str(path), f"valid {kind} ({type(exc).__name__})") from None


@dataclass(frozen=True)
class BallTarget:
    """Where the kicked ball should end (``drakevia.ball.target``): its stop (ground kick, rolling)
    or first landing (air kick) at (x_m, y_m), in the support-sole world like the ball's centre."""

    x_m: float
    y_m: float = 0.0

    def __post_init__(self) -> None:
        _set(self, "x_m", _finite("ball.target.x_m", self.x_m, -20.0, 20.0))
        _set(self, "y_m", _finite("ball.target.y_m", self.y_m, -20.0, 20.0))


@dataclass(frozen=True)
class BallSpec:
    """The ball (Fig. 2). Distances in metres.

    distance_m: d, from the support foot's toe to the ball centre along x.
    height_m: h, height of the ball centre.
    lateral_m: y of the ball centre; None = in line with the kicking toe.
    radius_m: None = ``height_m`` (a ball resting on the ground).
    target: None (kick as hard as the objective asks) or where the ball should end (BallTarget).
    """

    distance_m: float = 0.065
    height_m: float = 0.035
    lateral_m: float | None = None
    radius_m: float | None = None
    target: BallTarget | None = None

    def __post_init__(self) -> None:
        _set(self, "distance_m", _finite("ball.distance_m", self.distance_m, 0.0, 2.0))
        _set(self, "height_m", _finite("ball.height_m", self.height_m, 0.0, 2.0, open_lo=True))
        _set(self, "lateral_m", _c.optional(_c.number, "ball.lateral_m", self.lateral_m, -2.0, 2.0))
        _set(self, "radius_m", _c.optional(_c.number, "ball.radius_m", self.radius_m, 0.0, self.height_m,
                                           open_lo=True))
        if isinstance(self.target, dict):
            known = {f.name for f in dataclasses.fields(BallTarget)}
            for key in self.target:
                if key not in known:
                    raise InputError(f"ball.target.{key}", self.target[key], "a known field: x_m, y_m")
            if "x_m" not in self.target:
                raise InputError("ball.target", self.target, "a mapping with x_m (and y_m)")
            _set(self, "target", BallTarget(**self.target))
        elif self.target is not None and not isinstance(self.target, BallTarget):
            raise InputError("ball.target", self.target, "a mapping {x_m: ..., y_m: ...}")

    @property
    def radius(self) -> float:
        """The ball's radius in m: ``radius_m``, or ``height_m`` when it is not given."""
        return self.height_m if self.radius_m is None else self.radius_m


@dataclass(frozen=True)
class ImpactSpec:
    """Foot posture at impact (Fig. 2) and the kind of kick.

    foot_angle_deg: theta_f, the flying foot's pitch to the horizontal, toe down.
    contact_angle_deg: theta_b, the angle below the horizontal of the line from
        the ball centre to the contact point (0 = the ball's equator).
    kind: "ground" (V_y = V_z = 0, maximise V_x) or "air" (V_y = 0, maximise 2 V_x V_z / g).
    direction_deg: psi, the kick direction (yaw in the ground plane, + = to the left):
        it turns the foot's posture, the contact normal and the velocity axes
        (V_x forward along psi, V_y across it).
    contact: "toe" (the paper's toe point, whatever else of the foot touches the ball
        first; the default, which Tables 1 and 2 reproduce) or "surface" (the point of the
        foot's collision box whose surface normal is the ball's normal at the contact meets
        the ball there; with ``limits.ball_clearance`` no part of the foot touches earlier).
    """

    kind: str = "ground"
    foot_angle_deg: float = 0.0
    contact_angle_deg: float = 0.0
    direction_deg: float = 0.0
    contact: str = "toe"

    def __post_init__(self) -> None:
        _choice("impact.kind", self.kind, KICKS)
        _set(self, "foot_angle_deg", _finite("impact.foot_angle_deg", self.foot_angle_deg, -80.0, 80.0))
        _set(self, "contact_angle_deg",
             _finite("impact.contact_angle_deg", self.contact_angle_deg, -80.0, 80.0))
        _set(self, "direction_deg", _finite("impact.direction_deg", self.direction_deg, -45.0, 45.0))
        _choice("impact.contact", self.contact, CONTACTS)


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
        this time, and falls back to 0 over the same time before tf (a C3 septic ramp).
    leg_clearance: enforce the robot config's leg-to-leg clearance pairs.
    ball_clearance: the kicking foot's collision box keeps a signed distance >= 0
        to the ball on [0, t_via) (no early contact). Off by default: with the paper's
        toe contact at theta_f = theta_b = 45 deg the box's front edge is 12 mm inside
        the ball at t_via, so Table 1's air kicks need ``impact.contact: surface`` with it.
    """

    torque_fraction: float = 1.0
    zmp_margin_m: float = 0.010
    min_normal_force_fraction: float = 0.1
    foot_clearance_m: float = 0.0
    clearance_ramp_s: float = 0.2
    leg_clearance: bool = True
    ball_clearance: bool = False

    def __post_init__(self) -> None:
        _set(self, "torque_fraction", _finite("limits.torque_fraction", self.torque_fraction, 0.0, 10.0,
                                              open_lo=True))
        _set(self, "zmp_margin_m", _finite("limits.zmp_margin_m", self.zmp_margin_m, 0.0, 0.5))
        _set(self, "min_normal_force_fraction", _finite("limits.min_normal_force_fraction",
                                                        self.min_normal_force_fraction, 0.0, 1.0))
        _set(self, "foot_clearance_m", _finite("limits.foot_clearance_m", self.foot_clearance_m, 0.0, 0.5))
        _set(self, "clearance_ramp_s", _finite("limits.clearance_ramp_s", self.clearance_ramp_s, 0.0, 100.0,
                                               open_lo=True))
        _set(self, "leg_clearance", _c.boolean("limits.leg_clearance", self.leg_clearance))
        _set(self, "ball_clearance", _c.boolean("limits.ball_clearance", self.ball_clearance))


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
        _set(self, "coarse_step_s", _finite("sip.coarse_step_s", self.coarse_step_s, 1e-4, 10.0))
        _set(self, "fixed_step_s", _finite("sip.fixed_step_s", self.fixed_step_s, 1e-4, 10.0))
        _set(self, "verify_step_s", _finite("sip.verify_step_s", self.verify_step_s, 1e-5, 1.0))
        _set(self, "tolerance", _finite("sip.tolerance", self.tolerance, 0.0, 1.0, open_lo=True))
        _set(self, "grid_margin", _finite("sip.grid_margin", self.grid_margin, 0.0, 1.0))
        _set(self, "max_rounds", _c.integer("sip.max_rounds", self.max_rounds, 1, 100))

    def check_against(self, tf: float) -> None:
        """Refuse grids that cannot work for a motion of ``tf`` seconds (no interior point, or so
        many points that a round never ends)."""
        for name, step, most in (("sip.coarse_step_s", self.coarse_step_s, MAX_GRID_POINTS),
                                 ("sip.fixed_step_s", self.fixed_step_s, MAX_GRID_POINTS),
                                 ("sip.verify_step_s", self.verify_step_s, MAX_SAMPLES)):
            if step > tf / 2:
                raise InputError(name, step, f"a step of at most tf_s / 2 = {tf / 2:g} s (the grid needs "
                                 "points inside the motion)")
            if tf / step > most:
                raise InputError(name, step, f"a step of at least tf_s / {most} = {tf / most:.3g} s "
                                 f"(at most {most} grid points)")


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
        _set(self, "max_iterations", _c.integer("solver.max_iterations", self.max_iterations, 1, 100_000))
        _set(self, "time_limit_s", _c.optional(_c.number, "solver.time_limit_s", self.time_limit_s, 0.0, 1e6,
                                               open_lo=True))
        options = _c.mapping("solver.options", self.options)
        for key in options:
            _c.text(f"solver.options key {key!r}", key, 200)
        _set(self, "options", {k: _option_value(f"solver.options[{k!r}]", v) for k, v in options.items()})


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
        _set(self, "tf_s", tf)
        raw = self.via_times_s
        if isinstance(raw, (int, float, str)) and not isinstance(raw, bool):
            raw = (raw,)  # one via-point time given as a number (or "0.8")
        times = _c.numbers("via_times_s", raw, min_length=1, max_length=MAX_VIA_POINTS)
        for i, t in enumerate(times):
            if not 0.0 < t < tf:
                raise InputError(f"via_times_s[{i}]", raw[i], f"a time inside (0, {tf:g}) s (tf_s = {tf:g})")
            if i and t <= times[i - 1]:
                raise InputError(f"via_times_s[{i}]", raw[i],
                                 f"a time after via_times_s[{i - 1}] = {times[i - 1]:g} s")
        _set(self, "via_times_s", times)
        for name, part in (("ball", BallSpec), ("impact", ImpactSpec), ("limits", LimitsSpec),
                           ("sip", SipSpec), ("solver", SolverSpec)):
            if not isinstance(getattr(self, name), part):
                raise InputError(name, getattr(self, name), f"a {part.__name__}")
        self.sip.check_against(tf)
        _set(self, "robot", _c.optional(_c.text, "robot", self.robot))
        _set(self, "impact_index", _c.integer("impact_index", self.impact_index, 0, len(times) - 1))
        _set(self, "pelvis_drop_m", _c.optional(_c.number, "pelvis_drop_m", self.pelvis_drop_m, 0.0, 0.5))
        for name in ("start_q_rad", "end_q_rad"):
            value = _c.optional(_c.numbers, name, getattr(self, name), min_length=1, max_length=1000,
                                lo=-2 * math.pi, hi=2 * math.pi)
            _set(self, name, value)
        _set(self, "experiment", _c.optional(_c.text, "experiment", self.experiment, 100))

    # ------------------------------------------------------------- (de)serialise
    def to_dict(self) -> dict[str, Any]:
        """Every field as plain data (the YAML/JSON spec format)."""
        return dataclasses.asdict(self)

    def replace(self, **changes: Any) -> KickSpec:
        """A copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict[str, Any], base_dir: Path | None = None) -> KickSpec:
        """Validate and coerce a spec document; a relative ``robot`` path is read from ``base_dir``."""
        if not isinstance(data, dict):
            raise InputError("kick spec", _c.type_name(data), "a mapping of KickSpec fields")
        parts = {"ball": BallSpec, "impact": ImpactSpec, "limits": LimitsSpec, "sip": SipSpec,
                 "solver": SolverSpec}
        kwargs: dict[str, Any] = {}
        known = {f.name for f in dataclasses.fields(cls)}
        for key, value in data.items():
            if key not in known:
                raise InputError(str(key), value, "a known field: " + ", ".join(sorted(known)))
            if key in parts:
                sub = parts[key]
                sub_known = {f.name for f in dataclasses.fields(sub)}
                if not isinstance(value, dict):
                    raise InputError(key, value, f"a mapping with fields {', '.join(sorted(sub_known))}")
                for sub_key in value:
                    if sub_key not in sub_known:
                        raise InputError(f"{key}.{sub_key}", value[sub_key],
                                         "a known field: " + ", ".join(sorted(sub_known)))
                kwargs[key] = sub(**value)
            else:
                kwargs[key] = value
        if "robot" in kwargs:
            kwargs["robot"] = resolve_robot(_c.optional(_c.text, "robot", kwargs["robot"]), base_dir)
        return cls(**kwargs)

    @classmethod
    def load(cls, path: str | Path) -> KickSpec:
        """Read a spec from a YAML or JSON file (a relative ``robot`` is read from the file's folder)."""
        path = Path(path)
        data = read_document(path, "config")
        if data is None:
            raise InputError("config", str(path), "a mapping of KickSpec fields (the file is empty; "
                             "write {} to plan the defaults)")
        return cls.from_dict(data, base_dir=path.resolve().parent)
