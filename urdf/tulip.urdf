<?xml version="1.0"?>
<!--
  TULip in the sagittal plane, thesis Table 2-1 (dimensions, masses, inertias)
  and Table 2-2 (ranges of motion).  x forward, z up, units SI.

  Chain: foot (fixed base, 0.3 kg) -> ankle_pitch -> lower_legs ->
  knee_pitch -> upper_legs -> hip_pitch -> trunk.  Both legs are lumped into
  one: masses and inertias are twice the per-leg values of Table 2-1
  (2 x 1.10 kg, 2 x 2.14 kg; inertias 2 x 0.00368 and 2 x 0.01133 kg m^2).
  Total mass 17.94 kg, total length 0.320 + 0.275 + 0.499 = 1.094 m.

  The sole lies at z = 0 with the ankle on it (Table 2-1 lists no foot
  height), so x_CoP = tau_ankle / F_z as in eq. (3-3).  Foot edges: toe
  0.138 m ahead of and heel 0.048 m behind the ankle (chapter 2-2-1).

  Joint axes are 0 -1 0 so that a positive angle tilts the segment
  backwards: the thesis's sign convention (eq. 6-8: x = -l sin(phi)).  With
  it a positive knee angle is a flexion (thigh tilting back relative to the
  shank), matching the knee range 0 to 5 pi / 6 of Table 2-2.

  CoM offsets c_i (Table 2-1) are measured from each segment's lower joint,
  i.e. its parent joint in this foot-to-trunk chain: lower legs 0.15 m above
  the ankle, upper legs 0.097 m above the knee, trunk 0.225 m above the hip.
  This is the convention the thesis's own DIPM kinematics use (eq. 7-3 and
  Table 7-1 measure c_1 from the ankle and c_2 from the hip); Table 2-1 does
  not say it, so this is a modelling choice.

  Inertias are about each segment's CoM.  Only iyy matters for planar
  motion; ixx, izz are set to physically valid values.  Velocity limits are
  not in the thesis; 10 rad/s is a generous bound.  Effort: 24 N m.

  Push point: the frame "push" on the trunk 0.365 m above the hip, where the
  disturbance rod hits (chapter 8-1-2).
-->
<robot name="tulip">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="lightblue"><color rgba="0.4 0.6 0.9 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>

  <!-- The foot: a 0.3 kg plate (the thesis neglects the foot's mass; 0.3 kg is an aluminium sole of the
       visual's size, 0.186 x 0.10 x 0.03 m, iyy of a uniform box).  The fixed-foot mode leaves its
       weight to the ground; the foot-contact mode (contact mode "foot") moves it.  Sole from heel
       (-0.048) to toe (0.138) at z = 0. -->
  <link name="foot">
    <inertial>
      <origin xyz="0.045 0 0.015" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000273" ixy="0" ixz="0" iyy="0.000887" iyz="0" izz="0.001115"/>
    </inertial>
    <visual>
      <origin xyz="0.045 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.186 0.10 0.03"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <link name="toe"/>
  <joint name="toe_fixed" type="fixed">
    <parent link="foot"/><child link="toe"/>
    <origin xyz="0.138 0 0" rpy="0 0 0"/>
  </joint>
  <link name="heel"/>
  <joint name="heel_fixed" type="fixed">
    <parent link="foot"/><child link="heel"/>
    <origin xyz="-0.048 0 0" rpy="0 0 0"/>
  </joint>

  <joint name="ankle_pitch" type="revolute">
    <parent link="foot"/><child link="lower_legs"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="24" velocity="10"/>
  </joint>

  <link name="lower_legs">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="2.20"/>
      <inertia ixx="0.00736" ixy="0" ixz="0" iyy="0.00736" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.320"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="knee_pitch" type="revolute">
    <parent link="lower_legs"/><child link="upper_legs"/>
    <origin xyz="0 0 0.320" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.6179938779914944" effort="24" velocity="10"/>
  </joint>

  <link name="upper_legs">
    <inertial>
      <origin xyz="0 0 0.097" rpy="0 0 0"/>
      <mass value="4.28"/>
      <inertia ixx="0.02266" ixy="0" ixz="0" iyy="0.02266" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.275"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>

  <joint name="hip_pitch" type="revolute">
    <parent link="upper_legs"/><child link="trunk"/>
    <origin xyz="0 0 0.275" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="24" velocity="10"/>
  </joint>

  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <mass value="11.46"/>
      <inertia ixx="0.20518" ixy="0" ixz="0" iyy="0.20518" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2495" rpy="0 0 0"/>
      <geometry><box size="0.10 0.22 0.499"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <link name="push"/>
  <joint name="push_fixed" type="fixed">
    <parent link="trunk"/><child link="push"/>
    <origin xyz="0 0 0.365" rpy="0 0 0"/>
  </joint>
</robot>
