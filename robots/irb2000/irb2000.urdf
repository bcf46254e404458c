<?xml version="1.0"?>
<!--
  ABB IRB 2000, six-joint industrial robot: kinematic model for ikd.

  UNOFFICIAL VALUES. Official Denavit-Hartenberg data is not publicly available. The lengths
  come from a public simulation model, not from ABB:
    d1 = 0.78 m   height of the joint 2 axis above the base frame
    a2 = 0.71 m   upper arm, joint 2 -> joint 3 (vertical at q = 0)
    a3 = 0.125 m  offset from the joint 3 axis up to the forearm line
    d4 = 0.85 m   forearm length along the forearm line, up to the wrist centre
    0.15 m        wrist centre -> flange (tool0); spherical wrist (axes 4, 5, 6 meet at the
                  wrist centre)
  Joint ranges +-180, +-100, +-60, +-200, +-120, +-200 degrees (same public model), written in
  radians. The velocity limits (2.0, 2.0, 2.0, 5.0, 5.0, 6.0 rad/s) are CHOSEN as plausible
  values for an arm of this size; they are not ABB data. Effort values are placeholders.

  JOINT 3 CONVENTION: serial. q3 is the forearm angle relative to the upper arm (the usual
  serial-chain / DH convention), NOT ABB's parallelogram convention in which axis 3 is measured
  to the horizontal (ABB axis 3 = q2 + q3 here). The +-60 degree range is applied to the serial
  q3 as an approximation.

  At q = 0: upper arm vertical, forearm horizontal pointing along +x, wrist straight.
  tool0 has the flange's axes (x points out of the flange), not the ROS-Industrial
  "z out of the flange" convention. No meshes: kinematics only.
-->
<robot name="irb2000">
  <link name="base_link"/>
  <link name="link_1"/>
  <link name="link_2"/>
  <link name="link_3"/>
  <link name="link_4"/>
  <link name="link_5"/>
  <link name="link_6"/>
  <link name="tool0"/>

  <!-- Axis 1: vertical base rotation. -->
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000" velocity="2.0"/>
  </joint>

  <!-- Axis 2: shoulder, d1 = 0.78 above the base. -->
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.78" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" effort="1000" velocity="2.0"/>
  </joint>

  <!-- Axis 3: elbow, a2 = 0.71 up the (vertical at q = 0) upper arm. Serial convention. -->
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.71" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="1000" velocity="2.0"/>
  </joint>

  <!-- Axis 4: forearm roll, on the forearm line a3 = 0.125 above joint 3. The roll joint is
       placed 0.40 m along the forearm; the remaining 0.45 m of d4 = 0.85 lead to the wrist. -->
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.40 0 0.125" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.490658503988659" upper="3.490658503988659" effort="300" velocity="5.0"/>
  </joint>

  <!-- Axis 5: wrist bend at the wrist centre (0.85 along the forearm line from joint 3). -->
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="300" velocity="5.0"/>
  </joint>

  <!-- Axis 6: flange rotation, through the wrist centre. -->
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.490658503988659" upper="3.490658503988659" effort="200" velocity="6.0"/>
  </joint>

  <!-- Flange / tool point 0.15 m from the wrist centre along x. -->
  <joint name="tool_joint" type="fixed">
    <parent link="link_6"/>
    <child link="tool0"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
  </joint>
</robot>
