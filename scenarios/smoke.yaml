# A short, benign run for CI: three of the paper's robots already close to their places
# in a triangle, heading along a straight reference and rolling at its speed, with the
# true parameters as initial estimate, so the law only corrects small errors and no pair
# comes near the barrier. Measured (formation-ctrl run scenarios/smoke.yaml --json):
# MuJoCo and ideal plant alike, peak torque 119 N m (model limit 300, never saturated),
# no contact, closest pair 5.66 m, largest position error 1.0 m -> 0.35 m in 3 s.
# (With theta_hat0 = Theta/2 the robots first fall behind: 1.0 m -> 1.6 m in 3 s.)
name: smoke
description: Three robots near their slots in a triangle, following a straight line for 3 s.
seed: 0
horizon: 3.0                 # s

team:
  count: 3
  model: diffdrive/diffdrive.xml
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  # Desired places at t0: q_od(0) + l_i = (0, 6), (5.196, -3), (-5.196, -3); each robot
  # starts about 1 m from its place, every pair >= 8.9 m apart (far outside b_ij = 5 m).
  positions:
    - [-0.8, 5.4]
    - [4.6, -3.6]
    - [-5.8, -2.4]
  headings:
    mode: explicit
    values: [0.1, -0.1, 0.0] # rad, near phi_od = 0
  omega0: [6.6667, 6.6667]   # rad/s: v = r omega = 1 m/s = u_od, w = 0
  theta_hat0:
    fraction: 1.0            # the true Theta; adaptation stays on

formation:
  offsets:                   # equilateral triangle of side 10.4 m (> b_ij = 5 m, eq. 22)
    generator: polygon
    radius: 6.0

reference:                   # u_od = 1 m/s along x
  kind: line
  start: [0.0, 0.0]
  heading: 0.0
  speed: 1.0

gains:
  k0: 0.25                   # (26): k0 < 1/(2 (pi/2) 1) = 0.318
  k: 1.0
  L: 2.0
  Gamma: 0.1
  psi: arctan

plant:
  kind: mujoco
  mujoco:
    timestep: 0.002

record:
  rate: 20.0                 # Hz
  trail_length: 3.0          # s
