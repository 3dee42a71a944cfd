"""The closed-form reference curves of :mod:`formation_ctrl.reference` sampled in compiled
code: what a compiled right-hand side reads the common reference q_od(t) from (eq. 8-9 of
[Do2008]).

:func:`compiled_form` describes a curve by a code and a parameter vector;
:func:`sample_row` evaluates it at a time, with ``Curve.sample`` 's formulas in the same
order (eq. 9 as :func:`formation_ctrl.reference._from_derivatives` writes it) and the C
library's elementary functions (numpy's may differ in the last bit; tested to 1e-12).
The sinusoid of Section V, the straight line and the circle; the waypoint spline has no
compiled sampler (its callers keep the Python path). :class:`CompiledReference` is such a
curve as a run samples it: the same numbers as :class:`ReferenceSample` objects for the
Python tick and as the stages' reference vectors, many at once, for the compiled ticks.
"""

from __future__ import annotations

import math

import numpy as np

from formation_ctrl.control.compiled.records import (
    REF_COS_PHI_OD,
    REF_PHI_OD,
    REF_Q_OD,
    REF_Q_OD_DDDOT,
    REF_Q_OD_DDOT,
    REF_Q_OD_DOT,
    REF_SIN_PHI_OD,
    REF_U_OD,
    REF_U_OD_DDOT,
    REF_U_OD_DOT,
)
from formation_ctrl.jit import jit
from formation_ctrl.reference import Circle, Reference, ReferenceSample, Sinusoid, StraightLine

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


@jit
def write_ref(row: np.ndarray, out: np.ndarray) -> None:
    """A :func:`sample_row` row as the stages' reference vector (the layout of
    :func:`formation_ctrl.control.compiled.records.ref_vector`), ``q_od_dddot`` by
    :func:`formation_ctrl.reference.q_od_dddot_of`."""
    phi, phi_dot, phi_ddot, u, u_dot, u_ddot = row[6], row[7], row[8], row[9], row[10], row[11]
    c, s = math.cos(phi), math.sin(phi)
    along = u_ddot - u * phi_dot**2
    across = 2.0 * u_dot * phi_dot + u * phi_ddot
    out[REF_Q_OD : REF_Q_OD + 2] = row[0:2]
    out[REF_Q_OD_DOT : REF_Q_OD_DOT + 2] = row[2:4]
    out[REF_Q_OD_DDOT : REF_Q_OD_DDOT + 2] = row[4:6]
    out[REF_Q_OD_DDDOT] = along * c + across * -s
    out[REF_Q_OD_DDDOT + 1] = along * s + across * c
    out[REF_COS_PHI_OD], out[REF_SIN_PHI_OD], out[REF_PHI_OD] = c, s, phi
    out[REF_U_OD], out[REF_U_OD_DOT], out[REF_U_OD_DDOT] = u, u_dot, u_ddot


@jit
def ref_vectors(curve: int, prm: np.ndarray, times: np.ndarray, out: np.ndarray) -> None:
    """Eq. (8)-(9) at each of ``times`` (S,) [s]: the stages' reference vectors into
    ``out`` (S, REF_SIZE) (:func:`sample_row`, then :func:`write_ref`)."""
    row = np.empty(SAMPLE_SIZE)
    for s in range(times.shape[0]):
        sample_row(curve, prm, times[s], row)
        write_ref(row, out[s])


class CompiledReference:
    """A closed-form reference ``source`` (:func:`compiled_form`) sampled by
    :func:`sample_row` on every path of a run: :meth:`sample` for the Python tick,
    :meth:`vectors` for compiled ticks, the same numbers (the C library's elementary
    functions; ``source.sample``'s numpy ones may differ in the last bit)."""

    def __init__(self, source: Reference, curve: int, prm: np.ndarray) -> None:
        self.source, self.curve, self.prm = source, curve, prm

    def sample(self, t: float) -> ReferenceSample:
        """Eq. (8)-(9) at time t [s], as :meth:`Reference.sample` gives it."""
        row = np.empty(SAMPLE_SIZE)
        sample_row(self.curve, self.prm, t, row)
        phi, phi_dot, phi_ddot, u, u_dot, u_ddot = row[6:].tolist()
        q, q1, q2 = row[0:2], row[2:4], row[4:6]
        return ReferenceSample(q, q1, q2, phi, phi_dot, phi_ddot, u, u_dot, u_ddot)

    def vectors(self, times: np.ndarray, out: np.ndarray) -> np.ndarray:
        """The stages' reference vectors at ``times`` (S,) [s] into ``out`` (S, REF_SIZE),
        one compiled call; returns ``out``."""
        ref_vectors(self.curve, self.prm, times, out)
        return out

    def u_od_bounds(self, t0: float, t1: float) -> tuple[float, float]:
        """``(min, max)`` of u_od over ``[t0, t1]`` [m/s], the source curve's."""
        return self.source.u_od_bounds(t0, t1)


def compiled_reference(ref: Reference) -> Reference:
    """``ref`` as a run samples it: a :class:`CompiledReference` when the curve has a
    compiled sampler (:func:`compiled_form`), else ``ref`` itself."""
    form = compiled_form(ref)
    return ref if form is None else CompiledReference(ref, *form)
