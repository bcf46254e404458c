<?xml version="1.0"?>
<!--
  Test fixture: a 6-DOF arm in the style of a UR5 (shoulder/elbow offsets and rpy frame
  rotations), with fixed joints in the middle of the chain (a forearm mount between joints 3 and
  4, a flange between joints 6 and the tool) and a tool offset with an rpy rotation at the end.
  joint_5's axis is given unnormalised ("0 0 2"), which URDF parsers normalise.
  Not a faithful model of any real robot.
-->
<robot name="fixed_tool">
  <link name="world"/>
  <link name="base_link">
    <inertial>
      <mass value="4.0"/>
      <inertia ixx="0.0044" ixy="0" ixz="0" iyy="0.0044" iyz="0" izz="0.0072"/>
    </inertial>
    <visual>
      <geometry>
        <cylinder radius="0.06" length="0.05"/>
      </geometry>
    </visual>
  </link>
  <link name="shoulder_link"/>
  <link name="upper_arm_link"/>
  <link name="forearm_link"/>
  <link name="forearm_mount"/>
  <link name="wrist_1_link"/>
  <link name="wrist_2_link"/>
  <link name="wrist_3_link"/>
  <link name="flange"/>
  <link name="tool0"/>
  <link name="tcp"/>

  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.2 -0.1 0.8" rpy="0 0 0.3"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/>
  </joint>
  <!-- fixed joint in the middle of the chain -->
  <joint name="forearm_mount_joint" type="fixed">
    <parent link="forearm_link"/>
    <child link="forearm_mount"/>
    <origin xyz="0 0 0.2" rpy="0.1 -0.2 0.05"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_mount"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.19225" rpy="-0.1 0.2 -0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 2"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0.0823 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="tool0_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <!-- tool offset with an rpy rotation at the end -->
  <joint name="tcp_joint" type="fixed">
    <parent link="tool0"/>
    <child link="tcp"/>
    <origin xyz="0.01 -0.02 0.16" rpy="0.3 -0.4 0.7"/>
  </joint>
</robot>
