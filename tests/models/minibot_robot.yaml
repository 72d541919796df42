# A test robot: kicks with its LEFT foot, standing on the right one.
name: minibot
urdf: minibot.urdf
support_sole_frame: r_sole
kicking_sole_frame: l_sole
kicking_toe_frame: l_tip
pelvis_body: base
torso_body: chest
controlled_joints: [l_hip_z, l_hip_x, l_hip_y, l_knee_y, l_ankle_y, l_ankle_x,
                    r_hip_z, r_hip_x, r_hip_y, r_knee_y, r_ankle_y, r_ankle_x, trunk_pitch]
held_joint_positions_rad: {}
sole_rectangles_m:
  r_sole: {x: [-0.05, 0.09], y: [-0.04, 0.04]}
  l_sole: {x: [-0.05, 0.09], y: [-0.04, 0.04]}
standing:
  kicking_sole_position_m: [0.0, 0.10, 0.0]
  pelvis_drop_m: 0.02
clearance:
  - {name: inner_edges, kicking: [l_foot, [0.09, -0.04, -0.03]], support: [r_foot, [0.09, 0.04, -0.03]], min_gap_m: 0.005}
  - {name: knees, kicking: [l_lower_leg, [0, 0, 0]], support: [r_lower_leg, [0, 0, 0]], min_gap_m: 0.05}
