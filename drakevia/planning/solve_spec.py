"""How a kick's semi-infinite program is solved: the SIP grids (SipSpec) and the solver (SolverSpec).

Both are frozen dataclasses validated on construction (InputError naming the
field); they are parts of ``drakevia.planning.spec.KickSpec`` and of its YAML/JSON format.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from drakevia import _coerce as _c
from drakevia.errors import InputError
from drakevia.planning.snopt_options import check_snopt_option

__all__ = ["MAX_GRID_POINTS", "MAX_SAMPLES", "SIP_MODES", "SOLVERS", "SipSpec", "SolverSpec"]

SOLVERS = ("snopt", "sqp", "ipopt")
SIP_MODES = ("adaptive", "fixed")
MAX_SAMPLES = 200_000  # verification samples over [0, tf]; beyond this a check takes hours
MAX_GRID_POINTS = 20_000  # points of a coarse or fixed SIP grid

_set = _c.set_field


def _finite(name: str, value: Any, lo: float, hi: float, open_lo: bool = False) -> float:
    return _c.number(name, value, lo, hi, open_lo=open_lo)


def _choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    return _c.choice(name, value, options)


@dataclass(frozen=True)
class SipSpec:
    """Semi-infinite handling. Times in seconds, violations in each family's unit.

    mode: "adaptive" (coarse grid, then add the verification grid's worst
        points until the violation is within tolerance) or "fixed" (one grid).
    grid_margin: on the optimiser's grid every limit is tightened by this much
        (in each family's unit: N m, m, N, rad), so that the small moves of a
        maximum between rounds stay inside the true limit, which is what the
        verification checks.
    """

    mode: str = "adaptive"
    coarse_step_s: float = 0.05
    fixed_step_s: float = 0.005
    verify_step_s: float = 0.001
    tolerance: float = 1e-6
    max_rounds: int = 12
    grid_margin: float = 1e-4

    def __post_init__(self) -> None:
        _choice("sip.mode", self.mode, SIP_MODES)
        _set(self, "coarse_step_s", _finite("sip.coarse_step_s", self.coarse_step_s, 1e-4, 10.0))
        _set(self, "fixed_step_s", _finite("sip.fixed_step_s", self.fixed_step_s, 1e-4, 10.0))
        _set(self, "verify_step_s", _finite("sip.verify_step_s", self.verify_step_s, 1e-5, 1.0))
        _set(self, "tolerance", _finite("sip.tolerance", self.tolerance, 0.0, 1.0, open_lo=True))
        _set(self, "grid_margin", _finite("sip.grid_margin", self.grid_margin, 0.0, 1.0))
        _set(self, "max_rounds", _c.integer("sip.max_rounds", self.max_rounds, 1, 100))

    def check_against(self, tf: float) -> None:
        """Refuse grids that cannot work for a motion of ``tf`` seconds (no interior point, or so
        many points that a round never ends)."""
        for name, step, most in (("sip.coarse_step_s", self.coarse_step_s, MAX_GRID_POINTS),
                                 ("sip.fixed_step_s", self.fixed_step_s, MAX_GRID_POINTS),
                                 ("sip.verify_step_s", self.verify_step_s, MAX_SAMPLES)):
            if step > tf / 2:
                raise InputError(name, step, f"a step of at most tf_s / 2 = {tf / 2:g} s (the grid needs "
                                 "points inside the motion)")
            if tf / step > most:
                raise InputError(name, step, f"a step of at least tf_s / {most} = {tf / most:.3g} s "
                                 f"(at most {most} grid points)")


@dataclass(frozen=True)
class SolverSpec:
    """Solver choice.

    name: "snopt" (the default) or "ipopt" through Drake, or "sqp": drakevia's own dense SQP
        (``drakevia.solvers.sqp``), whose quasi-Newton model carries over from one semi-infinite
        round to the next (about 2x faster on Tables 1-2, but it can end at another local optimum:
        README, "Solvers"); a solve it cannot finish is handed to SNOPT from the same start.
    options: for SNOPT and Ipopt passed to the solver verbatim (their own names), overriding
        drakevia's defaults (for Ipopt: SR1 quasi-Newton updates, SPRAL with METIS ordering, no
        matching scaling, spral_nemin 1; rows scaled by their limit span); for the SQP
        ``optimality_tolerance`` and ``step_limit`` (``drakevia.solvers.sqp.SQP_OPTIONS``).

    time_limit_s: wall-clock budget of the whole semi-infinite loop: no new
        round starts after it (the SNOPT of the pip wheel has no time-limit
        option; Ipopt also gets it as max_wall_time per solve).
    dynamics: "fast" evaluates the grid with drakevia's vectorised Newton-Euler
        pass over all samples (BatchDynamics, checked against Drake to 1e-10 by
        the tests); "drake" calls Drake's AutoDiff inverse dynamics per sample
        (DrakeGridDynamics).
    """

    name: str = "snopt"
    max_iterations: int = 500
    time_limit_s: float | None = None
    options: dict[str, Any] = field(default_factory=dict)
    dynamics: str = "fast"

    @property
    def active_set(self) -> bool:
        """An active-set solver (the SQP, SNOPT), whose iterates stay near their warm start, unlike
        Ipopt's interior-point iterates: the SIP loop prunes far rows and scans coarsely for them."""
        return self.name != "ipopt"

    def __post_init__(self) -> None:
        _choice("solver.name", self.name, SOLVERS)
        _choice("solver.dynamics", self.dynamics, ("fast", "drake"))
        _set(self, "max_iterations", _c.integer("solver.max_iterations", self.max_iterations, 1, 100_000))
        _set(self, "time_limit_s", _c.optional(_c.number, "solver.time_limit_s", self.time_limit_s, 0.0, 1e6,
                                               open_lo=True))
        options = _c.mapping("solver.options", self.options)
        for key in options:
            _c.text(f"solver.options key {key!r}", key, 200)
        options = {k: _c.option_value(f"solver.options[{k!r}]", v) for k, v in options.items()}
        if self.name == "snopt":  # SNOPT reads a mistyped name or value loosely: planning.snopt_options
            options = dict(check_snopt_option(k, v) for k, v in options.items())
        elif self.name == "sqp":
            from drakevia.solvers.sqp import check_sqp_option

            options = dict(check_sqp_option(k, v) for k, v in options.items())
        _set(self, "options", options)
