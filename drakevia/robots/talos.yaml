# PAL Talos (reduced model) from the example-robot-data wheel, unmodified.
name: talos
urdf: dist:example-robot-data/cmeel.prefix/share/example-robot-data/robots/talos_data/robots/talos_reduced.urdf
srdf: dist:example-robot-data/cmeel.prefix/share/example-robot-data/robots/talos_data/srdf/talos.srdf
packages:
  example-robot-data: dist:example-robot-data/cmeel.prefix/share/example-robot-data
# The URDF's *_sole_link sits on the sole, 107 mm below the ankle; the toe is
# the front of the foot's collision mesh (x = 0.105, 10 mm above the sole;
# the 0.21 x 0.13 m sole rectangle ends at 0.10).
frames:
  right_toe: {body: right_sole_link, xyz: [0.105, 0.0, 0.0]}
support_sole_frame: left_sole_link
kicking_sole_frame: right_sole_link
kicking_toe_frame: right_toe
pelvis_body: base_link
torso_body: torso_2_link
# The 12 leg joints and the torso pitch (torso_2_joint, which has no
# <transmission>: its actuator comes from <limit effort>). The grippers'
# <mimic> joints are held with their parents.
controlled_joints: [leg_right_1_joint, leg_right_2_joint, leg_right_3_joint, leg_right_4_joint,
                    leg_right_5_joint, leg_right_6_joint, leg_left_1_joint, leg_left_2_joint, leg_left_3_joint,
                    leg_left_4_joint, leg_left_5_joint, leg_left_6_joint, torso_2_joint]
sole_rectangles_m:
  left_sole_link: {x: [-0.10, 0.10], y: [-0.065, 0.065]}
  right_sole_link: {x: [-0.10, 0.10], y: [-0.065, 0.065]}
