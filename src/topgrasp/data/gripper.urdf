<?xml version="1.0"?>
<!-- Free-floating parallel-jaw hand for topgrasp.simulate (hand frame: docs/data.md).
     The base link's frame is the hand frame: origin at the centre of the palm's front face,
     z = approach (the fingers point along +z), x = closing axis. Its inertial origin is that
     frame too, because pybullet places and reports a base by its inertial frame.
     Each finger is 1 cm (x) x 2 cm (y) x 5 cm (z, from 0 to 0.05); its prismatic joint value is
     the distance of its inner face from the hand's yz plane, 0 (closed) to 0.0425 (open:
     opening 0.085 m). Lateral friction 1.0: bullet multiplies the two bodies' frictions, so
     a contact with the hand has the object's own friction. -->
<robot name="topgrasp_gripper">
  <link name="palm">
    <contact><lateral_friction value="1.0"/></contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="2.7e-5" ixy="0" ixz="0" iyy="3.7e-4" iyz="0" izz="3.7e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.105 0.02 0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.105 0.02 0.02"/></geometry>
    </collision>
  </link>
  <link name="finger_right">
    <contact><lateral_friction value="1.0"/></contact>
    <inertial>
      <origin xyz="0.005 0 0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.2e-5" ixy="0" ixz="0" iyy="1.1e-5" iyz="0" izz="2.1e-6"/>
    </inertial>
    <visual>
      <origin xyz="0.005 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.005 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.05"/></geometry>
    </collision>
  </link>
  <link name="finger_left">
    <contact><lateral_friction value="1.0"/></contact>
    <inertial>
      <origin xyz="-0.005 0 0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.2e-5" ixy="0" ixz="0" iyy="1.1e-5" iyz="0" izz="2.1e-6"/>
    </inertial>
    <visual>
      <origin xyz="-0.005 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.005 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.05"/></geometry>
    </collision>
  </link>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_right"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.0425" effort="100" velocity="1"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_left"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.0425" effort="100" velocity="1"/>
  </joint>
</robot>
