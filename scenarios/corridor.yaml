# A corridor narrower than the formation: four of the paper's robots in a diamond 11.3 m
# across (offsets 5.66 m from the centre, every pair 8 m apart, outside b_ij = 5 m) follow
# a straight reference along x at 1 m/s. Two walls funnel the whole arena into a corridor
# 9 m wide (inner faces at y = +-4.35 m) from x = 20 m to x = 45 m: each wall runs from the
# arena's edge (y = +-19.5 m at x = 10 m) down to the corridor and along it, so the team
# can only go through it, and its flank robots (at y = +-5.66 m) cannot keep their
# places there. The paper's law [Do2008] knows nothing of walls: they run into the
# funnel. With a safety filter (`--set safety_filter.kind=barrier`, docs/safety.md) every
# safety disc stays off the walls: measured over 25 s, no contact, min obstacle clearance
# 0.28 m (unfiltered: -0.54 m); tests/runner/test_safety_run.py runs a 6 s start nearer
# the funnel both ways.
# Measured (formation-ctrl run scenarios/corridor.yaml, MuJoCo, 60 s): completed, no
# robot-robot contact (min gap 1.81 m); the front and rear robots pass, the flank robots
# are held at the funnel (final position error 43 m): obstacle_contacts 23917 (pair,
# tick), 1419 contact episodes (a hull pushed along a wall touches and leaves it again and
# again), min_obstacle_clearance_m -0.54, wheel slip up to 3.9 m/s, requested torque up
# to 2.8e5 N m (clipped at 300).
name: corridor
description: >
  Four robots in a diamond 11.3 m across following a line at 1 m/s, funnelled into a corridor
  9 m wide (x = 20 .. 45 m): the formation does not fit; the paper's law ignores walls.
seed: 0
horizon: 60.0                # s

team:
  count: 4
  model: diffdrive/diffdrive.xml
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  positions:                 # at their places q_od(0) + l_i
    generator: polygon
    radius: 5.657
  headings:
    mode: explicit
    values: [0.0, 0.0, 0.0, 0.0]   # rad, along the reference
  omega0: [6.6667, 6.6667]   # rad/s: v = r omega = 1 m/s = u_od
  theta_hat0:
    fraction: 1.0

formation:
  offsets:                   # (0, 5.657), (5.657, 0), (0, -5.657), (-5.657, 0)
    generator: polygon
    radius: 5.657

reference:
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

world:
  obstacles:
    - {shape: wall, points: [[10.0, 19.5], [20.0, 4.5], [45.0, 4.5]], thickness: 0.3}
    - {shape: wall, points: [[10.0, -19.5], [20.0, -4.5], [45.0, -4.5]], thickness: 0.3}
  arena: {min: [-15.0, -20.0], max: [90.0, 20.0]}
  floor: {friction: 1.0}

plant:
  kind: mujoco
  mujoco:
    timestep: 0.002

record:
  rate: 20.0                 # Hz
  trail_length: 20.0         # s
