# A corridor narrower than the formation: four of the paper's robots in a diamond 11.3 m
# across (offsets 5.66 m from the centre, every pair 8 m apart, outside b_ij = 5 m) follow
# a straight reference along x at 1 m/s, into a corridor of two walls 9 m apart (inner
# faces at y = +-4.35 m) from x = 15 m to x = 45 m. The robots at y = +-5.66 m cannot keep
# their places inside it: the paper's law [Do2008] knows nothing of walls, so they run
# into them (robot-obstacle contacts; the physics holds them back) until the corridor
# ends. With a safety filter (issue 12, later) the same start is the test that it keeps
# every safety disc off the walls. Arena: a rectangle well around the course.
# Measured (formation-ctrl run scenarios/corridor.yaml, MuJoCo, 60 s): completed, no
# robot-robot contact, min gap 2.11 m; obstacle_contacts 9076 (pair, tick), 992 contact
# episodes (a hull sliding along a wall touches and leaves it again and again),
# min_obstacle_clearance_m -0.77, wheel slip up to 1.93 m/s while pushing on a wall.
name: corridor
description: >
  Four robots in a diamond 11.3 m across following a line at 1 m/s through a corridor of two
  walls 9 m apart (x = 15 .. 45 m): the formation does not fit; the paper's law ignores walls.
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
    - {shape: wall, points: [[15.0, 4.5], [45.0, 4.5]], thickness: 0.3}
    - {shape: wall, points: [[15.0, -4.5], [45.0, -4.5]], thickness: 0.3}
  arena: {min: [-15.0, -20.0], max: [90.0, 20.0]}
  floor: {friction: 1.0}

plant:
  kind: mujoco
  mujoco:
    timestep: 0.002

record:
  rate: 20.0                 # Hz
  trail_length: 20.0         # s
