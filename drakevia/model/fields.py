"""Typed readers for hand-written config documents: each raises one ``InputError`` line naming
the field, the value and what was expected (never a TypeError or KeyError from deep inside)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from drakevia._coerce import has_control
from drakevia.errors import InputError

__all__ = ["mapping", "number", "string", "string_list", "vector"]


def mapping(field: str, value: Any, *, allow_none: bool = True) -> dict[str, Any]:
    """``value`` as a dict with string keys (None or absent: empty, when allowed)."""
    if value is None and allow_none:
        return {}
    if not isinstance(value, Mapping):
        raise InputError(field, value, "a mapping of names to values")
    for key in value:
        if not isinstance(key, str) or not key:
            raise InputError(f"{field} key", key, "a non-empty string")
    return dict(value)


def string(field: str, value: Any) -> str:
    """A non-empty string without control characters (numbers, lists and None are refused, not
    converted): a name with a newline split every message and line of output that shows it."""
    if not isinstance(value, str) or not value.strip() or has_control(value):
        raise InputError(field, value, "a non-empty string without control characters")
    return value


def number(field: str, value: Any, lo: float = -math.inf, hi: float = math.inf, *,
           open_lo: bool = False, unit: str = "") -> float:
    """A finite real number in [lo, hi] (or (lo, hi] with ``open_lo``); bools and strings are refused."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(field, value, f"a number{' in ' + unit if unit else ''}")
    out = float(value)
    if not math.isfinite(out) or out > hi or out < lo or (open_lo and out == lo):
        left = "(" if open_lo else "["
        raise InputError(
            field, value, f"a finite number in {left}{lo:g}, {hi:g}]{' ' + unit if unit else ''}"
        )
    return out


def vector(field: str, value: Any, size: int, unit: str = "") -> tuple[float, ...]:
    """A list of ``size`` finite numbers."""
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise InputError(field, value, f"a list of {size} numbers{' in ' + unit if unit else ''}")
    return tuple(number(f"{field}[{i}]", v, unit=unit) for i, v in enumerate(value))


def string_list(field: str, value: Any, *, non_empty: bool = True) -> tuple[str, ...]:
    """A list of distinct non-empty strings."""
    if value is None and not non_empty:
        return ()
    if not isinstance(value, (list, tuple)) or (non_empty and not value):
        raise InputError(field, value, "a non-empty list of names" if non_empty else "a list of names")
    names = tuple(string(f"{field}[{i}]", v) for i, v in enumerate(value))
    seen: set[str] = set()
    for i, name in enumerate(names):
        if name in seen:
            raise InputError(f"{field}[{i}]", name, "a name not already in the list")
        seen.add(name)
    return names
