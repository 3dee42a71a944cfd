<!-- The differential-drive robot of Section V of K. D. Do, "Formation Tracking Control of
  Unicycle-Type Mobile Robots With Limited Sensing Ranges", IEEE TCST 2008 (parameters
  from its ref. [21]). Provenance, derivation and every modelling choice: README.md. -->
<mujoco model="diffdrive">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="discrete" cone="elliptic"/>

  <default>
    <default class="diffdrive">
      <joint damping="10"/>
      <motor gear="1" ctrlrange="-300 300"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" density="0" priority="1"/>
        <default class="wheel">
          <geom type="sphere" size="0.15" contype="1" conaffinity="0" condim="3"
            friction="1 0.005 0.0001" solref="0.004 1"/>
        </default>
        <default class="caster">
          <geom type="sphere" size="0.05" contype="1" conaffinity="0" condim="1"
            friction="0 0 0" solref="0.004 1"/>
        </default>
        <default class="hull">
          <geom type="cylinder" contype="2" conaffinity="2" condim="3" friction="0.5 0.005 0.0001"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Body frame at P0 (middle of the wheel axle) projected on the floor: x forward. -->
    <body name="chassis" childclass="diffdrive">
      <freejoint name="root_joint"/>
      <!-- m_c = 30 kg at P_c = P0 + a x (a = 0.3 m), at axle height; yaw inertia
        I_c = 15.625 about the vertical through P_c; roll/pitch of a uniform disc of
        radius sqrt(2 I_c / m_c) and thickness 0.2 m: I_c/2 + m_c 0.2^2/12. -->
      <inertial pos="0.3 0 0.15" quat="1 0 0 0" mass="30" diaginertia="7.9125 7.9125 15.625"/>
      <geom name="hull" class="hull" size="1.0206207261596576 0.1" pos="0.3 0 0.15"/>
      <geom name="caster" class="caster" pos="0.9 0 0.05"/>
      <geom name="deck" class="visual" type="cylinder" size="1.0206207261596576 0.02"
        pos="0.3 0 0.27" rgba="0.30 0.45 0.70 0.6"/>
      <geom name="axle" class="visual" type="capsule" fromto="0 -0.45 0.15 0 0.45 0.15"
        size="0.03" rgba="0.2 0.2 0.2 1"/>
      <geom name="heading" class="visual" type="box" size="0.15 0.03 0.01" pos="0.45 0 0.3"
        rgba="0.9 0.9 0.9 1"/>
      <geom name="caster_visual" class="visual" type="sphere" size="0.05" pos="0.9 0 0.05"
        rgba="0.2 0.2 0.2 1"/>
      <!-- Wheel 1 = right wheel at y = -b; wheel 2 = left wheel at y = +b. -->
      <body name="right_wheel" pos="0 -0.5 0.15">
        <inertial pos="0 0 0" quat="1 0 0 0" mass="1" diaginertia="0.0025 0.005 0.0025"/>
        <joint name="right_wheel_joint" type="hinge" axis="0 1 0"/>
        <geom name="right_wheel" class="wheel"/>
        <geom name="right_wheel_visual" class="visual" type="cylinder" size="0.15 0.04"
          zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="left_wheel" pos="0 0.5 0.15">
        <inertial pos="0 0 0" quat="1 0 0 0" mass="1" diaginertia="0.0025 0.005 0.0025"/>
        <joint name="left_wheel_joint" type="hinge" axis="0 1 0"/>
        <geom name="left_wheel" class="wheel"/>
        <geom name="left_wheel_visual" class="visual" type="cylinder" size="0.15 0.04"
          zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="right_wheel" class="diffdrive" joint="right_wheel_joint"/>
    <motor name="left_wheel" class="diffdrive" joint="left_wheel_joint"/>
  </actuator>

  <sensor>
    <jointvel name="right_wheel_vel" joint="right_wheel_joint"/>
    <jointvel name="left_wheel_vel" joint="left_wheel_joint"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0 1 0 0 0 0 0"/>
  </keyframe>
</mujoco>
