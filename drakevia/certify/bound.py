"""Branch and bound over [0, tf]: prove every constraint row of a plan for all t.

``certify(cons, x)`` partitions [0, tf] into intervals inside the trajectory's
polynomial segments, encloses every row over every interval at once
(drakevia.certify.enclosure), samples every row at the midpoints, and subdivides
only the intervals that still matter for some row: those whose upper bound of the
signed slack is above zero while no sample violates the row (not yet proven), or
more than ``tolerance`` of the row's scale above the best sample (not yet tight).
The other intervals retire with their bound, which is final. The bound of a row is
the maximum over the leaves' enclosures, so it is sound whatever the budget.
"""

from __future__ import annotations

import itertools
import time
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia.certify.enclosure import RowEnclosures, dynamics_columns, enclose_rows, relief_breaks
from drakevia.certify.result import Certificate, FamilyBound
from drakevia.errors import InputError
from drakevia.model.tree_points import point_nodes
from drakevia.planning.diagnosis import FAMILY_UNITS
from drakevia.planning.velocity_limits import velocity_family  # limits.joint_velocity: exact extrema

if TYPE_CHECKING:
    from collections.abc import Callable

    from drakevia.model.humanoid import HumanoidModel
    from drakevia.planning.constraints import GridConstraints
    from drakevia.planning.problem import Problem
    from drakevia.planning.results import KickPlan

__all__ = ["CertifyOptions", "certify", "certify_plan", "problem_certifier"]

UNITS = {f: FAMILY_UNITS[f] for f in ("joint_rad", "torque_nm", "zmp_m", "normal_force_n", "foot_height_m",
                                     "leg_clearance_m", "ball_distance_m", "torsion_m")}  # enclosed, in order


#: Families this certificate has no enclosure for: they would be reported NOT PROVEN, and a plan that
#: has them would stand on the sampled verification alone (noted; planning/build.py). None: the
#: foot-ball distance (drakevia.certify.ball) and the support foot's torsion (certify.enclosure) are
#: enclosed like every other row, so an unproven one blocks success.
SAMPLED_ONLY_FAMILIES: tuple[str, ...] = ()

@dataclass(frozen=True)
class CertifyOptions:
    """Parameters of the search.

    Attributes:
        degree: degree in t of the Taylor models (1, 2 or 3; 3 needs about half the intervals of 2
            at ~1.5x the cost of each: 25-30% less time on the Table 1/2 plans).
        initial_intervals: intervals of the first pass over [0, tf] (split at the via times).
        split: pieces each refined interval is cut into, at least; more when few are refined, so
            that a pass encloses about ``batch`` intervals (a pass costs a fixed ~7 ms CPU).
        batch: intervals per pass aimed at when splitting.
        tolerance: refine until each row's bound is within this fraction of its scale
            (limit span, or |limit| for a one-sided row) of its best sample.
        feasibility: a row is proven when its bound is at most this (in the row's unit): the
            plan's own success tolerance (``SipSpec.tolerance``, 1e-6); 0 proves the exact limits.
        max_rounds: enclosure passes at most.
        max_intervals: intervals enclosed in one pass at most (the search stops before).
    """

    degree: int = 3
    initial_intervals: int = 40
    split: int = 4
    batch: int = 40
    tolerance: float = 5e-3
    feasibility: float = 1e-6
    max_rounds: int = 12
    max_intervals: int = 4096

    def __post_init__(self) -> None:
        checks = (("degree", self.degree in (1, 2, 3), "1, 2 or 3"),
                  ("initial_intervals", int(self.initial_intervals) >= 1, "an integer >= 1"),
                  ("split", int(self.split) >= 2, "an integer >= 2"),
                  ("batch", int(self.batch) >= 1, "an integer >= 1"),
                  ("tolerance", 0 < float(self.tolerance) < 1, "a fraction in (0, 1)"),
                  ("feasibility", 0 <= float(self.feasibility) < 1,
                   "a tolerance in [0, 1) in each row's unit"),
                  ("max_rounds", int(self.max_rounds) >= 1, "an integer >= 1"),
                  ("max_intervals", int(self.max_intervals) >= 1, "an integer >= 1"))
        for name, ok, expected in checks:
            if not ok:
                raise InputError(f"certify.{name}", getattr(self, name), expected)


