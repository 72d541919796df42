"""Joint-velocity limits, |qdot_j(t)| <= v_j for every t in [0, tf]: a constraint family linear in X.

qdot is linear in X, like q, so the family needs no callback and no Jacobian code:

- on a grid it is linear rows ``A X + c`` (the parameterisation's ``joint_rows(t, j, 1)``, i.e. its
  ``maps(t, 1)``), added by :func:`add_velocity_rows` for the joints the loop found nearly active
  (an exchange: a problem whose rates stay below their limits gets no row and keeps its optimum);
- between grid points it is checked on the exact extrema of each joint's rate (on every quintic
  segment qdot is a quartic whose extrema are the real roots of qddot, plus the segment ends:
  ``JointTrajectory.extrema(1)``), by :func:`velocity_check`;
- the SIP loop adds a window of single (time, joint) rows around every nearly active extremum
  (:func:`velocity_windows`), as it does for the joint angles;
- the certificate takes the exact extrema as the family's bound (:func:`velocity_family`): the
  maximum of a polynomial on an interval is attained at an end or a root of its derivative, so the
  bound is proven by construction (up to the rounding of the roots, which a maximum is second-order
  insensitive to).

Single (time, joint) velocity rows travel in the loop's ``joint_pairs`` with the joint index
offset by n (index j + n is joint j's rate), so that no program signature changes.
The family is on with ``limits.joint_velocity`` and covers the joints with a finite limit
(``HumanoidModel.velocity_limits_rad_s``: URDF ``<limit velocity>`` or the config's override).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from drakevia.trajectory.base import Extrema

# ``cons`` below is a ``planning.constraints.GridConstraints`` and ``ver`` its ``Verification``
# (typed Any: constraints imports this module).

__all__ = ["FAMILY", "add_velocity_rows", "enforced_limits", "fixed_velocity_check", "velocity_check",
           "velocity_family", "velocity_windows"]

FAMILY = "joint_velocity_rad_s"
#: an extremum within this fraction of its limit gets a window of rows in the SIP loop
NEAR = 2e-2
_NONE = (np.zeros(0), np.zeros(0, dtype=int))


def enforced_limits(cons: Any) -> np.ndarray | None:
    """(n,) the velocity limits held (rad/s, inf where none); None when the family is off or no joint
    has a finite limit."""
    limits = getattr(cons, "limits", None)
    if limits is None or not getattr(limits, "joint_velocity", False):
        return None
    v = np.asarray(cons.model.velocity_limits_rad_s, dtype=float)
    return v if np.isfinite(v).any() else None


def add_velocity_rows(prog: Any, xv: Any, cons: Any, free: np.ndarray, x_ref: np.ndarray,
                      grid_t: np.ndarray, pairs: tuple[np.ndarray, np.ndarray], margin: float = 0.0) -> None:
    """Add -v_j + margin <= qdot_j(t) <= v_j - margin as linear constraints in the free part of X.

    Args:
        prog: the MathematicalProgram.
        xv: its decision variables (the free entries of X).
        cons: the grid constraints (its ``limits`` switch the family on).
        free: the mask of the free entries of X.
        x_ref: X (the entries not free keep these values).
        grid_t: every joint that has a single rate row in ``pairs`` (one the loop found nearly
            active) gets a row at each of these times.
        pairs: (times, indices) of single rows; only indices >= n (joint index + n) are rates.
        margin: the limit tightened by this (rad/s).
    """
    lim = enforced_limits(cons)
    if lim is None:
        return
    n = cons.n
    grid_t = np.asarray(grid_t, dtype=float)
    p_t, p_j = (np.asarray(a) for a in pairs)
    rate = p_j >= n
    p_t, p_j = p_t[rate].astype(float), p_j[rate].astype(int) - n
    keep = np.isfinite(lim[p_j])
    # Only the joints that the loop found nearly active get rows on the whole grid: inactive linear
    # rows are not neutral for SNOPT (its scaling of the linear rows and variables changes), and
    # rows for every joint moved HOAP-3's Table 1 optima (2-b: V 2.068 -> 2.006 m/s at 0.74 of its
    # limits); the windows and the exact-extrema check make the family hold for all t either way.
    limited = np.unique(p_j[keep])
    times = np.concatenate([np.repeat(grid_t, len(limited)), p_t[keep]])
    joints = np.concatenate([np.tile(limited, len(grid_t)), p_j[keep]])
    if not len(times):
        return
    a, c = cons.joint_rows(times, joints, derivative=1)
    bound = lim[joints] - margin
    shift = c + a[:, ~free] @ x_ref[~free]
    prog.AddLinearConstraint(a[:, free], -bound - shift, bound - shift, xv).evaluator().set_description(
        "joint velocity limits")


def velocity_check(cons: Any, x: np.ndarray) -> tuple[float, Extrema] | None:
    """(largest violation over [0, tf] in rad/s, the exact rate extrema), None when the family is off."""
    lim = enforced_limits(cons)
    if lim is None:
        return None
    ext = cons.trajectory(x).extrema(1)
    with np.errstate(invalid="ignore"):
        slack = np.maximum(-lim - ext.min, ext.max - lim)
    return float(np.maximum(np.nan_to_num(slack, nan=-np.inf), 0.0).max()), ext


def velocity_windows(cons: Any, ver: Any, pairs: tuple[np.ndarray, np.ndarray],
                     step_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(times, joint index + n) of the rate rows the SIP loop adds: +-10 ``step_s`` around every exact
    extremum within ``NEAR`` of its limit that no window covers yet (or that is violated)."""
    ext = getattr(ver, "velocity_extrema", None)
    lim = enforced_limits(cons)
    if ext is None or lim is None:
        return _NONE
    n = len(lim)
    with np.errstate(invalid="ignore"):
        over_lo, over_hi = -lim - ext.min, ext.max - lim
    band = NEAR * lim
    near_lo, near_hi = np.flatnonzero(over_lo > -band), np.flatnonzero(over_hi > -band)
    centres = np.concatenate([ext.t_min_s[near_lo], ext.t_max_s[near_hi]])
    joints = np.concatenate([near_lo, near_hi])
    violated = np.concatenate([over_lo[near_lo], over_hi[near_hi]]) > 0
    p_t, p_j = (np.asarray(a) for a in pairs)
    covered = np.array([np.any((p_j == j + n) & (np.abs(p_t - c) < 5 * step_s))
                        for c, j in zip(centres, joints)], dtype=bool)
    centres, joints = centres[~covered | violated], joints[~covered | violated]
    offsets = step_s * np.arange(-10, 11)
    return (centres[:, None] + offsets[None, :]).ravel(), np.repeat(joints + n, len(offsets))


