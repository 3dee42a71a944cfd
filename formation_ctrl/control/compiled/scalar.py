"""Scalar forms of the law's special functions for the compiled stages (:mod:`.stages`).

Each function here is the one-element form of a numpy function of the law, with the same
formula in the same order of operations and the same constants (imported, never retyped);
integer powers go through the C library's ``pow`` (:func:`_ipow`), as numpy's ``x**n``
does (repeated products were ~1.5x cheaper at N = 1000 but differed from numpy by a few
units in the last place, which a cancellation near the barrier amplified past the 1e-12
the tests hold the compiled stages to):

* :func:`beta_derivs_poly` = :func:`.potential.beta_derivs` with
  :meth:`.bump.PolynomialBump.derivs` (eq. 13-14, 21-22): ``1 - h`` as the binomial tail
  of the smaller side, never as ``1 - h`` by subtraction; exactly 0 for ``s >= B``;
  ``(-inf, +inf, -inf)`` for ``s <= A``;
* :func:`psi_derivs` = :class:`.psi.Psi` (eq. 25-26): arctan (``PSI_ARCTAN``) and tanh
  (``PSI_TANH``);
* :func:`heading_trig_scalar` = :func:`.trig.heading_trig` (eq. 37-38): the Taylor series
  of ``trig.SERIES_COEFFS`` below ``trig.SERIES_BELOW``, the closed forms above.

Only the polynomial bump has a scalar form: the smooth bump's ``1 - h`` is a vectorised
quadrature (Remark 2) and stays on the numpy path. All functions are compiled with numba's
numpy error model (a division by 0 gives an IEEE inf or NaN, as in numpy, never an
exception).
"""

from __future__ import annotations

import math

import numpy as np

from formation_ctrl.control.compiled.records import PSI_ARCTAN
from formation_ctrl.control.trig import SERIES_BELOW, SERIES_COEFFS
from formation_ctrl.jit import jit, jit_typed


@jit_typed("float64(float64, int64)")
def _ipow(x: float, n: int) -> float:
    """``x^n`` for an integer ``n >= 0`` as numpy's ``x**n`` computes it: the C library's
    ``pow`` (numpy's shortcuts for n = 0, 1, 2 give the same numbers: pow is exact there)."""
    return math.pow(x, float(n))


@jit
def _tail(tau: float, p: int, binom: np.ndarray) -> float:
    """``I_tau(p+1, p+1) = sum_{j=p+1}^{2p+1} C(2p+1, j) tau^j (1-tau)^(2p+1-j)`` (eq. 13)."""
    n = 2 * p + 1
    s = 1.0 - tau
    out = 0.0
    for j in range(p + 1, n + 1):
        out += binom[j] * _ipow(tau, j) * _ipow(s, n - j)
    return out


@jit
def bump_derivs_poly(x: float, a: float, b: float, p: int, K: float, binom: np.ndarray):
    """Eq. (13)-(14) of [Do2008] with ``f = y^p``: ``(h, 1 - h, h', h'', h''')`` at x.

    ``K = (2p+1)!/(p!)^2`` and ``binom[j] = C(2p+1, j)`` are the bump's own
    (:class:`.bump.PolynomialBump`); the formulas are those of its ``derivs``.
    """
    L = b - a
    if x >= b:
        t = 1.0
    elif x <= a:
        t = 0.0
    else:
        t = min(max((x - a) / L, 0.0), 1.0)
    left = t <= 0.5
    small = _tail(t if left else 1.0 - t, p, binom)
    one_minus_h = small if left else 1.0 - small
    h = 1.0 - small if left else small
    if not (x > a and x < b):
        return h, one_minus_h, 0.0, 0.0, 0.0
    s = 1.0 - t
    fp = float(p)
    P = _ipow(t, p) * _ipow(s, p)
    P1 = fp * _ipow(t, p - 1) * _ipow(s, p - 1) * (1.0 - 2.0 * t)
    if p == 1:
        P2 = -2.0
    else:
        u = 1.0 - 2.0 * t
        P2 = fp * (
            (fp - 1.0) * _ipow(t, p - 2) * _ipow(s, p - 2) * (u * u)
            - 2.0 * _ipow(t, p - 1) * _ipow(s, p - 1)
        )
    return h, one_minus_h, -K * P / L, -K * P1 / (L * L), -K * P2 / _ipow(L, 3)


@jit
def beta_derivs_poly(s: float, A: float, B: float, p: int, K: float, binom: np.ndarray):
    """Eq. (22) of [Do2008]: ``(beta', beta'', beta''')`` at ``s = |q_ij|^2/2``.

    ``A = a_ij^2/2 < B = b_ij^2/2``; the ratio forms of :mod:`.potential` (one division by
    ``1 - h`` per order), exactly 0 for ``s >= B`` and the signed limits
    ``(-inf, +inf, -inf)`` where ``1 - h = 0`` (``s <= A``, a collision).
    """
    _, one_minus_h, h1, h2, h3 = bump_derivs_poly(s, A, B, p, K, binom)
    if one_minus_h <= 0.0:
        return -np.inf, np.inf, -np.inf
    d = one_minus_h
    r1 = h1 / d
    r2 = h2 / d
    r3 = h3 / d
    beta1 = r1 / d
    beta2 = (r2 + 2.0 * (r1 * r1)) / d
    beta3 = (r3 + 6.0 * r1 * r2 + 6.0 * _ipow(r1, 3)) / d
    # an inf - inf next to A resolves to the limit's sign (see potential.beta_derivs)
    if math.isnan(beta2):
        beta2 = np.inf
    if math.isnan(beta3):
        beta3 = -np.inf
    return beta1, beta2, beta3


