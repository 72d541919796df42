"""The ball's properties as the Drake simulation realises them, measured by a throw test.

Drake's discrete point contact (SAP) is a linear spring with Hunt-Crossley
dissipation, stepped implicitly. A 50 g ball on 2e4 N/m stays in contact for
about 5 ms, i.e. five 1 ms steps, and the implicit step removes energy of its
own: a ball hit by a block at 1-3 m/s leaves with e = 0.41-0.43 at a 1 ms step,
0.52-0.70 at 0.2 ms, and only as the step goes to zero does e approach the
Hunt-Crossley value of the continuous law (0.81 at 1 m/s, 0.60 at 3 m/s;
``impulse.hunt_crossley_restitution``). The impulse model must use the
restitution of the contact that the simulation actually has, so
``simulated_ball_model`` measures it: a free block of the robot's contact
properties, moving at the approach speed, hits the ball at rest with gravity
off; e = (v_ball - v_block) / v_approach after separation. The block's mass
barely matters (0.2 kg to 1 t change e by < 0.02).

The step phase. With only about five steps in the contact, e depends on where
in a time step the surfaces meet: at the 1 ms step and 2 m/s, e falls from
0.46 for a contact that begins just after a step starts to 0.32 for one that
begins just before the next (the throw test with the block started so that it
meets the ball at that fraction of a step: ``contact_restitution(...,
phase=)``); at a 0.25 ms step the same range is 0.57-0.58. The default (phase
None, a 0.5 mm gap: 0.25 ms after a step start at 2 m/s) sits inside it. A
plan whose foot meets the ball at a step boundary (t_via = 0.8 s at 1 ms
steps: every Table 1 ground kick and every real-foot kick) lands on either
side of that jump by microseconds of servo lag, which is not predictable from
the plan: this is the +-5% scatter of the 1 ms simulated launch speeds about
the model (docs/table1_foot.md).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from drakevia.ball.impulse import BallModel
from drakevia.model.eigen import eigen

__all__ = ["combined_friction", "contact_restitution", "simulated_ball_model"]

_BLOCK_SIZE_M = 0.05
_GAP_M = 5e-4


def _props(stiffness: float, dissipation: float, friction: float):
    from pydrake.geometry import AddContactMaterial, ProximityProperties
    from pydrake.multibody.plant import CoulombFriction

    props = ProximityProperties()
    AddContactMaterial(
        dissipation=dissipation,
        point_stiffness=stiffness,
        friction=CoulombFriction(friction, friction),
        properties=props,
    )
    return props


@lru_cache(maxsize=64)
def _throw(
    settings_items: tuple, ball_mass_kg: float, radius_m: float, speed_m_s: float, block_mass_kg: float,
    gap_m: float = _GAP_M,
) -> float:
    from pydrake.geometry import Box, Sphere
    from pydrake.math import RigidTransform
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.multibody.plant import (
        AddMultibodyPlantSceneGraph,
        DiscreteContactApproximation,
    )
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    s = dict(settings_items)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, s["time_step_s"])
    plant.set_discrete_contact_approximation(
        {
            "sap": DiscreteContactApproximation.kSap,
            "similar": DiscreteContactApproximation.kSimilar,
            "lagged": DiscreteContactApproximation.kLagged,
        }[s["discrete_contact_approximation"]]
    )
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    ball = plant.AddRigidBody("ball", SpatialInertia.HollowSphereWithMass(ball_mass_kg, radius_m))
    plant.RegisterCollisionGeometry(
        ball,
        RigidTransform(),
        Sphere(radius_m),
        "ball",
        _props(s["ball_stiffness_n_m"], s["ball_dissipation_s_m"], s["ball_friction"]),
    )
    block = plant.AddRigidBody(
        "block", SpatialInertia.SolidBoxWithMass(block_mass_kg, *(3 * [_BLOCK_SIZE_M]))
    )
    plant.RegisterCollisionGeometry(
        block,
        RigidTransform(),
        Box(*(3 * [_BLOCK_SIZE_M])),
        "block",
        _props(s["robot_stiffness_n_m"], s["robot_dissipation_s_m"], s["floor_friction"]),
    )
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(context)
    plant.SetFreeBodyPose(pctx, ball, RigidTransform())
    block_x_m = -(radius_m + _BLOCK_SIZE_M / 2 + gap_m)
    plant.SetFreeBodyPose(pctx, block, RigidTransform(eigen([block_x_m, 0.0, 0.0])))
    plant.SetFreeBodySpatialVelocity(
        pctx, block, SpatialVelocity(eigen(np.zeros(3)), eigen(np.array([speed_m_s, 0.0, 0.0])))
    )
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(gap_m / speed_m_s + 40 * np.sqrt(ball_mass_kg / s["ball_stiffness_n_m"]))
    v_ball = plant.EvalBodySpatialVelocityInWorld(pctx, ball).translational()[0]
    v_block = plant.EvalBodySpatialVelocityInWorld(pctx, block).translational()[0]
    return float((v_ball - v_block) / speed_m_s)


def combined_friction(mu_1: float, mu_2: float) -> float:
    """The Coulomb coefficient Drake gives a contact between materials of friction mu_1 and mu_2:
    2 mu_1 mu_2 / (mu_1 + mu_2) (MultibodyPlant's combination rule; 0 if either is 0)."""
    return 0.0 if mu_1 + mu_2 <= 0 else 2.0 * mu_1 * mu_2 / (mu_1 + mu_2)


def contact_restitution(
    settings=None,
    ball_mass_kg: float = 0.05,
    radius_m: float = 0.035,
    speed_m_s: float = 2.0,
    block_mass_kg: float = 0.5,
    phase: float | None = None,
) -> float:
    """The restitution of the simulated foot-ball contact (throw test, module docstring).

    settings: a ``drakevia.sim.settings.SimSettings`` (None = its defaults).
    phase: the fraction of a time step, in [0, 1), after a step's start at which the surfaces meet
    (None: a 0.5 mm gap from t = 0)."""
    from drakevia.errors import InputError
    from drakevia.sim.settings import SimSettings

    settings = settings or SimSettings()
    items = tuple(sorted(settings.to_dict().items()))
    speed = round(float(speed_m_s), 2)
    gap = _GAP_M
    if phase is not None:
        if not (0.0 <= phase < 1.0):
            raise InputError("phase", phase, "a fraction of a time step in [0, 1)")
        gap = speed * settings.time_step_s * (1.0 + round(float(phase), 3))  # met in the second step
    return _throw(items, float(ball_mass_kg), float(radius_m), speed, float(block_mass_kg), gap)


def simulated_ball_model(
    settings=None,
    ball_mass_kg: float = 0.05,
    radius_m: float = 0.035,
    speed_m_s: float = 2.0,
    rolling_resistance: float | None = None,
) -> BallModel:
    """A BallModel with the simulation's contact: its series stiffness, the ball's friction and the
    restitution measured by the throw test at ``speed_m_s``, and the simulation's rolling
    resistance (``settings.ball_rolling_resistance`` unless ``rolling_resistance`` is given)."""
    from drakevia.sim.settings import SimSettings

    settings = settings or SimSettings()
    k1, k2 = settings.ball_stiffness_n_m, settings.robot_stiffness_n_m
    stiffness = k1 * k2 / (k1 + k2)
    dissipation = (k2 * settings.ball_dissipation_s_m + k1 * settings.robot_dissipation_s_m) / (k1 + k2)
    e = contact_restitution(settings, ball_mass_kg, radius_m, speed_m_s)
    # The foot's and the floor's contact materials both have floor_friction; Drake combines it with the
    # ball's: both the foot-ball and the ball-floor contacts have combined_friction(...).
    mu = combined_friction(settings.ball_friction, settings.floor_friction)
    if rolling_resistance is None:
        rolling_resistance = settings.ball_rolling_resistance
    return BallModel(
        mass_kg=ball_mass_kg,
        radius_m=radius_m,
        restitution=e,
        friction=mu,
        stiffness_n_m=stiffness,
        dissipation_s_m=dissipation,
        rolling_resistance=rolling_resistance,
    )
