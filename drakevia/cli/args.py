"""Argument types of the command line: one-line errors, and numbers checked where they are parsed."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable
from typing import Any, NoReturn

from drakevia._coerce import did_you_mean

__all__ = ["INPUTS", "ROBOT_HELP", "Parser", "input_files", "number", "positive", "whole"]

#: The argument names (dests) that name files a command reads: no output may be written over them.
INPUTS = ("plan", "config", "original", "scene", "sweep", "robot")

ROBOT_HELP = ("a shipped robot (drakevia robots: hoap3, g1, talos, icub) or a robot config YAML "
              "(default: HOAP-3)")


class _StoreOnce(argparse._StoreAction):
    """argparse's ``store``, refusing an option given twice: argparse keeps the last value silently
    (``check --step 0.01 --step 0.02`` checked on 0.02), so one of the two was ignored unsaid."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        given = namespace.__dict__.setdefault("_given_options", {})
        if option_string is not None and self.dest in given:
            parser.error(f"argument {'/'.join(self.option_strings)}: given twice ({given[self.dest]!r}, "
                         f"then {values!r}): give it once")
        given[self.dest] = values
        super().__call__(parser, namespace, values, option_string)


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``drakevia: error: ...``, exit 2) instead of usage dumps, and
    no empty values: ``--robot ""`` or ``--from ""`` read as the option left out (HOAP-3, a plan made
    anew) where the user named something. An option that takes one value is given once (``_StoreOnce``)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.register("action", None, _StoreOnce)
        self.register("action", "store", _StoreOnce)

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        """argparse's, then refuse an option or argument given as empty text (this parser's own)."""
        parsed, extras = super().parse_known_args(args, namespace)
        for action in self._actions:
            value = getattr(parsed, action.dest, None)
            values = value if isinstance(value, list) else [value]
            if value is not action.default and any(isinstance(v, str) and not v.strip() for v in values):
                name = "/".join(action.option_strings) or action.dest
                self.error(f"argument {name}: an empty value {value!r} (give one, or leave the option out)")
        return parsed, extras

    def parse_args(self, args: Any = None, namespace: Any = None) -> Any:
        """argparse's, with an unrecognised argument pointed at the verb's ``--help`` (argparse's own
        check runs in the top-level parser, which said 'see drakevia drakevia --help')."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            verb = getattr(parsed, "command", None)
            self.exit(2, f"drakevia: error: unrecognized arguments: {' '.join(extras)} "
                         f"(see drakevia {verb + ' ' if verb else ''}--help)\n")
        return parsed

    def error(self, message: str) -> NoReturn:
        """Print ``message`` on one line with a pointer to the verb's ``--help`` and exit 2.

        Args:
            message: argparse's description of what is wrong with the command line.
        """
        wrong = re.search(r"invalid choice: '(.*?)' \(choose from (.*)\)", message)
        if wrong:  # 'plna' (did you mean 'plan'?), as for an unknown key in a spec
            message += did_you_mean(wrong[1], re.findall(r"'([^']*)'", wrong[2]))
        verb = self.prog.split(" ", 1)[1] + " " if " " in self.prog else ""  # "drakevia plan" or "drakevia"
        self.exit(2, f"drakevia: error: {message} (see drakevia {verb}--help)\n")


def input_files(args: argparse.Namespace) -> list[str]:
    """The files named by the command's input arguments (``INPUTS``), for ``drakevia._io.reading``."""
    values = (getattr(args, dest, None) for dest in INPUTS)
    return [v for v in values if isinstance(v, str) and v]


def number(lo: float, hi: float, unit: str, positive: bool = False) -> Callable[[str], float]:
    """An argparse ``type`` for a finite number in ``[lo, hi]`` (and > 0 with ``positive``).

    Args:
        lo: smallest accepted value.
        hi: largest accepted value.
        unit: unit named in the error message.
        positive: also refuse 0 (and below).

    Returns:
        A parser from text to float that raises ``argparse.ArgumentTypeError`` (a one-line
        error) on anything else.
    """
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number "
                                             f"(expected {unit} in [{lo:g}, {hi:g}])")
        if not (math.isfinite(x) and lo <= x <= hi and (x > 0 or not positive)):
            raise argparse.ArgumentTypeError(f"{text!r} is outside [{lo:g}, {hi:g}] {unit} (or not finite)")
        return x
    return parse


def positive(lo: float, hi: float, unit: str) -> Callable[[str], float]:
    """An argparse ``type`` for a finite number in ``[lo, hi]`` that is also strictly positive."""
    return number(lo, hi, unit, positive=True)


def whole(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse ``type`` for a whole number in ``[lo, hi]``.

    Args:
        lo: smallest accepted value.
        hi: largest accepted value.

    Returns:
        A parser from text to int that raises ``argparse.ArgumentTypeError`` (a one-line error)
        on anything else.
    """
    def parse(text: str) -> int:
        try:
            k = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number in [{lo}, {hi}]")
        if not lo <= k <= hi:
            raise argparse.ArgumentTypeError(f"{text!r} is outside [{lo}, {hi}]")
        return k
    return parse
