# Section V of [Do2008] (Fig. 4) on the ideal plant: the paper's own dynamics (5)-(6)
# integrated with an adaptive solver under continuous-time control and unlimited torque,
# i.e. the setting in which Theorem 1 holds. Identical to paper_fig4.yaml except for the
# plant; `formation-ctrl run scenarios/paper_fig4.yaml --plant ideal` gives the same run.
# Expect torque peaks of order 1e8 N m in the first milliseconds (derivation.md §8).
name: paper_fig4_ideal
description: >
  Section V of [Do2008] on the ideal plant (eq. 5), continuous-time control, unlimited torque.
seed: 0                      # initial headings drawn from this seed, uniform in [0, 2 pi)
horizon: 60.0                # s

team:
  count: 10
  model: diffdrive/diffdrive.xml   # true parameters of the ideal plant come from here
  R_lo: 1.8                  # m
  R_hi: 5.0                  # m
  positions:
    generator: paper_rings
    outer_radius: 9.0
    inner_radius: 5.0
    per_ring: 6
  headings:
    mode: drawn
  omega0: [0.0, 0.0]         # rad/s
  theta_hat0:
    fraction: 0.5

formation:
  offsets:
    generator: polygon
    radius: 10.0

reference:
  kind: sinusoid
  amplitude: 10.0
  wavenumber: 0.1
  s_dot: 2.0
  s0: 0.0

gains:
  k0: 0.1
  k: 2.0
  L: 4.0
  Gamma: 0.2
  psi: arctan
  bump: polynomial
  p: 4

plant:
  kind: ideal
  ideal:
    mode: continuous         # the law evaluated continuously, not sampled
    method: DOP853           # adaptive Runge-Kutta; the first ~10 ms need steps ~1e-6 s
    rtol: 1.0e-10
    atol: 1.0e-10

control_dt: null             # continuous-time control has no period
torque_limit: null           # unlimited, as in the paper (eq. 5 has no actuator)

record:
  rate: 50.0                 # Hz
  trail_length: 20.0         # s
