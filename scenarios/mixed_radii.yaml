# A mixed team: six robots with different safety radii R_lo and sensing radii R_hi.
# With the Section V defaults a_ij = R_lo_i + R_lo_j and b_ij = min(R_hi_i, R_hi_j):
# the largest barrier is 2.2 + 2.0 = 4.2 m and the smallest sensing range 5 m, so
# R_lo_i + R_lo_j <= a_ij < b_ij <= min(R_hi_i, R_hi_j) holds for every pair (eq. 21-22)
# and Assumption 1.1 (R_hi_i > R_lo_i + R_lo_j) follows. Offsets: hexagon of
# circumradius 10 m, neighbours 10 m apart >= every b_ij (<= 8 m), condition (10) and
# b_ij <= ||q_ijd||. Start on one ring of 12 m: neighbours 12 m apart, (7) holds.
# u_od <= 1.5 sqrt(1 + 0.5^2) = 1.68 m/s: (26) asks k0 < 1/(pi 1.68) = 0.190.
# Measured on MuJoCo over 20 s (formation-ctrl run ... --horizon 20 --json): completed,
# no contact or safety violation, closest gap 5.41 m; the law asked up to 8.0e3 N m and
# the 300 N m limit held it 8 % of the time.
name: mixed_radii
description: Six robots with different safety and sensing radii track a gentle sinusoid.
seed: 2
horizon: 60.0

team:
  count: 6
  names: [scout, hauler, tank, rover, giant, medic]
  model: diffdrive/diffdrive.xml
  R_lo: [1.5, 1.8, 2.0, 1.6, 2.2, 1.8]    # m
  R_hi: [5.0, 6.0, 7.0, 5.5, 8.0, 6.0]    # m
  positions:
    generator: paper_rings
    outer_radius: 12.0
    inner_radius: 6.0        # unused: all six are on the outer ring
    per_ring: 6
  headings:
    mode: drawn
  theta_hat0:
    fraction: 0.5

formation:
  offsets:
    generator: polygon
    radius: 10.0

reference:
  kind: sinusoid
  amplitude: 5.0             # m
  wavenumber: 0.1            # rad/m
  s_dot: 1.5                 # m/s
  s0: 0.0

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
  trail_length: 20.0
