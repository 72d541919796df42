"""Baselines the paper compares against: B-spline planning, the paper's SLSQP pipeline, the comparison.

Modules: ``bspline`` (the B-spline planning problem), ``slsqp``, ``compare`` (running the
comparison) and ``report`` (its rows and Markdown)."""
