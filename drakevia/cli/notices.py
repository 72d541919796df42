"""Warnings of one command, held until its outcome is known.

A warning printed as soon as it is found comes before the error that may follow
(``ball radius 2.000 m is out of scale`` and then ``ball ... is out of reach``): two
lines where a refusal is one. ``warn`` keeps it; ``drakevia.cli.main`` prints the kept
warnings after a command that succeeds, and puts them at the end of the error line of
one that fails.
"""

from __future__ import annotations

__all__ = ["clear", "pending", "warn"]

_PENDING: list[str] = []


def warn(text: str) -> None:
    """Keep ``text`` (one line) for the end of the command."""
    _PENDING.append(" ".join(str(text).split()))


def pending() -> list[str]:
    """The warnings kept so far, oldest first."""
    return list(_PENDING)


def clear() -> None:
    """Forget the kept warnings (a new command starts)."""
    _PENDING.clear()
