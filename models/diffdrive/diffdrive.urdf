<?xml version="1.0"?>
<!-- The differential-drive robot of Section V of K. D. Do, "Formation Tracking Control of
     Unicycle-Type Mobile Robots With Limited Sensing Ranges", IEEE TCST 2008, as a URDF:
     r = 0.15, b = 0.5, a = 0.3, m_c = 30, m_w = 1, I_c = 15.625, I_w = 0.005,
     I_m = 0.0025, d11 = d22 = 10 (SI units). It describes the same robot as the
     hand-written diffdrive.xml next to it: `formation-ctrl import-urdf diffdrive.urdf`
     derives the same r, a, b, masses, inertias and damping, and the same MJCF structure.

     Frames: the root link `base_link` is at P0 (middle of the wheel axle) projected on
     the floor, x forward, y left, z up. Choices that are not in the paper (they are the
     hand-written model's, see README.md): the centre of mass P_c at axle height, the
     chassis roll/pitch inertia 7.9125 (a uniform disc of radius sqrt(2 I_c / m_c) and
     thickness 0.2 m), the hull cylinder of that radius, a frictionless caster sphere of
     radius 0.05 m at 0.9 m ahead of P0, a wheel width of 0.08 m, and the motor limit:
     300 N m, which with d = 10 N m s/rad is a torque-speed line with a no-load wheel
     speed of 30 rad/s. -->
<robot name="diffdrive">
  <link name="base_link">
    <inertial>
      <origin xyz="0.3 0 0.15" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="7.9125" ixy="0" ixz="0" iyy="7.9125" iyz="0" izz="15.625"/>
    </inertial>
    <collision name="hull">
      <origin xyz="0.3 0 0.15" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="1.0206207261596576" length="0.2"/>
      </geometry>
    </collision>
    <collision name="caster">
      <origin xyz="0.9 0 0.05" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.05"/>
      </geometry>
    </collision>
  </link>

  <!-- Wheel 1: the right wheel, at y = -b. -->
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.5 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="10"/>
    <limit effort="300" velocity="30"/>
  </joint>
  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0025"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.15" length="0.08"/>
      </geometry>
    </collision>
  </link>

  <!-- Wheel 2: the left wheel, at y = +b. -->
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.5 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="10"/>
    <limit effort="300" velocity="30"/>
  </joint>
  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0025"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.15" length="0.08"/>
      </geometry>
    </collision>
  </link>
</robot>
