<?xml version="1.0"?>
<!-- Branched (tree) test robot: a torso turning about z (t1) on a fixed base carries two 3-joint
     arms, l1..l3 (left, +y side) and r1..r3 (right, -y side): shoulder pitch (y), shoulder roll (x),
     elbow (y). Zero pose: torso upright, arms hanging straight down along -z.
     Representative primitives, NOT a real robot: solid boxes/cylinders/spheres, 30.8 kg in total;
     each rotor's mass and inertia are lumped into the <inertial> of its carrier link (the parent
     of its joint), as the toolkit's convention requires. A fixed joint carries a hand sphere
     on each forearm (merged into the forearm). effort = max joint torque [Nm], velocity =
     max motor velocity / reduction [rad/s]. Drivetrains: torso2arms.yaml. -->
<robot name="torso2arms">
  <link name="base">
    <!-- solid box m=12 kg 0.3x0.3x0.2 m; pedestal incl. rotor/gear of t1 -->
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.13" iyz="0" izz="0.18"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.3 0.3 0.2"/></geometry>
    </visual>
  </link>
  <joint name="t1" type="revolute">
    <parent link="base"/>
    <child link="torso"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="200" velocity="4.6875"/>
  </joint>
  <link name="torso">
    <!-- solid box m=9 kg 0.25x0.40x0.55 m (CoM raised to 0.30 m by the shoulder drives); incl. rotors/gears of l1 and r1 -->
    <inertial>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.346875" ixy="0" ixz="0" iyy="0.27375" iyz="0" izz="0.166875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.275" rpy="0 0 0"/>
      <geometry><box size="0.25 0.4 0.55"/></geometry>
    </visual>
  </link>
  <joint name="l1" type="revolute">
    <parent link="torso"/>
    <child link="l_shoulder"/>
    <origin xyz="0 0.26 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="4.6875"/>
  </joint>
  <link name="l_shoulder">
    <!-- solid cylinder m=1.4 kg r=0.055 m h=0.10 m along y; incl. rotor/gear of l2 -->
    <inertial>
      <origin xyz="0 0.05 0" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.00222542" ixy="0" ixz="0" iyy="0.0021175" iyz="0" izz="0.00222542"/>
    </inertial>
    <visual>
      <origin xyz="0 0.05 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.1"/></geometry>
    </visual>
  </link>
  <joint name="l2" type="revolute">
    <parent link="l_shoulder"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="2.6" effort="60" velocity="5.0"/>
  </joint>
  <link name="l_upper_arm">
    <!-- solid cylinder m=2.0 kg r=0.045 m h=0.30 m along z; incl. rotor/gear of l3 -->
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0160125" ixy="0" ixz="0" iyy="0.0160125" iyz="0" izz="0.002025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </visual>
  </link>
  <joint name="l3" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.4" upper="0.1" effort="30" velocity="9.0"/>
  </joint>
  <link name="l_forearm">
    <!-- solid cylinder m=1.1 kg r=0.04 m h=0.26 m along z -->
    <inertial>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.00663667" ixy="0" ixz="0" iyy="0.00663667" iyz="0" izz="0.00088"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.26"/></geometry>
    </visual>
  </link>
  <joint name="l_hand_joint" type="fixed">
    <parent link="l_forearm"/>
    <child link="l_hand"/>
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
  </joint>
  <link name="l_hand">
    <!-- solid sphere m=0.4 kg r=0.045 m (tool/payload on a fixed joint) -->
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000324" ixy="0" ixz="0" iyy="0.000324" iyz="0" izz="0.000324"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </visual>
  </link>
  <joint name="r1" type="revolute">
    <parent link="torso"/>
    <child link="r_shoulder"/>
    <origin xyz="0 -0.26 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="4.6875"/>
  </joint>
  <link name="r_shoulder">
    <!-- solid cylinder m=1.4 kg r=0.055 m h=0.10 m along y; incl. rotor/gear of r2 -->
    <inertial>
      <origin xyz="0 -0.05 0" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.00222542" ixy="0" ixz="0" iyy="0.0021175" iyz="0" izz="0.00222542"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.05 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.1"/></geometry>
    </visual>
  </link>
  <joint name="r2" type="revolute">
    <parent link="r_shoulder"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 -0.1 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.6" upper="0.3" effort="60" velocity="5.0"/>
  </joint>
  <link name="r_upper_arm">
    <!-- solid cylinder m=2.0 kg r=0.045 m h=0.30 m along z; incl. rotor/gear of r3 -->
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0160125" ixy="0" ixz="0" iyy="0.0160125" iyz="0" izz="0.002025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </visual>
  </link>
  <joint name="r3" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.4" upper="0.1" effort="30" velocity="9.0"/>
  </joint>
  <link name="r_forearm">
    <!-- solid cylinder m=1.1 kg r=0.04 m h=0.26 m along z -->
    <inertial>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.00663667" ixy="0" ixz="0" iyy="0.00663667" iyz="0" izz="0.00088"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.26"/></geometry>
    </visual>
  </link>
  <joint name="r_hand_joint" type="fixed">
    <parent link="r_forearm"/>
    <child link="r_hand"/>
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
  </joint>
  <link name="r_hand">
    <!-- solid sphere m=0.4 kg r=0.045 m (tool/payload on a fixed joint) -->
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000324" ixy="0" ixz="0" iyy="0.000324" iyz="0" izz="0.000324"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </visual>
  </link>
</robot>
