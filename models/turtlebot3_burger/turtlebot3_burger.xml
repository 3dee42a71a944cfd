<!-- turtlebot3_burger: generated from turtlebot3_burger.urdf by formation-ctrl 0.1.0 import-urdf; provenance and derivation: README.md. -->
<mujoco model="turtlebot3_burger">
  <compiler angle="radian" />
  <option integrator="discrete" cone="elliptic" />
  <size nkey="1" />
  <default>
    <default class="turtlebot3_burger">
      <joint damping="0.2345441266617405" />
      <general ctrlrange="-1.4 1.4" />
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" />
      </default>
      <default class="collision">
        <geom group="3" priority="1" density="0" />
        <default class="wheel">
          <geom size="0.033 0.0 0.0" conaffinity="0" solref="0.004 1.0" />
        </default>
        <default class="caster">
          <geom conaffinity="0" condim="1" friction="0.0 0.0 0.0" solref="0.004 1.0" />
        </default>
        <default class="hull">
          <geom contype="2" conaffinity="2" friction="0.5 0.005 0.0001" />
        </default>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="chassis" childclass="turtlebot3_burger">
      <inertial pos="-0.0042900917488992475 0.0 0.030733855706251773" mass="0.94473504" fullinertia="0.00717896283442594 0.0072180446925676515 0.004138580358141712 -1.2294101e-05 0.0005767404678225616 -5.0120904e-06" />
      <joint name="root_joint" class="main" type="free" />
      <geom name="hull" class="hull" size="0.07 0.07 0.0715" pos="-0.032 0.0 0.08000000000000002" type="box" />
      <geom name="hull_1" class="hull" size="0.055 0.01575 0.0" pos="-0.017 0.0 0.1755" type="cylinder" />
      <geom name="caster" class="caster" size="0.004507961840300587 0.0 0.0" pos="-0.081 7.963267107332634e-07 0.004507961840300587" />
      <geom name="caster_visual" class="visual" size="0.015 0.0045 0.01" pos="-0.081 7.963267107332634e-07 0.005000000317068164" quat="0.7073882691671998 -0.706825181105366 0.0 0.0" type="box" rgba="0.2 0.2 0.2 1" />
      <geom name="hull_visual" class="visual" size="0.07 0.07 0.0715" pos="-0.032 0.0 0.08000000000000002" type="box" rgba="0.3 0.45 0.7 0.6" />
      <geom name="hull_visual_1" class="visual" size="0.055 0.01575 0.0" pos="-0.017 0.0 0.1755" type="cylinder" rgba="0.3 0.45 0.7 0.6" />
      <body name="right_wheel" pos="0.0 -0.08 0.033">
        <inertial pos="0.0 0.0 0.0" mass="0.02849894" quat="1.0 0.0 0.0 0.0" diaginertia="1.117558e-05 2.0712558e-05 1.1192419060003235e-05" />
        <joint name="right_wheel_joint" axis="0 1 0" />
        <geom name="right_wheel" class="wheel" />
        <geom name="right_wheel_visual" class="visual" size="0.033 0.009 0.0" quat="0.7073882691671998 -0.706825181105366 0.0 0.0" type="cylinder" rgba="0.1 0.1 0.1 1" />
      </body>
      <body name="left_wheel" pos="0.0 0.08 0.033">
        <inertial pos="0.0 0.0 0.0" mass="0.02849894" quat="1.0 0.0 0.0 0.0" diaginertia="1.117558e-05 2.0712558e-05 1.1192419060003235e-05" />
        <joint name="left_wheel_joint" axis="0 1 0" />
        <geom name="left_wheel" class="wheel" />
        <geom name="left_wheel_visual" class="visual" size="0.033 0.009 0.0" quat="0.7073882691671998 -0.706825181105366 0.0 0.0" type="cylinder" rgba="0.1 0.1 0.1 1" />
      </body>
    </body>
  </worldbody>
  <actuator>
    <general name="right_wheel" class="turtlebot3_burger" joint="right_wheel_joint" />
    <general name="left_wheel" class="turtlebot3_burger" joint="left_wheel_joint" />
  </actuator>
  <sensor>
    <jointvel joint="right_wheel_joint" name="right_wheel_vel" />
    <jointvel joint="left_wheel_joint" name="left_wheel_vel" />
  </sensor>
  <keyframe>
    <key name="home" />
  </keyframe>
</mujoco>
