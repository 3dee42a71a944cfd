"""The closed-form reference curves of :mod:`formation_ctrl.reference` sampled in compiled
code: what a compiled right-hand side reads the common reference q_od(t) from (eq. 8-9 of
[Do2008]).

:func:`compiled_form` describes a curve by a code and a parameter vector;
:func:`sample_row` evaluates it at a time, with ``Curve.sample`` 's formulas in the same
order (eq. 9 as :func:`formation_ctrl.reference._from_derivatives` writes it) and the C
library's elementary functions (numpy's may differ in the last bit; tested to 1e-12).
The sinusoid of Section V, the straight line and the circle; the waypoint spline has no
compiled sampler (its callers keep the Python path).
"""

from __future__ import annotations

import math

import numpy as np

from formation_ctrl.jit import jit
from formation_ctrl.reference import Circle, Sinusoid, StraightLine

CURVE_SINUSOID, CURVE_LINE, CURVE_CIRCLE = 0, 1, 2
"""The curve codes of :func:`compiled_form`."""
SAMPLE_SIZE = 12
"""The row :func:`sample_row` writes: ``q_od`` (2), ``q_od_dot`` (2), ``q_od_ddot`` (2),
``phi_od, phi_od_dot, phi_od_ddot, u_od, u_od_dot, u_od_ddot``: the fields of
:class:`formation_ctrl.reference.ReferenceSample` in their order."""


def compiled_form(ref: object) -> tuple[int, np.ndarray] | None:
    """``(curve code, parameters)`` of ``ref`` for :func:`sample_row`, or None for a curve
    without a compiled sampler (the waypoint spline, any other object)."""
    if isinstance(ref, Sinusoid):
        return CURVE_SINUSOID, np.array([ref.amplitude, ref.wavenumber, ref.s_dot, ref.s0])
    if isinstance(ref, StraightLine):
        e = (np.cos(ref.heading), np.sin(ref.heading))
        return CURVE_LINE, np.array([*ref.start, ref.heading, ref.speed, *e])
    if isinstance(ref, Circle):
        sigma = 1.0 if ref.ccw else -1.0
        return CURVE_CIRCLE, np.array([*ref.center, ref.radius, ref.speed, ref.phase0, sigma])
    return None


@jit
def sample_row(curve: int, prm: np.ndarray, t: float, out: np.ndarray) -> None:
    """Eq. (8)-(9) of [Do2008]: the reference at time t [s] into ``out``
    (:data:`SAMPLE_SIZE`,) for the curve :func:`compiled_form` described."""
    q = np.empty((4, 2))  # q_od and its first three time derivatives
    if curve == CURVE_SINUSOID:
        A, k, sd = prm[0], prm[1], prm[2]
        s = prm[3] + sd * t
        c, sn = math.cos(k * s), math.sin(k * s)
        q[0, 0], q[0, 1] = s, A * sn
        q[1, 0], q[1, 1] = sd, A * k * sd * c
        q[2, 0], q[2, 1] = 0.0, -A * k**2 * sd**2 * sn
        q[3, 0], q[3, 1] = 0.0, -A * k**3 * sd**3 * c
        phi = math.atan(A * k * c)
    elif curve == CURVE_LINE:
        speed, ex, ey = prm[3], prm[4], prm[5]
        q[0, 0], q[0, 1] = prm[0] + speed * t * ex, prm[1] + speed * t * ey
        q[1, 0], q[1, 1] = speed * ex, speed * ey
        q[2:] = 0.0
        phi = prm[2]
    else:
        radius, speed, sigma = prm[2], prm[3], prm[5]
        w = speed / radius
        theta = prm[4] + sigma * w * t
        rc, rs = math.cos(theta), math.sin(theta)
        q[0, 0], q[0, 1] = prm[0] + radius * rc, prm[1] + radius * rs
        q[1, 0], q[1, 1] = sigma * speed * -rs, sigma * speed * rc
        q[2, 0], q[2, 1] = -speed * w * rc, -speed * w * rs
        q[3, 0], q[3, 1] = -sigma * speed * w**2 * -rs, -sigma * speed * w**2 * rc
        phi = theta + sigma * math.pi / 2.0
    q1, q2, q3 = q[1], q[2], q[3]
    u = math.hypot(q1[0], q1[1])
    u_dot = (q1[0] * q2[0] + q1[1] * q2[1]) / u
    u_ddot = ((q2[0] * q2[0] + q2[1] * q2[1]) + (q1[0] * q3[0] + q1[1] * q3[1]) - u_dot**2) / u
    phi_dot = (q1[0] * q2[1] - q1[1] * q2[0]) / u**2
    phi_ddot = (q1[0] * q3[1] - q1[1] * q3[0]) / u**2 - 2.0 * phi_dot * u_dot / u
    out[0:2], out[2:4], out[4:6] = q[0], q1, q2
    out[6], out[7], out[8] = phi, phi_dot, phi_ddot
    out[9], out[10], out[11] = u, u_dot, u_ddot
