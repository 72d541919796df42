"""Progress lines for long commands: shown on a terminal, silent when piped or ``--quiet``.

The planner calls ``progress.report(...)`` once per SIP round, ``table1`` and
``compare`` once per case; nothing is printed unless a front end (the CLI)
called ``enable()``. Lines go to stderr so that stdout stays the result.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["enable", "enabled", "report"]

_stream: TextIO | None = None
_started = time.perf_counter()


def enable(on: bool | None = None, stream: TextIO | None = None) -> bool:
    """Show progress on ``stream`` (default stderr): ``on=None`` means "if it is a terminal".

    Returns whether progress is now shown.
    """
    global _stream, _started
    stream = stream or sys.stderr
    if on is None:
        try:
            on = stream.isatty()
        except (AttributeError, ValueError):
            on = False
    _stream = stream if on else None
    _started = time.perf_counter()
    return _stream is not None


def enabled() -> bool:
    """Whether progress lines are shown."""
    return _stream is not None


def report(message: str) -> None:
    """One progress line (prefixed by the elapsed time), if progress is shown."""
    if _stream is None:
        return
    try:
        _stream.write(f"[{time.perf_counter() - _started:6.1f} s] {message}\n")
        _stream.flush()
    except (OSError, ValueError):  # a closed terminal must not stop the work
        pass
