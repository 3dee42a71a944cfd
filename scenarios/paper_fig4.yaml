# Section V of K. D. Do, "Formation Tracking Control of Unicycle-Type Mobile Robots With
# Limited Sensing Ranges", IEEE TCST 2008 (Fig. 4), on MuJoCo, with the law taken
# literally: the controller runs every physics step (control_dt: null) and the torque
# limit is the model's actuator range (torque_limit: model). Every field: README.md.
name: paper_fig4
description: >
  Section V of [Do2008]: 10 robots from two rings track a sinusoid in a regular decagon.
seed: 0                      # initial headings drawn from this seed, uniform in [0, 2 pi)
horizon: 60.0                # s

team:
  count: 10                  # N = 10
  model: diffdrive/diffdrive.xml   # the paper's robot (models/diffdrive)
  R_lo: 1.8                  # m, safety radius (R underbar)
  R_hi: 5.0                  # m, sensing radius (R overbar)
  positions:                 # x_i = R0 sin((i-1) 2 pi/6), y_i = R0 cos((i-1) 2 pi/6)
    generator: paper_rings
    outer_radius: 9.0        # R0 = 9 for i = 1..6
    inner_radius: 5.0        # R0 = 5 for i = 7..10
    per_ring: 6
  headings:
    mode: drawn              # used as drawn (no re-representation near alpha_phi)
  omega0: [0.0, 0.0]         # omega_1i = omega_2i = 0, rad/s
  theta_hat0:
    fraction: 0.5            # "half of their true values"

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

gains:
  k0: 0.1                    # (26): k0 < 1/(2 (pi/2) 2 sqrt 2) = 0.1125
  k: 2.0                     # k_i
  L: 4.0                     # L_i = 4 I_2
  Gamma: 0.2                 # Gamma_i = 0.2 I_8 (the paper prints I_6; Theta has 8 terms)
  psi: arctan
  bump: polynomial
  p: 4
  a_ij: null                 # default R_lo_i + R_lo_j = 2 R_lo = 3.6 m
  b_ij: null                 # default min(R_hi_i, R_hi_j) = R_hi = 5 m

plant:
  kind: mujoco
  mujoco:
    timestep: 0.002          # s, the model's own step

control_dt: null             # = plant.mujoco.timestep: the law evaluated every physics step
torque_limit: model          # the model's actuator range

adaptation:
  enabled: true

record:
  rate: 50.0                 # Hz
  trail_length: 20.0         # s
