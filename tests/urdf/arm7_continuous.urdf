<?xml version="1.0"?>
<!--
  Test fixture: a 7-DOF arm in the style of the Franka Panda (its link offsets and rpy frame
  rotations), modified for testing: joint_3 and joint_7 are continuous, joint_6 has a tilted
  (non-axis-aligned) axis, and a hand with a TCP offset is attached by fixed joints.
  Not a faithful model of any real robot.
-->
<robot name="arm7_continuous">
  <link name="arm_link0"/>
  <link name="arm_link1"/>
  <link name="arm_link2"/>
  <link name="arm_link3"/>
  <link name="arm_link4"/>
  <link name="arm_link5"/>
  <link name="arm_link6"/>
  <link name="arm_link7"/>
  <link name="arm_link8"/>
  <link name="arm_hand"/>
  <link name="arm_hand_tcp"/>

  <joint name="arm_joint1" type="revolute">
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <parent link="arm_link0"/>
    <child link="arm_link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="arm_joint2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="arm_link1"/>
    <child link="arm_link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <joint name="arm_joint3" type="continuous">
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <parent link="arm_link2"/>
    <child link="arm_link3"/>
    <axis xyz="0 0 1"/>
    <limit effort="87" velocity="2.175"/>
  </joint>
  <joint name="arm_joint4" type="revolute">
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="arm_link3"/>
    <child link="arm_link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <joint name="arm_joint5" type="revolute">
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="arm_link4"/>
    <child link="arm_link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="arm_joint6" type="revolute">
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="arm_link5"/>
    <child link="arm_link6"/>
    <!-- deliberately tilted axis (unit length: 0.28^2 + 0.96^2 = 1) -->
    <axis xyz="0 0.28 0.96"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <joint name="arm_joint7" type="continuous">
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="arm_link6"/>
    <child link="arm_link7"/>
    <axis xyz="0 0 1"/>
    <limit effort="12" velocity="2.61"/>
  </joint>
  <joint name="arm_joint8" type="fixed">
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
    <parent link="arm_link7"/>
    <child link="arm_link8"/>
  </joint>
  <joint name="arm_hand_joint" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
    <parent link="arm_link8"/>
    <child link="arm_hand"/>
  </joint>
  <joint name="arm_hand_tcp_joint" type="fixed">
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
    <parent link="arm_hand"/>
    <child link="arm_hand_tcp"/>
  </joint>
</robot>
