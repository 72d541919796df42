"""A kick re-planned in mid-motion: the executed piece on [0, t0] joined to a new one on [t0, tf].

:func:`drakevia.planning.online.replan_from_state` keeps what the robot already did
(the original plan on [0, t0]) and plans the rest from the state at t0. Both
pieces are via-point minimum-jerk trajectories (Eq. 3); the second one has the
general start conditions (q, qdot, qddot at t0) and runs in its own clock
s = t - t0 on [0, tf - t0].

:class:`JoinedTrajectory` evaluates the whole motion in global time;
:class:`JoinedKickPlan` is the KickPlan of it, schema version 2. Its fields keep
the meaning they have for a whole plan (``tf``, ``start_positions_rad`` and
``samples`` cover [0, tf]; ``t_via`` and the via-point fields are the new piece's,
in global time) and add ``t0_s``, the state the new piece starts from
(``switch_state``) and the executed piece (``executed``). ``check`` verifies both
pieces and the join.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from drakevia.planning.results import KickPlan
from drakevia.trajectory.minjerk import (
    Extrema,
    MinJerkBasis,
    ViaPointTrajectory,
    condition_vector,
)
from drakevia.trajectory.parameterisation import ViaPointParameterisation
from drakevia.trajectory.polynomials import critical_points_unit, falling, horner

__all__ = ["JOINED_SCHEMA_VERSION", "JoinedKickPlan", "JoinedTrajectory", "certify_pieces",
           "piece_trajectory"]

JOINED_SCHEMA_VERSION = 2


def piece_trajectory(piece: dict[str, Any]) -> ViaPointTrajectory:
    """The exact trajectory of a piece dict (``tf``, ``t_via``, start/end/via fields, rad and rad/s)."""
    basis = MinJerkBasis(float(piece["tf"]), tuple(piece["t_via"]))
    return ViaPointTrajectory(basis, condition_vector(
        basis, piece["start_positions_rad"], piece["end_positions_rad"],
        np.array(piece["via_positions_rad"]), np.array(piece["via_velocities_rad_s"]),
        start_vel=piece.get("start_velocities_rad_s"), start_acc=piece.get("start_accelerations_rad_s")))


def _window_extrema(traj: ViaPointTrajectory, t_end: float, derivative: int) -> Extrema:
    """Exact extrema of ``traj``'s derivative on [0, t_end] (segment ends, t_end and interior roots)."""
    br = traj.basis.breaks
    h = np.diff(br)
    c = traj._segment_coefficients  # (S, n, 6) in x = (t - t_j) / h_j
    d, k = derivative, np.arange(6 - derivative)
    p = c[..., d:] * falling(k + d, d) / h[:, None, None] ** d
    x = critical_points_unit(p[..., 1:] * k[1:])
    x_end = np.clip((t_end - br[:-1]) / h, 0.0, 1.0)[:, None, None] * np.ones((1, c.shape[1], 1))
    x = np.concatenate([np.zeros_like(x_end), np.ones_like(x_end), x_end, x], axis=-1)
    times = br[:-1, None, None] + h[:, None, None] * x
    vals = np.where(times <= t_end + 1e-12, horner(p, x), np.nan)
    vals = vals.transpose(1, 0, 2).reshape(c.shape[1], -1)
    times = times.transpose(1, 0, 2).reshape(c.shape[1], -1)
    imax, imin, rows = np.nanargmax(vals, 1), np.nanargmin(vals, 1), np.arange(c.shape[1])
    return Extrema(times[rows, imin], vals[rows, imin], times[rows, imax], vals[rows, imax])


