"""The ball of a KickSpec: where it lies, and what the kick should make of it (a target, a launch,
an obstacle to clear). Part of the spec's YAML/JSON format (``drakevia.planning.spec``)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from drakevia import _coerce as _c
from drakevia.errors import InputError

__all__ = ["BallLaunch", "BallObstacle", "BallSpec", "BallTarget"]

_set = _c.set_field
_finite = _c.number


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
class BallLaunch:
    """The ball's launch the kick should give (``drakevia.ball.aim``): speed_m_s, and direction_deg
    (yaw in the ground plane, + = to the left; the kick direction psi is set to it)."""

    speed_m_s: float
    direction_deg: float = 0.0

    def __post_init__(self) -> None:
        _set(self, "speed_m_s", _finite("ball.launch.speed_m_s", self.speed_m_s, 0.0, 50.0, open_lo=True))
        _set(self, "direction_deg", _finite("ball.launch.direction_deg", self.direction_deg, -45.0, 45.0))


@dataclass(frozen=True)
class BallObstacle:
    """An obstacle an air kick's ball must fly over (``drakevia.ball.aim``): a wall ``distance_m`` from
    the ball's centre along the kick direction, ``height_m`` high; the ball's lowest point passes it at
    least ``margin_m`` above its top. Alone, the kick is the least one that clears it so; with a target
    or a launch, that kick must clear it."""

    distance_m: float
    height_m: float
    margin_m: float = 0.01

    def __post_init__(self) -> None:
        _set(self, "distance_m", _finite("ball.obstacle.distance_m", self.distance_m, 0.0, 20.0,
                                         open_lo=True))
        _set(self, "height_m", _finite("ball.obstacle.height_m", self.height_m, 0.0, 5.0))
        _set(self, "margin_m", _finite("ball.obstacle.margin_m", self.margin_m, 0.0, 1.0))


def _part(name: str, value: Any, cls: type, required: tuple[str, ...]) -> Any:
    """A ball sub-section from a mapping (each key checked), an instance of ``cls``, or None."""
    if value is None or isinstance(value, cls):
        return value
    known = [f.name for f in dataclasses.fields(cls)]
    if not isinstance(value, dict):
        raise InputError(name, value, "a mapping {" + ", ".join(f"{k}: ..." for k in known) + "}")
    for key in value:
        if key not in known:
            raise _c.unknown_field(f"{name}.{key}", value[key], known)
    for key in required:
        if key not in value:
            raise InputError(name, value, f"a mapping with {key}")
    return cls(**value)


@dataclass(frozen=True)
class BallSpec:
    """The ball (Fig. 2). Distances in metres.

    distance_m: d, from the support foot's toe to the ball centre along x.
    height_m: h, height of the ball centre.
    lateral_m: y of the ball centre; None = in line with the kicking toe.
    radius_m: None = ``height_m`` (a ball resting on the ground).
    target: None (kick as hard as the objective asks) or where the ball should end (BallTarget).
    launch: None, or the ball's launch speed and direction (BallLaunch); not with ``target``.
    obstacle: None, or an obstacle an air kick's ball must clear by a margin (BallObstacle).
    """

    distance_m: float = 0.065
    height_m: float = 0.035
    lateral_m: float | None = None
    radius_m: float | None = None
    target: BallTarget | None = None
    launch: BallLaunch | None = None
    obstacle: BallObstacle | None = None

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
                    raise _c.unknown_field(f"ball.target.{key}", self.target[key], known)
            if "x_m" not in self.target:
                raise InputError("ball.target", self.target, "a mapping with x_m (and y_m)")
            _set(self, "target", BallTarget(**self.target))
        elif self.target is not None and not isinstance(self.target, BallTarget):
            raise InputError("ball.target", self.target, "a mapping {x_m: ..., y_m: ...}")
        _set(self, "launch", _part("ball.launch", self.launch, BallLaunch, ("speed_m_s",)))
        _set(self, "obstacle", _part("ball.obstacle", self.obstacle, BallObstacle,
                                     ("distance_m", "height_m")))
        if self.launch is not None and self.target is not None:
            raise InputError("ball.launch", dataclasses.asdict(self.launch),
                             "no launch when ball.target is given (a target sets the launch)")

    @property
    def radius(self) -> float:
        """The ball's radius in m: ``radius_m``, or ``height_m`` when it is not given."""
        return self.height_m if self.radius_m is None else self.radius_m
