"""Numerical solvers of drakevia's own: a dense QP (``dense_qp``) and the SQP built on it (``sqp``).

Imported by module (``from drakevia.solvers.sqp import ...``); this package imports nothing heavy.
"""
