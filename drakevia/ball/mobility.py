"""The robot's point mobility at the contact: rigid (joints free) and with the joint servos acting.

Rigid. With the support foot fixed, the controlled joints' rates v obey
M(q) dv = J^T P for an impulse P at a point c of the kicking foot, J the
point's translational Jacobian (3 x n), M the n x n mass matrix. The point's
velocity changes by J M^-1 J^T P = W_r P; m_eff = 1 / (n^T W_r n) is the
whole-body effective mass along the normal n.

With servos. A real contact is not instantaneous: the ball's contact spring k
lets the impact last T = pi sqrt(m_red / k) (about 5 ms for a 50 g ball on
2e4 N/m), and during T every PD-servoed joint resists the motion that the
impact forces on it. Linearised about the contact state (the reference, the
feed-forward and the velocity-product terms change little in 5 ms), the
deviation dq caused by the contact obeys

    M ddq'' + K_d ddq' + K_p ddq = J^T P phi(t),   phi(t) = (pi / 2T) sin(pi t / T) on [0, T],

a half-sine pulse of unit area (the shape of a linear spring's force). At the
end of the pulse the point's velocity has changed by W_s(T) P with
W_s = J H(T) J^T, H(T) = the velocity block of int_0^T exp(A (T - s)) B phi(s) ds,
evaluated exactly by one matrix exponential of the system augmented with the
pulse's oscillator (Van Loan). Without gains H = M^-1 and W_s = W_r; a joint
damping K_d with K_d / (pi / T) much larger than the joint's inertia makes the
joint nearly rigid for the ball, so the effective mass grows. Joints that are
saturated during the contact cannot respond: pass them in ``saturated``.
Units: SI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakevia.errors import InputError

__all__ = [
    "ServoGains",
    "contact_duration_s",
    "mass_matrix",
    "point_jacobian",
    "robot_mobility",
    "servo_mobility",
]


@dataclass(frozen=True)
class ServoGains:
    """Joint PD gains (per controlled joint, model order): kp in N m/rad, kd in N m s/rad."""

    kp_nm_rad: tuple[float, ...]
    kd_nm_s_rad: tuple[float, ...]

    @classmethod
    def uniform(cls, n: int, kp: float, kd: float) -> ServoGains:
        """The same gains on all ``n`` joints."""
        return cls((float(kp),) * n, (float(kd),) * n)


def _set(model, q: np.ndarray, v: np.ndarray | None = None):
    plant = model.plant
    ctx = plant.CreateDefaultContext()
    full = np.zeros(model.nq)
    full[model.position_indices] = q
    plant.SetPositions(ctx, full)
    if v is not None:
        vel = np.zeros(model.nv)
        vel[model.velocity_indices] = v
        plant.SetVelocities(ctx, vel)
    return plant, ctx


def point_jacobian(model, frame: str, point_in_frame_m, q) -> np.ndarray:
    """(3, n) translational Jacobian of a point fixed in ``frame`` w.r.t. the controlled joints' rates
    (support sole fixed; world axes)."""
    from pydrake.multibody.tree import JacobianWrtVariable

    plant, ctx = _set(model, np.asarray(q, dtype=float))
    jac = plant.CalcJacobianTranslationalVelocity(
        ctx,
        JacobianWrtVariable.kV,
        plant.GetFrameByName(frame),
        np.asarray(point_in_frame_m, dtype=float),
        plant.world_frame(),
        plant.world_frame(),
    )
    return jac[:, model.velocity_indices]


def mass_matrix(model, q) -> np.ndarray:
    """(n, n) mass matrix of the controlled joints with the support sole fixed."""
    plant, ctx = _set(model, np.asarray(q, dtype=float))
    idx = model.velocity_indices
    return plant.CalcMassMatrix(ctx)[np.ix_(idx, idx)]


def robot_mobility(model, q, frame: str, point_in_frame_m) -> np.ndarray:
    """W_r = J M^-1 J^T (3 x 3, 1/kg): the point's velocity change per unit impulse, joints free."""
    jac = point_jacobian(model, frame, point_in_frame_m, q)
    return jac @ np.linalg.solve(mass_matrix(model, q), jac.T)


def _pulse_response(mass: np.ndarray, kp: np.ndarray, kd: np.ndarray, duration: float) -> np.ndarray:
    """H(T): joint-rate change at T per unit generalized impulse delivered as a half-sine pulse."""
    from scipy.linalg import expm

    n = len(mass)
    minv = np.linalg.inv(mass)
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -minv * kp[None, :]
    a[n:, n:] = -minv * kd[None, :]
    omega = np.pi / duration
    z = np.zeros((4 * n, 4 * n))
    z[: 2 * n, : 2 * n] = a
    z[n : 2 * n, 2 * n : 3 * n] = minv * (np.pi / (2 * duration))  # forcing by the sin(omega t) channel
    z[2 * n : 3 * n, 3 * n :] = omega * np.eye(n)  # (sin)' = omega cos
    z[3 * n :, 2 * n : 3 * n] = -omega * np.eye(n)  # (cos)' = -omega sin
    phi = expm(z * duration)
    return phi[n : 2 * n, 3 * n :]  # start: sin = 0, cos = 1 (x g)


def contact_duration_s(mobility_along_normal: float, ball) -> float:
    """The half period pi sqrt(m_red / k) with 1 / m_red = 1 / m_ball + n^T W n."""
    return ball.contact_duration_s(1.0 / (1.0 / ball.mass_kg + mobility_along_normal))


def servo_mobility(
    model, q, frame: str, point_in_frame_m, normal, gains: ServoGains, ball, saturated: tuple[int, ...] = ()
) -> tuple[np.ndarray, float]:
    """W_s(T) (3 x 3, 1/kg) with the servos acting over the contact, and the contact duration T (s).

    T and W_s are found together: T = pi sqrt(m_red / k) with 1 / m_red = 1 / m_b + n^T W_s(T) n
    (a few fixed-point steps; the module docstring gives the model)."""
    n_joints = model.n
    kp = np.asarray(gains.kp_nm_rad, dtype=float)
    kd = np.asarray(gains.kd_nm_s_rad, dtype=float)
    if kp.shape != (n_joints,) or kd.shape != (n_joints,):
        raise InputError(
            "gains", f"{kp.shape}, {kd.shape}", f"{n_joints} gains each (one per controlled joint)"
        )
    for j in saturated:
        kp[j] = kd[j] = 0.0
    jac = point_jacobian(model, frame, point_in_frame_m, q)
    mass = mass_matrix(model, q)
    u = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    w = jac @ np.linalg.solve(mass, jac.T)
    duration = contact_duration_s(float(u @ w @ u), ball)
    for _ in range(6):
        w = jac @ _pulse_response(mass, kp, kd, duration) @ jac.T
        new = contact_duration_s(float(u @ w @ u), ball)
        converged = abs(new - duration) < 1e-3 * duration
        duration = new
        if converged:
            break
    return 0.5 * (w + w.T), duration
