"""The semi-infinite constraints of Eq. 9 / Eq. 20, as functions of the decision vector X.

X is laid out by a parameterisation (``drakevia.trajectory.parameterisation``):
the paper's via-points, X = [theta_1, thetadot_1, ..., theta_m, thetadot_m], or
B-spline control points. Every joint trajectory is linear in X, so
q(t), qdot(t), qddot(t) on a time grid are one matrix product away, and their
derivatives with respect to X are those same maps. The robot layer gives the
derivatives of torques, floor wrench and point positions with respect to
[q, qdot, qddot] per sample; the chain rule here turns them into exact
derivatives with respect to X. No finite differences anywhere.

Per-sample rows (all inequalities lb <= value <= ub):
  torque_nm (n), zmp_m (x, y), normal_force_n (1), foot_height_m (corners + toe),
  leg_clearance_m (one per clearance pair), ball_distance_m (the foot's box to the
  ball before t_via, ``planning.ball_rows``; when given). Joint limits are linear in X and
  handled separately (``joint_rows``), with exact continuous-time extrema; so are the joint
  velocity limits (``planning.velocity_limits``, with ``limits.joint_velocity``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drakevia.errors import InputError
from drakevia.model.config import SoleRectangle
from drakevia.model.drake_dynamics import GridEvaluation
from drakevia.model.humanoid import GRAVITY_M_S2, HumanoidModel, zmp_from_wrench
from drakevia.planning.ball_rows import BallClearance
from drakevia.planning.clearance import relief, relief_ramps
from drakevia.planning.grid_reuse import evaluate_reusing
from drakevia.planning.maps_memo import memoise_maps
from drakevia.planning.refine import refine_maxima
from drakevia.planning.spec import LimitsSpec
from drakevia.planning.torsion_rows import torsion_rows
from drakevia.planning.velocity_limits import FAMILY as VELOCITY_FAMILY
from drakevia.planning.velocity_limits import velocity_check
from drakevia.trajectory.base import Extrema
from drakevia.trajectory.parameterisation import JointTrajectory, LinearParameterisation, Parameterisation

__all__ = ["FAMILIES", "GridConstraints", "GridValues", "Verification"]

FAMILIES = ("joint_rad", "torque_nm", "zmp_m", "normal_force_n", "foot_height_m", "leg_clearance_m",
            "ball_distance_m", "torsion_m", "follow_through_m")


@dataclass(frozen=True)
class GridValues:
    """Constraint values (K, r) on times t_s (K,), Jacobians (K, r, len(X)) if asked."""

    t_s: np.ndarray
    values: np.ndarray
    jacobians: np.ndarray | None
    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    qdd_rad_s2: np.ndarray
    wrench: np.ndarray
    points_m: np.ndarray


@dataclass(frozen=True)
class Verification:
    """Result of ``GridConstraints.verify``: per-family max violation (continuous time),
    the grid violations (K, r), the refined local maxima (time, row, slack) and the joint extrema;
    ``evaluation`` is the grid's evaluation (values only, its times in ``t_s``), which a result
    built from the same X reuses instead of evaluating the grid again."""

    report: dict[str, float]
    grid_violation: np.ndarray
    peak_t_s: np.ndarray
    peak_rows: np.ndarray
    peak_slack: np.ndarray
    joint_extrema: Extrema
    velocity_extrema: Extrema | None = None  # the exact rate extrema, with limits.joint_velocity
    evaluation: GridValues | None = None


class GridConstraints:
    """Evaluates every per-sample constraint family of one kick problem.

    ``param`` (a :class:`~drakevia.trajectory.parameterisation.Parameterisation`)
    owns the layout of X and its maps to joint trajectories; this class owns the
    rows, their limits and the chain rule from the robot's derivatives to X.
    ``ball``: the foot-ball rows (``planning.ball_rows``), None for none.
    """

    def __init__(self, model: HumanoidModel, param: Parameterisation, limits: LimitsSpec,
                 dynamics: str = "fast", ball: BallClearance | None = None) -> None:
        cfg, n = model.config, model.n
        if param.n != n:
            raise InputError("start_q_rad", param.n,
                             f"{n} joint angles, one per controlled joint of the model")
        # The fast evaluator takes the parameterisation's own weights as tangent directions, so
        # its Jacobians are d/dX at once (see _directions); Drake's gives d/d[q, qd, qdd].
        self._seeded = dynamics == "fast" and isinstance(param, LinearParameterisation)
        self._evaluate_grid: Callable[..., GridEvaluation]
        if dynamics == "fast":
            from drakevia.model.batch_dynamics import BatchDynamics
            self._evaluate_grid = BatchDynamics.of(model).evaluate
        else:
            from drakevia.model.drake_dynamics import DrakeGridDynamics
            self._evaluate_grid = DrakeGridDynamics(model).evaluate
        self.model, self.param, self.limits = model, param, limits
        memoise_maps(param)
        self.n, self.n_x, self.tf = n, param.n_x, param.tf
        self.clock_offset_s, self.motion_tf_s = 0.0, param.tf  # the clearance ramp's clock (set_clock)
        self.zmp_rect: SoleRectangle = cfg.support_rectangle.shrunk(limits.zmp_margin_m)
        corners = np.array(cfg.kicking_rectangle.corners_m())
        self._points = [(cfg.kicking_sole_frame, corners), (cfg.kicking_toe_frame, np.zeros((1, 3)))]
        self.n_height = len(corners) + 1
        self.pairs = cfg.clearance if limits.leg_clearance else ()
        for pair in self.pairs:
            self._points += [(pair.kicking_frame, np.array([pair.kicking_point_m])),
                             (pair.support_frame, np.array([pair.support_point_m]))]
        self.side = cfg.kicking_side_sign
        self.torque_limit_nm = model.effort_limits_nm * limits.torque_fraction
        self.min_normal_force_n = limits.min_normal_force_fraction * model.total_mass_kg * GRAVITY_M_S2
        self._set_rows(model, limits, len(corners))
        mu_t = limits.torsion_coefficient_m
        self.torsion = mu_t is not None  # its row goes before the ball rows (planning.torsion_rows)
        if mu_t is not None:
            self._add_row(-mu_t, mu_t, "torsion_m", "support yaw moment / normal force", 2.0 * mu_t)
        self.ball = ball
        if ball is not None:
            self._add_ball_rows(ball)

    def _set_rows(self, model: HumanoidModel, limits: LimitsSpec, n_corners: int) -> None:
        """Row limits, families, names and scales."""
        n, inf = self.n, np.inf
        self.lb = np.concatenate([-self.torque_limit_nm, [self.zmp_rect.x_m[0], self.zmp_rect.y_m[0]],
                                  [self.min_normal_force_n], np.full(self.n_height, limits.foot_clearance_m),
                                  [p.min_gap_m for p in self.pairs]])
        self.ub = np.concatenate([self.torque_limit_nm, [self.zmp_rect.x_m[1], self.zmp_rect.y_m[1]],
                                  [inf], np.full(self.n_height, inf), np.full(len(self.pairs), inf)])
        self.row_family = (["torque_nm"] * n + ["zmp_m"] * 2 + ["normal_force_n"]
                           + ["foot_height_m"] * self.n_height + ["leg_clearance_m"] * len(self.pairs))
        self.row_names = ([f"torque {j}" for j in model.joint_names] + ["zmp x", "zmp y", "normal force"]
                          + [f"sole corner {i} height" for i in range(n_corners)] + ["toe height"]
                          + [f"clearance {p.name}" for p in self.pairs])
        self.r = len(self.lb)
        # A row counts as nearly active within 1% of its scale (limit span, or 1 cm / 1 N).
        span = np.where(np.isfinite(self.ub), self.ub - self.lb, np.maximum(np.abs(self.lb), 1e-2))
        self.row_scale = span  # each row's characteristic size, in its unit
        self.active_band = 1e-2 * span

    def _add_row(self, lo: float, hi: float, family: str, name: str, scale: float) -> None:
        """Append one per-sample row (limits, family, name, scale; nearly active within 1% of scale)."""
        self.lb, self.ub = np.append(self.lb, lo), np.append(self.ub, hi)
        self.row_family, self.row_names = self.row_family + [family], self.row_names + [name]
        self.r = len(self.lb)
        self.row_scale = np.append(self.row_scale, scale)
        self.active_band = np.append(self.active_band, 1e-2 * scale)

    def _add_ball_rows(self, ball: BallClearance) -> None:
        """Append the foot-ball row (its four frame points go last in the point list)."""
        self._points.append(ball.points())
        self.lb, self.ub = np.append(self.lb, 0.0), np.append(self.ub, np.inf)
        self.row_family = self.row_family + ["ball_distance_m"]
        self.row_names = self.row_names + ["foot-ball"]
        self.r = len(self.lb)
        self.row_scale, self.active_band = np.append(self.row_scale, 1e-2), np.append(self.active_band, 1e-4)
        if ball.follow is not None:  # the follow-through row (planning.ball_rows.FollowThrough), last
            self._add_row(0.0, np.inf, "follow_through_m", "foot-ball follow-through", 1e-2)

    def _ball_block(self, t: np.ndarray, pts: np.ndarray, js: np.ndarray | None, x: np.ndarray):
        """The foot-ball rows' values (K, 0|1|2), Jacobians (K, 0|1|2, columns of ``js``) and the
        follow-through row's direct d/dX (K, len(X)) through the predicted launch (None without)."""
        if self.ball is None:
            return np.zeros((len(t), 0)), None if js is None else np.zeros((len(t), 0, js.shape[-1])), None
        jp = None if js is None else js[:, -12:].reshape(len(t), 4, 3, -1)
        launch, d_launch_dx = None, None
        if self.ball.follow is not None:
            launch, d_launch_dx = self.ball.follow.launch(self.model, self.param, x, js is not None)
        values, jac, d_row = self.ball.rows(t, pts[:, -4:], jp, launch)
        return values, jac, None if d_launch_dx is None else d_row @ d_launch_dx

    # ------------------------------------------------------------ trajectory
    def trajectory(self, x: np.ndarray) -> JointTrajectory:
        """The exact joint trajectories of parameters X."""
        return self.param.trajectory(x)

    def joint_values(self, x: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """q^(d) of every joint on times ``t`` (K, n)."""
        return self.param.values(x, t, derivative)

    def joint_rows(self, t: np.ndarray, joints: np.ndarray | None = None,
                   derivative: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (``derivative`` 1: rates) as A @ X + c (see ``LinearParameterisation.joint_rows``)."""
        return self.param.joint_rows(t, joints, derivative)

    # ------------------------------------------------------------- evaluate
    def _directions(self, t: np.ndarray,
                    free: np.ndarray | None) -> tuple[list[np.ndarray] | None, np.ndarray]:
        """The tangent directions (W_0, W_1, W_2 restricted to the slots in use) and those slots;
        None for the directions where the chain rule is cheaper.

        X.reshape(p, n)[s, j] moves joint j by W_d[:, s] in its d-th derivative, so these weights
        seed the forward derivatives directly. With ``free`` (a mask over X) only the slots that
        hold a free entry are carried (a re-plan's velocities: one slot in p). With more than three
        slots (m >= 2 via-points free: 2m) the seeded pass would carry more directions per joint
        than (q, qd, qdd): the chain rule then serves.
        """
        p, n = self.n_x // self.n, self.n
        slots = np.arange(p) if free is None else np.nonzero(np.reshape(free, (p, n)).any(axis=1))[0]
        if len(slots) > 3:
            return None, slots
        return [self.param.maps(t, d)[1][:, slots] for d in (0, 1, 2)], slots

    def _x_columns(self, js: np.ndarray, slots: np.ndarray) -> np.ndarray:
        """d/dX (K, r, len(X)) from the seeded Jacobians (K, r, len(slots) n): zeros off the slots."""
        p, n = self.n_x // self.n, self.n
        if len(slots) == p:
            return js
        out = np.zeros((len(js), js.shape[1], p, n))
        out[:, :, slots] = js.reshape(len(js), js.shape[1], len(slots), n)
        return out.reshape(len(js), js.shape[1], self.n_x)

    def evaluate(self, x: np.ndarray, t: np.ndarray, gradient: bool = True,
                 free: np.ndarray | None = None) -> GridValues:
        """All per-sample constraint values on ``t``, with d/dX when ``gradient``.

        ``free`` (a boolean mask over X): the caller needs only those columns of d/dX; the
        others may then be returned as zeros.
        """
        t = np.asarray(t, dtype=float)
        q, qd, qdd = (self.joint_values(x, t, d) for d in (0, 1, 2))
        seeds, slots = self._directions(t, free) if gradient and self._seeded else (None, np.zeros(0, int))
        if seeds is not None:
            ev = self._evaluate_grid(q, qd, qdd, self._points, gradient=True, seeds=seeds)
        else:
            ev = self._evaluate_grid(q, qd, qdd, self._points, gradient=gradient)
        n, k_count = self.n, len(t)
        wrench, pts = ev.wrench, ev.points_m
        fz = wrench[:, 5]
        zmp = zmp_from_wrench(wrench)
        heights = pts[:, : self.n_height, 2] + self.height_relief(t)[:, None]
        base = self.n_height
        clear = np.stack([self.side * (pts[:, base + 2 * i, 1] - pts[:, base + 2 * i + 1, 1])
                          for i in range(len(self.pairs))], axis=1) if self.pairs else np.zeros((k_count, 0))
        ball_v, ball_j, ball_dx = self._ball_block(t, pts, ev.jacobians if gradient else None, x)
        tors_v = torsion_rows(wrench, zmp, None, None)[0] if self.torsion else np.zeros((k_count, 0))
        values = np.hstack([ev.tau_nm, zmp, fz[:, None], heights, clear, tors_v, ball_v])
        jac = None
        if gradient:
            js = ev.jacobians  # (K, rows, 3n) w.r.t. [q, qd, qdd], or (K, rows, S n) along the seeds
            assert js is not None  # the grid was evaluated with gradient=True
            jw = js[:, n: n + 6]
            djz = np.stack([(-jw[:, 1] - zmp[:, :1] * jw[:, 5]) / fz[:, None],
                            (jw[:, 0] - zmp[:, 1:] * jw[:, 5]) / fz[:, None]], axis=1)
            jp = js[:, n + 6:].reshape(k_count, -1, 3, js.shape[-1])
            jh = jp[:, : self.n_height, 2]
            jc = (np.stack([self.side * (jp[:, base + 2 * i, 1] - jp[:, base + 2 * i + 1, 1])
                            for i in range(len(self.pairs))], axis=1)
                  if self.pairs else np.zeros((k_count, 0, js.shape[-1])))
            tors_j = (torsion_rows(wrench, zmp, jw, djz)[1] if self.torsion
                      else np.zeros((k_count, 0, js.shape[-1])))
            js_rows = np.concatenate([js[:, :n], djz, jw[:, 5:6], jh, jc, tors_j, ball_j], axis=1)
            jac = self._x_columns(js_rows, slots) if seeds is not None else self.param.chain(js_rows, t)
            if ball_dx is not None:  # the follow-through row's launch depends on X directly
                jac[:, -1] += ball_dx
        return GridValues(t, values, jac, q, qd, qdd, wrench, pts)

    def relief_ramps(self) -> list[tuple[float, float, float, float, float]]:
        """The foot-height rows' ramps (lift-off, touch-down, the impact): ``planning.clearance``,
        laid out on the whole motion's clock [0, ``motion_tf_s``] and given in these rows' clock."""
        off, t_via = self.clock_offset_s, getattr(self.param, "impact_time_s", None)
        ramps = relief_ramps(self.limits, self.motion_tf_s, None if t_via is None else t_via + off)
        return [(anchor - off, direction, length, rest, depth)
                for anchor, direction, length, rest, depth in ramps]

    def height_relief(self, t: np.ndarray) -> np.ndarray:
        """(K,) what the foot-height rows add to the height: clearance x (1 - ramp(t)).

        The rows then read height + relief >= clearance: height >= 0 where the sole
        stands on the floor (its rests after 0 and before tf) and where the ball sets the foot's
        height (t_via, with ``limits.impact_clearance_s``), height >= clearance away from them. The ramps are
        C3 septic smoothsteps (``drakevia.planning.clearance``). It depends on t only, so
        d/dX is unchanged. The ramps run on the whole motion's clock (``set_clock``: a re-plan's
        piece from t0 does not restart them).
        """
        return relief(self.relief_ramps(), t)

    def set_clock(self, offset_s: float, motion_tf_s: float) -> None:
        """Put the clearance ramp (``height_relief``) on the whole motion's clock: t = 0 of these rows is
        the motion's ``offset_s`` and it ends at ``motion_tf_s`` (a re-plan's new piece from t0)."""
        self.clock_offset_s, self.motion_tf_s = float(offset_s), float(motion_tf_s)

    def slack(self, values: np.ndarray) -> np.ndarray:
        """(K, r) signed distance outside [lb, ub] in each row's unit: > 0 violated, < 0 inside."""
        return np.maximum(self.lb - values, values - self.ub)

    def verify(self, x: np.ndarray, t: np.ndarray, known: GridValues | None = None) -> Verification:
        """Check every family between grid points, not just on them.

        Evaluates the rows on the grid ``t``, takes every local maximum of a
        nearly active row's slack, and refines it to the continuous-time
        maximiser (``planning.refine``: two nested stencils, then a parabolic
        step; three evaluations in all). Joint limits use the
        exact extrema of the polynomials. Returns the largest violation per
        family over the grid and the refined maxima. ``known``: an evaluation of
        the same X on some of these times (a coarser scan's), which is not repeated.
        """
        evaluation = evaluate_reusing(self.evaluate, x, np.asarray(t, float), known)
        values = evaluation.values

        def slack_of(times: np.ndarray) -> np.ndarray:
            return self.slack(self.evaluate(x, times, gradient=False).values)

        peak_t, cols, peak_s = refine_maxima(slack_of, t, self.slack(values), self.active_band, self.tf)
        report = self.family_max(values)
        fam = np.array(self.row_family)
        for name in report:
            sel = fam[cols] == name
            if sel.any():
                report[name] = max(report[name], float(np.maximum(peak_s[sel], 0).max()))
        ext = self.trajectory(x).extrema(0)
        lo, hi = self.model.position_limits_rad.T
        joint = float(np.maximum(np.maximum(lo - ext.min, ext.max - hi), 0.0).max())
        vel = velocity_check(self, x)  # None unless limits.joint_velocity
        if vel is not None:
            report[VELOCITY_FAMILY] = vel[0]
        return Verification({"joint_rad": joint, **report}, self.violation(values), peak_t, cols, peak_s, ext,
                            velocity_extrema=None if vel is None else vel[1], evaluation=evaluation)

    def violation(self, values: np.ndarray) -> np.ndarray:
        """(K, r) amount by which each row is outside [lb, ub], in its unit (0 inside)."""
        return np.maximum(np.maximum(self.lb - values, values - self.ub), 0.0)

    def family_max(self, values: np.ndarray) -> dict[str, float]:
        """Largest violation of each constraint family over ``values`` (K, r), in its unit (0 if none)."""
        viol = self.violation(values)
        out = {}
        fam = np.array(self.row_family)
        for name in FAMILIES[1:]:
            cols = fam == name
            out[name] = float(viol[:, cols].max()) if cols.any() and len(viol) else 0.0
        return out
