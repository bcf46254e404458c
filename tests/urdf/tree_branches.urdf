<?xml version="1.0"?>
<!--
  Test fixture: a tree. A torso on a prismatic lift carries a pan/tilt camera mast and two arms;
  the left arm ends in a gripper with two prismatic fingers and a tool frame. A chain is
  extracted between a named base and tip; every off-chain branch must be ignored.
  Not a faithful model of any real robot.
-->
<robot name="tree_branches">
  <link name="base_link">
    <visual>
      <geometry>
        <box size="0.5 0.5 0.3"/>
      </geometry>
    </visual>
  </link>
  <link name="torso_link"/>
  <link name="head_pan_link"/>
  <link name="head_tilt_link"/>
  <link name="head_camera_link"/>
  <link name="l_shoulder_link"/>
  <link name="l_upper_arm_link"/>
  <link name="l_forearm_link"/>
  <link name="l_wrist_link"/>
  <link name="l_gripper_link"/>
  <link name="l_finger_a_link"/>
  <link name="l_finger_b_link"/>
  <link name="l_tool"/>
  <link name="r_shoulder_link"/>
  <link name="r_upper_arm_link"/>
  <link name="r_forearm_link"/>
  <link name="r_wrist_link"/>
  <link name="r_tool"/>

  <!-- prismatic torso lift -->
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_link"/>
    <origin xyz="-0.05 0 0.38" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.4" effort="500" velocity="0.1"/>
  </joint>

  <!-- camera mast: an off-chain branch for the arm chains -->
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0 0 0.6" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="10" velocity="2.0"/>
  </joint>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.05 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="1.2" effort="10" velocity="2.0"/>
  </joint>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_camera_link"/>
    <origin xyz="0.08 0 0.03" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>

  <!-- left arm -->
  <joint name="l_shoulder_pan_joint" type="revolute">
    <parent link="torso_link"/>
    <child link="l_shoulder_link"/>
    <origin xyz="0 0.19 0.35" rpy="0.2 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="2.3" effort="30" velocity="2.0"/>
  </joint>
  <joint name="l_shoulder_lift_joint" type="revolute">
    <parent link="l_shoulder_link"/>
    <child link="l_upper_arm_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="1.4" effort="30" velocity="2.0"/>
  </joint>
  <joint name="l_elbow_joint" type="revolute">
    <parent link="l_upper_arm_link"/>
    <child link="l_forearm_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.1" upper="0.0" effort="30" velocity="2.0"/>
  </joint>
  <joint name="l_wrist_roll_joint" type="continuous">
    <parent link="l_forearm_link"/>
    <child link="l_wrist_link"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="10" velocity="3.0"/>
  </joint>
  <joint name="l_gripper_mount_joint" type="fixed">
    <parent link="l_wrist_link"/>
    <child link="l_gripper_link"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="l_finger_a_joint" type="prismatic">
    <parent link="l_gripper_link"/>
    <child link="l_finger_a_link"/>
    <origin xyz="0.05 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.05"/>
  </joint>
  <joint name="l_finger_b_joint" type="prismatic">
    <parent link="l_gripper_link"/>
    <child link="l_finger_b_link"/>
    <origin xyz="0.05 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.05"/>
  </joint>
  <joint name="l_tool_joint" type="fixed">
    <parent link="l_gripper_link"/>
    <child link="l_tool"/>
    <origin xyz="0.09 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>

  <!-- right arm -->
  <joint name="r_shoulder_pan_joint" type="revolute">
    <parent link="torso_link"/>
    <child link="r_shoulder_link"/>
    <origin xyz="0 -0.19 0.35" rpy="-0.2 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.3" upper="0.7" effort="30" velocity="2.0"/>
  </joint>
  <joint name="r_shoulder_lift_joint" type="revolute">
    <parent link="r_shoulder_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="1.4" effort="30" velocity="2.0"/>
  </joint>
  <joint name="r_elbow_joint" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.1" upper="0.0" effort="30" velocity="2.0"/>
  </joint>
  <joint name="r_wrist_flex_joint" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_wrist_link"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="3.0"/>
  </joint>
  <joint name="r_tool_joint" type="fixed">
    <parent link="r_wrist_link"/>
    <child link="r_tool"/>
    <origin xyz="0.15 0 0.02" rpy="0.1 0.2 0.3"/>
  </joint>
</robot>
