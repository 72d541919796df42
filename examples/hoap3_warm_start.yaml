# Warm starts measured: 40 HOAP-3 ground kicks, planned cold and warm-started
#   python bench/bench_sweep.py --no-scaling --warm            # cold, then warm, on 1 worker
#   drakevia sweep examples/hoap3_warm_start.yaml --store warm.sqlite --warm-start
# 10 ball distances x 4 lateral positions from 3 cm outside the kicking toe's line to on it.
# (1 cm inside it, y = -7.3 cm, a plan takes 400-700 SNOPT iterations, minutes on a shared
# machine, and fails beyond d = 6 cm: add that line for a comparison across the boundary.)
base:
  experiment: 1-a            # ground kick, tf = 1.5 s, impact at 0.8 s, ball 3.5 cm high
axes:
  ball.distance_m: {from: 0.03, to: 0.12, num: 10}
  ball.lateral_m: [-0.113, -0.103, -0.093, -0.083]   # the kicking toe's line is y = -8.3 cm
keep_samples: false
