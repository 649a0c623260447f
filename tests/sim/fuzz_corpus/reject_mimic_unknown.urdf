<?xml version="1.0"?>
<robot name="r"><link name="a"/><link name="b"/>
  <joint name="j" type="prismatic"><parent link="a"/><child link="b"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/><mimic joint="nobody"/></joint></robot>
