# Collision avoidance under stress: 20 robots in two rows of 10 on a straight reference,
# and the offsets put each row where the other started, so every robot must cross the
# other row head-on (robot k and robot k + 10 start at the same x and swap places) while
# the formation moves on. Rows 12 m apart and 8 m between neighbours in a row, both
# beyond every sensing disc (R_hi = 5 m), so nobody interacts at t0: (7) holds
# (> 3.6 m), and b_ij = 5 m <= 8 m = the smallest ||l_i - l_j|| (eq. 21-22, (10)).
# Everyone starts heading along the reference and rolling at its speed, so the swap is
# the only demand. u_od = 2 m/s: (26) asks k0 < 1/(2 (pi/2) 2) = 0.159; k0 = 0.15 lets
# a robot move sideways at up to k0 u_od^2 (pi/2) = 0.94 m/s.
name: swap_rows_20
description: Two rows of ten robots swap sides while following a straight line.
seed: 3
horizon: 90.0                # s

team:
  count: 20
  model: diffdrive/diffdrive.xml
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  positions:                 # robots 0-9 at y = -6, robots 10-19 at y = +6
    generator: grid
    columns: 10
    spacing: 8.0
    row_spacing: 12.0
    origin: [-36.0, -6.0]
  headings:
    mode: explicit           # along the reference (phi_od = 0)
    values: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
  omega0: [13.3333, 13.3333] # rad/s: v = r omega = 2 m/s = u_od
  theta_hat0:
    fraction: 0.5

formation:
  offsets:                   # robots 0-9 go to y = +6, robots 10-19 to y = -6
    - [-36, 6]
    - [-28, 6]
    - [-20, 6]
    - [-12, 6]
    - [-4, 6]
    - [4, 6]
    - [12, 6]
    - [20, 6]
    - [28, 6]
    - [36, 6]
    - [-36, -6]
    - [-28, -6]
    - [-20, -6]
    - [-12, -6]
    - [-4, -6]
    - [4, -6]
    - [12, -6]
    - [20, -6]
    - [28, -6]
    - [36, -6]

reference:
  kind: line
  start: [0.0, 0.0]
  heading: 0.0               # rad, along +x
  speed: 2.0                 # m/s

gains:
  k0: 0.15
  k: 2.0
  L: 4.0
  Gamma: 0.2
  psi: arctan

plant:
  kind: mujoco

record:
  rate: 50.0
  trail_length: 30.0
