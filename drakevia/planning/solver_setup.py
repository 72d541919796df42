"""How drakevia runs SNOPT and Ipopt: their options, Ipopt's OpenMP threads, the iteration count from
the print file."""

from __future__ import annotations

import contextlib
import functools
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from drakevia.planning.spec import SolverSpec

__all__ = ["major_iterations", "openmp_threads", "solver_settings"]


def major_iterations(log: str) -> int:
    """Major iterations (SNOPT) or iterations (Ipopt) from a solver print file; 0 if absent."""
    found = re.findall(r"No\. of major iterations\s+(\d+)|Number of Iterations\.+:\s+(\d+)", log)
    return int(next(a or b for a, b in reversed(found))) if found else 0


@contextlib.contextmanager
def openmp_threads(count: int | None) -> Iterator[None]:
    """Run the block with ``count`` OpenMP threads in Drake's own libgomp (None: unchanged).

    SPRAL (Ipopt's linear solver in the pip wheel) opens an OpenMP team per
    factorization; on these small systems a second thread only adds
    synchronisation (1-b: 12.2 s with two threads, 10.3 s with one).
    """
    lib = _drake_libgomp() if count is not None else None
    if lib is None:
        yield
        return
    before = lib.omp_get_max_threads()
    lib.omp_set_num_threads(count)
    try:
        yield
    finally:
        lib.omp_set_num_threads(before)


@functools.lru_cache(maxsize=1)
def _drake_libgomp() -> Any:
    """The libgomp bundled with the drake wheel, or None (another build of Drake)."""
    import ctypes

    import pydrake

    found = sorted(Path(pydrake.__file__).parent.parent.glob("drake.libs/libgomp*.so*"))
    try:
        return ctypes.CDLL(str(found[0])) if found else None
    except OSError:
        return None


def solver_settings(solver: SolverSpec, feasibility: float) -> dict[str, Any]:
    """Drakevia's options for the solver, overridden by ``solver.options``."""
    if solver.name == "snopt":
        settings: dict[str, Any] = {
            "Major feasibility tolerance": feasibility, "Major optimality tolerance": 1e-7,
            "Minor feasibility tolerance": feasibility,
            "Major iterations limit": solver.max_iterations, "Iterations limit": 100000}
    else:
        # Drake gives Ipopt no Hessian, so it builds a quasi-Newton one: SR1 follows
        # the indefinite curvature of this problem in far fewer iterations than the
        # default L-BFGS (1-a: 130-500 iterations per round -> 25-140). The KKT systems
        # are tiny (26 columns) with dense rows; SPRAL's METIS ordering without
        # matching scaling or node amalgamation factors them 5-10x faster.
        settings = {"tol": 1e-8, "constr_viol_tol": feasibility, "max_iter": solver.max_iterations,
                    "print_level": 0, "limited_memory_update_type": "sr1",
                    "spral_order": "metis", "spral_scaling": "none", "spral_nemin": 1}
        if solver.time_limit_s is not None:
            settings["max_wall_time"] = float(solver.time_limit_s)
    settings.update(solver.options)
    return settings
