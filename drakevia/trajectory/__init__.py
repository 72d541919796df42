"""Joint trajectories: minimum-jerk via-points, B-splines, and the parameterisation seam.

Modules: ``minjerk`` (Eq. 3 via-point trajectories), ``bspline`` (clamped B-splines),
``polynomials`` (shared helpers), ``parameterisation`` (the layout of X and its linear maps)."""
