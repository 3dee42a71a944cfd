<robot name="no_wheels">
  <link name="base_link">
    <inertial>
      <origin xyz="0.1 0 0.15"/>
      <mass value="5"/>
      <inertia ixx="0.3" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.5"/>
    </inertial>
    <collision>
      <origin xyz="0.3 0 0.03"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="plate_joint" type="fixed"><parent link="base_link"/><child link="plate"/></joint>
  <link name="plate"/>
</robot>
