"""The drakevia exception family.

Every error names the offending field, the value it got and what was expected,
so that a message read in a terminal is enough to fix the input.
"""

from __future__ import annotations

import os
from typing import Any

__all__ = [
    "DrakeviaError",
    "InputError",
    "ModelError",
    "PostureError",
    "UnreachableError",
    "PlanningError",
    "SchemaError",
    "short_repr",
]


class DrakeviaError(Exception):
    """Base class of every error raised on purpose by drakevia."""


class InputError(DrakeviaError, ValueError):
    """A user-supplied value is malformed or out of range.

    Args:
        field: Name of the offending field, e.g. ``"via_times_s[1]"``.
        value: The value received.
        expected: What would have been accepted, e.g. ``"a time in (0, 1.5) s"``.
    """

    def __init__(self, field: str, value: Any, expected: str) -> None:
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{field} = {short_repr(value)} is invalid: expected {expected}")


class SchemaError(InputError):
    """A saved file (plan, config) does not follow the expected schema."""


class ModelError(DrakeviaError):
    """A robot model or robot config cannot be loaded or is inconsistent."""


class PostureError(DrakeviaError):
    """The standing posture (or another posture problem) has no solution."""


class UnreachableError(DrakeviaError):
    """A task target lies outside what the robot can reach."""


class PlanningError(DrakeviaError):
    """The optimizer did not return a motion meeting every constraint.

    Attributes:
        violations: Largest violation per constraint family, in its unit.
        details: Human-readable lines (family, size, time) for the worst points.
    """

    def __init__(self, message: str, violations: dict[str, float] | None = None,
                 details: list[str] | None = None) -> None:
        self.violations = dict(violations or {})
        self.details = list(details or [])
        text = message
        if self.details:
            text += "\n" + "\n".join("  " + line for line in self.details)
        super().__init__(text)


class _Full(Exception):
    """The message's budget of characters is spent."""


def _plain(value: Any) -> Any:
    """A numpy scalar as the Python number it holds (``0.1``, not ``np.float64(0.1)``)."""
    if type(value).__module__ == "numpy" and getattr(value, "ndim", None) == 0 and hasattr(value, "item"):
        return value.item()
    return value


def _path_text(value: Any) -> str | None:
    """The text of a path (an ``os.PathLike``: ``pathlib.Path`` and the like), or None for any other value."""
    if not isinstance(value, os.PathLike):
        return None
    try:
        text = os.fspath(value)
    except Exception:  # a broken __fspath__: shown as any other value
        return None
    return os.fsdecode(text) if isinstance(text, (str, bytes)) else None


def _tail_repr(text: str, limit: int) -> str:
    """``repr(text)`` cut at its head to ``limit`` characters (``'...dir/plan.json'``): a path's
    last characters, its file name whole when that fits, are the part a reader needs. Only the
    shown tail is repr'd, so a huge text costs no more than a short one."""
    if len(text) + 2 <= limit and len(shown := repr(text)) <= limit:
        return shown
    n = max(limit - 5, 1)  # "'..." and the closing quote; each character shows as one or more
    shown = repr(text[-n:])
    while len(shown) + 3 > limit and n > 1:  # escapes (\\, \x1b) take more than one character each
        n = max(1, n - (len(shown) + 3 - limit))
        shown = repr(text[-n:])
    return shown[0] + "..." + shown[1:]


def short_repr(value: Any, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters, built only as far as it is shown: a value read
    from a file may be a YAML alias bomb (9 aliases of 9 aliases ... nine deep: 10^8 leaves in a
    few hundred bytes, whose full repr took 55 s and gigabytes) or a recursive list.

    A path (``pathlib.Path`` or another ``os.PathLike``) shows as its text, and a long one is cut
    at its head instead (``'...pytest-0/out/1-a.json'``): a deep folder's tail ends in the file name
    the message is about. Callers that hold a path as a string pass it as a ``Path``."""
    path = _path_text(_plain(value))
    if path is not None:
        return _tail_repr(path, limit)
    parts: list[str] = []
    size = 0

    def emit(text: str) -> None:
        nonlocal size
        parts.append(text)
        size += len(text)
        if size > limit:
            raise _Full

    def walk(x: Any) -> None:
        x = _plain(x)
        if isinstance(x, dict):
            emit("{")
            for i, (k, v) in enumerate(x.items()):
                emit(", " if i else "")
                walk(k)
                emit(": ")
                walk(v)
            emit("}")
        elif type(x) in (list, tuple) or (type(x) in (set, frozenset) and x):
            ends = "[]" if type(x) is list else "()" if type(x) is tuple else "{}"
            emit(ends[0])
            for i, item in enumerate(x):
                emit(", " if i else "")
                walk(item)
            emit(("," if type(x) is tuple and len(x) == 1 else "") + ends[1])
        else:
            emit(repr(x))

    try:
        walk(value)
    except _Full:
        pass
    text = "".join(parts)
    return text if size <= limit else text[: limit - 3] + "..."
