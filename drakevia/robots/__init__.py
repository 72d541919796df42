"""Robot configs shipped with drakevia: ``drakevia robots`` lists them, ``--robot NAME`` uses one.

Each ``<name>.yaml`` here points at the unmodified robot files of the
``example-robot-data`` wheel (``pip install 'drakevia[robots]'``), found through
the installed package; HOAP-3 (``hoap3``) ships in ``models/hoap3_urdf``.
"""

from __future__ import annotations

from drakevia.model.loading import SHIPPED_DIR, shipped_robots

__all__ = ["EXAMPLE_BALLS", "EXAMPLE_LIMITS", "SHIPPED_DIR", "example_kick", "shipped_robots"]

# A ball of about 0.14 leg lengths (HOAP-3: 3.5 cm at 0.25 m) ahead of the support toe:
# (distance_m, radius_m). And the limits the simulation shows an air kick needs (torque
# fraction, ZMP margin in m): at the defaults (1.0, 0.01) the G1's and the iCub's support
# foot spins on the floor and rolls onto its edge (see bench/robots.py).
EXAMPLE_BALLS = {"g1": (0.15, 0.11), "talos": (0.28, 0.15), "icub": (0.14, 0.078)}
EXAMPLE_LIMITS = {("g1", "air"): (0.6, 0.01), ("icub", "air"): (0.6, 0.02)}


def example_kick(name: str, kind: str):
    """The KickSpec of a shipped robot's example ground or air kick (what the tests and the bench plan)."""
    from drakevia.errors import InputError
    from drakevia.planning.spec import BallSpec, ImpactSpec, KickSpec, LimitsSpec

    if name not in EXAMPLE_BALLS:
        raise InputError("robot", name, "one of " + ", ".join(EXAMPLE_BALLS))
    distance, radius = EXAMPLE_BALLS[name]
    torque, margin = EXAMPLE_LIMITS.get((name, kind), (1.0, 0.01))
    angle = 0.0 if kind == "ground" else 30.0
    return KickSpec(robot=name, ball=BallSpec(distance_m=distance, height_m=radius),
                    impact=ImpactSpec(kind=kind, foot_angle_deg=angle, contact_angle_deg=angle),
                    limits=LimitsSpec(torque_fraction=torque, zmp_margin_m=margin))
