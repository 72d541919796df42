"""drakevia's optional compiled extensions (built at install by setup.py), each imported once by name.

An extension that was not built (no C compiler at install) is None here and its wrapper's caller falls
back to the numpy code of the same contract (``model.rnea_compiled``, ``certify.taylor_compiled``).
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["extension"]

_LOADED: dict[str, ModuleType | None] = {}


def extension(name: str) -> ModuleType | None:
    """The extension module ``name`` (e.g. ``drakevia.model._rnea``), or None when it was not built."""
    if name not in _LOADED:
        try:  # by name: a ``from package import _ext`` in a package's submodule reads as a cycle
            _LOADED[name] = importlib.import_module(name)
        except ImportError:
            _LOADED[name] = None
    return _LOADED[name]
