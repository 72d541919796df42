"""The foot-ball impulse: the ball's launch velocity and spin from the foot's motion at contact.

Derivation (rigid-body impact, Newton's restitution, Coulomb friction).
Let n be the unit contact normal into the ball, c the contact point, r = c - b
the lever from the ball centre b (r = -R n), m_b the ball's mass and
I_b = k m_b R^2 its moment of inertia (k = 2/3 for a hollow shell, 2/5 solid).
The impulse P (foot on ball) changes the ball's velocity by P / m_b and its spin
by I_b^-1 (r x P), so the velocity of the ball's material point at c changes by
W_b P with the ball's point mobility

    W_b = (1 / m_b) [I + (1 / k) (I - n n^T)].

The robot's point at c changes its velocity by -W_r P, where W_r = J M^-1 J^T is
the robot's 3 x 3 point mobility (``drakevia.ball.mobility``; J the contact
point's translational Jacobian, M the mass matrix with the support foot fixed).
The relative velocity u = v_ball(c) - v_foot(c) (ball at rest: u0 = -v_foot(c))
therefore changes by W P with W = W_r + W_b. Its normal part u_n = n.u is
negative while the bodies approach.

* Restitution: the normal separation velocity after the impact is e times the
  approach velocity, n.u1 = -e n.u0.
* Stick: the tangential relative velocity after the impact vanishes,
  (I - n n^T) u1 = 0. Both together fix P = W^-1 (u1 - u0) with
  u1 = -e (n.u0) n. The impulse ratio |P_t| / P_n is then what friction would
  have to supply.
* Slip: if that ratio exceeds the friction coefficient mu, the ball slides on
  the foot throughout; friction acts against the initial tangential sliding,
  s = -(I - n n^T) u0 / |.|, and P = P_n (n + mu s), with P_n from the
  restitution condition: P_n = -(1 + e) n.u0 / (n^T W (n + mu s)).

Frictionless (mu = 0) and with a scalar effective mass m_eff = 1 / (n^T W_r n),
this reduces to the classic v_ball = (1 + e) m_eff / (m_eff + m_b) (n.v_foot) n.

Restitution of a compliant contact. Drake's point contact is a linear spring
with Hunt-Crossley dissipation, f = k x (1 + d xdot). Scaling x by
v0 sqrt(m/k) and t by sqrt(m/k) leaves xi'' = -xi (1 + (d v0) xi'), so its
restitution depends on the product d v0 only; ``hunt_crossley_restitution``
integrates that equation. Units: SI (m, s, kg, N s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from drakevia.errors import InputError

__all__ = ["BallModel", "Impact", "ball_mobility", "hunt_crossley_restitution", "impulse"]


@dataclass(frozen=True)
class BallModel:
    """The ball's physical properties (SI units).

    mass_kg / radius_m: the ball.
    inertia_ratio: k in I_b = k m R^2 (2/3: a hollow shell, as simulated).
    restitution: Newton's e of the foot-ball contact; None = the Hunt-Crossley
        value for ``dissipation_s_m`` at the approach speed.
    friction: Coulomb coefficient of the foot on the ball and of the ball on the floor.
    stiffness_n_m / dissipation_s_m: the contact's linear stiffness and Hunt-Crossley
        dissipation (they set the contact duration and, with restitution None, e).
    rolling_resistance: c_rr, the floor's normal force on a rolling ball sits
        c_rr R ahead of the contact point (a resisting moment c_rr m g R).
    """

    mass_kg: float = 0.05
    radius_m: float = 0.035
    inertia_ratio: float = 2.0 / 3.0
    restitution: float | None = None
    friction: float = 0.4
    stiffness_n_m: float = 1.96e4
    dissipation_s_m: float = 0.314
    rolling_resistance: float = 0.05

    def __post_init__(self) -> None:
        for name in ("mass_kg", "radius_m", "stiffness_n_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value < 1e9 and math.isfinite(value)):
                raise InputError(f"ball.{name}", value, "a finite positive number")
        if not (isinstance(self.inertia_ratio, (int, float)) and 0 < self.inertia_ratio <= 1):
            raise InputError("ball.inertia_ratio", self.inertia_ratio, "a number in (0, 1]")
        if self.restitution is not None and not (0 <= self.restitution <= 1):
            raise InputError("ball.restitution", self.restitution, "None or a coefficient in [0, 1]")
        for name in ("friction", "dissipation_s_m", "rolling_resistance"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 <= value < 100 and math.isfinite(value)):
                raise InputError(f"ball.{name}", value, "a finite non-negative number below 100")

    def e(self, approach_speed_m_s: float) -> float:
        """Restitution at this normal approach speed (the fixed value, or Hunt-Crossley's)."""
        if self.restitution is not None:
            return float(self.restitution)
        return hunt_crossley_restitution(self.dissipation_s_m * abs(approach_speed_m_s))

    def contact_duration_s(self, reduced_mass_kg: float) -> float:
        """Half period pi sqrt(m / k) of the contact spring with this reduced mass."""
        return math.pi * math.sqrt(reduced_mass_kg / self.stiffness_n_m)


def ball_mobility(ball: BallModel, normal: np.ndarray) -> np.ndarray:
    """W_b: velocity change of the ball's material point at the contact per unit impulse (3 x 3, 1/kg)."""
    n = np.asarray(normal, dtype=float)
    tangent = np.eye(3) - np.outer(n, n)
    return (np.eye(3) + tangent / ball.inertia_ratio) / ball.mass_kg


@lru_cache(maxsize=512)
def _hc_restitution(dv: float) -> float:
    # xi'' = -xi (1 + dv xi'), xi(0) = 0, xi'(0) = 1; the contact ends when the force
    # xi (1 + dv xi') returns to zero (Hunt-Crossley never pulls), at speed -xi'.
    if dv <= 0:
        return 1.0
    h = 1e-3 / (1.0 + dv)
    x, v = 0.0, 1.0

    def acc(x: float, v: float) -> float:
        return -x * max(1.0 + dv * v, 0.0)

    for _ in range(int(50 / h)):
        k1x, k1v = v, acc(x, v)
        k2x, k2v = v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
        k3x, k3v = v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
        k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v)
        x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if x <= 0 or (v < 0 and 1.0 + dv * v <= 0):
            break
    return float(min(max(-v, 0.0), 1.0))


