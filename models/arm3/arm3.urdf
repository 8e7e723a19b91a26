<?xml version="1.0"?>
<!-- Representative small anthropomorphic 3-axis arm (z, y, y), stretched along +z in the zero
     pose, with a tool flange on a fixed joint at the tip. Rotors lumped into carrier links;
     the j3 rotor lies along the upper arm (bevel stage), see arm3.yaml. -->
<robot name="arm3">
  <link name="base">
    <!-- solid cylinder m=1.5 kg r=0.06 m h=0.1 m; base incl. rotor/gear of j1 -->
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.0026" iyz="0" izz="0.0027"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="shoulder"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="20" velocity="4"/>
  </joint>
  <link name="shoulder">
    <!-- solid cylinder m=1.2 kg r=0.055 m h=0.15 m; shoulder incl. rotor/gear of j2 -->
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0031575" ixy="0" ixz="0" iyy="0.0031575" iyz="0" izz="0.001815"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.15"/></geometry>
    </visual>
  </link>
  <joint name="j2" type="revolute">
    <parent link="shoulder"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="40" velocity="3.33333"/>
  </joint>
  <link name="upper_arm">
    <!-- solid cylinder m=1.5 kg r=0.045 m h=0.35 m; upper arm incl. rotor/gear of j3 -->
    <inertial>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0160719" ixy="0" ixz="0" iyy="0.0160719" iyz="0" izz="0.00151875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.35"/></geometry>
    </visual>
  </link>
  <joint name="j3" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="4"/>
  </joint>
  <link name="forearm">
    <!-- solid cylinder m=1.0 kg r=0.04 m h=0.3 m; forearm -->
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0079" ixy="0" ixz="0" iyy="0.0079" iyz="0" izz="0.0008"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry>
    </visual>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="forearm"/>
    <child link="tool_flange"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
  </joint>
  <link name="tool_flange">
    <!-- solid cylinder m=0.3 kg r=0.04 m h=0.02 m; tool flange with a small tool -->
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00024"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.02"/></geometry>
    </visual>
  </link>
</robot>
