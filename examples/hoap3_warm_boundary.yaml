# Warm starts across the feasibility boundary: HOAP-3 ground kicks on the three lines of ball
# positions where the full capability map (examples/hoap3_capability.yaml) turns infeasible.
#   python bench/bench_sweep.py --no-scaling --warm --warm-sweep examples/hoap3_warm_boundary.yaml
# y = -8.3 cm is the kicking toe's line (feasible almost everywhere), -7.3 cm is 1 cm inside it
# (feasible for some d only, cold), -6.3 cm is 2 cm inside it (infeasible everywhere, cold).
base:
  experiment: 1-a            # the paper's timing (tf = 1.5 s, impact at 0.8 s), ball 3.5 cm high
axes:
  ball.distance_m: {from: 0.03, to: 0.12, num: 10}
  ball.lateral_m: [-0.083, -0.073, -0.063]
keep_samples: false
