<?xml version="1.0"?>
<!-- SAFF: the Simplest Articulated Free-Floating model (paper Sec. II, Fig. 1).
     Two point masses moving vertically. z points up here (the paper's z points down).
     q1 = trunk height (prismatic root along z), q2 = foot position relative to the trunk,
     so z_foot = q1 + q2 (paper eq. 1) and M = [[m, m2], [m2, m2]] (paper eq. 9). -->
<robot name="saff">
  <link name="world"/>
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="40.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="trunk_z" type="prismatic">
    <parent link="world"/>
    <child link="trunk"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="0" velocity="100"/>
  </joint>
  <joint name="foot_z" type="prismatic">
    <parent link="trunk"/>
    <child link="foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="0" effort="5000" velocity="100"/>
  </joint>
</robot>