def fixed_velocity_check(cons: Any, x: np.ndarray,
                         t: np.ndarray) -> tuple[float, tuple[np.ndarray, np.ndarray]]:
    """The fixed-grid mode's view: (largest violation on the points ``t``, the (time, joint + n) pairs of
    the interior local maxima of each joint's slack within ``NEAR`` of its limit)."""
    lim = enforced_limits(cons)
    if lim is None or len(t) < 3:
        return 0.0, _NONE
    qd = cons.joint_values(x, t, 1)
    with np.errstate(invalid="ignore"):
        slack = np.nan_to_num(np.abs(qd) - lim, nan=-np.inf)
    mid = slack[1:-1]
    hit = (mid > -NEAR * lim) & (mid >= slack[:-2]) & (mid >= slack[2:])
    k, j = np.nonzero(hit)
    return float(slack.max()), (np.asarray(t)[k + 1], j + len(lim))


def velocity_family(cons: Any, x: np.ndarray, feasibility: float) -> list[Any]:
    """The certificate's FamilyBound of the rate limits ([] when the family is off): the exact extrema.

    The bound adds 1e-12 of the limit for the rounding of the polynomial roots and values.
    """
    from drakevia.certify.result import FamilyBound

    checked = velocity_check(cons, x)
    lim = enforced_limits(cons)
    if checked is None or lim is None:
        return []
    _, ext = checked
    with np.errstate(invalid="ignore"):
        slack = np.nan_to_num(np.maximum(-lim - ext.min, ext.max - lim), nan=-np.inf)
    k = int(np.argmax(slack))
    sampled = float(slack[k])
    bound = sampled + 1e-12 * float(lim[k])
    return [FamilyBound(family=FAMILY, unit="rad/s", bound=bound, sampled=sampled,
                        worst_row=f"joint velocity {cons.model.joint_names[k]}",
                        intervals=len(cons.param.basis.breaks) - 1,  # one exact pass per segment
                        proven=bool(bound <= feasibility))]
