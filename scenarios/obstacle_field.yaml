# The Fig. 4 team of [Do2008] through a field of cylinders: scenarios/paper_fig4_physical.yaml
# (the paper's robot, law, gains, reference q_od = [s, 10 sin(0.1 s)], s_dot = 2 m/s,
# formation and theta_hat(0), with its five named deviations: decagon start, 300 N m,
# 2 ms, anti-windup, projection) unchanged, in a world of 27 upright cylinders of radius
# 1 m in staggered rows 14 m apart from x = 30 m to x = 100 m, 12 m apart across, over
# the whole band the team sweeps (|y| <= 24 m), inside an arena. The law does not sense
# obstacles: which robots hit which cylinders is what the recording shows
# (obstacle_contact events, min_obstacle_clearance_m). With the safety filter
# (--set safety_filter.kind=barrier, 10 seeds, docs/paper_on_physics.md's seed table) no
# robot touches a cylinder, but every run still stops (median 21.7 s). Measured
# (formation-ctrl run scenarios/obstacle_field.yaml, MuJoCo, seed 0): stopped at
# t = 13.9 s, exit code 1 — cylinders knocked robots off their paths (48 contact episodes, 1532 (pair, tick) contacts, clearance -0.66 m, slip up to
# 6.2 m/s) into each other's barrier a_ij, where the law's torque became non-finite
# (robot_00 - robot_02, one safety violation). Without the cylinders the same start
# completes (paper_fig4_physical.yaml).
name: obstacle_field
description: >
  Fig. 4 team of [Do2008] through a field of 27 cylinders on MuJoCo, 300 N m per wheel, 2 ms
  control period, anti-windup and projection of the estimate, starting on an enlarged decagon
  (2 m outside the places). The law does not sense obstacles.
seed: 0                      # initial headings drawn from this seed, uniform in [0, 2 pi)
horizon: 60.0                # s

team:
  count: 10                  # N = 10
  model: diffdrive/diffdrive.xml   # the paper's robot (models/diffdrive)
  R_lo: 1.8                  # m, safety radius (R underbar)
  R_hi: 5.0                  # m, sensing radius (R overbar)
  positions:                 # deviation 1: 12 [sin((i-1) 2 pi/10), cos((i-1) 2 pi/10)]
    generator: polygon
    radius: 12.0
  headings:
    mode: near_alpha_phi     # deviation 1: drawn, then within pi of alpha_phi_i(t0)
  omega0: [0.0, 0.0]         # omega_1i = omega_2i = 0, rad/s (as in the paper)
  theta_hat0:
    fraction: 0.5            # "half of their true values" (as in the paper)

formation:
  offsets:                   # l_i = 10 [sin((i-1) 2 pi/N), cos((i-1) 2 pi/N)]
    generator: polygon
    radius: 10.0

reference:                   # q_od = [s, 10 sin(0.1 s)], s_dot = 2: u_od in [2, 2 sqrt 2] m/s
  kind: sinusoid
  amplitude: 10.0
  wavenumber: 0.1
  s_dot: 2.0
  s0: 0.0

gains:                       # the paper's
  k0: 0.1                    # (26): k0 < 1/(2 (pi/2) 2 sqrt 2) = 0.1125
  k: 2.0
  L: 4.0
  Gamma: 0.2                 # Gamma_i = 0.2 I_8
  psi: arctan
  bump: polynomial
  p: 4
  a_ij: null                 # 2 R_lo = 3.6 m
  b_ij: null                 # R_hi = 5 m

plant:
  kind: mujoco
  mujoco:
    timestep: 0.002          # s, the model's own step

control_dt: 0.002            # deviation 3: s, a real controller's period (zero-order hold)
torque_limit: 300.0          # deviation 2: N m per wheel = the model's actuator range

adaptation:
  enabled: true
  freeze_while_saturated: true   # deviation 4: anti-windup
  projection:                    # deviation 5: [b c, d11, d12, m11, c/b, d21, d22, m22]
    lower: [0.0253125, 2.5, -2.0, 0.09125, 0.10125, -2.0, 2.5, 0.2130875]
    upper: [0.405, 40.0, 2.0, 1.46, 1.62, 2.0, 40.0, 3.4094]

world:
  obstacles:                 # rows at x = 30, 44, ..., 100 m; every other row shifted 6 m
    - {shape: cylinder, center: [30.0, -24.0], radius: 1.0}
    - {shape: cylinder, center: [30.0, -12.0], radius: 1.0}
    - {shape: cylinder, center: [30.0, 0.0], radius: 1.0}
    - {shape: cylinder, center: [30.0, 12.0], radius: 1.0}
    - {shape: cylinder, center: [30.0, 24.0], radius: 1.0}
    - {shape: cylinder, center: [44.0, -18.0], radius: 1.0}
    - {shape: cylinder, center: [44.0, -6.0], radius: 1.0}
    - {shape: cylinder, center: [44.0, 6.0], radius: 1.0}
    - {shape: cylinder, center: [44.0, 18.0], radius: 1.0}
    - {shape: cylinder, center: [58.0, -24.0], radius: 1.0}
    - {shape: cylinder, center: [58.0, -12.0], radius: 1.0}
    - {shape: cylinder, center: [58.0, 0.0], radius: 1.0}
    - {shape: cylinder, center: [58.0, 12.0], radius: 1.0}
    - {shape: cylinder, center: [58.0, 24.0], radius: 1.0}
    - {shape: cylinder, center: [72.0, -18.0], radius: 1.0}
    - {shape: cylinder, center: [72.0, -6.0], radius: 1.0}
    - {shape: cylinder, center: [72.0, 6.0], radius: 1.0}
    - {shape: cylinder, center: [72.0, 18.0], radius: 1.0}
    - {shape: cylinder, center: [86.0, -24.0], radius: 1.0}
    - {shape: cylinder, center: [86.0, -12.0], radius: 1.0}
    - {shape: cylinder, center: [86.0, 0.0], radius: 1.0}
    - {shape: cylinder, center: [86.0, 12.0], radius: 1.0}
    - {shape: cylinder, center: [86.0, 24.0], radius: 1.0}
    - {shape: cylinder, center: [100.0, -18.0], radius: 1.0}
    - {shape: cylinder, center: [100.0, -6.0], radius: 1.0}
    - {shape: cylinder, center: [100.0, 6.0], radius: 1.0}
    - {shape: cylinder, center: [100.0, 18.0], radius: 1.0}
  arena: {min: [-25.0, -40.0], max: [140.0, 40.0]}

record:
  rate: 50.0                 # Hz
  trail_length: 20.0         # s
