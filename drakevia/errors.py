"""The drakevia exception family.

Every error names the offending field, the value it got and what was expected,
so that a message read in a terminal is enough to fix the input.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "DrakeviaError",
    "InputError",
    "ModelError",
    "PostureError",
    "UnreachableError",
    "PlanningError",
    "SchemaError",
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
        super().__init__(f"{field} = {_short(value)} is invalid: expected {expected}")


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


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
