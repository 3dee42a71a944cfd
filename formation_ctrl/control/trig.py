"""The smooth heading-error functions of eq. (37)-(38) of [Do2008] (derivation.md §3).

``Omega_i^T Delta_1i / phi_ie`` is well defined because ``sin(x)/x`` and ``(cos(x) - 1)/x``
are smooth on the whole real line; ``alpha_w_dot`` also needs their derivatives. Here

- ``s(x)  = sin(x) / x``,               ``s'(x) = (x cos x - sin x) / x^2``,
- ``c(x)  = (cos(x) - 1) / x``,         ``c'(x) = (1 - cos x - x sin x) / x^2``,

unnormalised (``numpy.sinc`` is ``sin(pi y)/(pi y)`` and is not used). None of them ever
divides by a small ``x``: for ``|x| < SERIES_BELOW`` each is its Taylor series in ``x^2``,
truncated where the next term is below 1e-19 relative; above it the closed forms lose at
most ~1e-15 relative (``s'`` has the only cancellation, ``3 eps / x^2`` relative).
"""

from __future__ import annotations

from math import factorial

import numpy as np

SERIES_BELOW = 0.5
"""|x| below which the series are used [rad]."""

_N_TERMS = 9
SERIES_COEFFS = np.array(
    [
        [(-1) ** n / factorial(2 * n + 1) for n in range(_N_TERMS)],
        [(-1) ** n / factorial(2 * n) for n in range(1, _N_TERMS + 1)],
        [(-1) ** n * 2 * n / factorial(2 * n + 1) for n in range(1, _N_TERMS + 1)],
        [(-1) ** n * (2 * n - 1) / factorial(2 * n) for n in range(1, _N_TERMS + 1)],
    ]
)
"""(4, 9) the Taylor coefficients in ``y = x^2``, one row per function (c and s' carry a
factor x): ``s = sum_{n>=0} (-1)^n y^n/(2n+1)!``, ``c = x sum_{n>=1} (-1)^n y^(n-1)/(2n)!``,
``s' = x sum_{n>=1} (-1)^n 2n y^(n-1)/(2n+1)!``, ``c' = sum_{n>=1} (-1)^n (2n-1)
y^(n-1)/(2n)!``; the compiled scalar form reads the same table."""


def heading_trig(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (37)-(38) of [Do2008]: ``(s, c, s', c')`` at ``x`` (any shape).

    ``s = sin x / x``, ``c = (cos x - 1)/x``, ``s' = ds/dx``, ``c' = dc/dx`` (derivation.md §3),
    all finite and smooth for every real ``x`` [rad], including 0 (s = 1, c = 0, s' = 0,
    c' = -1/2). Each entry is the series or the closed form by its own ``|x|`` only.
    """
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < SERIES_BELOW
    n_small = int(np.count_nonzero(small))
    series = heading_trig_series(x) if n_small else None
    if n_small == x.size:
        return series
    closed = heading_trig_closed(np.where(small, 1.0, x))  # never at 0
    if not n_small:
        return closed
    return tuple(np.where(small, a, b) for a, b in zip(series, closed, strict=True))


def heading_trig_series(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Taylor series of (s, c, s', c') about 0, accurate to machine precision for |x| < 0.5
    (the form :func:`heading_trig` takes there).

    The four polynomials in ``x^2`` by one Horner loop over a (4, size) stack.
    """
    flat = x.reshape(1, -1)
    y = flat * flat
    coeffs = SERIES_COEFFS[:, :, None]
    acc = np.repeat(coeffs[:, -1], flat.shape[1], axis=1)
    for n in range(_N_TERMS - 2, -1, -1):
        acc = acc * y + coeffs[:, n]
    acc[1:3] *= flat
    return tuple(row.reshape(x.shape) for row in acc)


def heading_trig_closed(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closed forms of (s, c, s', c') for x != 0 (``1 - cos x = 2 sin^2(x/2)``, no
    cancellation; the form :func:`heading_trig` takes for ``|x| >= SERIES_BELOW``)."""
    sin_x, cos_x = np.sin(x), np.cos(x)
    sin_half = np.sin(0.5 * x)
    one_minus_cos = 2.0 * sin_half * sin_half
    x2 = x * x
    return sin_x / x, -one_minus_cos / x, (x * cos_x - sin_x) / x2, (one_minus_cos - x * sin_x) / x2
