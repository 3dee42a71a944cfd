# Collision avoidance under stress: 20 robots in two rows of 10 on a straight reference,
# and the offsets put each row where the other started, so every robot must cross the
# other row while the formation moves on. Rows 12 m apart (outside every sensing disc at
# t0), 5.5 m between neighbours in a row: (7) holds (> 3.6 m) and b_ij = 5 m <= 5.5 m =
# the smallest ||l_i - l_j|| (eq. 21-22, condition (10)). u_od = 2 m/s: (26) asks
# k0 < 1/(2 (pi/2) 2) = 0.159; k0 = 0.15 lets a robot move sideways at up to
# k0 u_od^2 (pi/2) = 0.94 m/s, so the 12 m swap takes ~15-30 s.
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
    spacing: 5.5
    row_spacing: 12.0
    origin: [-24.75, -6.0]
  headings:
    mode: near_alpha_phi
  theta_hat0:
    fraction: 0.5

formation:
  offsets:                   # robots 0-9 go to y = +6, robots 10-19 to y = -6
    - [-24.75, 6]
    - [-19.25, 6]
    - [-13.75, 6]
    - [-8.25, 6]
    - [-2.75, 6]
    - [2.75, 6]
    - [8.25, 6]
    - [13.75, 6]
    - [19.25, 6]
    - [24.75, 6]
    - [-24.75, -6]
    - [-19.25, -6]
    - [-13.75, -6]
    - [-8.25, -6]
    - [-2.75, -6]
    - [2.75, -6]
    - [8.25, -6]
    - [13.75, -6]
    - [19.25, -6]
    - [24.75, -6]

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
