# Unitree G1 (29 dof, rev 1.0) from the example-robot-data wheel, unmodified.
# "dist:" paths are found through the installed Python package (pip install
# 'drakevia[robots]'), wherever it lives. SI units.
name: g1
urdf: dist:example-robot-data/cmeel.prefix/share/example-robot-data/robots/g1_description/urdf/g1_29dof_rev_1_0.urdf
packages:
  example-robot-data: dist:example-robot-data/cmeel.prefix/share/example-robot-data
# The URDF has no sole or toe frames: the four contact spheres of each
# ankle-roll link (radius 5 mm, centres 30 mm below the link) give the sole
# plane 35 mm below the link, heel at x = -0.05, front contacts at x = 0.12.
# The toe (where the planned impact puts the ball) is the foot's real front:
# its mesh reaches x = 0.142 on the sole plane, 22 mm ahead of the spheres.
frames:
  left_sole: {body: left_ankle_roll_link, xyz: [0.0, 0.0, -0.035]}
  right_sole: {body: right_ankle_roll_link, xyz: [0.0, 0.0, -0.035]}
  right_toe: {body: right_ankle_roll_link, xyz: [0.142, 0.0, -0.035]}
support_sole_frame: left_sole
kicking_sole_frame: right_sole
kicking_toe_frame: right_toe
pelvis_body: pelvis
torso_body: torso_link
# As in the paper: the 12 leg joints and the waist pitch. The other 16 joints
# (waist yaw and roll, arms, wrists) are held at 0. The URDF has <limit effort>
# but no <transmission>: drakevia adds the actuators.
controlled_joints: [right_hip_pitch_joint, right_hip_roll_joint, right_hip_yaw_joint, right_knee_joint,
                    right_ankle_pitch_joint, right_ankle_roll_joint, left_hip_pitch_joint, left_hip_roll_joint,
                    left_hip_yaw_joint, left_knee_joint, left_ankle_pitch_joint, left_ankle_roll_joint,
                    waist_pitch_joint]
sole_rectangles_m:
  left_sole: {x: [-0.05, 0.12], y: [-0.025, 0.025]}
  right_sole: {x: [-0.05, 0.12], y: [-0.025, 0.025]}
