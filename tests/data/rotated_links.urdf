<?xml version="1.0"?>
<!-- A chassis of three rigidly attached links with rotated inertial frames, non-diagonal
     inertias and offsets (tests/test_urdf_import.py checks the combination against point
     masses), a root footprint link, one visual mesh that exists and one that does not. -->
<robot name="rotated_links">
  <link name="base_footprint"/>
  <joint name="footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0.05 0.01 0.12" rpy="0.3 -0.2 0.5"/>
      <mass value="4"/>
      <inertia ixx="0.2" ixy="0.01" ixz="-0.02" iyy="0.25" iyz="0.015" izz="0.3"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0.2" rpy="0 0 0.3"/>
      <geometry><mesh filename="package://fake_description/meshes/tetra.obj" scale="2 2 2"/></geometry>
    </visual>
    <visual>
      <geometry><mesh filename="package://fake_description/meshes/missing.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.3 0 0.01"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.2" rpy="0 0 0.2"/>
      <geometry><box size="0.4 0.3 0.2"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm"/>
    <origin xyz="-0.2 0.05 0.1" rpy="0.4 0.1 -0.7"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.03 -0.01 0.02" rpy="-0.2 0.3 0.1"/>
      <mass value="1.5"/>
      <inertia ixx="0.02" ixy="-0.003" ixz="0.002" iyy="0.03" iyz="0.001" izz="0.025"/>
    </inertial>
  </link>
  <joint name="sensor_joint" type="fixed">
    <parent link="arm"/>
    <child link="sensor"/>
    <origin xyz="0.1 0 0.05" rpy="0 0.5 0"/>
  </joint>
  <link name="sensor">
    <inertial>
      <origin xyz="0 0 0" rpy="0.1 0.2 0.3"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0025"/>
    </inertial>
  </link>
  <joint name="wheel_r" type="continuous">
    <parent link="base_link"/>
    <child link="tyre_r"/>
    <origin xyz="0 -0.2 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="tyre_r">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/>
    </inertial>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="wheel_l" type="continuous">
    <parent link="base_link"/>
    <child link="tyre_l"/>
    <origin xyz="0 0.2 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.7"/>
    <limit effort="3" velocity="12"/>
  </joint>
  <link name="tyre_l">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/>
    </inertial>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
    </collision>
  </link>
</robot>
