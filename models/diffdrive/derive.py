"""Reproduce every derived number of diffdrive.xml and README.md from the paper's constants.

Run: /work/venv/bin/python models/diffdrive/derive.py
"""

import math

from formation_ctrl.params import PAPER_ROBOT as P

G = 9.81
X_CASTER = 0.9  # caster contact 0.9 m ahead of P0 (README, choice 2)
MU = 1.0  # wheel-floor friction (README, choice 3)
DECK = 0.2  # thickness of the uniform disc that stands for the chassis [m]

R_hull = math.sqrt(2.0 * P.I_c / P.m_c)  # uniform disc of mass m_c with yaw inertia I_c
I_roll = P.I_c / 2.0 + P.m_c * DECK**2 / 12.0  # the same disc about a diameter
N_wheel = 0.5 * G * (P.m_c * (1.0 - P.a / X_CASTER) + 2.0 * P.m_w)  # static load per wheel
N_caster = G * P.m_c * P.a / X_CASTER

print(f"hull radius sqrt(2 I_c / m_c)          = {R_hull!r} m")
print(f"hull reach ahead of P0 (a + R)           = {P.a + R_hull:.4f} m  (R_lo = 1.8 m)")
print(f"chassis roll/pitch inertia I_c/2 + m_c h^2/12 = {I_roll:.4f} kg m^2")
print(f"static load: per wheel {N_wheel:.2f} N, caster {N_caster:.2f} N")
print(
    f"traction per wheel mu N                  = {MU * N_wheel:.1f} N "
    f"= {MU * N_wheel * P.r:.1f} N m of wheel torque beyond damping"
)
print(f"m = {P.m}, I = {P.I:.4f}, m11 = {P.m11:.6f}, m12 = {P.m12:.6f}, c = {P.c:.6f}")
print(
    f"Mbar = diag({P.M_bar[0, 0]:.6f}, {P.M_bar[1, 1]:.6f}), time constants "
    f"{1e3 * P.M_bar[0, 0] / P.d11:.1f} ms (v), {1e3 * P.M_bar[1, 1] / P.d11:.1f} ms (w)"
)
v_200 = P.r * 400.0 / (2.0 * P.d11)
print(f"steady v = r (tau1 + tau2) / (2 d) at 200 N m per wheel: {v_200:.1f} m/s")
