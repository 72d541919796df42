# drakevia robot config for HOAP-3. SI units (m, rad). Paths are relative to
# this file. The code reads every robot-specific name from here.
name: hoap3
urdf: hoap3.urdf
support_sole_frame: left_sole     # welded flat to the ground; origin of every result
kicking_sole_frame: right_sole
kicking_toe_frame: right_toe      # the paper's "toe" of the flying foot
pelvis_body: pelvis
torso_body: body
# The paper's 13 motors: the 12 leg joints and the waist pitch.
controlled_joints:
  - right_hip_yaw
  - right_hip_roll
  - right_hip_pitch
  - right_knee_pitch
  - right_ankle_pitch
  - right_ankle_roll
  - left_hip_yaw
  - left_hip_roll
  - left_hip_pitch
  - left_knee_pitch
  - left_ankle_pitch
  - left_ankle_roll
  - waist_pitch
# Joints not controlled in the kick are held (welded) at these angles.
held_joint_positions_rad:
  right_shoulder_pitch: 0.0
  right_shoulder_roll: 0.0
  right_shoulder_yaw: 0.0
  right_elbow_pitch: 0.0
  left_shoulder_pitch: 0.0
  left_shoulder_roll: 0.0
  left_shoulder_yaw: 0.0
  left_elbow_pitch: 0.0
  neck_yaw: 0.0
  neck_pitch: 0.0
# Sole rectangles in each sole frame (hoap3_parameters.yaml foot_sole_mm).
sole_rectangles_m:
  left_sole: {x: [-0.040, 0.068], y: [-0.0315, 0.0415]}
  right_sole: {x: [-0.040, 0.068], y: [-0.0415, 0.0315]}
standing:
  # Nominal place of the kicking sole in the support sole frame: the hips are
  # 2 x 39 mm apart, so the feet stand 78 mm apart.
  kicking_sole_position_m: [0.0, -0.078, 0.0]
  pelvis_drop_m: 0.015            # pelvis this much lower than with straight legs
  # Table 1 and 2 start from the smallest-joint-angle posture, whose pelvis leans
  # 0.13 rad (the torso is upright); true keeps the pelvis level as well.
  pelvis_upright: false
# Leg-to-leg clearance: each pair is a point on the kicking leg and a point on
# the support leg; the kicking point must stay at least min_gap_m further out
# (to the kicking side, along y) than the support point. The gaps are chosen:
# sole edges 5 mm, ankles and knees the two links' widths plus 5 mm.
clearance:
  - {name: toe_inner_edge, kicking: [right_foot, [0.068, 0.0315, -0.040]], support: [left_foot, [0.068, -0.0315, -0.040]], min_gap_m: 0.005}
  - {name: heel_inner_edge, kicking: [right_foot, [-0.040, 0.0315, -0.040]], support: [left_foot, [-0.040, -0.0315, -0.040]], min_gap_m: 0.005}
  - {name: ankles, kicking: [right_foot, [0.0, 0.0, 0.0]], support: [left_foot, [0.0, 0.0, 0.0]], min_gap_m: 0.040}
  - {name: knees, kicking: [right_shank, [0.0, 0.0, 0.0]], support: [left_shank, [0.0, 0.0, 0.0]], min_gap_m: 0.047}
