"""Robot configs shipped with drakevia: ``drakevia robots`` lists them, ``--robot NAME`` uses one.

Each ``<name>.yaml`` here points at the unmodified robot files of the
``example-robot-data`` wheel (``pip install 'drakevia[robots]'``), found through
the installed package; HOAP-3 (``hoap3``) ships in ``models/hoap3_urdf``.
"""

from __future__ import annotations

from drakevia.model.loading import SHIPPED_DIR, shipped_robots

__all__ = ["EXAMPLE_AIR_CONTACT_DEG", "EXAMPLE_BALLS", "EXAMPLE_CONTACT", "EXAMPLE_LIMITS", "EXAMPLE_TORSION",
           "SHIPPED_DIR", "example_kick", "shipped_robots"]

# A ball of about 0.14 leg lengths (HOAP-3: 3.5 cm at 0.25 m) ahead of the support toe:
# (distance_m, radius_m). And the limits that differ from the defaults (torque fraction, ZMP
# margin in m). With HOAP-3's toe-down air-kick foot the G1's and the iCub's support foot spun
# and they needed a torque fraction of 0.6. With the foot flat and the toe at the foot's front
# both stand at full torque, the iCub with a 20 mm ZMP margin; the G1's support foot then
# slides 23 mm unless its yaw moment is bounded: EXAMPLE_TORSION gives mu_t (m) for
# ``limits.torsion_coefficient_m``, 0.04 m for the G1 (floor friction 1 times 0.046 m, the
# mean distance from the centre of its 0.17 x 0.05 m sole: the most a uniformly loaded sole holds).
EXAMPLE_BALLS = {"g1": (0.15, 0.11), "talos": (0.28, 0.15), "icub": (0.14, 0.078)}
EXAMPLE_LIMITS = {("icub", "air"): (1.0, 0.02)}
EXAMPLE_TORSION = {("g1", "air"): 0.04}
# The air kicks' contact angle theta_b (deg, below the ball's equator), with the foot flat
# (theta_f = 0). HOAP-3's toe-down foot (theta_f = theta_b, the paper's) works for its thin
# sole box; these robots' feet are 6-16 cm tall at the front, and a toe-down foot drives its
# upper front into the ball before the toe arrives (Talos: its ankle hull 26 mm inside the
# ball at t_via, the ball hit above its centre and pushed down). With the foot flat, the
# front of each foot's collision shape slants back enough that the toe meets the ball first,
# and the contact normal theta_b above the horizontal launches it (docs/robots.md).
EXAMPLE_AIR_CONTACT_DEG = {"g1": 45.0, "talos": 30.0, "icub": 45.0}
# The planner's real-foot defaults (impact.contact: surface, limits.ball_clearance) need the kicking
# foot's collision box; none of these robots has one (the G1's foot is four 5 mm spheres, Talos'
# and the iCub's are meshes), so their examples say the paper's toe point explicitly (the toe
# frame is the front of each foot's shape: docs/robots.md). Asking for the surface contact on
# them is a ModelError naming this. So they take the paper's whole foot model, as the paper's
# experiments do: no swing clearance either (with the 5 mm default the iCub's air kick, measured,
# no longer lifts the ball over the scene's obstacle: blocked instead of a goal; not investigated).
EXAMPLE_CONTACT = "toe"


def example_kick(name: str, kind: str):
    """The KickSpec of a shipped robot's example ground or air kick (what the tests and the bench plan)."""
    from drakevia.errors import InputError
    from drakevia.planning.spec import BallSpec, ImpactSpec, KickSpec, LimitsSpec

    if name not in EXAMPLE_BALLS:
        raise InputError("robot", name, "one of " + ", ".join(EXAMPLE_BALLS))
    distance, radius = EXAMPLE_BALLS[name]
    torque, margin = EXAMPLE_LIMITS.get((name, kind), (1.0, 0.01))
    contact = 0.0 if kind == "ground" else EXAMPLE_AIR_CONTACT_DEG[name]
    return KickSpec(robot=name, ball=BallSpec(distance_m=distance, height_m=radius),
                    impact=ImpactSpec(kind=kind, foot_angle_deg=0.0, contact_angle_deg=contact,
                                      contact=EXAMPLE_CONTACT),
                    limits=LimitsSpec(torque_fraction=torque, zmp_margin_m=margin, ball_clearance=False,
                                      foot_clearance_m=0.0,
                                      torsion_coefficient_m=EXAMPLE_TORSION.get((name, kind))))
