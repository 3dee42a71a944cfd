# The smoke team (scenarios/smoke.yaml: three of the paper's robots about 1 m from their
# places in a triangle, rolling at the reference's 1 m/s) driven by the consensus baseline
# (kind: consensus, formation_ctrl/controllers/consensus.py, docs/controllers.md) instead
# of the paper's law, for 30 s. Measured in closed loop on MuJoCo with the per-robot
# controllers on the ideal channel (tests/controllers/test_consensus_closed_loop.py):
# every position error |q_i - q_od - l_i| < 0.1 m from t = 2.7 s on (1.0 m at t = 0),
# < 1e-4 m at 30 s; closest pair 9.27 m, no contact, peak torque 200 N m (limit 300).
name: consensus_smoke
description: Three robots near their slots in a triangle on a straight line, consensus baseline, 30 s.
seed: 0
horizon: 30.0                # s

team:                        # = scenarios/smoke.yaml's team
  count: 3
  model: diffdrive/diffdrive.xml
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  positions:
    - [-0.8, 5.4]
    - [4.6, -3.6]
    - [-5.8, -2.4]
  headings:
    mode: explicit
    values: [0.1, -0.1, 0.0] # rad, near phi_od = 0
  omega0: [6.6667, 6.6667]   # rad/s: v = r omega = 1 m/s = u_od, w = 0

formation:
  offsets:                   # equilateral triangle of side 10.4 m
    generator: polygon
    radius: 6.0

reference:                   # u_od = 1 m/s along x
  kind: line
  start: [0.0, 0.0]
  heading: 0.0
  speed: 1.0

controller:
  kind: consensus
  params:                    # the defaults, written out (docs/controllers.md)
    ell: 0.5                 # m, the point ahead of the axle
    k_p: 1.0                 # 1/s, own formation error
    k_c: 0.5                 # 1/s, consensus over the robots heard
    v_max: 4.0               # m/s
    w_max: 3.0               # rad/s
    damping: 10.0            # N m s/rad, nominal wheel damping (the paper's Section V)
    k_omega: 5.0             # N m s/rad, wheel-speed P
    k_i: 20.0                # N m/rad, wheel-speed I

plant:
  kind: mujoco
  mujoco:
    timestep: 0.002

control_dt: 0.01             # s, five physics steps
torque_limit: 300.0          # N m per wheel, the model's actuator range

record:
  rate: 20.0                 # Hz
  trail_length: 5.0          # s
