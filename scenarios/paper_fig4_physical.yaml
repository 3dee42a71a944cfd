# The Fig. 4 team of [Do2008] on MuJoCo with a real actuator and a real control period —
# the paper's robot, law, gains (k0, k, L, Gamma), reference, formation and theta_hat(0)
# unchanged — plus exactly these named deviations, each off by default in the testbed and
# each recorded (this text is logged into the recording). Measurements and the options
# that did not work: docs/paper_on_physics.md (script: docs/physics_study.py).
#
#  1. START (team.positions, team.headings): the robots start on the formation's own
#     decagon enlarged to radius 12 m (each 2 m outside its place q_id(0); every pair
#     7.4 m apart, outside the sensing band b_ij = 5 m), instead of the paper's two rings
#     of 9 m and 5 m, from which the inner robots must cross the team. Headings drawn
#     from the seed as in the paper and represented within pi of alpha_phi_i(t0)
#     (headings.mode: near_alpha_phi, derivation.md §3). On MuJoCo no option below makes
#     the ring start work (docs/paper_on_physics.md: every ring variant collides with the
#     barrier a_ij within 2.4 s, whatever the adaptation setting, period or gains).
#  2. ACTUATOR (torque_limit): 300 N m per wheel, the model's actuator range (about 1.5 x
#     the law's steady demand of ~200 N m at cruising speed), clipped.
#  3. CONTROL PERIOD (control_dt): 2 ms, zero-order hold, = the physics step.
#  4. ANTI-WINDUP (adaptation.freeze_while_saturated): the update law (46) is paused for
#     a robot while one of its wheel torques is clipped.
#  5. PROJECTION (adaptation.projection): theta_hat kept in known bounds, every term of
#     Theta within [0.25, 4] x its true value, the cross terms d12, d21 (true 0) in
#     [-2, 2] N m s. theta_hat(0) = Theta/2 lies inside.
name: paper_fig4_physical
description: >
  Fig. 4 team of [Do2008] on MuJoCo, 300 N m per wheel, 2 ms control period, anti-windup and
  projection of the estimate, starting on an enlarged decagon (2 m outside the places).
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

record:
  rate: 50.0                 # Hz
  trail_length: 20.0         # s
