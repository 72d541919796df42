"""Closed-loop contact simulation of a plan in Drake, with ball, goal and obstacle.

Modules: ``scene`` (SceneSpec), ``settings`` (SimSettings), ``diagram`` (the Drake diagram),
``contacts`` (contact accounting, effective mass), ``run`` (simulate), ``report`` (SimulationReport)."""
