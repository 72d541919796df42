"""The ball after the kick: ballistic flight (air kicks), sliding then rolling (ground kicks), and inverses.

Frame: the support-sole world (x forward, y left, z up), floor at z = 0; the
ball's centre is at z = R when it touches the floor. No air drag (a 50 g ball
at 3 m/s loses under 1% of its speed to drag over 0.5 m; the simulation has none).

Ballistic: p(t) = p0 + v0 t - g t^2 / 2 e_z; it lands when p_z = R. For a
launch at elevation a from height z0 towards a point D away horizontally,
z0 - R + D tan a - g D^2 / (2 v^2 cos^2 a) = 0 gives the launch speed
v^2 = g D^2 / (2 cos^2 a (z0 - R + D tan a)) (``launch_speed_for_landing``). A
barrier of top height H over horizontal distances [D1, D2] is cleared by the
ball's lowest point with margin c iff the (concave) centre parabola is at least
H + R + c at D1 and at D2 (``launch_speed_for_clearance``).

Sliding, then rolling. A ball on the floor with velocity v and spin w slips at
the contact with velocity v_c = v - R w x e_z. Kinetic friction mu m g opposes
v_c; with I = k m R^2 the slip velocity keeps its direction and shrinks at
mu g (1 + 1/k), so slipping ends at t_s = |v_c0| / (mu g (1 + 1/k)) with
v1 = v0 - mu g t_s c (c = v_c0 / |v_c0|). Rolling resistance (the floor's
normal force c_rr R ahead of the contact: a moment c_rr m g R, taken to act
once the ball rolls; while it slides, kinetic friction dominates) then
decelerates the rolling ball at a = c_rr g / (1 + k) along v1, and it stops
|v1|^2 / (2 a) further on. Every distance scales with the launch speed squared
for a fixed spin per speed, which makes the inverse (``launch_speed_for_roll``)
exact. The launch's vertical component is ignored for a ground kick (the ball
is taken to stay on the floor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drakevia.ball.impulse import BallModel
from drakevia.errors import UnreachableError
from drakevia.model.humanoid import GRAVITY_M_S2

__all__ = [
    "RollOutcome",
    "ballistic_landing",
    "ballistic_position",
    "launch_speed_for_clearance",
    "launch_speed_for_landing",
    "launch_speed_for_roll",
    "roll",
]

_Z = np.array([0.0, 0.0, 1.0])


def ballistic_position(p0, v0, t) -> np.ndarray:
    """Centre positions (K, 3) at times t (K,) of a ball launched from p0 with velocity v0 (no drag)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
    return np.asarray(p0, dtype=float) + np.asarray(v0, dtype=float) * t - 0.5 * GRAVITY_M_S2 * t**2 * _Z


def ballistic_landing(p0, v0, radius_m: float) -> tuple[float, np.ndarray]:
    """(time s, centre position m) when the ball's centre comes down to z = R."""
    z0, vz = float(p0[2]) - radius_m, float(v0[2])
    t = (vz + math.sqrt(max(vz * vz + 2 * GRAVITY_M_S2 * z0, 0.0))) / GRAVITY_M_S2
    return t, ballistic_position(p0, v0, [t])[0]


def launch_speed_for_landing(
    height_m: float, distance_m: float, elevation_rad: float, radius_m: float
) -> float:
    """Launch speed (m/s) that lands the ball ``distance_m`` away horizontally at this elevation."""
    denom = 2 * math.cos(elevation_rad) ** 2 * (height_m - radius_m + distance_m * math.tan(elevation_rad))
    if denom <= 0 or distance_m <= 0:
        raise UnreachableError(
            f"a landing {distance_m:.3f} m away is unreachable at elevation "
            f"{math.degrees(elevation_rad):.1f} deg from height {height_m:.3f} m"
        )
    return math.sqrt(GRAVITY_M_S2 * distance_m**2 / denom)


def launch_speed_for_clearance(
    height_m: float,
    span_m: tuple[float, float],
    top_m: float,
    margin_m: float,
    elevation_rad: float,
    radius_m: float,
) -> float:
    """Least launch speed (m/s) at this elevation whose ball clears a barrier of top ``top_m`` spanning
    horizontal distances ``span_m`` from the launch point, its lowest point ``margin_m`` above the top."""
    need = top_m + radius_m + margin_m
    speeds = []
    for dist in span_m:
        rise = height_m + dist * math.tan(elevation_rad) - need
        if rise <= 0:
            raise UnreachableError(
                f"no launch at elevation {math.degrees(elevation_rad):.1f} deg clears "
                f"{need:.3f} m at {dist:.3f} m: the launch line passes below it"
            )
        speeds.append(math.sqrt(GRAVITY_M_S2 * dist**2 / (2 * math.cos(elevation_rad) ** 2 * rise)))
    return max(speeds)


@dataclass(frozen=True)
class RollOutcome:
    """A ground kick's ball: slip end (time s, position m, velocity m/s) and the stop (time s, position m)."""

    slip_time_s: float
    slip_end_m: np.ndarray
    rolling_velocity_m_s: np.ndarray
    stop_time_s: float
    stop_m: np.ndarray


def roll(p0, v0, w0, ball: BallModel) -> RollOutcome:
    """Slide then roll to a stop (module docstring); the stop is at infinity without rolling resistance."""
    g, k, r = GRAVITY_M_S2, ball.inertia_ratio, ball.radius_m
    p0 = np.array(p0, dtype=float)
    v = np.array(v0, dtype=float)
    v[2] = 0.0
    vc = v - r * np.cross(np.asarray(w0, dtype=float), _Z)
    vc[2] = 0.0
    slip = float(np.linalg.norm(vc))
    if slip > 1e-12 and ball.friction > 0:
        t_s = slip / (ball.friction * g * (1 + 1 / k))
        c = vc / slip
    else:
        t_s, c = 0.0, np.zeros(3)
    v1 = v - ball.friction * g * t_s * c
    p1 = p0 + v * t_s - 0.5 * ball.friction * g * t_s**2 * c
    speed = float(np.linalg.norm(v1))
    a = ball.rolling_resistance * g / (1 + k)
    if a <= 0:
        far = np.inf if speed > 0 else 0.0
        return RollOutcome(t_s, p1, v1, math.inf, p1 + far * (v1 / speed if speed > 0 else 0.0))
    return RollOutcome(t_s, p1, v1, t_s + speed / a, p1 + v1 * speed / (2 * a))


def launch_speed_for_roll(distance_m: float, direction, spin_per_speed, ball: BallModel) -> float:
    """Launch speed (m/s) along ``direction`` (horizontal unit vector) that stops the ball ``distance_m``
    from its start, its spin being ``spin_per_speed`` (rad/s per m/s) times the speed."""
    unit = roll(
        np.zeros(3), np.asarray(direction, dtype=float), np.asarray(spin_per_speed, dtype=float), ball
    )
    reach = float(np.linalg.norm(unit.stop_m[:2]))
    if not math.isfinite(reach) or reach <= 0:
        raise UnreachableError(
            "without rolling resistance a rolling ball never stops: no launch speed "
            f"stops it {distance_m:.3f} m away"
        )
    return math.sqrt(distance_m / reach)
