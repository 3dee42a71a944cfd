# The Fig. 4 team of [Do2008] from the start of scenarios/paper_fig4_physical.yaml (the
# formation's decagon enlarged to 12 m, each robot 2 m outside its place, headings drawn
# from seed 0) on MuJoCo with 300 N m motors, driven by the consensus baseline (kind:
# consensus, docs/controllers.md) instead of the paper's law. The baseline has no
# collision avoidance: it completes without contact because from this start no robot
# has to cross the team. Measured in closed loop on MuJoCo with the per-robot
# controllers on the ideal channel (tests/controllers/test_consensus_closed_loop.py),
# 60 s: no contact, closest pair (P0 to P0) 4.70 m, peak torque 300 N m (clipped at
# the start), every position error < 0.1 m from t = 7.5 s on, < 1e-3 m at 60 s.
name: consensus_fig4_physical
description: >
  Fig. 4 team of [Do2008] on MuJoCo from the enlarged decagon start, 300 N m per wheel,
  consensus baseline instead of the paper's law.
seed: 0                      # initial headings drawn from this seed, uniform in [0, 2 pi)
horizon: 60.0                # s

team:
  count: 10
  model: diffdrive/diffdrive.xml
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  positions:                 # 12 [sin((i-1) 2 pi/10), cos((i-1) 2 pi/10)]
    generator: polygon
    radius: 12.0
  headings:
    mode: drawn              # the physical variant's headings up to whole turns
  omega0: [0.0, 0.0]         # rad/s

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

controller:
  kind: consensus
  params: {}                 # the defaults (docs/controllers.md)

plant:
  kind: mujoco
  mujoco:
    timestep: 0.002          # s

control_dt: 0.01             # s, five physics steps
torque_limit: 300.0          # N m per wheel, the model's actuator range

record:
  rate: 50.0                 # Hz
  trail_length: 20.0         # s
