"""The SNOPT options a spec's ``solver.options`` may set, by name and kind of value.

SNOPT reads an option as a line of text and matches its first words loosely: given
``Max iterations 5`` it read ``Maximize`` and maximised the cost (Drake issue #21551),
``Major iterations limit abc`` set the limit to 0, ``Scale option 2.5`` was taken without a
word. Drake refuses only names SNOPT cannot match at all. Here every name must be one of
SNOPT 7's documented keywords (case and spacing aside), and a whole-number or a real option
must be given a number of that kind; options that change the problem rather than its solution
(``Maximize``, ``Feasible point``, ``Objective row``) are refused: the kick's objective is the
spec's (``impact.objective``).
"""

from __future__ import annotations

from typing import Any

from drakevia import _coerce as _c
from drakevia.errors import InputError

__all__ = ["SNOPT_OPTIONS", "check_snopt_option"]

_WHOLE = ("Backup basis file", "Check frequency", "Crash option", "Debug level", "Derivative level",
          "Derivative option", "Dump file", "Expand frequency", "Factorization frequency", "Hessian flush",
          "Hessian frequency", "Hessian updates", "Insert file", "Iterations limit", "Load file",
          "Major iterations limit", "Major print level", "Minor iterations limit", "Minor print level",
          "New basis file", "New superbasics limit", "Old basis file", "Partial price", "Print frequency",
          "Proximal point method", "Punch file", "Reduced Hessian dimension", "Save frequency",
          "Scale option", "Solution file", "Start constraint check at column",
          "Start objective check at column", "Stop constraint check at column",
          "Stop objective check at column", "Summary frequency", "Superbasics limit", "Timing level",
          "Total character workspace", "Total integer workspace", "Total real workspace",
          "User character workspace", "User integer workspace", "User real workspace", "Verify level")
_REAL = ("Central difference interval", "Crash tolerance", "Difference interval", "Elastic weight",
         "Function precision", "Infinite bound", "Linesearch tolerance", "LU density tolerance",
         "LU factor tolerance", "LU singularity tolerance", "LU update tolerance",
         "Major feasibility tolerance", "Major optimality tolerance", "Major step limit",
         "Minor feasibility tolerance", "Penalty parameter", "Pivot tolerance", "Scale tolerance",
         "Time limit", "Unbounded objective value", "Unbounded step size", "Violation limit")
_TEXT = ("Derivative linesearch", "Elastic mode", "Hessian", "Hessian full memory", "Hessian limited memory",
         "LU complete pivoting", "LU partial pivoting", "LU rook pivoting", "Nonderivative linesearch",
         "Print file", "QPSolver", "Scale print", "Solution", "Sticky parameters", "Summary file",
         "Suppress options listing", "Suppress parameters", "System information")
_PROBLEM = ("Feasible point", "Maximize", "Minimize", "Objective row", "Problem type")
_INT32 = 2**31 - 1  # SNOPT's Fortran integers

#: name -> "whole", "real" or "text" (any value SNOPT itself checks).
SNOPT_OPTIONS: dict[str, str] = {**dict.fromkeys(_WHOLE, "whole"), **dict.fromkeys(_REAL, "real"),
                                 **dict.fromkeys(_TEXT, "text")}
_BY_KEY = {" ".join(n.lower().split()): n for n in SNOPT_OPTIONS}


def _key(name: Any) -> str:
    return " ".join(str(name).lower().split())


def check_snopt_option(name: str, value: Any) -> tuple[str, Any]:
    """(SNOPT's own spelling of ``name``, ``value``) for a solver option (``value`` already a number or a
    text: ``_coerce.option_value``). The spelling makes a user's ``major iterations  limit`` override
    drakevia's ``Major iterations limit`` instead of being a second, competing line.

    Raises:
        InputError: ``name`` is no SNOPT option, changes the problem, or ``value`` is not of its kind.
    """
    field = f"solver.options[{name!r}]"
    if _key(name) in map(_key, _PROBLEM):
        raise InputError(field, value, "no option that changes the problem (the kick's objective and rows "
                         "are the spec's), only how SNOPT solves it")
    canonical = _BY_KEY.get(_key(name))
    if canonical is None:
        hint = _c.did_you_mean(name, SNOPT_OPTIONS)
        raise InputError(field, value, f"an option name that SNOPT accepts{hint}: one of its documented "
                         "keywords (it matches a mistyped name loosely: 'Max iterations' read as 'Maximize')")
    kind = SNOPT_OPTIONS[canonical]
    try:
        if kind == "whole":
            return canonical, _c.integer(field, value, -_INT32, _INT32)
        if kind == "real":
            return canonical, _c.number(field, value)
    except InputError:
        raise InputError(field, value, f"{'a whole' if kind == 'whole' else 'a finite'} number: SNOPT's "
                         f"{canonical!r} takes one (given another value it reads something else, e.g. "
                         "'abc' as 0)") from None
    return canonical, value
