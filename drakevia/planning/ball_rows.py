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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakevia.ball.sdf import SoleBox, box_point_distance

__all__ = ["OFF_M", "BallClearance", "ball_clearance"]

#: The value of a switched-off row (m): far inside its bound.
OFF_M = 1.0


@dataclass(frozen=True)
class BallClearance:
    """The foot-ball rows of one kick: box, ball (support-sole world, m) and the impact time (s)."""

    box: SoleBox
    centre_m: tuple[float, float, float]
    radius_m: float
    t_via_s: float
    scale_m: float = 0.1

    def points(self) -> tuple[str, np.ndarray]:
        """The four points on the box's frame that the grid evaluator tracks."""
        s = self.scale_m
        return self.box.frame, np.array([[0.0, 0.0, 0.0], [s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]])

    def rows(
        self, t: np.ndarray, pts: np.ndarray, jac: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Values (K, 1) in m and, when ``jac`` ((K, 4, 3, 3n): the four points' Jacobians w.r.t.
        [q, qd, qdd]) is given, their Jacobians (K, 1, 3n). ``pts`` (K, 4, 3): the four points."""
        o = pts[:, 0]
        rot = np.transpose(pts[:, 1:] - o[:, None], (0, 2, 1)) / self.scale_m  # columns = frame axes
        local = np.einsum("kji,kj->ki", rot, np.asarray(self.centre_m) - o)
        dist, grad, _ = box_point_distance(local, self.box.centre_m, self.box.half_extents_m)
        on = np.asarray(t) < self.t_via_s
        values = np.where(on, dist - self.radius_m, OFF_M)[:, None]
        if jac is None:
            return values, None
        j_o = jac[:, 0]
        j_b = j_o + np.einsum("ki,kixy->kxy", local / self.scale_m, jac[:, 1:] - j_o[:, None])
        normal = np.einsum("kij,kj->ki", rot, grad)
        rows = -np.einsum("kx,kxy->ky", normal, j_b) * on[:, None]
        return values, rows[:, None, :]


def ball_clearance(spec, model, task) -> BallClearance | None:
    """The foot-ball rows of a spec (None when ``limits.ball_clearance`` is off)."""
    from drakevia.ball.sdf import kicking_sole_box

    if not spec.limits.ball_clearance:
        return None
    centre = tuple(float(c) for c in task.ball_centre_m)
    return BallClearance(
        kicking_sole_box(model),
        (centre[0], centre[1], centre[2]),
        float(task.ball_radius_m),
        float(spec.via_times_s[spec.impact_index]),
    )
