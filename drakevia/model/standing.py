"""The standing posture that starts and ends every kick.

Conditions (all in the support-sole world frame):
- both soles flat on the floor, the kicking sole at its nominal place;
- the whole-body CoM over the centre of the support sole rectangle;
- the pelvis ``pelvis_drop_m`` lower than with straight legs (knees bent);
- the torso upright (its z axis vertical) and, unless the config's
  ``standing.pelvis_upright`` is false, the pelvis upright and level too;
- every joint within its limits.
The remaining freedom is fixed by the smallest joint angles (least squares).
Before solving, the frames are checked against the convention these
conditions take (x forward, z up at q = 0); after, the config's leg-to-leg
clearance pairs are checked in the posture.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace

import numpy as np

from drakevia.errors import InputError, PostureError
from drakevia.model.eigen import eigen
from drakevia.model.humanoid import HumanoidModel

__all__ = ["StandingPosture", "solve_standing_posture", "standing_posture"]

_TOL = 1e-9


@dataclass(frozen=True)
class StandingPosture:
    """A solved standing posture: joint angles (rad, controlled order) and its residuals."""

    q_rad: np.ndarray
    com_m: np.ndarray
    pelvis_height_m: float
    residuals: dict[str, float]


def _vee_skew(rot) -> np.ndarray:
    """sin(angle) * axis of a rotation matrix (zero for the identity)."""
    return 0.5 * np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])


def _conditions(model: HumanoidModel, q, sole_target: np.ndarray, com_target: np.ndarray,
                pelvis_z: float) -> dict[str, np.ndarray]:
    cfg = model.config
    p_sole, r_sole = model.frame_pose(cfg.kicking_sole_frame, q)
    _, r_torso = model.frame_pose(cfg.torso_body, q)
    p_pelvis, _ = model.frame_pose(cfg.pelvis_body, q)
    com = model.com(q)
    out = {
        "kicking sole position (m)": p_sole - sole_target,
        "kicking sole flat (rad)": _vee_skew(r_sole),
        "CoM over the support sole centre (m)": com[:2] - com_target,
        "pelvis height (m)": np.array([p_pelvis[2] - pelvis_z]),
        "torso upright (rad)": np.array([r_torso[0, 2], r_torso[1, 2]]),
    }
    if cfg.pelvis_upright:
        _, r_pelvis = model.frame_pose(cfg.pelvis_body, q)
        out["pelvis upright and level (rad)"] = np.array([r_pelvis[0, 2], r_pelvis[1, 2]])
    return out


def _check_axes(model: HumanoidModel) -> None:
    """The frames' axes at q = 0 against the convention the conditions take; PostureError if not."""
    cfg = model.config
    zero = np.zeros(model.n)
    roles = [("kicking_sole_frame", cfg.kicking_sole_frame), ("torso_body", cfg.torso_body)]
    if cfg.pelvis_upright:
        roles.append(("pelvis_body", cfg.pelvis_body))
    for role, frame in roles:
        z_axis = model.frame_pose(frame, zero)[1][:, 2]
        if abs(z_axis[2]) < np.cos(np.radians(30)):
            raise PostureError(
                f"{role} {frame!r} does not follow the axis convention: at q = 0 its z axis points "
                f"{z_axis.round(3).tolist()} in the support sole's frame, but the standing conditions take "
                "it as up (vertical); add a frame on that body with the rpy that turns its z axis up (robot "
                "config 'frames') and name that frame instead"
            )


def _check_clearance(model: HumanoidModel, q: np.ndarray) -> None:
    """Every leg-to-leg clearance pair of the config holds in the standing posture."""
    cfg = model.config
    sign = cfg.kicking_side_sign
    for pair in cfg.clearance:
        k = model.points_in_world(pair.kicking_frame, [pair.kicking_point_m], q)[0]
        s = model.points_in_world(pair.support_frame, [pair.support_point_m], q)[0]
        gap = sign * (k[1] - s[1])
        if gap < pair.min_gap_m - 1e-9:
            raise PostureError(
                f"the standing posture breaks clearance {pair.name!r}: the kicking point is "
                f"{gap:.4f} m to the kicking side of the support point, at least {pair.min_gap_m:.4f} m "
                "expected (widen standing.kicking_sole_position_m or lower the pair's min_gap_m)"
            )


#: Solved postures per model, keyed by the inputs (drop, sole position): a plan needs its model's
#: standing posture every time (70 ms of SNOPT, a twentieth of a plan), and it depends on nothing else.
_SOLVED: weakref.WeakKeyDictionary[HumanoidModel, dict[tuple, StandingPosture]] = weakref.WeakKeyDictionary()


