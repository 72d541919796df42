# iCub (reduced model) from the example-robot-data wheel, unmodified.
name: icub
urdf: dist:example-robot-data/cmeel.prefix/share/example-robot-data/robots/icub_description/robots/icub_reduced.urdf
srdf: dist:example-robot-data/cmeel.prefix/share/example-robot-data/robots/icub_description/srdf/icub.srdf
packages:
  example-robot-data: dist:example-robot-data/cmeel.prefix/share/example-robot-data
# The URDF's l_sole / r_sole frames are on the sole, under the ankle; the foot
# reaches 0.127 m forward of it (its collision mesh): the toe is there. The chest link's z axis is
# horizontal at q = 0 (iCub's link conventions): the torso frame here is the
# chest turned so that its z axis is up, as the standing posture expects.
frames:
  r_toe: {body: r_sole, xyz: [0.127, 0.0, 0.0]}
  chest_upright: {body: chest, rpy: [-1.5707963267948966, 0.0, 0.0]}
support_sole_frame: l_sole
kicking_sole_frame: r_sole
kicking_toe_frame: r_toe
pelvis_body: root_link
torso_body: chest_upright
controlled_joints: [r_hip_pitch, r_hip_roll, r_hip_yaw, r_knee, r_ankle_pitch, r_ankle_roll, l_hip_pitch,
                    l_hip_roll, l_hip_yaw, l_knee, l_ankle_pitch, l_ankle_roll, torso_pitch]
sole_rectangles_m:
  l_sole: {x: [-0.025, 0.12], y: [-0.028, 0.028]}
  r_sole: {x: [-0.025, 0.12], y: [-0.028, 0.028]}
