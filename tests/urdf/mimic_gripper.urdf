<?xml version="1.0"?>
<!--
  Test fixture: a 3-DOF arm with a linkage gripper. On the chain base_link .. left_fingertip,
  left_inner_finger_joint mimics left_knuckle_joint (multiplier -0.8, offset 0.1), so the chain
  has 5 moving joints but only 4 variables. The right finger joints mimic left_knuckle_joint
  too; they are off that chain and must be ignored. Not a faithful model of any real gripper.
-->
<robot name="mimic_gripper">
  <link name="base_link"/>
  <link name="link_1"/>
  <link name="link_2"/>
  <link name="link_3"/>
  <link name="gripper_base"/>
  <link name="left_knuckle"/>
  <link name="left_inner_finger"/>
  <link name="left_fingertip"/>
  <link name="right_knuckle"/>
  <link name="right_inner_finger"/>

  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="50" velocity="2.0"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="2.0"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="2.0"/>
  </joint>
  <joint name="gripper_mount_joint" type="fixed">
    <parent link="link_3"/>
    <child link="gripper_base"/>
    <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <joint name="left_knuckle_joint" type="revolute">
    <parent link="gripper_base"/>
    <child link="left_knuckle"/>
    <origin xyz="0 0.03 0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" effort="10" velocity="2.0"/>
  </joint>
  <joint name="left_inner_finger_joint" type="revolute">
    <parent link="left_knuckle"/>
    <child link="left_inner_finger"/>
    <origin xyz="0 0.04 0.04" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="10" velocity="2.0"/>
    <mimic joint="left_knuckle_joint" multiplier="-0.8" offset="0.1"/>
  </joint>
  <joint name="left_fingertip_joint" type="fixed">
    <parent link="left_inner_finger"/>
    <child link="left_fingertip"/>
    <origin xyz="0 0.005 0.045" rpy="0 0 0"/>
  </joint>
  <joint name="right_knuckle_joint" type="revolute">
    <parent link="gripper_base"/>
    <child link="right_knuckle"/>
    <origin xyz="0 -0.03 0.06" rpy="0 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" effort="10" velocity="2.0"/>
    <mimic joint="left_knuckle_joint"/>
  </joint>
  <joint name="right_inner_finger_joint" type="revolute">
    <parent link="right_knuckle"/>
    <child link="right_inner_finger"/>
    <origin xyz="0 0.04 0.04" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="10" velocity="2.0"/>
    <mimic joint="left_knuckle_joint" multiplier="-0.8" offset="0.1"/>
  </joint>
</robot>
