"""Contact accounting of the simulated scene: wrenches per role pair, and the foot's effective mass.

Every collision geometry of a ``SimScene`` has a role ("support_foot",
"kicking_foot", "robot", "floor", "ball", "goal", "obstacle"); one step's
Drake ``ContactResults`` are summed per (role, other role) into a
``ContactTally``. ``effective_mass_kg`` is the impact model's m_eff =
1 / (u^T J M^-1 J^T u) of a point on a robot body (whole floating robot,
joints free). World axes; m, kg, N, N m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from drakevia.sim.diagram import SimScene

__all__ = ["ROLES", "ContactTally", "effective_mass_kg", "geometry_roles", "tally_contacts"]

ROLES = ("support_foot", "kicking_foot", "robot", "floor", "ball", "goal", "obstacle")


def geometry_roles(sim: SimScene) -> dict:
    """GeometryId -> role name (feet take precedence over "robot")."""
    roles = {}
    for role in ("robot", "floor", "ball", "goal", "obstacle", "kicking_foot", "support_foot"):
        for gid in sim.geometry.get(role, ()):
            roles[gid] = role
    return roles


@dataclass
class ContactTally:
    """Contact wrenches of one step, summed per (body role, other role).

    ``wrench[(a, b)]`` is the [force (3) N; moment about the world origin (3) N m]
    that role ``b`` applies to role ``a``, world axes. ``ball_robot_normals`` are
    unit normals into the ball (one per ball-robot point contact) with their
    contact points (m).
    """

    wrench: dict
    ball_robot_normals: list

    def get(self, a: str, b: str) -> np.ndarray:
        """The wrench (6,) role ``b`` applies to role ``a`` (zeros without contact)."""
        return self.wrench.get((a, b), np.zeros(6))

    def force_on_ball_from_robot(self) -> np.ndarray:
        """The force (3,) in N of all robot parts on the ball."""
        return sum((self.get("ball", r)[:3] for r in ("kicking_foot", "support_foot", "robot")), np.zeros(3))


def tally_contacts(results, roles: dict) -> ContactTally:
    """Sum a ContactResults into a ContactTally (point-pair and, if any, hydroelastic contacts)."""
    sums: dict = {}
    normals: list = []

    def add(a: str, b: str, f, p, torque=(0.0, 0.0, 0.0)) -> None:
        fx, fy, fz = f
        px, py, pz = p
        w = (fx, fy, fz, torque[0] + py * fz - pz * fy, torque[1] + pz * fx - px * fz,
             torque[2] + px * fy - py * fx)
        for key, sign in (((a, b), 1.0), ((b, a), -1.0)):
            acc = sums.setdefault(key, [0.0] * 6)
            for i in range(6):
                acc[i] += sign * w[i]

    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        spatial = info.F_Ac_W()  # on the body of geometry M, at the centroid
        add(roles.get(surface.id_M(), "robot"), roles.get(surface.id_N(), "robot"),
            spatial.translational(), surface.centroid(), spatial.rotational())
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        pair = info.point_pair()
        a, b = roles.get(pair.id_A, "robot"), roles.get(pair.id_B, "robot")
        point = info.contact_point()
        add(b, a, info.contact_force(), point)  # contact_force acts on B
        if "ball" in (a, b) and a != b and {a, b} & {"kicking_foot", "support_foot", "robot"}:
            n = np.asarray(pair.nhat_BA_W)  # from B into A
            normals.append((n if a == "ball" else -n, np.asarray(point)))
    return ContactTally({k: np.array(v) for k, v in sums.items()}, normals)


def effective_mass_kg(plant, context, body, point_W: np.ndarray, u: np.ndarray) -> float:
    """1 / (u^T J M^-1 J^T u) at ``point_W`` fixed on ``body`` (whole floating robot, joints free)."""
    from pydrake.multibody.tree import JacobianWrtVariable

    X_WB = body.EvalPoseInWorld(context)
    p_B = X_WB.inverse().multiply(np.asarray(point_W, dtype=float))
    jac = plant.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, body.body_frame(), p_B,
                                                  plant.world_frame(), plant.world_frame())
    mass = plant.CalcMassMatrix(context)
    row = u @ jac
    return float(1.0 / (row @ np.linalg.solve(mass, row)))
