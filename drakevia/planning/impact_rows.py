"""The impact rows of the via-point program in floats, with their exact Jacobians (drakevia's SQP).

The rows at the impact via-point (the toe's pose and velocity equalities, the forward-kick rows,
Eq. 9's objective, Eq. 10's velocity target) depend on (q, qdot) at t_via only, a linear map of X.
Through Drake they are AutoDiffXd evaluations of the plant: ~0.6 ms per row and point, most of it
marshalling (three of them at every SQP point: 0.07-0.10 s of a 0.5 s plan). Here one pass of
``model.frame_kinematics`` gives the toe's pose, velocity and their first derivatives in floats, and
each row is a few products on them; ``planning.program`` hands them to the SQP as float Jacobians
and to SNOPT and Ipopt as AutoDiffXd built from them. The ball-speed objective
(``impact.objective: ball_speed``) has no float path and stays on Drake's AutoDiffXd plant. The
tests hold every row and Jacobian against Drake's AutoDiffXd ones.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.eigen import eigen
from drakevia.model.frame_kinematics import FrameMotion, frame_motion, frame_on_tree
from drakevia.model.humanoid import GRAVITY_M_S2
from drakevia.planning.task import rotation_error

if TYPE_CHECKING:
    from drakevia.model.humanoid import HumanoidModel
    from drakevia.planning.task import KickTask

__all__ = ["ImpactRows", "as_autodiff", "linear_map", "pose_error"]

Rows = tuple[np.ndarray, np.ndarray]  # values (m,), Jacobian (m, n_free)
State = tuple[np.ndarray, np.ndarray]  # (q, qdot)


def pose_error(m: FrameMotion, task: KickTask) -> tuple[np.ndarray, np.ndarray]:
    """The toe's position error (3, m) and posture error (3, ``task.rotation_error``) in the motion ``m``,
    and their derivative (6, n) in the joint angles."""
    d_rot = np.einsum("ab,bcj->acj", task.toe_rotation.T, m.d_rotation)  # d(R_d' R)/dq
    skew = 0.5 * np.stack([d_rot[2, 1] - d_rot[1, 2], d_rot[0, 2] - d_rot[2, 0], d_rot[1, 0] - d_rot[0, 1]])
    values = np.concatenate([m.position_m - task.toe_position_m,
                             rotation_error(m.rotation, task.toe_rotation)])
    return values, np.vstack([m.d_position, skew])


class ImpactRows:
    """The impact rows of one program at its free variables (float values and Jacobians), each point
    computed once for every row that asks.

    Args:
        model, task: the robot and the kick task.
        state_of: x_free -> (q, qdot) at the impact, floats.
        state_jacobian: (2n, n_free) d(q, qdot)/dx_free (the map is linear: constant).
    """

    def __init__(self, model: HumanoidModel, task: KickTask, state_of: Callable[[np.ndarray], State],
                 state_jacobian: np.ndarray) -> None:
        self.task, self.state_of = task, state_of
        self.tree = BatchDynamics.of(model).tree
        self.frame = frame_on_tree(self.tree, task.toe_frame)
        n = model.n
        self.dq, self.dv = state_jacobian[:n], state_jacobian[n:]
        self._last: tuple[bytes, FrameMotion] | None = None

    def _motion(self, x: np.ndarray) -> FrameMotion:
        key = np.ascontiguousarray(x, float).tobytes()
        if self._last is None or self._last[0] != key:
            q, v = (np.asarray(a, float) for a in self.state_of(x))
            self._last = (key, frame_motion(self.tree, *self.frame, q, v))
        return self._last[1]

    def _velocity(self, m: FrameMotion) -> Rows:
        """The toe's velocity (world axes) and its Jacobian."""
        return m.velocity_m_s, m.d_velocity_q @ self.dq + m.d_velocity_v @ self.dv

    def pose(self, x: np.ndarray) -> Rows:
        """Position error (3, m) and posture error (3, ``task.rotation_error``)."""
        values, d_q = pose_error(self._motion(x), self.task)
        return values, d_q @ self.dq

    def residual(self, x: np.ndarray) -> Rows:
        """``KickTask.residual``: the pose, then the held velocity components (heading axes)."""
        pose, d_pose = self.pose(x)
        vel, d_vel = self._velocity(self._motion(x))
        axes = list(self.task.fixed_velocity_axes)
        heading = self.task.heading.T
        return np.concatenate([pose, (heading @ vel)[axes]]), np.vstack([d_pose, (heading @ d_vel)[axes]])

    def velocity(self, x: np.ndarray, axes: list[int] | None = None, minus: np.ndarray | None = None) -> Rows:
        """The toe's velocity components ``axes`` (world), less ``minus``."""
        vel, d_vel = self._velocity(self._motion(x))
        if minus is not None:
            vel = vel - minus
        return (vel, d_vel) if axes is None else (vel[axes], d_vel[axes])

    def cost(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """``KickTask.cost`` (the toe objective) and its gradient."""
        vel, d_vel = self._velocity(self._motion(x))
        v, dv = self.task.heading.T @ vel, self.task.heading.T @ d_vel
        if self.task.kind == "ground":
            return -float(v[0]), -dv[0]
        return (-2.0 * float(v[0] * v[2]) / GRAVITY_M_S2,
                -2.0 * (dv[0] * v[2] + v[0] * dv[2]) / GRAVITY_M_S2)


def linear_map(fn: Callable[[np.ndarray], State], size: int) -> np.ndarray:
    """The (2n, size) matrix of a linear (affine) map x -> (q, qdot), by differences of unit vectors."""
    base = np.concatenate(fn(np.zeros(size)))
    return np.stack([np.concatenate(fn(e)) - base for e in np.eye(size)], axis=1)


def as_autodiff(fn: Callable[[Any], Any], fast: Callable[[np.ndarray], tuple[Any, np.ndarray]], z: Any,
                scalar: bool = False) -> Any:
    """``fn(z)`` for floats; for AutoDiffXd ``z`` the float rows and Jacobian of ``fast`` chained with z's
    derivatives (as the grid rows do), instead of Drake's AutoDiffXd plant; a ``scalar`` (a cost) as one
    AutoDiffXd, as Drake takes it."""
    if np.asarray(z).dtype != object:
        return fn(z)
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    values, jac = fast(ExtractValue(z).ravel())
    values, jac = np.atleast_1d(np.asarray(values, float)), np.atleast_2d(np.asarray(jac, float))
    out = InitializeAutoDiff(eigen(values), eigen(jac @ ExtractGradient(z))).ravel()
    return out[0] if scalar else out
