<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/>
  <link name="carriage"><collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
  <link name="arm"><collision><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><geometry><mesh filename="ignored.stl"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="carriage"/>
    <axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
  <joint name="spin" type="continuous"><parent link="carriage"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><axis xyz="0 1 1"/><limit effort="10" velocity="3"/></joint>
  <joint name="fix" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.2 0 0"/></joint>
</robot>
