"""HumanoidModel: kinematics, inverse dynamics, ground wrench, ZMP and CoM in Drake.

The support sole is attached to the world by an RPY floating joint named
``ground`` that is held at q = v = vdot = 0, so the sole lies flat with its
origin at the world origin (x forward, z up). One ``CalcInverseDynamics`` call
then returns the controlled joints' torques and, in the ground joint's six
entries, the wrench [moment; force] that the floor must apply to the support
sole about its origin: the ZMP comes from that whole-body wrench. Joints that
are not controlled are welded at their held angles.

Every method takes the controlled joints' values, one sample of shape (n,) or
a batch of shape (K, n), as floats or as ``AutoDiffXd`` object arrays, and
returns arrays with the matching leading shape. Units: m, rad, s, N, N m.
Whole time grids with derivatives are evaluated by ``drakevia.model.drake_dynamics``
(Drake AutoDiff) and ``drakevia.model.batch_dynamics`` (vectorised Newton-Euler).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drakevia.errors import InputError
from drakevia.model.config import RobotConfig
from drakevia.model.eigen import eigen

__all__ = ["GRAVITY_M_S2", "HumanoidModel", "InverseDynamics", "zmp_from_wrench"]

GRAVITY_M_S2 = 9.81


def zmp_from_wrench(wrench: np.ndarray) -> np.ndarray:
    """(K, 2) ZMP on the floor, (-n_y / f_z, n_x / f_z), from (K, 6) floor wrenches
    [moment about the floor origin (N m); force (N)]."""
    return np.stack([-wrench[:, 1] / wrench[:, 5], wrench[:, 0] / wrench[:, 5]], axis=1)


@dataclass(frozen=True)
class InverseDynamics:
    """Inverse dynamics of a batch: joint torques and the floor's wrench on the support sole.

    Attributes:
        tau_nm: (K, n) controlled joint torques, gravity included.
        wrench: (K, 6) [moment (N m); force (N)] applied by the floor to the
            support sole, about the sole origin, world axes.
    """

    tau_nm: np.ndarray
    wrench: np.ndarray

    @property
    def force_n(self) -> np.ndarray:
        """The wrenches' force parts (K, 3) in N."""
        return self.wrench[:, 3:]

    @property
    def zmp_m(self) -> np.ndarray:
        """(K, 2) ZMP on the floor: (-n_y / f_z, n_x / f_z)."""
        return zmp_from_wrench(self.wrench)


