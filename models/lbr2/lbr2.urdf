<?xml version="1.0"?>
<!-- Representative 7-axis lightweight arm in the style of the DLR LBR 2 / LWR:
     consecutive axes orthogonal (z y z y z y z in the zero pose, arm stretched along +z),
     base->a2 0.31 m, a2->a4 0.40 m, a4->a6 0.39 m, a6->flange 0.078 m.
     NOT DLR's data: masses/inertias are solid cylinders (17.0 kg total incl. the
     rotors, which are lumped into the carrier link of their joint).
     Joint limits: +-170 deg (z axes), +-130 deg (y axes; wider than the real LWR's +-120 deg
     so that the paper's +2 rad step fits). effort = max joint torque [Nm],
     velocity = max motor velocity / reduction [rad/s]. Drivetrains: lbr2.yaml. -->
<robot name="lbr2">
  <link name="base">
    <!-- solid cylinder m=2.5 kg r=0.07 m h=0.11 m; base housing incl. rotor/gear of a1 -->
    <inertial>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.00558333" ixy="0" ixz="0" iyy="0.00558333" iyz="0" izz="0.006125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.11"/></geometry>
    </visual>
  </link>
  <joint name="a1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="176" velocity="4.6875"/>
  </joint>
  <link name="link1">
    <!-- solid cylinder m=2.7 kg r=0.065 m h=0.2 m; incl. rotor/gear of a2 -->
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.0118519" ixy="0" ixz="0" iyy="0.0118519" iyz="0" izz="0.00570375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
    </visual>
  </link>
  <joint name="a2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.26893" upper="2.26893" effort="176" velocity="4.6875"/>
  </joint>
  <link name="link2">
    <!-- solid cylinder m=2.7 kg r=0.065 m h=0.2 m; incl. rotor/gear of a3 -->
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.0118519" ixy="0" ixz="0" iyy="0.0118519" iyz="0" izz="0.00570375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
    </visual>
  </link>
  <joint name="a3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="100" velocity="4.6875"/>
  </joint>
  <link name="link3">
    <!-- solid cylinder m=2.4 kg r=0.065 m h=0.2 m; incl. rotor/gear of a4 -->
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.010535" ixy="0" ixz="0" iyy="0.010535" iyz="0" izz="0.00507"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
    </visual>
  </link>
  <joint name="a4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.26893" upper="2.26893" effort="100" velocity="4.6875"/>
  </joint>
  <link name="link4">
    <!-- solid cylinder m=2.4 kg r=0.06 m h=0.195 m; incl. rotor/gear of a5 -->
    <inertial>
      <origin xyz="0 0 0.0975" rpy="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.009765" ixy="0" ixz="0" iyy="0.009765" iyz="0" izz="0.00432"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.195"/></geometry>
    </visual>
  </link>
  <joint name="a5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.195" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="54" velocity="8"/>
  </joint>
  <link name="link5">
    <!-- solid cylinder m=1.9 kg r=0.055 m h=0.195 m; incl. rotor/gear of a6 -->
    <inertial>
      <origin xyz="0 0 0.0975" rpy="0 0 0"/>
      <mass value="1.9"/>
      <inertia ixx="0.0074575" ixy="0" ixz="0" iyy="0.0074575" iyz="0" izz="0.00287375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.195"/></geometry>
    </visual>
  </link>
  <joint name="a6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.195" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.26893" upper="2.26893" effort="30" velocity="9"/>
  </joint>
  <link name="link6">
    <!-- solid cylinder m=1.6 kg r=0.05 m h=0.08 m; wrist housing incl. rotor/gear of a7 -->
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00185333" ixy="0" ixz="0" iyy="0.00185333" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.08"/></geometry>
    </visual>
  </link>
  <joint name="a7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="30" velocity="9"/>
  </joint>
  <link name="link7">
    <!-- solid cylinder m=0.6 kg r=0.05 m h=0.038 m; last wrist link -->
    <inertial>
      <origin xyz="0 0 0.019" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0004472" ixy="0" ixz="0" iyy="0.0004472" iyz="0" izz="0.00075"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.019" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.038"/></geometry>
    </visual>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link7"/>
    <child link="flange"/>
    <origin xyz="0 0 0.038" rpy="0 0 0"/>
  </joint>
  <link name="flange">
    <!-- solid cylinder m=0.2 kg r=0.04 m h=0.01 m; tool flange disc -->
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="8.16667e-05" ixy="0" ixz="0" iyy="8.16667e-05" iyz="0" izz="0.00016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.01"/></geometry>
    </visual>
  </link>
</robot>