def _rows(cons: GridConstraints) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str], list[str]]:
    """lb, ub, scale, family and name of every row: joints first, then cons' rows."""
    lim = np.asarray(cons.model.position_limits_rad, dtype=float)
    lb = np.concatenate([lim[:, 0], cons.lb])
    ub = np.concatenate([lim[:, 1], cons.ub])
    scale = np.concatenate([lim[:, 1] - lim[:, 0], cons.row_scale])
    fams = ["joint_rad"] * len(lim) + list(cons.row_family)
    names = [f"joint {j}" for j in cons.model.joint_names] + list(cons.row_names)
    return lb, ub, scale, fams, names


_POINTS: weakref.WeakKeyDictionary[Any, tuple[tuple, tuple[np.ndarray, np.ndarray]]] = (
    weakref.WeakKeyDictionary())


def _point_groups(cons: GridConstraints, bd: Any) -> tuple[np.ndarray, np.ndarray]:
    """The tree body and local position of each of ``cons``' point rows (read once per constraint set,
    ~0.5 ms of Drake frame look-ups; read again if its point list changed)."""
    key = tuple((name, np.asarray(p, dtype=float).tobytes()) for name, p in cons._points)
    found = _POINTS.get(cons)
    if found is None or found[0] != key:
        found = _POINTS[cons] = (key, point_nodes(bd.tree, cons._points))
    return found[1]


