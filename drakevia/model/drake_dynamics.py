"""DrakeGridDynamics: torques, floor wrench and points on a time grid, by Drake AutoDiff.

The reference evaluator of the constraint grid: for each of K samples one
``CalcInverseDynamics`` call of the model's Drake plant, in ``AutoDiffXd`` when
derivatives are asked for, gives the controlled joints' torques and the floor's
wrench on the support sole (see ``drakevia.model.humanoid``); the requested points come
from the double plant's kinematics. ``BatchDynamics`` (``drakevia.model.batch_dynamics``)
computes the same ``GridEvaluation`` with a vectorised Newton-Euler pass and is
checked against this one. Units: m, rad, s, N, N m.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.model.humanoid import HumanoidModel

if TYPE_CHECKING:
    from pydrake.multibody.tree import Frame

__all__ = ["DrakeGridDynamics", "GridEvaluation"]


@dataclass(frozen=True)
class GridEvaluation:
    """Values (K, r) and, if requested, Jacobians (K, r, 3n) w.r.t. [q, v, vd].

    Rows: n torques (N m), the floor wrench (6: moment N m, force N) and the
    requested points' world coordinates (3 per point, m).
    """

    values: np.ndarray
    jacobians: np.ndarray | None
    n: int
    n_points: int

    @property
    def tau_nm(self) -> np.ndarray:
        """(K, n) controlled joints' torques, N m."""
        return self.values[:, : self.n]

    @property
    def wrench(self) -> np.ndarray:
        """(K, 6) floor wrench on the support sole: moment about its origin (N m), force (N)."""
        return self.values[:, self.n: self.n + 6]

    @property
    def points_m(self) -> np.ndarray:
        """(K, P, 3) requested points in world coordinates, m."""
        return self.values[:, self.n + 6:].reshape(len(self.values), self.n_points, 3)


