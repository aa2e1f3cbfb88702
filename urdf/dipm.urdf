<?xml version="1.0"?>
<!--
  Double Inverted Pendulum Model (DIPM) of TULip, thesis Table 7-1 / Figure 7-1.

  Planar (sagittal) model, x forward, z up, units SI.  The foot is the fixed
  base (0.3 kg; the thesis's is massless, see the foot link) and its sole lies at z = 0 with the
  ankle on the sole, so that x_CoP = tau_ankle / F_z as in eq. (3-3).

  Joint axes are 0 -1 0 so that a positive joint angle tilts the segment
  backwards, exactly the thesis's sign convention (eq. 7-3: x = -l sin(phi)).
  A positive ankle torque therefore moves the CoP forward (eq. 3-3).

  CoM offsets are measured from each segment's lower joint (the joint that
  connects it to the segment below, i.e. its parent in this foot-to-trunk
  chain), as the kinematics of eq. (7-3) do: legs 0.298 m above the ankle,
  trunk 0.250 m above the hip (Table 7-1 rounds l_i / 2 of 0.2975 and 0.2495).

  Inertias are about each segment's CoM (Table 7-1).  Only iyy matters for
  planar motion; ixx and izz are set to physically valid values.

  Velocity limits are not given in the thesis; 10 rad/s is a generous bound
  that the thesis's motions (a lunge of about 1 rad in a few tenths of a
  second) stay under.  Effort limits: 24 N m (thesis chapter 7-1).
-->
<robot name="tulip_dipm">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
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
    <parent link="foot"/><child link="legs"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="24" velocity="10"/>
  </joint>

  <!-- Body 1: both legs as one rod, l1 = 0.595 m, m1 = 6.48 kg. -->
  <link name="legs">
    <inertial>
      <origin xyz="0 0 0.298" rpy="0 0 0"/>
      <mass value="6.48"/>
      <inertia ixx="0.10186" ixy="0" ixz="0" iyy="0.10186" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.595"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="hip_pitch" type="revolute">
    <parent link="legs"/><child link="trunk"/>
    <origin xyz="0 0 0.595" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="24" velocity="10"/>
  </joint>

  <!-- Body 2: trunk rod, l2 = 0.499 m, m2 = 11.46 kg. -->
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0.250" rpy="0 0 0"/>
      <mass value="11.46"/>
      <inertia ixx="0.20518" ixy="0" ixz="0" iyy="0.20518" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2495" rpy="0 0 0"/>
      <geometry><box size="0.10 0.20 0.499"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <!-- Push point: the trunk CoM, where chapter 7 applies its disturbances. -->
  <link name="push"/>
  <joint name="push_fixed" type="fixed">
    <parent link="trunk"/><child link="push"/>
    <origin xyz="0 0 0.250" rpy="0 0 0"/>
  </joint>
</robot>
