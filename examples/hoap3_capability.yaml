# HOAP-3 capability map: where can the robot kick from, and how hard?
#   drakevia sweep examples/hoap3_capability.yaml --store hoap3.sqlite
#   drakevia map hoap3.sqlite --out hoap3_map
# 10 ball distances x 7 lateral positions x 2 kick kinds = 140 plans, each feasible plan
# re-planned at half its impact velocity (Eq. 10): 280 cases.
base:
  experiment: 1-a            # the paper's timing (tf = 1.5 s, impact at 0.8 s), ball 3.5 cm high
axes:
  # d: ball centre ahead of the support foot's toe, 3 to 12 cm
  ball.distance_m: {from: 0.03, to: 0.12, num: 10}
  # y of the ball centre: the kicking toe stands at y = -8.3 cm (support sole frame, y left),
  # so this is -3 to +3 cm about the line of the kicking toe
  ball.lateral_m: {from: -0.113, to: -0.053, num: 7}
  # ground kick (foot flat, max V_x) or air kick (foot and contact at 45 deg, max 2 V_x V_z / g),
  # the paper's two kinds (Table 1)
  impact.kind:
    values: [ground, air]
    with: {impact.foot_angle_deg: [0, 45], impact.contact_angle_deg: [0, 45]}
replan:
  scale: [0.5]
