"""Why a solve failed, in words: the solver's status explained, and the violations that block it,
ordered by their size over each family's tolerance."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from drakevia.planning.constraints import GridConstraints

__all__ = ["FAMILY_UNITS", "SNOPT_STATUS_SOLVERS", "TRUSTED_SNOPT_INFO", "solver_failure", "solver_info",
           "violation_items", "violation_spans"]


_SNOPT_INFO = {3: "could not reach the requested accuracy", 11: "found the linear constraints infeasible",
               12: "found the linear equalities infeasible", 13: "found no point meeting every constraint "
               "(nonlinear infeasibilities minimised)", 14: "found no point meeting every constraint "
               "(infeasibilities minimised)", 31: "reached its iteration limit", 32: "reached its major "
               "iteration limit (solver.max_iterations)", 33: "hit its superbasics limit",
               41: "could not improve the current point", 42: "met a singular basis",
               43: "could not satisfy the general constraints", 44: "met an ill-conditioned null-space basis"}
_RESULTS = {"kInfeasibleConstraints": "found no point meeting every constraint",
            "kIterationLimit": "reached its iteration limit (solver.max_iterations)",
            "kUnbounded": "found the problem unbounded", "kInfeasibleOrUnbounded": "found the problem "
            "infeasible or unbounded", "kSolverSpecificError": "stopped without converging",
            "kDualInfeasible": "found the dual infeasible"}
# SNOPT ends that leave a feasible, locally best point: trusted when every constraint verifies.
TRUSTED_SNOPT_INFO = (3, 41)
# The solvers whose status may carry SNOPT's info code (the SQP's, when SNOPT finished its solve).
SNOPT_STATUS_SOLVERS = ("snopt", "sqp")


def solver_info(status: str) -> int | None:
    """The solver's info code in a status text ("... (info 41)"), None without one."""
    found = re.search(r"\(info (-?\d+)\)", status)
    return int(found.group(1)) if found else None


def solver_failure(status: str, solver: str = "snopt") -> str | None:
    """Why the solver did not converge, from its status text; None if it converged."""
    info = solver_info(status) if solver in SNOPT_STATUS_SOLVERS else None
    if status.startswith("kSolutionFound"):  # Drake maps SNOPT's info 3 (accuracy not reached) here too
        return _SNOPT_INFO[3] if info == 3 else None
    if info is not None and info in _SNOPT_INFO:
        return _SNOPT_INFO[info]
    return _RESULTS.get(status.split(" ")[0], f"ended with {status.split(' ')[0]}")


def violation_spans(t: np.ndarray, bad: np.ndarray, limit: int = 3) -> str:
    """The time intervals where ``bad`` holds, e.g. "0.512..0.560 s, 1.202 s"."""
    idx = np.nonzero(bad)[0]
    runs = np.split(idx, np.nonzero(np.diff(idx) > 1)[0] + 1) if len(idx) else []
    parts = [f"{t[r[0]]:.3f} s" if len(r) == 1 else f"{t[r[0]]:.3f}..{t[r[-1]]:.3f} s" for r in runs[:limit]]
    return ", ".join(parts) + (f" and {len(runs) - limit} more" if len(runs) > limit else "")


FAMILY_UNITS = {"joint_rad": "rad", "torque_nm": "N m", "zmp_m": "m", "normal_force_n": "N",
                "foot_height_m": "m", "leg_clearance_m": "m", "ball_distance_m": "m", "torsion_m": "m",
                "follow_through_m": "m"}  # each constraint family's unit, as its name says


def violation_items(cons: GridConstraints, viol: np.ndarray, t: np.ndarray,
                     tol: float) -> list[tuple[float, str]]:
    """(significance, line) of every grid row violated beyond ``tol`` on the verification grid."""
    items: list[tuple[float, str]] = []
    if viol.ndim != 2 or viol.shape[0] != len(t):
        return items
    for col in range(viol.shape[1]):
        worst = float(viol[:, col].max())
        if worst <= tol:
            continue
        k = int(np.argmax(viol[:, col]))
        unit = FAMILY_UNITS.get(cons.row_family[col], "")
        line = (f"{cons.row_names[col]} exceeded by {worst:.3g} {unit} at t = {t[k]:.3f} s "
                f"(beyond tolerance on {violation_spans(t, viol[:, col] > tol)})")
        items.append((worst / tol, line))
    return items
