<?xml version="1.0"?>
<!-- pcagrasp parallel-jaw two-finger gripper (our own design, MIT OR Apache-2.0).
     Frame of the palm link: origin at the flange (back of the palm), +Z = approach
     (the fingers point along +Z), +Y = closing axis (the left finger opens along +Y),
     +X = finger-pad height direction (the object's principal axis during a grasp).
     Opening = q_left + q_right: the pads touch at q = 0 and open to 2 x 0.0425 = 0.085 m.
     Pads: 20 mm tall (X) x 20 mm deep (Z) x 8 mm thick, on 8 mm stems; rubber friction is
     set by the simulator (URDF has no friction field). Masses follow the soft-contact
     pitfall of shared/notes/rapier-0.36.md: 0.1 kg per finger. -->
<robot name="pcagrasp_parallel_jaw">
  <link name="palm">
    <collision name="palm_block">
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.04 0.12 0.04"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="6.67e-4" iyy="1.33e-4" izz="6.67e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <link name="left_finger">
    <collision name="stem">
      <origin xyz="0 0.012 0.0275" rpy="0 0 0"/>
      <geometry><box size="0.02 0.008 0.055"/></geometry>
    </collision>
    <collision name="pad">
      <origin xyz="0 0.004 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.008 0.02"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.009 0.032" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="2.73e-5" iyy="2.85e-5" izz="5.5e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <link name="right_finger">
    <collision name="stem">
      <origin xyz="0 -0.012 0.0275" rpy="0 0 0"/>
      <geometry><box size="0.02 0.008 0.055"/></geometry>
    </collision>
    <collision name="pad">
      <origin xyz="0 -0.004 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.008 0.02"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.009 0.032" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="2.73e-5" iyy="2.85e-5" izz="5.5e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="left_finger_joint" type="prismatic">
    <parent link="palm"/>
    <child link="left_finger"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.0425" effort="40" velocity="0.1"/>
    <dynamics damping="0.5"/>
  </joint>

  <joint name="right_finger_joint" type="prismatic">
    <parent link="palm"/>
    <child link="right_finger"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.0425" effort="40" velocity="0.1"/>
    <mimic joint="left_finger_joint" multiplier="1" offset="0"/>
    <dynamics damping="0.5"/>
  </joint>
</robot>
