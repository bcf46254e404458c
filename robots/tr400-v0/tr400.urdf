<?xml version="1.0"?>
<!--
  ABB Trallfa TR400, five-joint hydraulic industrial robot: ikd's uncalibrated kinematic model (v0),
  the geometry that robots/tr400/tr400.urdf calibrates against the paper's alpha = 0.064.

  UNOFFICIAL GEOMETRY. The source paper's Denavit-Hartenberg figure is not available, so every
  link length and joint limit below is CHOSEN, not taken from ABB data. Only the structure is
  the TR400's: axis 1 vertical; axes 2, 3, 4 horizontal and parallel (all along the link y axis);
  axis 5 orthogonal to axis 4; the tool point lies on axis 5 (joint 5 gives no linear velocity).

  At q = 0 the upper arm points up (+z) and the forearm forward (+x), so q = 0 is far from the
  elbow singularity (q3 = +-pi/2, outside the +-1.2 rad range); the hydraulic joints 2 and 3 keep
  shoulder and elbow singularities out of the workspace. With the task
  (lin x base, lin y base, lin z base, ang y tool, ang z tool) the determinant of the 5x5 task
  Jacobian is proportional to cos q5: the only internal singularity is the wrist's, at
  cos q5 = 0.

  Lengths in metres, angles in radians, velocities in rad/s (chosen, unofficial). No meshes:
  kinematics only; the inertials are placeholders.
-->
<robot name="tr400">
  <link name="base_link">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="link_1">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="link_2">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="link_3">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="link_4">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="link_5">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="tool0"/>

  <!-- Axis 1: vertical base rotation. -->
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="1000" velocity="1.2"/>
  </joint>

  <!-- Axis 2: hydraulic shoulder, horizontal; the upper arm (0.90 m) points up at q = 0. -->
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.15 0 0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="1000" velocity="1.0"/>
  </joint>

  <!-- Axis 3: hydraulic elbow, parallel to axis 2; the forearm (1.00 m) points forward at q = 0. -->
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.90" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="1000" velocity="1.0"/>
  </joint>

  <!-- Axis 4: wrist bend, parallel to axes 2 and 3. -->
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="1.00 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="500" velocity="2.0"/>
  </joint>

  <!-- Axis 5: wrist rotation, orthogonal to axis 4 (vertical at q = 0). -->
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="200" velocity="2.5"/>
  </joint>

  <!-- Tool point 0.15 m along -z of link_5, i.e. on axis 5. -->
  <joint name="tool_joint" type="fixed">
    <parent link="link_5"/>
    <child link="tool0"/>
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
  </joint>
</robot>
