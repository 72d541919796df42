"""Rolling resistance on the simulated ball: the moment c_rr N R that opposes its rolling.

Drake's point contact has no rolling resistance: a ball rolling on a rigid
floor would roll forever. A real ball's floor pressure sits c_rr R ahead of the
contact point, a moment c_rr N R about the horizontal axis of its spin that
decelerates the rolling ball at c_rr g / (1 + k) (I = k m R^2;
``drakevia.ball.flight``, whose model the ground-kick targets are planned with).
Applied each step as an external moment on the ball while the floor pushes on
it (N: the previous step's floor force) and the ball rolls, its contact point's
slip below ``ROLLING_SLIP_M_S`` (as in the flight model: while the ball slides,
kinetic friction dominates and the moment is not applied; the slip shrinks by
about 0.01 m/s per 1 ms step, so this is within two steps of rolling). Within one step the moment may not
reverse the spin: it is capped at the one that stops the rolling motion
(inertia about the contact point (1 + k) m R^2) in one step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.model.eigen import eigen

if TYPE_CHECKING:
    from drakevia.sim.diagram import SimScene
    from drakevia.sim.settings import SimSettings

__all__ = ["ROLLING_SLIP_M_S", "rolling_hook", "rolling_resistance_moment", "slip_velocity"]

#: Below this contact-point slip speed (m/s) the ball counts as rolling.
ROLLING_SLIP_M_S = 0.02


def slip_velocity(v_m_s: np.ndarray, omega_rad_s: np.ndarray, radius_m: float) -> np.ndarray:
    """The horizontal velocity (3,) of the ball's material point touching the floor: v - R w x e_z."""
    vc = np.asarray(v_m_s, dtype=float) - radius_m * np.cross(
        np.asarray(omega_rad_s, dtype=float), [0.0, 0.0, 1.0]
    )
    vc[2] = 0.0
    return vc


def rolling_resistance_moment(
    omega_rad_s: np.ndarray,
    normal_force_n: float,
    c_rr: float,
    radius_m: float,
    mass_kg: float,
    inertia_ratio: float,
    dt_s: float,
) -> np.ndarray:
    """The resisting moment (3,) in N m, world axes, on a ball with angular velocity ``omega_rad_s``."""
    w = np.array([omega_rad_s[0], omega_rad_s[1], 0.0])
    speed = float(np.linalg.norm(w))
    if c_rr <= 0 or normal_force_n <= 0 or speed == 0.0:
        return np.zeros(3)
    cap = (1 + inertia_ratio) * mass_kg * radius_m**2 * speed / dt_s
    return -min(c_rr * normal_force_n * radius_m, cap) * w / speed


def rolling_hook(
    plant: Any, sim: SimScene, settings: SimSettings
) -> tuple[Any, Callable[[Any, float], list] | None]:
    """The applied-force port and a function (context, floor normal force) -> the ball's
    rolling-resistance wrench list; (None, None) without rolling resistance.

    Args:
        plant: the scene's MultibodyPlant (Any: pydrake's stubs do not type its ports).
        sim: the built scene (its ball body and radius).
        settings: the run's settings (``ball_rolling_resistance``, ``time_step_s``).
    """
    if settings.ball_rolling_resistance <= 0:
        return None, None
    from pydrake.multibody.math import SpatialForce
    from pydrake.multibody.plant import ExternallyAppliedSpatialForce

    ball = sim.ball
    mass = ball.default_mass()
    radius = sim.ball_radius_m
    inertia_ratio = float(ball.default_rotational_inertia().get_moments()[0]) / (mass * radius**2)

    def force(pctx: Any, normal_force_n: float) -> list:
        velocity = ball.EvalSpatialVelocityInWorld(pctx)
        omega = velocity.rotational()
        rolling = np.linalg.norm(slip_velocity(velocity.translational(), omega, radius)) < ROLLING_SLIP_M_S
        moment: Any = rolling_resistance_moment(omega, float(normal_force_n) if rolling else 0.0,
                                                settings.ball_rolling_resistance, radius, mass, inertia_ratio,
                                                settings.time_step_s)
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = ball.index()
        applied.p_BoBq_B = eigen(np.zeros(3))
        applied.F_Bq_W = SpatialForce(moment, eigen(np.zeros(3)))
        return [applied]
    return plant.get_applied_spatial_force_input_port(), force
