<?xml version="1.0"?>
<!-- Representative 2-link planar arm: both axes along y, links along +x in the zero pose,
     motion in the vertical x-z plane (gravity -z). Rotor of joint 2 lumped into link1.
     Drivetrains: planar2.yaml. -->
<robot name="planar2">
  <link name="base">
    <!-- solid box m=1.0 kg 0.1x0.1x0.1 m; mount incl. rotor/gear of j1 -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00166667" ixy="0" ixz="0" iyy="0.00166667" iyz="0" izz="0.00166667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.1"/></geometry>
    </visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="40" velocity="3.33333"/>
  </joint>
  <link name="link1">
    <!-- solid box m=2.0 kg 0.5x0.06x0.06 m; upper link incl. rotor/gear of j2 -->
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0422667" iyz="0" izz="0.0422667"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.06 0.06"/></geometry>
    </visual>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="20" velocity="4"/>
  </joint>
  <link name="link2">
    <!-- solid box m=1.2 kg 0.5x0.05x0.05 m; lower link -->
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.02525" iyz="0" izz="0.02525"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.05 0.05"/></geometry>
    </visual>
  </link>
</robot>