def standing_posture(model: HumanoidModel, pelvis_drop_m: float | None = None,
                     kicking_sole_position_m=None) -> StandingPosture:
    """The standing posture, solved once per model and inputs (see :func:`solve_standing_posture`);
    each call returns its own copy of the arrays."""
    try:
        key = (pelvis_drop_m if pelvis_drop_m is None else float(pelvis_drop_m),
               None if kicking_sole_position_m is None
               else tuple(np.asarray(kicking_sole_position_m, dtype=float).ravel().tolist()))
    except (TypeError, ValueError):
        key = None  # not a number: the solver's own validation names it
    solved = _SOLVED.setdefault(model, {})
    found = solved.get(key) if key is not None else None
    if found is None:
        found = solve_standing_posture(model, pelvis_drop_m, kicking_sole_position_m)
        if key is not None:
            solved[key] = found
    return replace(found, q_rad=found.q_rad.copy(), com_m=np.array(found.com_m, copy=True),
                   residuals=dict(found.residuals))


def solve_standing_posture(model: HumanoidModel, pelvis_drop_m: float | None = None,
                           kicking_sole_position_m=None) -> StandingPosture:
    """Solve the standing posture; raises PostureError naming the condition that fails.

    Args:
        model: The humanoid.
        pelvis_drop_m: How much lower than straight legs the pelvis stands
            (default: the robot config's, 15 mm for HOAP-3).
        kicking_sole_position_m: The kicking sole's place in the support sole
            frame (default: the robot config's, 78 mm to the right for HOAP-3).
    """
    from pydrake.solvers import MathematicalProgram, SnoptSolver, SolverOptions

    cfg = model.config
    raw_drop = cfg.pelvis_drop_m if pelvis_drop_m is None else pelvis_drop_m
    if raw_drop is None:
        raise InputError("pelvis_drop_m", None, "a depth in m below straight legs (the config names none)")
    drop = float(raw_drop)
    zero = np.zeros(model.n)
    straight_z = float(model.frame_pose(cfg.pelvis_body, zero)[0][2])
    if not np.isfinite(drop) or drop < 0 or drop >= straight_z:
        raise InputError("pelvis_drop_m", drop, f"a depth in [0, {straight_z:.3f}) m below straight legs")
    sole = np.asarray(cfg.kicking_sole_position_m if kicking_sole_position_m is None
                      else kicking_sole_position_m, dtype=float)
    if sole.shape != (3,) or not np.all(np.isfinite(sole)):
        raise InputError("kicking_sole_position_m", sole.tolist(), "three finite coordinates in m")
    _check_axes(model)
    com_target = np.array(cfg.support_rectangle.centre_m)
    pelvis_z = straight_z - drop

    prog = MathematicalProgram()
    q = prog.NewContinuousVariables(model.n, "q")
    lo, hi = model.position_limits_rad.T
    prog.AddBoundingBoxConstraint(lo, hi, q)
    names = list(_conditions(model, zero, sole, com_target, pelvis_z))
    for name in names:
        size = len(_conditions(model, zero, sole, com_target, pelvis_z)[name])
        prog.AddConstraint(lambda x, name=name: _conditions(model, x, sole, com_target, pelvis_z)[name],
                           eigen(np.zeros(size)), eigen(np.zeros(size)), q, description=name)
    prog.AddQuadraticCost(eigen(np.eye(model.n)), eigen(np.zeros(model.n)), q)
    options = SolverOptions()
    for key, value in (("Major feasibility tolerance", 1e-12), ("Major optimality tolerance", 1e-9),
                       ("Major iterations limit", 500)):
        options.SetOption(SnoptSolver.id(), key, value)
    # Start at the zero posture, kept 0.1 rad inside the limits (a straight knee at
    # its limit is a singular start); then from a few seeded nearby postures.
    rng = np.random.default_rng(0)
    starts = [np.clip(zero, lo + 0.1, hi - 0.1)]
    starts += [np.clip(starts[0] + rng.uniform(-0.3, 0.3, model.n), lo, hi) for _ in range(3)]
    for start in starts:
        result = SnoptSolver().Solve(prog, eigen(start), options)
        q_sol = np.clip(result.GetSolution(q), lo, hi)
        residuals = {k: float(np.max(np.abs(v))) for k, v in
                     _conditions(model, q_sol, sole, com_target, pelvis_z).items()}
        failed = {k: v for k, v in residuals.items() if v > 1e-7}
        if not failed:
            break
    if failed:
        text = "; ".join(f"{k} off by {v:.3g}" for k, v in failed.items())
        raise PostureError(f"no standing posture with pelvis_drop_m = {drop:.4f} and kicking sole at "
                           f"{sole.round(4).tolist()} m: {text} (solver: {result.get_solution_result()})")
    _check_clearance(model, q_sol)
    return StandingPosture(q_sol, model.com(q_sol), float(model.frame_pose(cfg.pelvis_body, q_sol)[0][2]),
                           residuals)