@dataclass(frozen=True, eq=False)
class JoinedTrajectory:
    """``first`` on [0, t0), ``second`` (its own clock t - t0) on [t0, t0 + second.tf]; n joints.

    Attributes:
        first: the executed piece (any duration >= t0).
        second: the new piece, starting at t0.
        t0_s: the switch time in s.
    """

    first: ViaPointTrajectory
    second: ViaPointTrajectory
    t0_s: float

    @property
    def tf(self) -> float:
        """Duration of the whole motion in s."""
        return self.t0_s + self.second.tf

    def value(self, t: Any, derivative: int = 0) -> np.ndarray:
        """d^derivative q / dt^derivative at global times t (s): (K, n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        before = t < self.t0_s
        out = np.empty((len(t), self.first.n_joints))
        if before.any():
            out[before] = self.first.value(np.maximum(t[before], 0.0), derivative)
        if (~before).any():
            out[~before] = self.second.value(t[~before] - self.t0_s, derivative)
        return out

    def sample(self, t: Any) -> dict[str, np.ndarray]:
        """Positions, velocities, accelerations and jerks at global times t (s), each (K, n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        keys = ("q_rad", "qd_rad_s", "qdd_rad_s2", "jerk_rad_s3")
        return {"t_s": t, **{key: self.value(t, d) for d, key in enumerate(keys)}}

    def join_gap(self) -> np.ndarray:
        """(3,) largest |jump| over the joints of q, qdot, qddot at t0 (0 for a C2 join)."""
        return np.array([np.abs(self.first.value(self.t0_s, d) - self.second.value(0.0, d)).max()
                         for d in range(3)])

    def extrema(self, derivative: int = 0) -> Extrema:
        """Exact per-joint extrema over [0, tf] of the derivative (0..2), global times."""
        a, b = _window_extrema(self.first, self.t0_s, derivative), self.second.extrema(derivative)
        lo, hi = a.min <= b.min, a.max >= b.max
        return Extrema(np.where(lo, a.t_min_s, b.t_min_s + self.t0_s), np.minimum(a.min, b.min),
                       np.where(hi, a.t_max_s, b.t_max_s + self.t0_s), np.maximum(a.max, b.max))

    def jerk_cost(self) -> np.ndarray:
        """Exact ``1/2 int_0^tf (q''')^2 dt`` per joint (rad^2/s^5): the first piece up to t0
        plus the second."""
        x, w = np.polynomial.legendre.leggauss(3)
        br = self.first.basis.breaks
        br = np.unique(np.r_[br[br < self.t0_s], self.t0_s])
        half = 0.5 * np.diff(br)
        t = (0.5 * (br[:-1] + br[1:])[:, None] + half[:, None] * x[None, :]).ravel()
        first = 0.5 * ((half[:, None] * w[None, :]).ravel() @ self.first.value(t, 3) ** 2)
        return first + self.second.jerk_cost()


@dataclass(frozen=True)
class JoinedKickPlan(KickPlan):
    """A KickPlan of a motion re-planned at ``t0_s`` (schema version 2; module docstring).

    Attributes:
        t0_s: the switch time (s).
        switch_state: the new piece's start state {"q_rad", "qd_rad_s", "qdd_rad_s2", "source"}.
        executed: the executed piece (a whole via-point plan's trajectory fields and its
            ``impact_index``), followed on [0, t0].
    """

    SCHEMA: ClassVar[int] = JOINED_SCHEMA_VERSION
    t0_s: float = 0.0
    switch_state: dict[str, Any] = field(default_factory=dict)
    executed: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from drakevia.errors import SchemaError

        t0 = self.t0_s
        if isinstance(t0, bool) or not isinstance(t0, (int, float)) or not 0.0 < t0 < self.tf:
            raise SchemaError("t0_s", t0, f"the switch time, in (0, tf = {self.tf}) s")
        n = len(self.joint_names)
        for key in ("q_rad", "qd_rad_s", "qdd_rad_s2"):
            value = self.switch_state.get(key) if isinstance(self.switch_state, dict) else None
            if not isinstance(value, list) or len(value) != n:
                raise SchemaError(f"switch_state.{key}", value, f"{n} numbers, the new piece's start state")
        need = ("tf", "t_via", "start_positions_rad", "end_positions_rad", "via_positions_rad",
                "via_velocities_rad_s", "impact_index")
        missing = [k for k in need if not isinstance(self.executed, dict) or k not in self.executed]
        if missing:
            raise SchemaError("executed", f"missing {missing}", "the executed piece's trajectory fields")
        # the stored samples must be the joined trajectory that both pieces define
        t = np.asarray(self.samples["t_s"], float)
        want = self.trajectory().value(t, 0)
        err = np.abs(np.asarray(self.samples["q_rad"], float) - want)
        if err.size and err.max() > 1e-6:
            i, j = np.unravel_index(int(np.argmax(err)), err.shape)
            raise SchemaError(f"samples.q_rad[{i}][{j}]", float(self.samples["q_rad"][i][j]),
                              f"{want[i, j]:.9g}, the value of the trajectory its two pieces define "
                              f"(t = {t[i]:.4f} s): the plan was edited")

    def new_piece(self) -> dict[str, Any]:
        """The new piece as a piece dict, in its own clock (t - t0)."""
        return {"tf": self.tf - self.t0_s, "t_via": [t - self.t0_s for t in self.t_via],
                "start_positions_rad": self.switch_state["q_rad"],
                "start_velocities_rad_s": self.switch_state["qd_rad_s"],
                "start_accelerations_rad_s": self.switch_state["qdd_rad_s2"],
                "end_positions_rad": self.end_positions_rad, "via_positions_rad": self.via_positions_rad,
                "via_velocities_rad_s": self.via_velocities_rad_s}

    @cached_property
    def _joined(self) -> JoinedTrajectory:
        return JoinedTrajectory(
            piece_trajectory(self.executed), piece_trajectory(self.new_piece()), self.t0_s
        )

    def trajectory(self) -> JoinedTrajectory:  # type: ignore[override]
        """The whole motion in global time: the executed piece, then the new one."""
        return self._joined

    def parameterisation(self) -> ViaPointParameterisation:
        """The new piece's parameterisation (its own clock t - t0, start state at t0); X = ``x()``."""
        traj = self._joined.second
        return ViaPointParameterisation(traj.basis, np.array(self.switch_state["q_rad"]),
                                        np.array(self.end_positions_rad), self.kick_spec().impact_index
                                        - int(self.executed.get("dropped_via_points", 0)),
                                        start_qd=np.array(self.switch_state["qd_rad_s"]),
                                        start_qdd=np.array(self.switch_state["qdd_rad_s2"]))

    def executed_parameterisation(self) -> tuple[ViaPointParameterisation, np.ndarray]:
        """The executed piece's parameterisation and X."""
        e = self.executed
        basis = MinJerkBasis(float(e["tf"]), tuple(e["t_via"]))
        x = np.concatenate([np.r_[q, v] for q, v in zip(e["via_positions_rad"], e["via_velocities_rad_s"])])
        return ViaPointParameterisation(
            basis,
            np.array(e["start_positions_rad"]),
            np.array(e["end_positions_rad"]),
            int(e["impact_index"]),
        ), x

    def check(self, verify_step_s: float = 1e-4, model=None) -> dict[str, float]:
        """Every constraint of both pieces on a ``verify_step_s`` grid (refined maxima, exact joint
        extrema; the executed piece on [0, t0], the new one on [t0, tf]), and ``join_c2``: the largest
        jump of q, qdot, qddot at t0 (rad, rad/s, rad/s^2; 0 for a C2 join)."""
        from drakevia.model.loading import load_model
        from drakevia.planning.constraints import GridConstraints

        spec = self.kick_spec()
        model = model or load_model(spec.robot)
        report: dict[str, float] = {}
        first, x_first = self.executed_parameterisation()
        pieces = [(first, x_first, self.t0_s, 0.0),
                  (self.parameterisation(), self.x(), self.tf - self.t0_s, self.t0_s)]
        for param, x, span, offset in pieces:
            cons = GridConstraints(model, param, spec.limits, dynamics="drake")
            cons.set_clock(offset, self.tf)  # the clearance ramp on the whole motion's clock
            t = np.linspace(0.0, span, max(round(span / verify_step_s), 1) + 1)
            ver = cons.verify(x, t)
            for key, value in ver.report.items():
                report[key] = max(report.get(key, 0.0), value)
        lo, hi = model.position_limits_rad.T
        ext = self._joined.extrema(0)  # the executed piece only up to t0, exactly
        report["joint_rad"] = float(np.maximum(np.maximum(lo - ext.min, ext.max - hi), 0.0).max())
        report["join_c2"] = float(self._joined.join_gap().max())
        return {**report, **self.impact_record(model, pieces[1][0], pieces[1][1])}  # the new piece's impact


def certify_pieces(plan: JoinedKickPlan, options: Any = None, model: Any = None) -> list[tuple[str, Any]]:
    """The certificates for all t of both pieces of a re-planned motion: [(label, Certificate)].

    The executed piece is proven on the whole original motion [0, tf] (which covers [0, t0], the part
    followed); the new piece on [t0, tf] (its own clock, as ``plan.certificate``). ``options``: a
    ``drakevia.certify.CertifyOptions`` (default: feasibility = the plan's ``sip.tolerance``).
    """
    from drakevia.certify import CertifyOptions, certify, certify_plan
    from drakevia.model.loading import load_model
    from drakevia.planning.constraints import GridConstraints

    spec = plan.kick_spec()
    model = model or load_model(spec.robot)
    options = options or CertifyOptions(feasibility=spec.sip.tolerance)
    first, x_first = plan.executed_parameterisation()
    executed = certify(GridConstraints(model, first, spec.limits), x_first, options)
    cons = GridConstraints(model, plan.parameterisation(), spec.limits)
    cons.set_clock(plan.t0_s, plan.tf)  # the clearance ramp on the whole motion's clock
    new = certify_plan(plan, options, cons=cons, model=model)
    return [(f"executed piece (the original plan, followed on [0, {plan.t0_s:g}] s)", executed),
            (f"new piece [{plan.t0_s:g}, {plan.tf:g}] s (clock t - t0)", new)]
