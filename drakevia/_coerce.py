"""Type checks and careful coercion of values read from user files, at the boundary.

Every function takes the field's dotted name first, so that a refusal names it:
``number("sip.verify_step_s", "1e-3", 1e-5, 1.0)`` returns ``0.001`` (PyYAML reads
``1e-3`` as a string, and users write it), while ``number("tf_s", [1])`` raises
``InputError("tf_s", [1], "a number")``. Booleans are never numbers, and a number is
never a boolean: ``True`` for a step or ``1`` for a switch is a typo, not a request.
"""

from __future__ import annotations

import difflib
import math
import sys
from collections.abc import Callable, Iterable
from typing import Any

from drakevia.errors import InputError

__all__ = ["boolean", "choice", "did_you_mean", "has_control", "integer", "mapping", "number", "numbers",
           "option_value", "optional", "set_field", "text", "type_name", "unknown_field"]

_TRUE, _FALSE = ("true", "yes", "on"), ("false", "no", "off")


def _interval(lo: float, hi: float, open_lo: bool, open_hi: bool) -> str:
    return f"{'(' if open_lo else '['}{lo:g}, {hi:g}{')' if open_hi else ']'}"


def number(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf, *,
           open_lo: bool = False, open_hi: bool = False, unit: str = "",
           error: type[InputError] = InputError) -> float:
    """A finite float in the interval; ints and numeric strings (``"1e-3"``) are accepted."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise error(name, value, f"a number{' in ' + unit if unit else ''}")
    try:
        x = float(value.strip()) if isinstance(value, str) else float(value)
    except (ValueError, OverflowError):
        raise error(name, value, f"a number{' in ' + unit if unit else ''}") from None
    if x != 0.0 and abs(x) < sys.float_info.min:  # subnormal: no unit makes 1e-320 a quantity
        raise error(name, value, f"a number of at least {sys.float_info.min:.1e} in size, or 0 (a subnormal "
                    "float carries a few bits of precision)")
    ok = (math.isfinite(x) and (x > lo if open_lo else x >= lo) and (x < hi if open_hi else x <= hi))
    if not ok:
        where = "" if (lo, hi) == (-math.inf, math.inf) else " in " + _interval(lo, hi, open_lo, open_hi)
        raise error(name, value, f"a finite number{where}{' ' + unit if unit else ''}")
    return x


def integer(name: str, value: Any, lo: int = -(2**62), hi: int = 2**62, *,
            error: type[InputError] = InputError) -> int:
    """A whole number in [lo, hi]; ``3``, ``3.0`` and ``"3"`` are accepted, ``3.5`` and ``True`` are not."""
    expected = f"a whole number in [{lo}, {hi}]"
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise error(name, value, expected)
    if isinstance(value, int):
        k = value
    else:
        try:
            x = float(value.strip()) if isinstance(value, str) else float(value)
        except (ValueError, OverflowError):
            raise error(name, value, expected) from None
        if not (math.isfinite(x) and x == int(x)):
            raise error(name, value, expected)
        k = int(x)
    if not lo <= k <= hi:
        raise error(name, value, expected)
    return k


def boolean(name: str, value: Any, *, error: type[InputError] = InputError) -> bool:
    """True or False; the strings true/false, yes/no, on/off (any case) are accepted."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in _TRUE + _FALSE:
        return value.strip().lower() in _TRUE
    raise error(name, value, "true or false")


def choice(name: str, value: Any, options: tuple[str, ...], *, error: type[InputError] = InputError) -> str:
    """One of ``options`` (exact, case-sensitive strings)."""
    if not isinstance(value, str) or value not in options:
        raise error(name, value, "one of " + ", ".join(repr(o) for o in options))
    return value


def has_control(value: str) -> bool:
    """Whether ``value`` holds a control character (a newline, a tab, an escape, DEL): in a name or a
    path it would split the one-line messages and reports that show it."""
    return any(ord(c) < 32 or ord(c) == 127 for c in value)


def text(name: str, value: Any, max_length: int = 4096, *, error: type[InputError] = InputError) -> str:
    """A non-empty string without control characters, at most ``max_length`` long."""
    if not isinstance(value, str) or not value.strip() or len(value) > max_length or has_control(value):
        raise error(name, value, f"a non-empty text of at most {max_length} printable characters")
    return value


def did_you_mean(word: Any, options: Iterable[str]) -> str:
    """`` (did you mean 'x_m'?)`` for the option nearest ``word`` (the one option it begins, else difflib's
    nearest with a ratio >= 0.6), or ``""``."""
    options, word = list(options), str(word)
    starts = [o for o in options if word and o.lower().startswith(word.lower())]
    close = starts if len(starts) == 1 else difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_field(name: str, value: Any, known: Iterable[str], *, what: str = "a known field",
                  error: type[InputError] = InputError) -> InputError:
    """The error for an unknown key ``name`` (dotted; its last part is compared with ``known``)."""
    known = sorted(known)
    hint = did_you_mean(str(name).rsplit(".", 1)[-1], known)
    return error(name, value, f"{what}{hint}: " + ", ".join(known))


def optional(convert: Callable[..., Any], name: str, value: Any, *args: Any, **kwargs: Any) -> Any:
    """``None`` stays ``None``; anything else goes through ``convert(name, value, ...)``."""
    return None if value is None else convert(name, value, *args, **kwargs)


def numbers(name: str, value: Any, length: int | None = None, *, min_length: int = 0,
            max_length: int = 10_000, lo: float = -math.inf, hi: float = math.inf,
            error: type[InputError] = InputError) -> tuple[float, ...]:
    """A list of finite numbers (each coerced as by ``number``), of the given length if any."""
    if not isinstance(value, (list, tuple)):
        raise error(name, value, "a list of numbers")
    if length is not None and len(value) != length:
        raise error(name, f"{len(value)} values", f"exactly {length} numbers")
    if not min_length <= len(value) <= max_length:
        raise error(name, f"{len(value)} values", f"between {min_length} and {max_length} numbers")
    return tuple(number(f"{name}[{i}]", v, lo, hi, error=error) for i, v in enumerate(value))


def mapping(name: str, value: Any, *, error: type[InputError] = InputError) -> dict[str, Any]:
    """A mapping with string keys (a YAML/JSON object)."""
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise error(name, value if not isinstance(value, dict) else type(value).__name__,
                    "a mapping of named fields")
    return value


def type_name(value: Any) -> str:
    """The YAML/JSON name of a value's type, for messages."""
    names = {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean", int: "an integer",
             float: "a number", type(None): "nothing (null or an empty document)"}
    return names.get(type(value), type(value).__name__)


def set_field(obj: Any, name: str, value: Any) -> None:
    """Store a coerced value on a frozen dataclass (in its __post_init__)."""
    object.__setattr__(obj, name, value)


def option_value(name: str, value: Any) -> int | float | str:
    """A solver option value: an int, a float or a string (a numeric string becomes a number)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise InputError(name, value, "a number or a string (the solver's option value)")
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            pass
        try:
            return number(name, value)
        except InputError:
            return text(name, value, 200)
    if isinstance(value, float) and not math.isfinite(value):
        raise InputError(name, value, "a finite number or a string (the solver's option value)")
    return value
