"""The foot-ball constraint family: the kicking foot's collision box keeps out of the ball before t_via.

One row per sample, ``ball_distance_m`` = the signed distance between the sole
box and the ball's sphere (``drakevia.ball.sdf``), >= 0 for t < t_via. At and
after t_via the row is switched off (its value is the constant ``OFF_M``, with
zero derivative): the impact equalities put the contact there, and afterwards
the ball has gone.

The rows ride on the grid evaluator's point machinery: four points fixed on
the box's frame, its origin o and o + s e_i, give the frame's pose (the
rotation's columns are (p_i - o) / s, exactly, the points being rigid) and,
because a rigid body's point velocity is affine in the point's body
coordinates, the translational Jacobian of the material point coinciding with
the ball centre b (box coordinates r): J_b = J_o + sum_i r_i (J_i - J_o) / s.
The distance's derivative is then -(R grad)^T J_b (``drakevia.ball.sdf``),
carried to X by the same chain as every other point row. Exact, no finite
differences.

With ``limits.follow_through_s`` a second row, ``follow_through_m``, keeps the box
out of the ball's predicted flight after t_via (``FollowThrough``): the same
distance to the moving centre b(t), whose launch speed depends on X through the
impact state; its derivative adds that dependence (exact too). The certificate
(``drakevia.certify.ball``) encloses the first row only: the second's launch needs
the impact state of X, which the enclosure is not given (it would need the
segment coefficients passed to ``ball_enclosure``); the certificate reports that
row as not enclosed, and it holds on the verification grid with refined maxima.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drakevia.ball.sdf import SoleBox, box_point_distance

__all__ = ["FOLLOW_RAMP_S", "OFF_M", "SPEED_SHARE", "BallClearance", "FollowThrough", "ball_clearance"]

#: The value of a switched-off row (m): far inside its bound.
OFF_M = 1.0


#: The follow-through rows' required distance rises from 0 at t_via to the margin over this (s): at
#: t_via the foot touches the ball, and the two separate at the restitution's rate.
FOLLOW_RAMP_S = 0.02

#: The share of the impulse model's launch velocity the follow-through rows assume (a slower ball is the
#: one the chasing foot reaches first). 1: measured on 2-a, 0.9 made the strongest air kick 24% slower
#: (toe 1.61 against 2.10 m/s with a 1 mm margin: the 0.3 m landing out of reach), while the model's own
#: launch with the 3 mm margin keeps the Drake kick aimed at 0.3 m to one foot-ball contact (1 mm: two).
SPEED_SHARE = 1.0


@dataclass(frozen=True)
class FollowThrough:
    """The kicking foot's box against the ball's predicted flight on (t_via, t_via + window_s].

    The launch is the impulse model's (``drakevia.ball.impulse``: restitution, Coulomb friction with
    stick or slip) at the planned velocity v_c of the foot's contact point at t_via, with the
    mobility W_s of the servoed robot over the contact (``ball.mobility``, the simulation's PD gains,
    as ``ball.predict``) and the simulated contact's ball model (``ball.calibrate``). Friction
    matters: on 2-a the foot moves nearly horizontally into a 45 deg normal, and the ball leaves
    about 14 deg below the normal (the frictionless model sends it up the normal, where the foot
    cannot catch it). The joints-free mobility is no use either: 0.08 kg along n on 2-a, which
    launches the ball slower than the foot.

    v_L(X) = SPEED_SHARE x the law (``law``, with its exact derivative in v_c) at v_c(X); W_s is
    taken at the first impact posture evaluated and held: the initial guess's IK pose for Eq. 9,
    the original plan's for Eq. 10 (the impact equalities pin the kicking foot's pose, but the
    body's differs: on 2-a the guess's m_eff along n is 1.00 kg, the plan's 0.78 kg, which is 1.3%
    of the launch speed and 1.9 mm at the row's tightest point). SPEED_SHARE
    (default 1) may shrink the launch for a safety factor (a slower ball is the one the chasing
    foot reaches first).
    Then b(t) = c + v_L tau + a tau^2 / 2, tau = t - t_via, a = -g e_z (air kick) or the sliding
    friction's -mu g along the launch (ground kick: the most the rolling ball slows). The row is
    phi(b(t)) - R - margin min(1, tau / FOLLOW_RAMP_S) >= 0 (phi the box distance). Not modelled:
    the floor's push on a ball kicked off the floor during the contact.

    v_c = v_toe + w x r (r the held lever from the toe to the contact point) depends on X through
    the impact state only: its gradient is exact (AutoDiff of the toe's spatial velocity at
    (q, qdot)(t_via), the parameterisation's impact_state), and so is the row's derivative: the
    box-distance chain of ``BallClearance.rows`` plus (R grad)^T tau dv_L/dX.
    """

    window_s: float
    margin_m: float
    normal: tuple[float, float, float]
    lever_m: tuple[float, float, float]  # contact point - toe origin at t_via (world; the pose is pinned)
    point_in_toe_m: tuple[float, float, float]
    accel_m_s2: tuple[float, float, float]
    ball_mass_kg: float
    ball_radius_m: float
    toe_frame: str
    _memo: dict = field(default_factory=dict, compare=False, repr=False)
    _held: dict = field(default_factory=dict, compare=False, repr=False)

    def mobility(self, model, q_via: np.ndarray) -> tuple[np.ndarray, object]:
        """(W_s, ball model): the servoed robot's point mobility at the first impact posture asked (held)."""
        if "mobility" not in self._held:
            from drakevia.ball.calibrate import simulated_ball_model
            from drakevia.ball.mobility import ServoGains, servo_mobility
            from drakevia.ball.predict import kicking_joints
            from drakevia.sim.settings import SimSettings

            sim, kick = SimSettings(), set(kicking_joints(model))
            joints = range(model.n)
            gains = ServoGains(tuple(sim.kick_kp_nm_rad if j in kick else sim.kp_nm_rad for j in joints),
                               tuple(sim.kick_kd_nm_s_rad if j in kick else sim.kd_nm_s_rad for j in joints))
            ball = simulated_ball_model(ball_mass_kg=self.ball_mass_kg, radius_m=self.ball_radius_m)
            w, _ = servo_mobility(model, np.asarray(q_via, dtype=float), self.toe_frame, self.point_in_toe_m,
                                  np.asarray(self.normal), gains, ball)
            self._held["mobility"] = (w, ball)
        return self._held["mobility"]

    def law(self, w_r: np.ndarray, ball, v_c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The impulse model's launch velocity (3,) for the contact velocity v_c and its exact derivative
        d v_L / d v_c (3, 3): stick, P = W^-1 (I + e n n^T) v_c, linear; slip, P = P_n (n + mu s),
        s = the unit tangential foot velocity, P_n = (1 + e) (n . v_c) / (n^T W (n + mu s))
        (``drakevia.ball.impulse``, whose values these are)."""
        from drakevia.ball.impulse import ball_mobility

        n = np.asarray(self.normal)
        e, mu, m_b = float(ball.e(2.0)), float(ball.friction), float(ball.mass_kg)
        w = w_r + ball_mobility(ball, n)
        stick = np.linalg.solve(w, np.eye(3) + e * np.outer(n, n))
        p = stick @ v_c
        pn = float(n @ p)
        slide = v_c - float(n @ v_c) * n
        sigma = float(np.linalg.norm(slide))
        if np.linalg.norm(p - pn * n) <= mu * pn or sigma < 1e-12:
            return p / m_b, stick / m_b
        s = slide / sigma
        d = n + mu * s
        ds = (np.eye(3) - np.outer(s, s)) @ (np.eye(3) - np.outer(n, n)) / sigma
        den = float(n @ w @ d)
        pn = (1.0 + e) * float(n @ v_c) / den
        dpn = (1.0 + e) * (n / den - float(n @ v_c) * mu * (n @ w @ ds) / den**2)
        return pn * d / m_b, (np.outer(d, dpn) + pn * mu * ds) / m_b

    def launch(self, model, param, x: np.ndarray, gradient: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """The predicted launch velocity v_L (3,) in m/s and, with ``gradient``, dv_L/dX (3, n_x)."""
        key = (np.asarray(x, dtype=float).tobytes(), gradient)
        if key in self._memo:
            return self._memo[key]
        lever = np.asarray(self.lever_m)
        if gradient:
            from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

            from drakevia.model.eigen import eigen

            q, v = param.impact_state(InitializeAutoDiff(eigen(np.asarray(x, dtype=float))).ravel())
            w, vt = model.frame_velocity(self.toe_frame, q, v)
            v_c_ad = vt + np.cross(w, lever)
            v_c, dv_c = ExtractValue(v_c_ad).ravel(), ExtractGradient(v_c_ad)
            q = ExtractValue(q).ravel()
        else:
            q, v = param.impact_state(np.asarray(x, dtype=float))
            w, vt = model.frame_velocity(self.toe_frame, q, v)
            v_c, dv_c = vt + np.cross(w, lever), None
        w_s, ball = self.mobility(model, q)
        v_l, a = self.law(w_s, ball, v_c)
        out = (SPEED_SHARE * v_l, None if dv_c is None else SPEED_SHARE * a @ dv_c)
        if len(self._memo) > 64:
            self._memo.clear()
        self._memo[key] = out
        return out

    def centre(self, centre_m, tau: np.ndarray, launch_m_s: np.ndarray) -> np.ndarray:
        """The predicted ball centres (K, 3) at tau = t - t_via (K,) for the launch velocity (3,)."""
        tau = np.asarray(tau, dtype=float)[:, None]
        return (np.asarray(centre_m) + np.asarray(launch_m_s) * tau
                + 0.5 * np.asarray(self.accel_m_s2) * tau**2)

    def required_m(self, tau: np.ndarray) -> np.ndarray:
        """The distance the rows ask for at tau (K,): the margin, ramped in over FOLLOW_RAMP_S."""
        return self.margin_m * np.clip(np.asarray(tau, dtype=float) / FOLLOW_RAMP_S, 0.0, 1.0)


@dataclass(frozen=True)
class BallClearance:
    """The foot-ball rows of one kick: box, ball (support-sole world, m) and the impact time (s)."""

    box: SoleBox
    centre_m: tuple[float, float, float]
    radius_m: float
    t_via_s: float
    scale_m: float = 0.1
    follow: FollowThrough | None = None

    def points(self) -> tuple[str, np.ndarray]:
        """The four points on the box's frame that the grid evaluator tracks."""
        s = self.scale_m
        return self.box.frame, np.array([[0.0, 0.0, 0.0], [s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]])

    def rows(
        self, t: np.ndarray, pts: np.ndarray, jac: np.ndarray | None, launch_m_s: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """Values (K, 1|2) in m and, when ``jac`` ((K, 4, 3, 3n): the four points' Jacobians w.r.t.
        [q, qd, qdd]) is given, their Jacobians (K, 1|2, 3n) for the predicted launch velocity
        ``launch_m_s`` (3,); and (K, 3) d(follow row)/d(launch) (zeros without it). ``pts`` (K, 4, 3):
        the four points."""
        t = np.asarray(t, dtype=float)
        o = pts[:, 0]
        rot = np.transpose(pts[:, 1:] - o[:, None], (0, 2, 1)) / self.scale_m  # columns = frame axes
        before = t < self.t_via_s
        centres = [np.broadcast_to(np.asarray(self.centre_m), o.shape)]
        on, need = [before], [np.zeros(len(t))]
        if self.follow is not None:
            tau = t - self.t_via_s
            centres.append(self.follow.centre(self.centre_m, tau, np.zeros(3) if launch_m_s is None
                                              else launch_m_s))
            on.append((tau > 0) & (tau <= self.follow.window_s))
            need.append(self.follow.required_m(tau))
        values, rows, d_launch = [], [], np.zeros((len(t), 3))
        for i, centre in enumerate(centres):
            local = np.einsum("kji,kj->ki", rot, centre - o)
            dist, grad, _ = box_point_distance(local, self.box.centre_m, self.box.half_extents_m)
            values.append(np.where(on[i], dist - self.radius_m - need[i], OFF_M))
            normal = np.einsum("kij,kj->ki", rot, grad)  # d phi / d centre (world)
            if i == 1:  # the centre moves with the launch by tau per m/s
                d_launch = normal * ((t - self.t_via_s) * on[i])[:, None]
            if jac is not None:
                j_o = jac[:, 0]
                j_b = j_o + np.einsum("ki,kixy->kxy", local / self.scale_m, jac[:, 1:] - j_o[:, None])
                rows.append(-np.einsum("kx,kxy->ky", normal, j_b) * on[i][:, None])
        return np.stack(values, axis=1), (np.stack(rows, axis=1) if jac is not None else None), d_launch


def _vec(v) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float)
    return float(a[0]), float(a[1]), float(a[2])


def follow_through(spec, model, task) -> FollowThrough | None:
    """The follow-through rows of a spec (None when ``limits.follow_through_s`` is 0): the ball model is
    the simulation's (``ball.calibrate.simulated_ball_model``: its restitution and friction)."""
    from drakevia.ball.calibrate import simulated_ball_model
    from drakevia.model.humanoid import GRAVITY_M_S2

    if spec.limits.follow_through_s <= 0:
        return None
    ball = simulated_ball_model(radius_m=float(task.ball_radius_m))  # its friction (the ground kick's)
    n = np.asarray(task.contact_normal, dtype=float)
    lever = np.asarray(task.contact_point_m, dtype=float) - np.asarray(task.toe_position_m, dtype=float)
    if task.kind == "air":
        accel = np.array([0.0, 0.0, -GRAVITY_M_S2])
    else:
        horizontal = np.array([n[0], n[1], 0.0])
        accel = -ball.friction * GRAVITY_M_S2 * horizontal / np.linalg.norm(horizontal)
    return FollowThrough(spec.limits.follow_through_s, spec.limits.follow_through_margin_m, _vec(n),
                         _vec(lever), _vec(np.asarray(task.toe_rotation).T @ lever), _vec(accel),
                         ball.mass_kg, float(task.ball_radius_m), task.toe_frame)


def ball_clearance(spec, model, task) -> BallClearance | None:
    """The foot-ball rows of a spec (None when ``limits.ball_clearance`` is off), with the
    follow-through row when ``limits.follow_through_s`` > 0."""
    from drakevia.ball.sdf import kicking_sole_box

    if not spec.limits.ball_clearance:
        return None
    return BallClearance(
        kicking_sole_box(model),
        _vec(task.ball_centre_m),
        float(task.ball_radius_m),
        float(spec.via_times_s[spec.impact_index]),
        follow=follow_through(spec, model, task),
    )
