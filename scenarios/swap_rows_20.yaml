# Collision avoidance under stress: 20 robots in two rows of 10 on a straight reference,
# and the offsets put each row where the other started, so every robot must cross the
# other row (robot k and robot k + 10 swap places) while the formation moves on. The
# rows are staggered by 2 m: with them aligned, each swapping pair is mirror-symmetric
# about the reference and the law holds it at a saddle (measured: stuck 8 m short at
# 20 s). Rows 12 m apart and 8 m between neighbours in a row, both beyond every sensing disc (R_hi = 5 m), so nobody interacts at t0: (7) holds
# (> 3.6 m), and b_ij = 5 m <= 8 m = the smallest ||l_i - l_j|| (eq. 21-22, (10)).
# Everyone starts heading along the reference and rolling at its speed, so the swap is
# the only demand. u_od = 2 m/s: (26) asks k0 < 1/(2 (pi/2) 2) = 0.159; k0 = 0.15 lets
# a robot move sideways at up to k0 u_od^2 (pi/2) = 0.94 m/s.
# Measured (formation-ctrl run ... --json): on the ideal plant (--plant ideal, 40 s) the
# swap completes, no collision, closest gap 0.64 m at t = 1.9 s, position errors 0.15 m
# at 40 s, but the law asks up to 4.1e4 N m; on MuJoCo with the model's 300 N m limit
# the robots cannot brake in time and the run stops at t = 4.6 s (non-finite torque:
# a pair inside the barrier a_ij). That gap between law and motors is the point.
name: swap_rows_20
description: Two rows of ten robots swap sides while following a straight line.
seed: 3
horizon: 90.0                # s

team:
  count: 20
  model: diffdrive/diffdrive.xml
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  positions:                 # robots 0-9 at y = -6, robots 10-19 at y = +6, 2 m to the right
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
    - [-34, 6]
    - [-26, 6]
    - [-18, 6]
    - [-10, 6]
    - [-2, 6]
    - [6, 6]
    - [14, 6]
    - [22, 6]
    - [30, 6]
    - [38, 6]
  headings:
    mode: explicit           # along the reference (phi_od = 0)
    values: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
  omega0: [13.3333, 13.3333] # rad/s: v = r omega = 2 m/s = u_od
  theta_hat0:
    fraction: 0.5

formation:
  offsets:                   # robot k goes to where robot k+10 started, and back
    - [-34, 6]
    - [-26, 6]
    - [-18, 6]
    - [-10, 6]
    - [-2, 6]
    - [6, 6]
    - [14, 6]
    - [22, 6]
    - [30, 6]
    - [38, 6]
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
