# Six robots form a regular hexagon that travels round a circle of radius 30 m.
# Offsets: hexagon of circumradius 8 m, so neighbours are 8 m apart (> b_ij = 5 m, so
# condition (10) and b_ij <= ||q_ijd|| of eq. (21)-(22) hold with room). They start on a
# wider hexagon (circumradius 11 m, neighbours 11 m apart: (7) holds, and nobody is in
# another's sensing disc) about q_od(0) = (30, 0), from rest, with headings drawn from the
# seed but represented within pi of alpha_phi(t0) (so none turns the long way round), and
# must close in while speeding up to u_od. u_od = 2 m/s constant:
# (26) asks k0 < 1/(2 (pi/2) 2) = 0.159.
# Measured over 20 s (formation-ctrl run ... --horizon 20 --json): ideal plant, no
# collision, closest gap 4.35 m, peak torque 468 N m; on MuJoCo the 300 N m limit
# saturates and the run stops at t = 9.6 s (non-finite torque near the barrier).
name: hexagon_circle
description: A hexagon of six robots on a circular reference of radius 30 m.
seed: 1
horizon: 60.0                # s; one lap takes 2 pi 30 / 2 = 94 s

team:
  count: 6
  model: diffdrive/diffdrive.xml
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  positions:
    generator: polygon
    radius: 11.0
    center: [30.0, 0.0]
  headings:
    mode: near_alpha_phi     # drawn from the seed, then within pi of alpha_phi(t0)
  omega0: [0.0, 0.0]
  theta_hat0:
    fraction: 0.5

formation:
  offsets:
    generator: polygon
    radius: 8.0

reference:
  kind: circle
  center: [0.0, 0.0]
  radius: 30.0               # m
  speed: 2.0                 # m/s
  phase0: 0.0                # rad: starts at (30, 0) heading +y
  ccw: true

gains:
  k0: 0.1
  k: 2.0
  L: 4.0
  Gamma: 0.2
  psi: arctan

plant:
  kind: mujoco

record:
  rate: 50.0
  trail_length: 20.0