def _initial(breaks: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """About ``count`` equal intervals over [0, tf], none straddling a break."""
    lo, hi, step = [], [], breaks[-1] / count
    for a, b in itertools.pairwise(breaks):
        e = np.linspace(a, b, max(1, int(np.ceil((b - a) / step - 1e-9))) + 1)
        e[-1] = b
        lo.append(e[:-1])
        hi.append(e[1:])
    return np.concatenate(lo), np.concatenate(hi)


def _slack_upper(lo: np.ndarray, hi: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """(K, R) upper bound of max(lb - g, g - ub) from enclosures [lo, hi] (inf-safe)."""
    with np.errstate(invalid="ignore"):  # inf - inf of a one-sided row's open side: masked just below
        below = np.where(np.isfinite(lb), lb - lo, -np.inf)
        above = np.where(np.isfinite(ub), hi - ub, -np.inf)
    return np.nan_to_num(np.maximum(below, above), nan=np.inf)


def _pad_unenclosed(enc: Any, count: int, missing: int) -> None:
    """Append ``missing`` unbounded rows (no enclosure) to the enclosures of ``count`` intervals."""
    inf = np.full((count, missing), np.inf)
    enc.lo, enc.hi = np.hstack([enc.lo, -inf]), np.hstack([enc.hi, inf])
    enc.reach_lo, enc.reach_hi = np.hstack([enc.reach_lo, inf]), np.hstack([enc.reach_hi, -inf])


def _enclose(cons: GridConstraints, bd: Any, points: tuple[np.ndarray, np.ndarray], seg_coef: np.ndarray,
             t_lo: np.ndarray, t_hi: np.ndarray, degree: int, dyn: np.ndarray) -> RowEnclosures:
    """The enclosures of every interval, with the Newton-Euler pass only over those where ``dyn``."""
    if dyn.all() or not dyn.any():
        return enclose_rows(cons, bd, points, seg_coef, t_lo, t_hi, degree, dynamics=bool(dyn.any()))
    full = enclose_rows(cons, bd, points, seg_coef, t_lo[dyn], t_hi[dyn], degree)
    kin = enclose_rows(cons, bd, points, seg_coef, t_lo[~dyn], t_hi[~dyn], degree, dynamics=False)
    return RowEnclosures.merged(dyn, full, kin)


def _pass_slacks(cons: GridConstraints, enc: RowEnclosures, lb: np.ndarray, ub: np.ndarray,
                 inherited: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """One pass's (K, R) upper bounds of the slack (kept below the parents' ``inherited``), the (R,)
    largest slack provably reached (the enclosures' inner side), and how many rows had no enclosure
    (padded as unbounded)."""
    missing = len(cons.lb) - enc.lo.shape[1]
    if missing > 0:
        _pad_unenclosed(enc, len(inherited), missing)
    su = np.minimum(_slack_upper(np.hstack([enc.q_lo, enc.lo]), np.hstack([enc.q_hi, enc.hi]), lb, ub),
                    inherited)
    reach = _slack_upper(np.hstack([enc.q_reach_lo, enc.reach_lo]),
                         np.hstack([enc.q_reach_hi, enc.reach_hi]), lb, ub)
    return su, np.where(np.isfinite(reach), reach, -np.inf).max(axis=0), missing


def _subdivide(t_lo: np.ndarray, t_hi: np.ndarray, pieces: int) -> tuple[np.ndarray, np.ndarray]:
    """Every interval [t_lo, t_hi] cut into ``pieces`` equal parts (the ends kept exactly)."""
    frac = np.linspace(0.0, 1.0, pieces + 1)
    edges = t_lo[:, None] + (t_hi - t_lo)[:, None] * frac[None]
    edges[:, -1] = t_hi
    return edges[:, :-1].ravel(), edges[:, 1:].ravel()


def _family_bounds(order: list[str], fam_arr: np.ndarray, bound: np.ndarray, best: np.ndarray,
                   names: list[str], used: dict[str, int], feasibility: float) -> list[FamilyBound]:
    """Each family's proof: its worst row's bound, the best reached value, the intervals used."""
    families = []
    for f in order:
        cols = np.flatnonzero(fam_arr == f)
        k = cols[int(np.argmax(bound[cols]))]
        b = min(float(bound[k]), float(np.finfo(float).max))  # no enclosure: the largest float (JSON)
        families.append(FamilyBound(family=f, unit=UNITS[f], bound=b, sampled=float(best[cols].max()),
                                    worst_row=names[k], intervals=used[f], proven=bool(b <= feasibility)))
    return families


def certify(cons: GridConstraints, x: np.ndarray, options: CertifyOptions | None = None) -> Certificate:
    """Prove (or fail to prove) every limit of ``cons`` for all t in [0, tf] along parameters ``x``.

    Args:
        cons: the plan's GridConstraints (drakevia.planning.constraints).
        x: the full parameter vector X.
        options: search parameters (CertifyOptions()).

    Returns:
        A Certificate: per family the proven upper bound of the signed slack, the best sample, the
        intervals used and whether it is proven; the midpoints of the intervals left unproven.
    """
    from drakevia.model.batch_dynamics import BatchDynamics

    opt, wall, x = options or CertifyOptions(), time.perf_counter(), np.asarray(x, dtype=float)
    if x.shape != (cons.n_x,) or not np.all(np.isfinite(x)):
        raise InputError("x", f"array of shape {x.shape}", f"{cons.n_x} finite parameters")
    bd = BatchDynamics.of(cons.model)  # the model's tree is read once per model
    points = _point_groups(cons, bd)
    seg_coef = cons.trajectory(x)._segment_coefficients  # type: ignore[attr-defined]
    lb, ub, scale, fams, names = _rows(cons)
    fam_arr, order, fams_order = np.array(fams), [f for f in UNITS if f in fams], sorted(set(fams))
    fam_idx = np.array([fams_order.index(f) for f in fams])  # row -> its family's place in fams_order
    breaks = np.union1d(cons.param.basis.breaks, relief_breaks(cons))  # type: ignore[attr-defined]
    t_lo, t_hi = _initial(breaks, opt.initial_intervals)
    # per row (unit): a value of the slack that is provably reached; the bound over retired leaves
    best, retired = np.full(len(lb), -np.inf), np.full(len(lb), -np.inf)
    used = {f: len(t_lo) for f in order}
    leaves, rounds, notes, failed = 0, 0, [], []
    su = np.zeros((0, len(lb)))
    # dynamics rows (su columns); per interval: whether its dynamics rows need a new bound, and the
    # bound of every row inherited from its parent interval (also valid on the child: a subset)
    dyn_cols = len(lb) - len(cons.lb) + dynamics_columns(cons)
    dyn, inherited = np.ones(len(t_lo), bool), np.full((len(t_lo), len(lb)), np.inf)
    while True:
        rounds += 1
        enc = _enclose(cons, bd, points, seg_coef, t_lo, t_hi, opt.degree, dyn)
        su, reached, missing = _pass_slacks(cons, enc, lb, ub, inherited)
        if missing > 0 and rounds == 1:  # rows this certificate has no enclosure for: never proven
            notes.append(f"no enclosure for {sorted(set(fams[-missing:]))} (rows added after the "
                         f"certificate's families): not proven")
        mid = 0.5 * (t_lo + t_hi)
        best = np.maximum(best, reached)
        feas = opt.feasibility
        # tight: only what could hold a family's bound must come within tolerance of the family's
        # best reached value (a row far below its family's maximum needs no tighter bound)
        fam_best = np.array([best[fam_arr == f].max() for f in fams_order])[fam_idx]
        known = np.arange(len(lb)) < len(lb) - max(missing, 0)  # rows with an enclosure
        need = ((su > fam_best + opt.tolerance * scale) | ((su > feas) & (best <= feas))) & known
        flag = need.any(axis=1)
        done = ~flag
        if done.any():
            retired = np.maximum(retired, su[done].max(axis=0))
            bad = done & (su[:, known] > opt.feasibility).any(axis=1)
            failed += list(mid[bad])
        leaves += int(done.sum())
        t_lo, t_hi, su = t_lo[flag], t_hi[flag], su[flag]
        if not flag.any():
            break
        if rounds >= opt.max_rounds or flag.sum() * opt.split > opt.max_intervals:
            notes.append(f"search budget reached with {int(flag.sum())} intervals still open "
                         f"(rounds {rounds}, max_intervals {opt.max_intervals}); their bounds stand")
            break
        pieces = int(np.clip(np.ceil(opt.batch / flag.sum()), opt.split, 32))
        for f in order:
            used[f] += (pieces - 1) * int(need[flag][:, fam_arr == f].any(axis=1).sum())
        t_lo, t_hi = _subdivide(t_lo, t_hi, pieces)
        # children of intervals whose dynamics rows were already final skip the Newton-Euler pass
        dyn = np.repeat(need[flag][:, dyn_cols].any(axis=1), pieces)
        inherited = np.repeat(su, pieces, axis=0)
    leaves += len(t_lo)
    bound = np.maximum(retired, su.max(axis=0) if len(su) else -np.inf)
    unproven = (su[:, known] > opt.feasibility).any(axis=1) if len(su) else np.zeros(0, bool)
    failed += list(0.5 * (t_lo + t_hi)[unproven])
    families = _family_bounds(order, fam_arr, bound, best, names, used, feas) + velocity_family(cons, x, feas)
    return Certificate(families=tuple(families), proven=all(f.proven for f in families),
                       feasibility=opt.feasibility, intervals=leaves,
                       rounds=rounds, degree=opt.degree, wall_s=time.perf_counter() - wall,
                       failed_t_s=tuple(sorted(float(t) for t in failed)), notes=tuple(notes))


def certify_plan(plan: KickPlan, options: CertifyOptions | None = None,
                 cons: GridConstraints | None = None, model: HumanoidModel | None = None) -> Certificate:
    """The certificate of a KickPlan: its rows are rebuilt from its spec and parameterisation unless given.

    Args:
        plan: a planned or loaded KickPlan.
        options: search parameters (default: ``feasibility`` = the plan's ``sip.tolerance``).
        cons: the plan's GridConstraints, when at hand.
        model: the robot (default: the spec's, loaded).
    """
    spec = plan.kick_spec()
    if cons is None:
        from drakevia.model.loading import load_model
        from drakevia.planning.constraints import GridConstraints as _Grid

        cons = _Grid(model or load_model(spec.robot), plan.parameterisation(), spec.limits)
    if options is None:
        options = CertifyOptions(feasibility=spec.sip.tolerance)
    return certify(cons, plan.x(), options)


def problem_certifier(problem: Problem, options: CertifyOptions | None = None
                      ) -> Callable[[np.ndarray], Certificate] | None:
    """The function X -> certificate of a planning problem.

    None unless the problem is parameterised by via-points: the certificate reads the exact
    piecewise quintics of ``ViaPointParameterisation``.
    """
    from drakevia.trajectory.parameterisation import ViaPointParameterisation

    if not isinstance(problem.param, ViaPointParameterisation):
        return None
    opt = options or CertifyOptions(feasibility=problem.spec.sip.tolerance)
    cons = problem.cons
    return lambda x: certify(cons, x, opt)
