# Six TurtleBot3 Burgers (models/turtlebot3_burger: r = 0.033 m, b = 0.08 m, XL430-W250
# motors: 1.4 N m stall torque, 5.969 rad/s no-load speed, damping d = 0.2345 N m s/rad)
# keep a hexagon while following a circle, on MuJoCo, within their real motor limits.
# Every number below is derived from the robot, not copied from Section V:
#
# - R_lo = 0.15 m: the footprint about P0 is 0.124 m (hull box corner (-0.102, +-0.07) m;
#   wheels reach (+-0.033, +-0.089) m, i.e. the 178 mm width), plus 0.026 m for the
#   LDS-01's range error (+-15 mm below 0.5 m) and the hull's roundness. a_ij = 2 R_lo =
#   0.3 m then leaves >= 0.3 - 2 x 0.124 = 0.052 m between two hulls at the barrier.
# - R_hi = 3.3 m: the LDS-01 lidar (base_scan, 0.032 m behind P0 in the URDF) ranges to
#   3.5 m; 3.5 - 0.032 - 0.124 = 3.34 m keeps a whole neighbour hull in range.
# - Formation: hexagon of circumradius 1.2 m (neighbours 1.2 m apart > a_ij, eq. 10).
#   b_ij = 1.0 m <= min(R_hi, ||l_i - l_j||) (eq. 21-22): 0.2 m below the neighbour
#   spacing, so two robots each within the 0.1 m settle radius of their slots feel no
#   barrier; the band [a_ij, b_ij] is 0.7 m wide, over twice the 0.3 m initial errors.
# - Start: 0.3 m outside the slots (hexagon of 1.5 m: pairs 1.5 m apart, eq. 7), at rest,
#   heading along phi_od(0) = pi/2.
# - Reference speed u_od = 0.1 m/s, about half the top speed r omega_max = 0.197 m/s: at
#   u_od each wheel turns at 3.03 rad/s and damping alone takes d omega = 0.71 N m of the
#   1.4 N m. The circle (radius 3 m, w_od = 0.033 rad/s) changes wheel speeds by +-2.7 %.
# - k0 = 2.5 s/m: (26) asks k0 < 1/(2 (pi/2) 0.1) = 3.18 s/m. Then |u_i| <= u_od (1 +
#   sqrt(2) k0 u_od pi/2) = 0.156 m/s < 0.197 m/s: the virtual velocity is always reachable.
#   The position loop gain k0 u_od^2 = 0.025 1/s (time constant 40 s; (26) caps it at
#   u_od / pi = 0.032 1/s whatever k0), hence the 120 s horizon (3 time constants).
# - k = 0.5 1/s: heading time constant 2 s, well between the wheels (2 ms) and the
#   position loop (40 s); k |phi_ie| stays below the 1.2 rad/s of yaw rate the wheels have
#   left at u_od for |phi_ie| < 2.4 rad.
# - control_dt = 10 ms (100 Hz, as a ROS 2 base controller runs). The wheel time
#   constants Mbar/d are 2.4 ms (v) and 1.7 ms (w) << 10 ms, so within one held period
#   the wheel speed settles to its damping equilibrium and the sampled wheel loop
#   multiplies the speed error by -L/d per period: it needs L < d = 0.2345. L = 0.1
#   (0.43 d). Measured: L = 0.5 > d chatters (74 % saturated, 0.3 m/s wheel slip, the
#   Lyapunov function (44) rising within 5 s).
# - Gamma = 5: were the whole speed deficit of a halved damping estimate left in v_ie,
#   the estimates would adapt at Gamma u_od^2 / (d + L) = 0.15 1/s (7 s), between the
#   heading and position loops. theta_hat0 = Theta / 2 (a 50 % error on every unknown,
#   as in Section V). Measured: the position feedback takes up most of the deficit, so
#   they adapt far slower (below); Gamma = 20 settles at 26.5 s instead of 30.5 s with
#   the same final errors, and winds the estimate of mbar11 up to 22 x its true value.
# - torque_limit: model = the XL430's 1.4 N m stall torque (the actuators' ctrlrange).
# - plant.mujoco.timestep = 0.2 ms: the law's held torque steps every 10 ms and MuJoCo's
#   implicit wheel damping lags a torque step by e_BE(h, Mbar/d) (tests/
#   tests/plants/test_agreement.py): 11 % / 15 % (v / w) at the default 2 ms, 1.5 % / 2.0 % at
#   0.2 ms, within that test's 2.1 % bound. Smooth in-traction torques (sines of 1.0 and
#   0.8 N m) agree with eq. (5) to 0.07 % of peak v, 0.33 mm and 0.36 mrad over 10 s
#   already at 2 ms. The ideal plant (--plant ideal) is sampled at the same step (RK4).
#
# Measured (formation-ctrl run scenarios/turtlebot3_hexagon.yaml; inspect --json):
# completed, no contact, no safety violation, min gap 0.883 m (robots 1-2 at 112.5 s),
# settled (all within 0.1 m) at 30.5 s, final position error 0.039 m (mean 0.019 m),
# heading error 0.010 rad, peak torque 1.4 N m (requested up to 9.8 N m while starting
# from rest, saturated fraction 0.86 %, all in the first 5 s; after that <= 0.78 N m),
# wheel slip up to 0.073 m/s in the first 0.5 s, Lyapunov (44) never increasing;
# 105-167 s wall (48-67 s CPU) on the shared 2-core machine. The damping estimates
# reach 0.14 of the true 0.2345 by 120 s; the position errors carry the rest (a
# 0.02-0.04 m residual).
name: turtlebot3_hexagon
description: Six TurtleBot3 Burgers in a hexagon on a circle, with their real motor limits.
seed: 0
horizon: 120.0               # s; one lap takes 2 pi 3 / 0.1 = 188 s

team:
  count: 6
  model: turtlebot3_burger/turtlebot3_burger.xml
  R_lo: 0.15                 # m
  R_hi: 3.3                  # m
  positions:
    generator: polygon
    radius: 1.5              # m: 0.3 m outside the slots
    center: [3.0, 0.0]       # q_od(0)
  headings:
    mode: explicit
    values: [1.5707963267948966, 1.5707963267948966, 1.5707963267948966,
             1.5707963267948966, 1.5707963267948966, 1.5707963267948966]  # phi_od(0), rad
  omega0: [0.0, 0.0]         # at rest
  theta_hat0:
    fraction: 0.5

formation:
  offsets:
    generator: polygon
    radius: 1.2              # m

reference:
  kind: circle
  center: [0.0, 0.0]
  radius: 3.0                # m
  speed: 0.1                 # m/s
  phase0: 0.0                # rad: starts at (3, 0) heading +y
  ccw: true

gains:
  k0: 2.5                    # s/m
  k: 0.5                     # 1/s
  L: 0.1                     # N m s/rad, < d = 0.2345
  Gamma: 5.0
  psi: arctan
  bump: polynomial
  p: 4
  a_ij: 0.3                  # m, = R_lo_i + R_lo_j
  b_ij: 1.0                  # m

plant:
  kind: mujoco
  mujoco:
    timestep: 0.0002         # s
  ideal:
    mode: sampled
    substep: 0.0002          # s

control_dt: 0.01             # s
torque_limit: model          # 1.4 N m

record:
  rate: 20.0                 # Hz
  trail_length: 30.0         # s
