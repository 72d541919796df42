"""Capability maps: sweep many kicks on Dask into a resumable SQLite store, and draw them.

``drakevia sweep sweep.yaml --store results.sqlite`` runs a sweep file;
``drakevia map results.sqlite --out DIR`` draws it; ``drakevia.sweep.load(store)``
returns its rows as a pandas DataFrame. Importing this package loads neither Dask,
pandas nor Drake.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = ["RunOptions", "SweepReport", "SweepSpec", "expand", "load", "load_plan", "run_sweep", "write_maps"]

_LAZY = {"RunOptions": "engine", "SweepReport": "engine", "run_sweep": "engine", "SweepSpec": "spec",
         "expand": "cases", "load": "store", "load_plan": "store", "write_maps": "maps"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(f"drakevia.sweep.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'drakevia.sweep' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
