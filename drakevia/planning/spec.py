"""Problem specifications: frozen dataclasses that are also the YAML/JSON format.

A ``KickSpec`` says everything the planner needs: the robot, the timing, the
ball, the foot posture at impact, the limits, the semi-infinite-programming
(SIP) grid and the solver. ``KickSpec.from_dict`` validates every field and
names the offending one; ``to_dict`` writes the same format back.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drakevia import _coerce as _c
from drakevia.errors import InputError
from drakevia.planning.ball_spec import BallLaunch, BallObstacle, BallSpec, BallTarget
from drakevia.planning.documents import read_document, resolve_robot
from drakevia.planning.solve_spec import MAX_SAMPLES, SipSpec, SolverSpec

__all__ = ["FOOT_MODELS", "MAX_SAMPLES", "BallLaunch", "BallObstacle", "BallSpec", "BallTarget", "ImpactSpec",
           "KickSpec", "LimitsSpec", "SipSpec", "SolverSpec", "read_document", "with_foot"]


KICKS = ("ground", "air")
CONTACTS = ("surface", "toe")
OBJECTIVES = ("toe", "ball_speed")
MAX_VIA_POINTS = 20
#: The foot models of ``with_foot``: the real foot (the defaults) and the paper's toe point.
FOOT_MODELS = ("real", "paper")


_set = _c.set_field


def _finite(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf,
            open_lo: bool = False) -> float:
    """A finite number in the interval (numeric strings such as "1e-3" accepted)."""
    return _c.number(name, value, lo, hi, open_lo=open_lo)


def _choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    return _c.choice(name, value, options)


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
    contact: "surface" (the default: the point of the foot's collision box whose surface
        normal is the ball's normal at the contact meets the ball there; with
        ``limits.ball_clearance`` no part of the foot touches earlier) or "toe" (the paper's
        toe point, whatever else of the foot touches the ball first; ``foot="paper"``, the
        default of ``experiment_spec`` and ``drakevia table1``, which reproduce the paper's Tables).
    objective: "toe" (the paper's: V_x, or 2 V_x V_z / g, of the toe; the default) or "ball_speed"
        (the same measures of the ball's launch from the impulse model, ``drakevia.ball.objective``).
    """

    kind: str = "ground"
    foot_angle_deg: float = 0.0
    contact_angle_deg: float = 0.0
    direction_deg: float = 0.0
    contact: str = "surface"
    objective: str = "toe"

    def __post_init__(self) -> None:
        _choice("impact.kind", self.kind, KICKS)
        _set(self, "foot_angle_deg", _finite("impact.foot_angle_deg", self.foot_angle_deg, -80.0, 80.0))
        _set(self, "contact_angle_deg",
             _finite("impact.contact_angle_deg", self.contact_angle_deg, -80.0, 80.0))
        _set(self, "direction_deg", _finite("impact.direction_deg", self.direction_deg, -45.0, 45.0))
        _choice("impact.contact", self.contact, CONTACTS)
        _choice("impact.objective", self.objective, OBJECTIVES)


