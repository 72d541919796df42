"""Ctrl-C that survives the solvers, and solver option errors that name the option.

SNOPT and Ipopt call back into Python for every constraint evaluation; a
``KeyboardInterrupt`` raised there is caught by the C++ side and comes back as a
``RuntimeError`` (or as a failed solve). ``solver_call`` turns both back into the
``KeyboardInterrupt`` the user asked for. ``handle_sigint`` (the CLI installs it)
records that Ctrl-C was pressed, so that the record survives any wrapping.
"""

from __future__ import annotations

import re
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from drakevia.errors import InputError

__all__ = ["handle_sigint", "interrupted", "is_interrupt", "raise_if_interrupted", "solver_call"]

T = TypeVar("T")
_pressed = threading.Event()
_OPTION_ERROR = re.compile(r"Error setting (\w+) (?:\w+ )?(?:parameter|option) (.+?)=(.*)$", re.DOTALL)


def interrupted() -> bool:
    """Whether Ctrl-C was pressed while ``handle_sigint`` was active."""
    return _pressed.is_set()


def is_interrupt(exc: BaseException) -> bool:
    """Whether an exception is (or wraps) a Ctrl-C."""
    return isinstance(exc, KeyboardInterrupt) or _pressed.is_set() or "KeyboardInterrupt" in str(exc)


def raise_if_interrupted() -> None:
    if _pressed.is_set():
        raise KeyboardInterrupt


def _on_sigint(signum: int, frame: Any) -> None:
    _pressed.set()
    raise KeyboardInterrupt


@contextmanager
def handle_sigint() -> Iterator[None]:
    """Within the block, Ctrl-C raises KeyboardInterrupt as usual and is also recorded."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _pressed.clear()
    before = signal.signal(signal.SIGINT, _on_sigint)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


def solver_call(solve: Callable[..., T], *args: Any) -> T:
    """``solve(*args)`` with an interrupt inside a solver callback re-raised as KeyboardInterrupt
    and a rejected solver option raised as ``InputError("solver.options[...]")``."""
    try:
        result = solve(*args)
    except RuntimeError as exc:
        message = str(exc)
        if _pressed.is_set() or "KeyboardInterrupt" in message:
            raise KeyboardInterrupt from None
        found = _OPTION_ERROR.search(message)
        if found:
            solver, name, value = found.groups()
            raise InputError(f"solver.options[{name.strip()!r}]", value.strip().strip("'"),
                             f"an option name and value that {solver} accepts (it refused them)") from None
        raise
    raise_if_interrupted()
    return result