@jit
def psi_derivs(kind: int, x: float):
    """Eq. (25)-(26) of [Do2008]: ``(psi, psi', psi'')`` at x for psi = arctan or tanh
    (``kind``: :data:`.records.PSI_ARCTAN`, :data:`.records.PSI_TANH`)."""
    if kind == PSI_ARCTAN:
        d = 1.0 + x * x
        return math.atan(x), 1.0 / d, -2.0 * x / (d * d)
    sech = 1.0 / math.cosh(x)  # cosh overflows beyond |x| ~ 710: sech^2 = 0 there
    sech2 = sech * sech
    th = math.tanh(x)
    return th, sech2, -2.0 * th * sech2


@jit
def heading_trig_scalar(x: float):
    """Eq. (37)-(38) of [Do2008]: ``(s, c, s', c')`` at x, as :func:`.trig.heading_trig`.

    ``s = sin x/x``, ``c = (cos x - 1)/x`` and their derivatives; the series (Horner in
    ``x^2``) for ``|x| < SERIES_BELOW``, the cancellation-free closed forms above.
    """
    if abs(x) < SERIES_BELOW:
        y = x * x
        n_terms = SERIES_COEFFS.shape[1]
        a0, a1, a2, a3 = (
            SERIES_COEFFS[0, n_terms - 1],
            SERIES_COEFFS[1, n_terms - 1],
            SERIES_COEFFS[2, n_terms - 1],
            SERIES_COEFFS[3, n_terms - 1],
        )
        for n in range(n_terms - 2, -1, -1):
            a0 = a0 * y + SERIES_COEFFS[0, n]
            a1 = a1 * y + SERIES_COEFFS[1, n]
            a2 = a2 * y + SERIES_COEFFS[2, n]
            a3 = a3 * y + SERIES_COEFFS[3, n]
        return a0, a1 * x, a2 * x, a3
    sin_x, cos_x = math.sin(x), math.cos(x)
    sin_half = math.sin(0.5 * x)
    one_minus_cos = 2.0 * sin_half * sin_half
    x2 = x * x
    return (
        sin_x / x,
        -one_minus_cos / x,
        (x * cos_x - sin_x) / x2,
        (one_minus_cos - x * sin_x) / x2,
    )


@jit
def beta_poly(s: float, A: float, B: float, p: int, K: float, binom: np.ndarray) -> float:
    """Eq. (22) of [Do2008]: ``beta = h / (1 - h)`` at ``s = |q_ij|^2/2``, the value only
    (:func:`.potential.beta_derivs`'s first output with the polynomial bump): exactly 0 for
    ``s >= B``, ``+inf`` where ``1 - h = 0`` (``s <= A``, a collision)."""
    h, one_minus_h, _, _, _ = bump_derivs_poly(s, A, B, p, K, binom)
    if one_minus_h <= 0.0:
        return np.inf
    return h / one_minus_h


@jit
def beta_sum_poly(
    q: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    p: int,
    K: float,
    binom: np.ndarray,
) -> float:
    """``sum_k beta_(i_k j_k)`` of eq. (44) of [Do2008] with the polynomial bump (eq. 22):
    the pairs ``(i, j)`` (K,) of positions ``q`` (N, 2) [m], ``a``/``b`` (K,) their
    ``a_ij``/``b_ij`` [m]; ``s``, ``A``, ``B`` formed as :func:`.lyapunov.beta_sum` forms
    them, summed in pair order."""
    out = 0.0
    for k in range(i.shape[0]):
        dx = q[i[k], 0] - q[j[k], 0]
        dy = q[i[k], 1] - q[j[k], 1]
        out += beta_poly(0.5 * (dx * dx + dy * dy), 0.5 * a[k] ** 2, 0.5 * b[k] ** 2, p, K, binom)
    return out


@jit
def quadratic_sum(x: np.ndarray, M: np.ndarray) -> float:
    """``sum_n x_n^T M_n x_n`` for ``x`` (N, m) and ``M`` (N, m, m): the kinetic and the
    estimate terms of eq. (44) of [Do2008] (``varpi_ie^T Mbar_i varpi_ie``,
    ``Theta_tilde_i^T Gamma_i^-1 Theta_tilde_i``) in one compiled call (numpy's einsum
    ``"ni,nij,nj->"`` to the rounding of the sum)."""
    out = 0.0
    for n in range(x.shape[0]):
        for i in range(x.shape[1]):
            row = 0.0
            for j in range(x.shape[1]):
                row += M[n, i, j] * x[n, j]
            out += x[n, i] * row
    return out