@dataclass(frozen=True)
class LimitsSpec:
    """Inequality limits held for every t in [0, tf].

    torque_fraction: |tau| <= fraction x the URDF effort (the maximum torque).
    zmp_margin_m: the support rectangle shrunk by this on every side (default
        10 mm; the paper's margins were "set by trial and error", value not given).
    min_normal_force_fraction: floor normal force >= this x the robot's weight.
    foot_clearance_m: the flying sole's corners and toe stay at least this high (default
        5 mm) away from lift-off, touch-down (where the sole stands on the floor) and the
        impact (where the ball sets the foot's height; ``drakevia.planning.clearance``).
    The rests, ramps and impact window must fit the motion (``planning.clearance.check_clock``,
    before planning: rests at most tf / 4, rest + ramp at most tf / 2, the window between them).

    clearance_rest_s: the sole may stay on the floor (height >= 0) this long after t = 0
        and before tf (default 0.1 s): a min-jerk kick from rest keeps its toe on the floor
        while the heel rises (toe-off), and lands toe first; without the rest even a 0.03 mm
        clearance at 0.05 s made Table 1's 2-a infeasible (``drakevia.planning.clearance``).
    clearance_ramp_s: after the rest the clearance rises from 0 to ``foot_clearance_m`` over
        this time, and falls back to 0 over the same time before the last rest (a C3 septic
        ramp; default 0.2 s, the first 5 mm of a min-jerk swing's lift in Table 1's plans).
    impact_clearance_s: the clearance falls to ``impact_clearance_m`` at t_via over this time
        before it and rises over the same time after it (default 0.1 s; 0: the clearance holds
        through the impact). An air kick of a ball lying on the floor meets it low: HOAP-3's
        front sole edge is 1.8 mm above the floor at Table 1's theta_f = theta_b = 45 deg, and
        the foot rises into the ball, so it comes from lower.
    impact_clearance_m: the clearance at t_via (default 1 mm; at most ``foot_clearance_m`` when
        that is above 0). Not 0: with the sole allowed down to the floor itself, the
        simulated 2-a and 2-c struck the floor just before the impact (10 N and 61 N at 0.787 s).
    leg_clearance: enforce the robot config's leg-to-leg clearance pairs.
    ball_clearance: the kicking foot's collision box keeps a signed distance >= 0
        to the ball on [0, t_via) (no early contact). On by default (with ``impact.contact:
        surface``); the paper's toe contact cannot have it: at theta_f = theta_b = 45 deg the
        box's front edge is 12 mm inside the ball at t_via. A robot whose kicking foot has no
        collision box needs ``contact: toe`` and ``ball_clearance: false`` (ModelError otherwise).
    joint_velocity: |qdot_j| <= the model's velocity limit (URDF ``<limit velocity>`` or the
        config's ``velocity_limits_rad_s``; joints without one are free) for all t: linear rows
        in X on the grid plus the exact extrema of each joint's rate
        (``drakevia.planning.velocity_limits``). On by default: measured, it leaves Tables 1-2
        bit-identical (their plans peak at 0.88 of HOAP-3's 10 rad/s, a URDF figure that is not
        from the data sheet; the paper has no velocity limit), and the other robots' URDF limits
        are their makers' (Talos' air kick reached 1.45x them without it).
    torsion_coefficient_m: mu_t (m): the floor's yaw moment on the support sole about the ZMP
        stays within +-mu_t x the normal force (torsional friction; ``planning.torsion_rows``).
        None (default): not limited.
    follow_through_s: after t_via, the kicking foot's box keeps out of the ball's predicted flight for this
        long (s; 0, default: off), by ``follow_through_margin_m`` (3 mm, reached over the first 20 ms):
        ``planning.ball_rows.FollowThrough``. Needs ``ball_clearance``.
    follow_through_margin_m: that distance (m).
    """

    torque_fraction: float = 1.0
    zmp_margin_m: float = 0.010
    min_normal_force_fraction: float = 0.1
    foot_clearance_m: float = 0.005
    clearance_rest_s: float = 0.1
    clearance_ramp_s: float = 0.2
    impact_clearance_s: float = 0.1
    impact_clearance_m: float = 0.001
    leg_clearance: bool = True
    ball_clearance: bool = True
    joint_velocity: bool = True
    torsion_coefficient_m: float | None = None
    follow_through_s: float = 0.0
    follow_through_margin_m: float = 0.003

    def __post_init__(self) -> None:
        _set(self, "torque_fraction", _finite("limits.torque_fraction", self.torque_fraction, 0.0, 10.0,
                                              open_lo=True))
        _set(self, "zmp_margin_m", _finite("limits.zmp_margin_m", self.zmp_margin_m, 0.0, 0.5))
        _set(self, "min_normal_force_fraction", _finite("limits.min_normal_force_fraction",
                                                        self.min_normal_force_fraction, 0.0, 1.0))
        _set(self, "foot_clearance_m", _finite("limits.foot_clearance_m", self.foot_clearance_m, 0.0, 0.5))
        _set(self, "clearance_ramp_s", _finite("limits.clearance_ramp_s", self.clearance_ramp_s, 0.0, 100.0,
                                               open_lo=True))
        _set(self, "clearance_rest_s", _finite("limits.clearance_rest_s", self.clearance_rest_s, 0.0,
                                               100.0))
        _set(self, "impact_clearance_s", _finite("limits.impact_clearance_s", self.impact_clearance_s, 0.0,
                                                 100.0))
        _set(self, "impact_clearance_m", _finite("limits.impact_clearance_m", self.impact_clearance_m, 0.0,
                                                 0.5))
        _set(self, "leg_clearance", _c.boolean("limits.leg_clearance", self.leg_clearance))
        _set(self, "ball_clearance", _c.boolean("limits.ball_clearance", self.ball_clearance))
        _set(self, "joint_velocity", _c.boolean("limits.joint_velocity", self.joint_velocity))
        if self.torsion_coefficient_m is not None:
            _set(self, "torsion_coefficient_m", _finite("limits.torsion_coefficient_m",
                                                        self.torsion_coefficient_m, 0.0, 1.0, open_lo=True))
        _set(self, "follow_through_s", _finite("limits.follow_through_s", self.follow_through_s, 0.0, 1.0))
        _set(self, "follow_through_margin_m", _finite("limits.follow_through_margin_m",
                                                      self.follow_through_margin_m, 0.0, 0.1))
        if 0.0 < self.foot_clearance_m < self.impact_clearance_m:
            raise InputError("limits.impact_clearance_m", self.impact_clearance_m,
                             f"at most limits.foot_clearance_m = {self.foot_clearance_m:g} m (the impact "
                             "window lowers the swing clearance at t_via; under 1 mm of swing clearance "
                             "set both)")
        if self.follow_through_s > 0 and not self.ball_clearance:
            raise InputError("limits.follow_through_s", self.follow_through_s,
                             "0 unless limits.ball_clearance is true (the rows extend the foot-ball rows)")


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
        after = tf - times[self.impact_index]  # the same in a re-plan's piece (both clocks shift by t0)
        if self.limits.follow_through_s > after + 1e-12:
            raise InputError("limits.follow_through_s", self.limits.follow_through_s,
                             f"at most tf_s - t_via = {after:g} s (the rows end with the motion)")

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
                raise _c.unknown_field(str(key), value, known)
            if key in parts:
                sub = parts[key]
                sub_known = {f.name for f in dataclasses.fields(sub)}
                if not isinstance(value, dict):
                    raise InputError(key, value, f"a mapping with fields {', '.join(sorted(sub_known))}")
                for sub_key in value:
                    if sub_key not in sub_known:
                        raise _c.unknown_field(f"{key}.{sub_key}", value[sub_key], sub_known)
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
            raise InputError("config", path, "a mapping of KickSpec fields (the file is empty; "
                             "write {} to plan the defaults)")
        spec = cls.from_dict(data, base_dir=path.resolve().parent)
        goal = "ball.target" if spec.ball.target is not None else "ball.launch" if spec.ball.launch else None
        if goal and spec.impact.direction_deg != 0.0:  # the aim sets psi: a direction given is not used
            raise InputError("impact.direction_deg", spec.impact.direction_deg,
                             f"0 (or left out) with {goal}: the goal sets the kick direction"
                             + (" (ball.launch.direction_deg)" if goal == "ball.launch" else ""))
        return spec


def with_foot(spec: KickSpec, foot: str) -> KickSpec:
    """``spec`` with a foot model: "real" (the defaults: the foot's collision box meets the ball
    with its surface normal, keeps out of it before t_via, and the swing sole keeps 5 mm above
    the floor) or "paper" (Sung et al.'s model, for comparison with the paper: the toe point
    meets the ball, nothing else of the foot is checked against it, no floor clearance).

    Raises:
        InputError: ``foot`` is not one of ``FOOT_MODELS``.
    """
    _choice("foot", foot, FOOT_MODELS)
    real = foot == "real"
    base_impact, base_limits = ImpactSpec(), LimitsSpec()
    impact = dataclasses.replace(spec.impact, contact=base_impact.contact if real else "toe")
    limits = dataclasses.replace(spec.limits, ball_clearance=real,
                                 foot_clearance_m=base_limits.foot_clearance_m if real else 0.0)
    return spec.replace(impact=impact, limits=limits)