def hunt_crossley_restitution(dv: float) -> float:
    """Restitution of a linear-spring Hunt-Crossley contact against a rigid wall, a function of d v0 only."""
    if not (math.isfinite(dv) and dv >= 0):
        raise InputError("d v0", dv, "a finite non-negative product of dissipation and approach speed")
    return _hc_restitution(round(float(dv), 4))


@dataclass(frozen=True)
class Impact:
    """The outcome of one foot-ball impact (world axes, SI units).

    velocity_m_s: the ball's launch velocity; spin_rad_s: its angular velocity.
    impulse_n_s: P, foot on ball; normal_impulse_n_s: n.P.
    sticks: the tangential impulse stayed inside the friction cone.
    impulse_ratio: |P_t| / P_n of the stick solution (what friction would have to supply).
    restitution: the e used; effective_mass_kg: 1 / (n^T W_r n).
    """

    velocity_m_s: np.ndarray
    spin_rad_s: np.ndarray
    impulse_n_s: np.ndarray
    normal_impulse_n_s: float
    sticks: bool
    impulse_ratio: float
    restitution: float
    effective_mass_kg: float

    @property
    def speed_m_s(self) -> float:
        """The launch speed (m/s)."""
        return float(np.linalg.norm(self.velocity_m_s))


def impulse(
    robot_mobility: np.ndarray, normal: np.ndarray, foot_velocity_m_s: np.ndarray, ball: BallModel
) -> Impact:
    """The impact of a foot point moving at ``foot_velocity_m_s`` on a ball at rest (module docstring).

    Args:
        robot_mobility: W_r (3 x 3, 1/kg), the robot's point mobility at the contact.
        normal: n, the contact normal into the ball (normalised here).
        foot_velocity_m_s: the foot's material point velocity at the contact.
        ball: the ball's properties.
    """
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    w_r = np.asarray(robot_mobility, dtype=float)
    u0 = -np.asarray(foot_velocity_m_s, dtype=float)
    un = float(n @ u0)
    m_eff = float(1.0 / (n @ w_r @ n))
    if un >= 0:
        raise InputError("foot velocity along the normal", -un, "a foot moving into the ball (> 0 m/s)")
    e = ball.e(-un)
    w = w_r + ball_mobility(ball, n)
    p = np.linalg.solve(w, -e * un * n - u0)
    pn = float(n @ p)
    pt = p - pn * n
    ratio = float(np.linalg.norm(pt) / pn)
    sticks = ratio <= ball.friction
    if not sticks:
        slide = -(u0 - un * n)
        if np.linalg.norm(slide) < 1e-12:  # no initial sliding: friction limits what stick would need
            slide = pt
        slide = slide / np.linalg.norm(slide)
        direction = n + ball.friction * slide
        pn = float(-(1.0 + e) * un / (n @ w @ direction))
        p = pn * direction
    lever = -ball.radius_m * n
    spin = np.cross(lever, p) / (ball.inertia_ratio * ball.mass_kg * ball.radius_m**2)
    return Impact(p / ball.mass_kg, spin, p, pn, bool(sticks), ratio, float(e), m_eff)
