<?xml version="1.0"?>
<!--
  ABB Trallfa TR400, five-joint hydraulic industrial robot: kinematic model for ikd,
  calibrated towards the paper's experiment.

  PUBLISHED (the paper): five revolute joints; axis 1 vertical; axes 2, 3, 4 horizontal and
  parallel; axis 5 orthogonal to axis 4; joints 2 and 3 driven by linear hydraulic actuators that
  keep the shoulder and elbow singularities out of the workspace; the experiment's start
  q(0) = (0, -0.1, 0.1, -0.1, pi/2 - 0.4) and its coupling alpha = 0.064 (W = I) at the wrist
  singularity. The paper's Denavit-Hartenberg figure is not in its text, and no TR400 data
  sheet with dimensions was found in public reach: every length, joint zero, joint limit and
  speed below is GUESSED (chosen, not ABB data).

  Structure as published: axis 1 along z; axes 2, 3, 4 along the link y axis; axis 5
  orthogonal to axis 4; the tool point lies on axis 5 (joint 5 gives no linear velocity). With
  the task (lin x base, lin y base, lin z base, ang y tool, ang z tool) the determinant of the
  5x5 task Jacobian is proportional to cos q5: the only internal singularity is the wrist's.

  Chosen values (the first model, robots/tr400-v0, in brackets):
    base to axis 2       0.75 m up, 0.30 m forward   [0.75, 0.15]
    upper arm            0.90 m, up at q2 = 0         [0.90]
    forearm              1.00 m, forward at q3 = 0    [1.00]
    wrist, axis 4 to 5   0.12 m                       [0.12]
    tool along axis 5    0.15 m                       [0.15]
    wrist zero           at q4 = 0 the wrist points 0.25 rad (14 deg) above the forearm
                         (origin pitch -0.25 of joint_4)  [0, in line]

  Why: at the singularity alpha = |sin t| / sqrt(r^2 + sin^2 t), t being the wrist's tilt from
  the horizontal and r the tool point's distance from axis 1. On the way to q5 = pi/2 the
  command tilts the wrist by about 0.55 rad whatever the lengths (omega_y with y0 held is made
  by joints 2-4 alone until the damping takes over), so with an in-line wrist zero the paper's
  q(0) crosses at t = 0.45 rad and alpha = 0.34 [v0]; link lengths alone would need r of about
  7 m for 0.064. The wrist zero, which the paper's q(0) depends on and does not publish, is the
  calibrated value. A zero of -0.351 rad (robots/tr400-alpha) gives alpha = 0.064, but then the
  paper's qualitative results no longer all hold in ikd's model: the DLS run's y0 deviation
  falls to 7 mm (1.9x the W2 run's, not a clear deviation) and the W1 run loses more omega_y
  than the W2 run (0.18 against 0.15 rad), because W1's degenerate direction, alpha = 0.69, is
  still mostly omega_y and W1 stays longer near the singularity. Over 700 geometries (shoulder
  offset, forearm, wrist and tool lengths, wrist zero) alpha = 0.11 was the smallest with every
  qualitative result; -0.25 gives alpha = 0.14 with margin on all of them.

  Lengths in metres, angles in radians, velocities in rad/s. No meshes: kinematics only; the
  inertials are placeholders.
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
    <origin xyz="0.30 0 0.30" rpy="0 0 0"/>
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

  <!-- Axis 4: wrist bend, parallel to axes 2 and 3; at q4 = 0 the wrist points 0.25 rad above
       the forearm (the calibrated zero). -->
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="1.00 0 0" rpy="0 -0.25 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="500" velocity="2.0"/>
  </joint>

  <!-- Axis 5: wrist rotation, orthogonal to axis 4 (0.25 rad off vertical at q = 0). -->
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
