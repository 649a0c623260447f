<?xml version="1.0"?>
<robot name="gripper">
  <link name="hand"/><link name="left"/><link name="right"/>
  <joint name="f1" type="prismatic"><parent link="hand"/><child link="left"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
  <joint name="f2" type="prismatic"><parent link="hand"/><child link="right"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="f1" multiplier="1" offset="0"/></joint>
</robot>
