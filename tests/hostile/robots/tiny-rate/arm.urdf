<?xml version="1.0"?>
<!-- The slider's mimic value is 1e308 · q + 1e308: finite numbers whose result overflows. -->
<robot name="mimic_overflow">
  <link name="base"/>
  <link name="carriage"/>
  <link name="slider"/>
  <joint name="drive" type="revolute">
    <parent link="base"/>
    <child link="carriage"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="follower" type="prismatic">
    <parent link="carriage"/>
    <child link="slider"/>
    <origin xyz="0.1 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="drive" multiplier="1e308" offset="1e308"/>
  </joint>
</robot>
