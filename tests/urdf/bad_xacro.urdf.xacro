<?xml version="1.0"?>
<!-- Test fixture, INVALID on purpose: a xacro file, which must be expanded (xacro) before it is
     a URDF. -->
<robot name="bad_xacro" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="upper_arm" value="0.4"/>

  <xacro:macro name="revolute" params="name parent child z">
    <joint name="${name}" type="revolute">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="0 0 ${z}" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="-1.5" upper="1.5" effort="50" velocity="2.0"/>
    </joint>
  </xacro:macro>

  <link name="base_link"/>
  <link name="link_1"/>
  <link name="link_2"/>

  <xacro:revolute name="joint_1" parent="base_link" child="link_1" z="0.3"/>
  <xacro:revolute name="joint_2" parent="link_1" child="link_2" z="${upper_arm}"/>
</robot>
