"""The ball-speed objective (``impact.objective: ball_speed``): maximise the ball's launch, not the toe's.

With the contact normal n fixed by the task (into the ball), the rigid,
frictionless impulse model (``drakevia.ball.impulse``, Newton restitution e)
launches the ball along n at

    s(q, v) = (1 + e) u / (1 + m_b w),   u = a . v,  w = a^T M^-1 a,  a = J_c^T n,

J_c(q) the translational Jacobian of the foot's contact point and M(q) the mass
matrix with the support foot fixed: m_eff = 1 / w is the robot's effective mass
along n, and m_eff / (m_eff + m_b) = 1 / (1 + m_b w). The objective is the
paper's measure taken on the ball instead of the toe: the launch speed along
the kick direction, (1 + e) ... (heading x . n) s, for a ground kick; 2 V_x V_z / g
of the ball, (2 n_x n_z / g) s^2 (n in the heading's axes), for an air kick. It
rewards the postures that put more of the body's mass behind the foot, which
the toe's velocity does not see. (The servo response that ``predict`` adds
raises m_eff further but does not change which way the posture pays; the
rigid law has exact derivatives.)

Derivatives (exact; dJ/dq and dM/dq from Drake's AutoDiff plant, once per call):
du/dv = a, du/dq_i = n^T (dJ/dq_i) v, dw/dq_i = 2 (dJ/dq_i^T n)^T M^-1 a
- (M^-1 a)^T (dM/dq_i) (M^-1 a).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drakevia.model.eigen import eigen
from drakevia.model.humanoid import GRAVITY_M_S2

__all__ = ["BallSpeedObjective"]


@dataclass(frozen=True, eq=False)
class BallSpeedObjective:
    """The ball-speed objective of one kick (module docstring). Arrays in world axes, SI units.

    model: the HumanoidModel; frame / point_in_frame_m: the foot point that meets the ball;
    normal: n; heading: the kick direction's rotation; kind: "ground" or "air"."""

    model: Any = field(repr=False)
    frame: str
    point_in_frame_m: np.ndarray
    normal: np.ndarray
    heading: np.ndarray
    kind: str
    ball_mass_kg: float
    restitution: float

    def _factor(self) -> tuple[float, int]:
        n_h = self.heading.T @ self.normal
        if self.kind == "ground":
            return (1 + self.restitution) * float(n_h[0]), 1
        return 2.0 * (1 + self.restitution) ** 2 * float(n_h[0] * n_h[2]) / GRAVITY_M_S2, 2

    def _terms(self, q: np.ndarray):
        """J (3, n), M (n, n) and their q-derivatives dJ (3, n, n), dM (n, n, n) (last axis: q_i)."""
        from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
        from pydrake.multibody.tree import JacobianWrtVariable

        m = self.model
        plant = m.plant_ad
        ctx = plant.CreateDefaultContext()
        q_ad = InitializeAutoDiff(eigen(np.asarray(q, dtype=float))).ravel()
        full = np.array([q_ad[0] * 0.0 for _ in range(m.nq)], dtype=object)
        full[m.position_indices] = q_ad
        plant.SetPositions(ctx, full)
        point = np.array([q_ad[0] * 0.0 + float(c) for c in self.point_in_frame_m], dtype=object)
        frame = plant.GetFrameByName(self.frame)
        jac = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, frame, point,
                                                      plant.world_frame(), plant.world_frame())
        idx = m.velocity_indices
        jac = jac[:, idx]
        mass = plant.CalcMassMatrix(ctx)[np.ix_(idx, idx)]
        n = m.n
        j_val = np.asarray(ExtractValue(jac.ravel())).reshape((3, n))
        dj = np.asarray(ExtractGradient(jac.ravel())).reshape((3, n, n))
        m_val = np.asarray(ExtractValue(mass.ravel())).reshape((n, n))
        dm = np.asarray(ExtractGradient(mass.ravel())).reshape((n, n, n))
        return j_val, m_val, dj, dm

    def value_and_gradient(self, q, v) -> tuple[float, np.ndarray, np.ndarray]:
        """The objective (m/s for ground, m for air) and its derivatives d/dq (n,), d/dv (n,)."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        j, mass, dj, dm = self._terms(q)
        nrm = np.asarray(self.normal, dtype=float)
        a = j.T @ nrm
        minv_a = np.linalg.solve(mass, a)
        u, w = float(a @ v), float(a @ minv_a)
        da = np.einsum("x,xji->ji", nrm, dj)  # da_j/dq_i
        du_dq = da.T @ v
        dw_dq = 2.0 * da.T @ minv_a - np.einsum("j,jki,k->i", minv_a, dm, minv_a)
        mb = self.ball_mass_kg
        s = u / (1.0 + mb * w)
        ds_dq = du_dq / (1.0 + mb * w) - u * mb * dw_dq / (1.0 + mb * w) ** 2
        ds_dv = a / (1.0 + mb * w)
        c, p = self._factor()
        f = c * s**p
        df_ds = c * p * s ** (p - 1)
        return f, df_ds * ds_dq, df_ds * ds_dv

    def __call__(self, q, v) -> Any:
        """The objective; an AutoDiffXd carrying the exact gradient when q or v are AutoDiffXd."""
        q_arr, v_arr = np.asarray(q), np.asarray(v)
        if q_arr.dtype != object and v_arr.dtype != object:
            return self.value_and_gradient(q_arr, v_arr)[0]
        from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue

        def split(x: np.ndarray) -> tuple[Any, Any]:
            if x.dtype != object:
                return x.astype(float), None
            return ExtractValue(x).ravel(), ExtractGradient(x)

        (qv, dq), (vv, dv) = split(q_arr), split(v_arr)
        f, gq, gv = self.value_and_gradient(qv, vv)
        grads = [g @ d for g, d in ((gq, dq), (gv, dv)) if d is not None and d.size]
        if not grads:
            return AutoDiffXd(f)
        return AutoDiffXd(f, np.sum(grads, axis=0))
