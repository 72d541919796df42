"""What a plan does to the ball: where the foot first touches it, and the ball's launch.

The plan constrains the toe point at t_via, but the sole box is what touches
the ball. ``first_contact`` follows the plan's exact joint trajectory and finds
the first time the box-sphere signed distance (``sdf``) reaches zero (a scan
at ``scan_step_s``, then bisection to 1 microsecond); the contact point is the
box's closest point, the normal the distance gradient (into the ball), and the
foot's velocity that material point's velocity. For the paper's air kicks
(foot pitched 45 deg, contact 45 deg below the equator) the box's front face
meets the ball 2-4 ms before the toe edge would, above it, with a normal about
10 deg flatter than the planned one.

``predict_launch`` applies the impulse model (``impulse``) with the robot's
mobility over the contact with the joint servos acting (``mobility``): joints
whose planned torque at the contact is within ``saturation_fraction`` of the
effort limit cannot add torque and are left free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakevia.ball.impulse import BallModel, Impact, impulse
from drakevia.ball.mobility import ServoGains, point_jacobian, servo_mobility
from drakevia.ball.sdf import SoleBox, box_point_distance, kicking_sole_box

__all__ = ["Contact", "Launch", "first_contact", "kicking_joints", "predict_launch"]


@dataclass(frozen=True)
class Contact:
    """The first foot-ball contact of a plan (support-sole world, SI units).

    time_s; point_m (on the box surface); point_in_frame_m (the same point in the box's frame);
    normal (unit, into the ball); foot_velocity_m_s (that material point's velocity);
    feature ("face", "edge" or "corner"); q_rad / v_rad_s (the plan's joint state then).
    """

    time_s: float
    point_m: np.ndarray
    point_in_frame_m: np.ndarray
    normal: np.ndarray
    foot_velocity_m_s: np.ndarray
    feature: str
    q_rad: np.ndarray
    v_rad_s: np.ndarray


@dataclass(frozen=True)
class Launch:
    """A predicted launch: the contact, the impact, the servo mobility and the contact duration."""

    contact: Contact
    impact: Impact
    mobility: np.ndarray
    duration_s: float
    saturated: tuple[str, ...]


def _distance(model, box: SoleBox, centre: np.ndarray, radius: float, q: np.ndarray):
    p, rot = model.frame_pose(box.frame, q)
    local = rot.T @ (centre - p)
    dist, grad, feature = box_point_distance(local, box.centre_m, box.half_extents_m)
    return float(dist[0] - radius), local, grad[0], int(feature[0]), p, rot


def first_contact(
    plan,
    model,
    box: SoleBox | None = None,
    scan_step_s: float = 2e-4,
    window_s: tuple[float, float] = (0.1, 0.02),
) -> Contact | None:
    """The first time in [t_via - window[0], t_via + window[1]] the sole box touches the ball, or None."""
    box = box or kicking_sole_box(model)
    traj = plan.trajectory()
    centre = np.asarray(plan.ball["centre_m"], dtype=float)
    radius = float(plan.ball["radius_m"])
    t_via = float(plan.t_via[0])
    times = np.arange(max(0.0, t_via - window_s[0]), min(plan.tf, t_via + window_s[1]), scan_step_s)
    qs = traj.value(times)
    prev = None
    for t, q in zip(times, qs):
        if _distance(model, box, centre, radius, q)[0] <= 0:
            if prev is None:
                lo = hi = t
            else:
                lo, hi = prev, t
            while hi - lo > 1e-6:
                mid = 0.5 * (lo + hi)
                if _distance(model, box, centre, radius, traj.value(np.array([mid]))[0])[0] <= 0:
                    hi = mid
                else:
                    lo = mid
            q_c = traj.value(np.array([hi]))[0]
            v_c = traj.value(np.array([hi]), 1)[0]
            _, local, grad, feature, p, rot = _distance(model, box, centre, radius, q_c)
            witness = local - grad * _depth(local, box)  # the box's closest point
            jac = point_jacobian(model, box.frame, witness, q_c)
            return Contact(
                float(hi),
                p + rot @ witness,
                witness,
                rot @ grad,
                jac @ v_c,
                {1: "face", 2: "edge", 3: "corner"}.get(feature, "inside"),
                q_c,
                v_c,
            )
        prev = t
    return None


def _depth(local: np.ndarray, box: SoleBox) -> float:
    dist, _, _ = box_point_distance(local, box.centre_m, box.half_extents_m)
    return float(dist[0])


def kicking_joints(model) -> tuple[int, ...]:
    """Indices (model order) of the controlled joints between the pelvis and the kicking sole."""
    plant = model.plant
    inboard = {plant.get_joint(i).child_body().index(): plant.get_joint(i) for i in plant.GetJointIndices()}
    body = plant.GetFrameByName(model.config.kicking_sole_frame).body()
    pelvis = plant.GetBodyByName(model.config.pelvis_body).index()
    names = set()
    while body.index() != pelvis and body.index() in inboard:
        joint = inboard[body.index()]
        names.add(joint.name())
        body = joint.parent_body()
    return tuple(i for i, name in enumerate(model.joint_names) if name in names)


def predict_launch(
    plan, model, ball: BallModel, settings=None, box: SoleBox | None = None, saturation_fraction: float = 0.9
) -> Launch | None:
    """The predicted ball launch of ``plan`` (module docstring); None if the foot never touches the ball.

    settings: the ``SimSettings`` whose PD gains the servos have (None = its defaults)."""
    from drakevia.sim.settings import SimSettings

    settings = settings or SimSettings()
    box = box or kicking_sole_box(model)
    contact = first_contact(plan, model, box)
    if contact is None:
        return None
    kick = set(kicking_joints(model))
    kp = [settings.kick_kp_nm_rad if j in kick else settings.kp_nm_rad for j in range(model.n)]
    kd = [settings.kick_kd_nm_s_rad if j in kick else settings.kd_nm_s_rad for j in range(model.n)]
    t_s = np.asarray(plan.samples["t_s"], dtype=float)
    tau = np.asarray(plan.samples["tau_nm"], dtype=float)
    tau_c = np.array([np.interp(contact.time_s, t_s, tau[:, j]) for j in range(model.n)])
    saturated = tuple(
        int(j) for j in np.flatnonzero(np.abs(tau_c) >= saturation_fraction * model.effort_limits_nm)
    )
    mobility, duration = servo_mobility(
        model,
        contact.q_rad,
        box.frame,
        contact.point_in_frame_m,
        contact.normal,
        ServoGains(tuple(kp), tuple(kd)),
        ball,
        saturated,
    )
    result = impulse(mobility, contact.normal, contact.foot_velocity_m_s, ball)
    return Launch(contact, result, mobility, duration, tuple(model.joint_names[j] for j in saturated))
