"""Capability maps: sweep many kicks on Dask into a resumable SQLite store, and draw them.

``drakevia sweep sweep.yaml --store results.sqlite`` runs a sweep file;
``drakevia map results.sqlite --out DIR`` draws it; ``drakevia.sweep.load(store)``
returns its rows as a pandas DataFrame. Importing this package loads neither Dask,
pandas nor Drake.
"""

from __future__ import annotations

from drakevia._lazy import lazy_attributes

__all__ = ["RunOptions", "SweepReport", "SweepSpec", "expand", "load", "load_plan", "run_sweep", "write_maps"]

_LAZY = {"RunOptions": "engine", "SweepReport": "engine", "run_sweep": "engine", "SweepSpec": "spec",
         "expand": "cases", "load": "store", "load_plan": "store", "write_maps": "maps"}


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
