# The example controller of docs/controllers.md (potential_field.py beside this file,
# loaded through kind: python) on the smoke team (scenarios/smoke.yaml: three of the
# paper's robots about 1 m from their places in a triangle, on a straight line at 1 m/s),
# for 30 s on MuJoCo. tests/controllers/test_example_potential_field.py drives the same
# team with these params on the ideal plant (eq. 5), per-robot controllers on the ideal
# channel: every position error < 0.01 m at 10 s.
name: potential_field
description: The example potential-field controller on the smoke team, 30 s.
seed: 0
horizon: 30.0                # s

team:
  count: 3
  model: diffdrive/diffdrive.xml
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  positions:
    - [-0.8, 5.4]
    - [4.6, -3.6]
    - [-5.8, -2.4]
  headings:
    mode: explicit
    values: [0.1, -0.1, 0.0] # rad
  omega0: [6.6667, 6.6667]   # rad/s: v = 1 m/s

formation:
  offsets:
    generator: polygon
    radius: 6.0

reference:
  kind: line
  start: [0.0, 0.0]
  heading: 0.0
  speed: 1.0

controller:
  kind: python
  entry: "potential_field.py:PotentialField"   # relative to this file
  params:
    k_att: 1.0               # 1/s, attraction to the place q_od + l_i
    k_rep: 4.0               # m^2/s, repulsion from the robots heard, zero at R_hi
    k_phi: 3.0               # 1/s, heading gain
    damping: 10.0            # N m s/rad, nominal wheel damping (the paper's Section V)
    k_omega: 5.0             # N m s/rad, wheel-speed P

plant:
  kind: mujoco
  mujoco:
    timestep: 0.002

control_dt: 0.01             # s
torque_limit: 300.0          # N m per wheel

record:
  rate: 20.0                 # Hz
  trail_length: 5.0          # s
