# The Franka Emika Panda's hand, cut from pybullet_data's franka_panda/panda.urdf (its licence:
# pybullet_data/franka_panda/LICENSE.txt, Apache 2.0): an overlay, given after a config, e.g.
#   snakemake -j2 all --configfile config/config.yaml config/hands/panda.yaml
# The hand frame sits where the fingers' joints are, 5.84 cm along the hand link's z, turned
# so that x is the first finger's opening direction (the link's y). Opening and finger length
# as bullet's collision shapes of its meshes measure them (topgrasp.hand checks both).
gripper:
  urdf: "pybullet_data:franka_panda/panda.urdf"
  base_link: panda_hand
  finger_joints: [panda_finger_joint1, panda_finger_joint2]
  hand_frame: {xyz: [0.0, 0.0, 0.0584], rpy: [0.0, 0.0, 1.5707963267948966]}
  max_opening: 0.0775
  finger_length: 0.055