class HumanoidModel:
    """A humanoid rooted at its support sole, reduced to its controlled joints."""

    def __init__(self, config: RobotConfig) -> None:
        from pydrake.multibody.plant import MultibodyPlant
        from pydrake.multibody.tree import RpyFloatingJoint

        from drakevia.model.robot_plant import add_robot, effort_limits, held_angles, velocity_limits
        from drakevia.model.urdf import read_urdf

        plant = MultibodyPlant(0.0)
        plant.mutable_gravity_field().set_gravity_vector(eigen([0.0, 0.0, -GRAVITY_M_S2]))
        add_robot(plant, config)
        info = read_urdf(config.urdf)
        self.held_joint_positions_rad: dict[str, float] = held_angles(config, info)
        self._ground = plant.AddJoint(RpyFloatingJoint(
            "ground", plant.world_frame(), plant.GetFrameByName(config.support_sole_frame)))
        plant.Finalize()
        self.plant = plant
        self.plant_ad = plant.ToAutoDiffXd()
        self._ctx = plant.CreateDefaultContext()
        self._ctx_ad = self.plant_ad.CreateDefaultContext()
        self.joint_names: tuple[str, ...] = config.controlled_joints
        joints = [plant.GetJointByName(j) for j in self.joint_names]
        self._qi = np.array([j.position_start() for j in joints])
        self._vi = np.array([j.velocity_start() for j in joints])
        self._gv = np.arange(self._ground.velocity_start(), self._ground.velocity_start() + 6)
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        self.position_limits_rad = np.array([[j.position_lower_limits()[0], j.position_upper_limits()[0]]
                                             for j in joints])
        self.effort_limits_nm = effort_limits(config, info)
        self.velocity_limits_rad_s = velocity_limits(config, info)
        self.total_mass_kg = float(plant.CalcTotalMass(self._ctx))
        self.config = config
        from drakevia.model.defaults import complete_config

        self.config = complete_config(self)

    @classmethod
    def load(cls, config: str | Path | RobotConfig | None = None) -> HumanoidModel:
        """Build from a config path (default: the shipped HOAP-3) or a RobotConfig."""
        if not isinstance(config, RobotConfig):
            config = RobotConfig.from_yaml(config)
        return cls(config)

    @property
    def n(self) -> int:
        """The number of joints."""
        return len(self.joint_names)

    @property
    def position_indices(self) -> np.ndarray:
        """Where the controlled joints' angles sit in the plant's q (joint_names order)."""
        return self._qi

    @property
    def velocity_indices(self) -> np.ndarray:
        """Where the controlled joints' rates sit in the plant's v (joint_names order)."""
        return self._vi

    @property
    def ground_velocity_indices(self) -> np.ndarray:
        """The support sole joint's six velocities in v; their generalized forces are the floor wrench."""
        return self._gv

    @property
    def ground_joint(self):
        """The RPY joint that roots the plant at the support sole (held at rest)."""
        return self._ground

    # ------------------------------------------------------------------ states
    def as_batch(self, name: str, value) -> tuple[np.ndarray, bool]:
        """``value`` as a (K, n) array of joint values and whether it was one sample (n,);
        an InputError naming ``name`` unless the shape is (n,) or (K, n) and every entry finite."""
        arr = np.asarray(value)
        single = arr.ndim == 1
        arr = np.atleast_2d(arr)
        if arr.ndim != 2 or arr.shape[1] != self.n:
            raise InputError(
                name, f"array of shape {np.shape(value)}", f"shape (n,) or (K, n) with n = {self.n}"
            )
        if arr.dtype != object and not np.all(np.isfinite(arr)):
            raise InputError(name, "non-finite entries", "finite joint values")
        return arr, single

    def _full(self, values: np.ndarray, index: np.ndarray, size: int) -> np.ndarray:
        if values.dtype == object:
            from pydrake.autodiffutils import AutoDiffXd
            out = np.array([AutoDiffXd(0.0) for _ in range(size)], dtype=object)
        else:
            out = np.zeros(size)
        out[index] = values
        return out

    def _context(self, q: np.ndarray, v: np.ndarray | None = None) -> tuple[Any, Any]:
        ad = q.dtype == object or (v is not None and v.dtype == object)
        plant: Any  # the float or the AutoDiffXd plant (their stubs share no SetPositions)
        ctx: Any
        plant, ctx = (self.plant_ad, self._ctx_ad) if ad else (self.plant, self._ctx)
        if ad and q.dtype != object:
            q = q.astype(object)
        plant.SetPositions(ctx, eigen(self._full(q, self._qi, self.nq)))
        if v is not None:
            if ad and v.dtype != object:
                v = v.astype(object)
            plant.SetVelocities(ctx, eigen(self._full(v, self._vi, self.nv)))
        return plant, ctx

    @staticmethod
    def _out(rows: list, single: bool) -> np.ndarray:
        arr = np.array(rows)
        return arr[0] if single else arr

    # -------------------------------------------------------------- kinematics
    def frame_pose(self, frame: str, q) -> tuple[np.ndarray, np.ndarray]:
        """Position (.., 3) m and rotation matrix (.., 3, 3) of ``frame`` in the support-sole world."""
        qb, single = self.as_batch("q_rad", q)
        ps, rs = [], []
        for qk in qb:
            plant, ctx = self._context(qk)
            pose = plant.GetFrameByName(frame).CalcPoseInWorld(ctx)
            ps.append(pose.translation())
            rs.append(pose.rotation().matrix())
        return self._out(ps, single), self._out(rs, single)

    def frame_velocity(self, frame: str, q, v) -> tuple[np.ndarray, np.ndarray]:
        """Angular (.., 3) rad/s and translational (.., 3) m/s velocity of ``frame``'s origin, world axes."""
        qb, single = self.as_batch("q_rad", q)
        vb, _ = self.as_batch("v_rad_s", v)
        ws, vs = [], []
        for qk, vk in zip(qb, vb):
            plant, ctx = self._context(qk, vk)
            spatial = plant.GetFrameByName(frame).CalcSpatialVelocityInWorld(ctx)
            ws.append(spatial.rotational())
            vs.append(spatial.translational())
        return self._out(ws, single), self._out(vs, single)

    def points_in_world(self, frame: str, points_m, q) -> np.ndarray:
        """World positions (.., P, 3) of points given (P, 3) in ``frame``."""
        qb, single = self.as_batch("q_rad", q)
        pts = np.asarray(points_m, dtype=float).reshape(-1, 3).T
        out = []
        for qk in qb:
            plant, ctx = self._context(qk)
            out.append(plant.CalcPointsPositions(ctx, plant.GetFrameByName(frame), pts,
                                                 plant.world_frame()).T)
        return self._out(out, single)

    def translational_jacobian(self, frame: str, q) -> np.ndarray:
        """(3, n) d(frame origin velocity)/d(qdot) of the controlled joints, world axes (float q)."""
        from pydrake.multibody.tree import JacobianWrtVariable

        plant, ctx = self._context(np.asarray(q, dtype=float))
        jac = plant.CalcJacobianTranslationalVelocity(
            ctx,
            JacobianWrtVariable.kV,
            plant.GetFrameByName(frame),
            np.zeros(3),
            plant.world_frame(),
            plant.world_frame(),
        )
        return jac[:, self._vi]

    def com(self, q) -> np.ndarray:
        """Whole-body centre of mass (.., 3) in m."""
        qb, single = self.as_batch("q_rad", q)
        out = []
        for qk in qb:
            plant, ctx = self._context(qk)
            out.append(plant.CalcCenterOfMassPositionInWorld(ctx))
        return self._out(out, single)

    # ---------------------------------------------------------------- dynamics
    def inverse_dynamics(self, q, v, vd) -> InverseDynamics:
        """Torques and floor wrench for a batch (always returned with a leading K axis)."""
        from pydrake.autodiffutils import AutoDiffXd
        from pydrake.multibody.tree import MultibodyForces_

        qb, _ = self.as_batch("q_rad", q)
        vb, _ = self.as_batch("v_rad_s", v)
        ab, _ = self.as_batch("vd_rad_s2", vd)
        if not (len(qb) == len(vb) == len(ab)):
            raise InputError("q, v, vd", (len(qb), len(vb), len(ab)), "the same number of samples")
        taus, wrenches = [], []
        for qk, vk, ak in zip(qb, vb, ab):
            plant, ctx = self._context(qk, vk)
            if ak.dtype != object and plant is self.plant_ad:
                ak = ak.astype(object)
            forces = MultibodyForces_[AutoDiffXd if plant is self.plant_ad else float](plant)
            plant.CalcForceElementsContribution(ctx, forces)
            tau = plant.CalcInverseDynamics(ctx, self._full(ak, self._vi, self.nv), forces)
            taus.append(tau[self._vi])
            wrenches.append(tau[self._gv])
        return InverseDynamics(np.array(taus), np.array(wrenches))

    def zmp(self, q, v, vd) -> np.ndarray:
        """ZMP (K, 2) in m from the floor's whole-body reaction wrench."""
        return self.inverse_dynamics(q, v, vd).zmp_m

    def ground_force(self, q, v, vd) -> np.ndarray:
        """Floor reaction force (K, 3) in N on the support sole."""
        return self.inverse_dynamics(q, v, vd).force_n
