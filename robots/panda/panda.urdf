<?xml version="1.0"?>
<!--
  Franka Emika Panda (FR3's predecessor), seven-joint arm: kinematic model for ikd, written from
  the modified (Craig) Denavit-Hartenberg parameters and joint limits Franka Emika publishes in
  its documentation ("Robot and interface specifications"):

    joint   a (m)     d (m)    alpha (rad)   range (rad)               max speed (rad/s)
    1       0         0.333    0             -2.8973 .. 2.8973         2.1750
    2       0         0        -pi/2         -1.7628 .. 1.7628         2.1750
    3       0         0.316    pi/2          -2.8973 .. 2.8973         2.1750
    4       0.0825    0        pi/2          -3.0718 .. -0.0698        2.1750
    5       -0.0825   0.384    -pi/2         -2.8973 .. 2.8973         2.6100
    6       0         0        pi/2          -0.0175 .. 3.7525         2.6100
    7       0.088     0        pi/2          -2.8973 .. 2.8973         2.6100
    flange  0         0.107    0

  A row (a, d, alpha) is the transform RotX(alpha) TransX(a) RotZ(q) TransZ(d); as a URDF
  origin that is xyz = (a, -d sin(alpha), d cos(alpha)), rpy = (alpha, 0, 0), then the joint
  about z. tool0 is the flange (link 8), without a hand. No meshes: kinematics only.
-->
<robot name="panda">
  <link name="panda_link0"/>
  <link name="panda_link1"/>
  <link name="panda_link2"/>
  <link name="panda_link3"/>
  <link name="panda_link4"/>
  <link name="panda_link5"/>
  <link name="panda_link6"/>
  <link name="panda_link7"/>
  <link name="tool0"/>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.1750"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.1750"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.6100"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100"/>
  </joint>
  <joint name="panda_flange" type="fixed">
    <parent link="panda_link7"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
