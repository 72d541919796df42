"""SimSettings: the contact, controller and model settings of a simulated kick (SI units).

Validated on construction (InputError); ``sim_scene.build_scene`` turns them into
Drake contact properties and PD gains, ``simulate`` uses the time step, the
feed-forward choice and the settle time, and the report (``sim_report``) the
restitution and the CoP margin.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

from drakevia.errors import DrakeviaError, InputError

__all__ = ["SimSettings", "settings_for_plan", "settings_for_robot"]


@dataclass(frozen=True)
class SimSettings:
    """Simulation settings (SI units).

    time_step_s: the discrete plant's step.
    discrete_contact_approximation: SAP variant ("lagged": Hunt-Crossley
        dissipation for point contact, which the ball's restitution uses).
    kp_nm_rad / kd_nm_s_rad: PD gains of the support leg's and the torso's joints. 300 N m/rad
        (a 0.01 rad error asks for 3 N m, the typical effort limit) and kd / kp = 20 ms; the
        ground-kick landing rocks the robot onto a sole edge at 200-400 N m/rad with kd / kp
        = 10 ms, not with 20 ms over 250-350 N m/rad.
    kick_kp_nm_rad / kick_kd_nm_s_rad: PD gains of the kicking leg's joints (between the
        pelvis and the toe's body).
    feedforward: "plan" (the plan's inverse-dynamics torques, interpolated) or "none".
    floor_friction: Coulomb friction of the soles on the floor (rubber on a hard floor).
    ball_friction: friction of the ball with the floor, the foot, the goal and the obstacle.
    sole_stiffness_n_m: total normal stiffness of one sole's contact-point grid on the floor
        (1e7 N/m: about 0.01 mm sinking under the robot's weight).
    sole_dissipation_s_m: Hunt-Crossley dissipation of the sole points.
    floor_stiffness_n_m: the floor's own point stiffness (in series with each contact's; stiff).
    ball_stiffness_n_m: point-contact stiffness of the ball (a hollow plastic ball).
    ball_dissipation_s_m: Hunt-Crossley dissipation of the ball's contacts.
    robot_stiffness_n_m / robot_dissipation_s_m: point-contact stiffness and dissipation
        of the robot's and the static boxes' geometry (stiff; the ball's softness dominates).
    obstacle_stiffness_n_m / obstacle_dissipation_s_m: the obstacle is a padded barrier (soft and
        strongly dissipative: a blocked ball stops at it instead of bouncing back into the robot).
    restitution: e of the simple impact model that the report compares with.
    ball_rolling_resistance: c_rr of the ball on the floor (``drakevia.sim.rolling``; 0: none,
        as Drake's point contact alone); the default is ``drakevia.ball.BallModel``'s.
    settle_s: simulated time after the plan ends (robot standing still, ball rolling).
    cop_margin_m: the CoP counts as inside the support sole when at least this far from
        every edge (a CoP on an edge means the foot is rotating about it).
    """

    time_step_s: float = 1e-3
    discrete_contact_approximation: str = "lagged"
    kp_nm_rad: float = 300.0
    kd_nm_s_rad: float = 6.0
    kick_kp_nm_rad: float = 300.0
    kick_kd_nm_s_rad: float = 6.0
    feedforward: str = "plan"
    floor_friction: float = 1.0
    ball_friction: float = 0.4
    sole_stiffness_n_m: float = 1.0e7
    sole_dissipation_s_m: float = 2.0
    floor_stiffness_n_m: float = 1.0e9
    ball_stiffness_n_m: float = 2.0e4
    ball_dissipation_s_m: float = 0.3
    robot_stiffness_n_m: float = 1.0e6
    robot_dissipation_s_m: float = 1.0
    obstacle_stiffness_n_m: float = 2.0e4
    obstacle_dissipation_s_m: float = 10.0
    restitution: float = 0.6
    ball_rolling_resistance: float = 0.05
    settle_s: float = 0.5
    cop_margin_m: float = 1e-3

    def __post_init__(self) -> None:
        if not (isinstance(self.time_step_s, (int, float)) and 1e-5 <= self.time_step_s <= 5e-3):
            raise InputError("time_step_s", self.time_step_s, "a step in [1e-5, 5e-3] s")
        if self.discrete_contact_approximation not in ("sap", "similar", "lagged"):
            raise InputError("discrete_contact_approximation", self.discrete_contact_approximation,
                             "'sap', 'similar' or 'lagged' (PD actuators need the SAP solver)")
        if self.feedforward not in ("plan", "none"):
            raise InputError("feedforward", self.feedforward, "'plan' or 'none'")
        for name in (
            "kp_nm_rad",
            "kd_nm_s_rad",
            "kick_kp_nm_rad",
            "kick_kd_nm_s_rad",
            "ball_dissipation_s_m",
            "robot_dissipation_s_m",
            "sole_dissipation_s_m",
            "settle_s",
            "obstacle_dissipation_s_m",
            "cop_margin_m",
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 <= value < 1e9):
                raise InputError(name, value, "a finite non-negative number")
        for name in (
            "floor_friction",
            "ball_friction",
            "sole_stiffness_n_m",
            "floor_stiffness_n_m",
            "obstacle_stiffness_n_m",
            "ball_stiffness_n_m",
            "robot_stiffness_n_m",
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value < 1e12):
                raise InputError(name, value, "a finite positive number")
        c_rr = self.ball_rolling_resistance
        if not (isinstance(c_rr, (int, float)) and 0 <= c_rr < 1):
            raise InputError("ball_rolling_resistance", c_rr, "a coefficient in [0, 1)")
        if not (isinstance(self.restitution, (int, float)) and 0 <= self.restitution <= 1):
            raise InputError("restitution", self.restitution, "a coefficient in [0, 1]")

    def to_dict(self) -> dict[str, Any]:
        """Every field as plain data."""
        return asdict(self)


HOAP3_MASS_KG = 8.8024
HOAP3_LEG_M = 0.25


def settings_for_robot(mass_kg: float, leg_length_m: float, ball_mass_kg: float = 0.05) -> SimSettings:
    """``SimSettings()`` scaled from HOAP-3 to a robot: PD stiffness with the gravity torque
    (m g l), the damping ratio kept (kd / kp with the pendulum time sqrt(l / g)), the sole
    and the ball stiffness with the weights they carry."""
    base = SimSettings()
    k = (mass_kg * leg_length_m) / (HOAP3_MASS_KG * HOAP3_LEG_M)
    t = (leg_length_m / HOAP3_LEG_M) ** 0.5
    m = mass_kg / HOAP3_MASS_KG
    return replace(
        base,
        kp_nm_rad=base.kp_nm_rad * k,
        kd_nm_s_rad=base.kd_nm_s_rad * k * t,
        kick_kp_nm_rad=base.kick_kp_nm_rad * k,
        kick_kd_nm_s_rad=base.kick_kd_nm_s_rad * k * t,
        sole_stiffness_n_m=base.sole_stiffness_n_m * m,
        robot_stiffness_n_m=base.robot_stiffness_n_m * m,
        ball_stiffness_n_m=base.ball_stiffness_n_m * ball_mass_kg / 0.05,
    )


def settings_for_plan(plan, ball_mass_kg: float) -> SimSettings:
    """``settings_for_robot`` for a saved plan's robot (``SimSettings()`` at HOAP-3's scale)."""
    from drakevia.model.defaults import robot_scale
    from drakevia.model.loading import load_model

    try:
        scale = robot_scale(load_model(getattr(plan, "robot_config", "") or None))
    except DrakeviaError:  # a plan of a robot whose config is gone: keep the unscaled defaults
        return SimSettings()
    if abs(scale.mass_kg - HOAP3_MASS_KG) < 1e-3 and abs(scale.leg_length_m - HOAP3_LEG_M) < 1e-9 \
            and abs(ball_mass_kg - 0.05) < 1e-12:
        return SimSettings()
    return settings_for_robot(scale.mass_kg, scale.leg_length_m, ball_mass_kg)
