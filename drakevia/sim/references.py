"""The joint references a simulated run tracks: the plan's q and qdot and its feed-forward torque.

Frames and units: plan joint order; rad, rad/s, N m.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["references"]


def references(plan: Any, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Desired q (rad), qdot (rad/s) and feed-forward torque (N m) at ``times``, plan joint order.

    After tf the end posture is held with the plan's last torque.

    Args:
        plan: the KickPlan played (Any: typed loosely so the sim package does not import planning).
        times: (K,) sample times in s.
    """
    traj = plan.trajectory()
    inside = np.clip(times, 0.0, plan.tf)
    q = traj.value(inside)
    qd = traj.value(inside, 1) * (times <= plan.tf)[:, None]
    t_s = np.asarray(plan.samples["t_s"], dtype=float)
    tau_plan = np.asarray(plan.samples["tau_nm"], dtype=float)
    tau = np.stack([np.interp(inside, t_s, tau_plan[:, j]) for j in range(tau_plan.shape[1])], axis=1)
    return q, qd, tau