class DrakeGridDynamics:
    """Torques, floor wrench and points of a HumanoidModel on K samples, one Drake call each.

    Attributes:
        model: the HumanoidModel evaluated (its plants; its own contexts are not touched).
        n: number of controlled joints.
    """

    def __init__(self, model: HumanoidModel) -> None:
        self.model, self.n = model, model.n
        self._plant, self._plant_ad = model.plant, model.plant_ad
        self._ctx, self._ctx_ad = model.plant.CreateDefaultContext(), model.plant_ad.CreateDefaultContext()
        self._nq, self._nv = model.nq, model.nv
        # The model's index maps: controlled joints in q and v, the ground joint's six entries of v.
        self._qi, self._vi = model.position_indices, model.velocity_indices
        self._gv = model.ground_velocity_indices

    def _point_groups(self, points: Sequence[tuple[str, np.ndarray]]
                      ) -> tuple[list[tuple[Frame, np.ndarray]], np.ndarray]:
        """Points regrouped by body (one kinematics call each) and the order to undo it."""
        by_body: dict[str, list[tuple[int, np.ndarray]]] = {}
        index = 0
        for frame_name, pts in points:
            frame = self._plant.GetFrameByName(frame_name)
            pose = frame.GetFixedPoseInBodyFrame()
            for p in np.asarray(pts, float).reshape(-1, 3):
                by_body.setdefault(frame.body().name(), []).append((index, pose.multiply(p)))
                index += 1
        groups: list[tuple[Frame, np.ndarray]] = []
        flat: list[int] = []
        for body, items in by_body.items():
            groups.append((self._plant.GetBodyByName(body).body_frame(), np.array([p for _, p in items]).T))
            flat += [i for i, _ in items]
        return groups, np.argsort(np.array(flat, dtype=int))

    def evaluate(self, q: np.ndarray, v: np.ndarray, vd: np.ndarray,
                 points: Sequence[tuple[str, np.ndarray]] = (), gradient: bool = True) -> GridEvaluation:
        """Torques, floor wrench and world point positions on K samples, with exact derivatives.

        Derivatives are taken with respect to the stacked per-sample state
        s = [q, v, vd] (3n columns): [q, v] by one AutoDiffXd pass per sample,
        vd through the mass matrix (inverse dynamics is linear in vd). The cost
        does not grow with the planner's number of decision variables; the
        caller chains them with its own linear maps ds/dX.

        Args:
            q: (K, n) controlled joint positions, rad.
            v: (K, n) controlled joint rates, rad/s.
            vd: (K, n) controlled joint accelerations, rad/s^2.
            points: (frame name, (P_i, 3) points in that frame in m) groups.
            gradient: False skips the AutoDiff pass (values only, about 50x cheaper).

        Returns:
            GridEvaluation with values (K, n + 6 + 3P): torques (N m), the floor's wrench on
            the support sole [moment about its origin (N m); force (N)], world points (m).
        """
        from pydrake.autodiffutils import (
            AutoDiffXd,
            ExtractGradient,
            ExtractValue,
            InitializeAutoDiff,
        )
        from pydrake.multibody.tree import MultibodyForces_

        # pydrake's stubs spell arrays ndarray[float64, ...] (a dtype where numpy has the shape), which
        # no numpy array matches: the AutoDiff helpers, the plants and the contexts are used untyped.
        initialize_autodiff: Any = InitializeAutoDiff
        extract_value: Any = ExtractValue
        qb, _ = self.model.as_batch("q_rad", q)
        vb, _ = self.model.as_batch("v_rad_s", v)
        ab, _ = self.model.as_batch("vd_rad_s2", vd)
        n, k_count, nq, nv = self.n, len(qb), self._nq, self._nv
        plant: Any
        ctx: Any
        plant, ctx = (self._plant_ad, self._ctx_ad) if gradient else (self._plant, self._ctx)
        forces = MultibodyForces_[AutoDiffXd if gradient else float](plant)
        groups, order = self._point_groups(points)
        n_pts = len(order)
        out = np.zeros((k_count, n + 6 + 3 * n_pts))
        jac: np.ndarray | None = np.zeros((k_count, n + 6 + 3 * n_pts, 3 * n)) if gradient else None
        x = np.zeros(nq + nv)
        # Inverse dynamics is linear in vd (tau = M(q) vd + h(q, v)), so AutoDiff
        # only needs [q, v]; d/dvd is the mass matrix, taken in double.
        seed = np.zeros((nq + nv, 2 * n))
        seed[self._qi, np.arange(n)] = 1.0
        seed[nq + self._vi, n + np.arange(n)] = 1.0
        vd_full = np.zeros(nv)
        rows = np.concatenate([self._vi, self._gv])
        dplant: Any = self._plant
        dctx = self._ctx
        for k in range(k_count):
            x[self._qi], x[nq + self._vi], vd_full[self._vi] = qb[k], vb[k], ab[k]
            if gradient:
                plant.SetPositionsAndVelocities(ctx, initialize_autodiff(x, seed))
                accel = vd_full.astype(object)
            else:
                plant.SetPositionsAndVelocities(ctx, x)
                accel = vd_full
            forces.SetZero()
            plant.CalcForceElementsContribution(ctx, forces)
            tau = plant.CalcInverseDynamics(ctx, accel, forces)
            dyn = np.concatenate([tau[self._vi], tau[self._gv]])
            pos, jp = self._points_at(x[:nq], groups, order, jac is not None)
            if jac is not None:  # the gradient pass
                out[k, : n + 6] = extract_value(dyn).reshape(-1)
                jac[k, : n + 6, : 2 * n] = ExtractGradient(dyn)
                jac[k, : n + 6, 2 * n:] = dplant.CalcMassMatrix(dctx)[np.ix_(rows, self._vi)]
                if jp is not None:
                    jac[k, n + 6:, :n] = jp[:, :, self._qi].reshape(-1, n)
            else:
                out[k, : n + 6] = dyn
            out[k, n + 6:] = pos
        return GridEvaluation(out, jac, n, n_pts)

    def _points_at(self, q_full: np.ndarray, groups: list, order: np.ndarray,
                   gradient: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """World positions (3P,) of the point groups at q (in double, one call per body) and, with
        ``gradient``, their Jacobians (P, 3, nq) in the plant's q order."""
        from pydrake.multibody.tree import JacobianWrtVariable

        plant: Any = self._plant
        ctx, world = self._ctx, plant.world_frame()
        plant.SetPositions(ctx, q_full)
        if not groups:
            return np.zeros(0), None
        pos = np.concatenate([plant.CalcPointsPositions(ctx, frame, pts, world).T for frame, pts in groups])
        if not gradient:
            return pos[order].reshape(-1), None
        jp = np.concatenate([plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kQDot, frame, pts, world, world).reshape(-1, 3, self._nq)
            for frame, pts in groups])[order]
        return pos[order].reshape(-1), jp
