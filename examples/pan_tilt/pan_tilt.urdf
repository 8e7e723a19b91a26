<?xml version="1.0"?>
<robot name="pan_tilt">
  <link name="base">
    <inertial><mass value="2.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="pan" type="revolute">
    <parent link="base"/><child link="turret"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="60" velocity="3"/>
  </joint>
  <!-- turret, with the rotor and gear of the tilt drive lumped in -->
  <link name="turret">
    <inertial><origin xyz="0 0 0.05"/><mass value="1.5"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="tilt" type="revolute">
    <parent link="turret"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="40" velocity="3"/>
  </joint>
  <!-- 0.6 m arm (1.0 kg) with a 1.5 kg tool at its end: COM at 0.48 m -->
  <link name="arm">
    <inertial><origin xyz="0.48 0 0"/><mass value="2.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/></inertial>
  </link>
</robot>
