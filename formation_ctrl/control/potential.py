"""The collision potential beta_ij of [Do2008], eq. (20)-(22), and its s-derivatives.

``beta_ij = h / (1 - h)``, ``h = h(s, A, B)`` (eq. 22) with ``s = |q_ij|^2/2``,
``A = a_ij^2/2``, ``B = b_ij^2/2``; primes are derivatives with respect to s
(derivation.md §2, property 3 of (21) as corrected there).

With the ratios ``r_k = h^(k) / (1 - h)`` the derivatives read

* ``beta'   = h'/(1-h)^2                                  = r1 / (1-h)``
* ``beta''  = (h''(1-h) + 2 h'^2)/(1-h)^3                 = (r2 + 2 r1^2) / (1-h)``
* ``beta''' = h'''/(1-h)^2 + 6h'h''/(1-h)^3 + 6h'^3/(1-h)^4 = (r3 + 6 r1 r2 + 6 r1^3) / (1-h)``

the right-hand forms divide by ``1 - h`` once, so nothing underflows before beta itself
overflows (``(1-h)^4`` would underflow near ``A`` where ``beta`` is still finite).

Signs at the barrier. Near ``A`` (``t = (s-A)/(B-A) -> 0+``) the polynomial bump gives
``1 - h ~ K t^(p+1)/(p+1)``, so ``beta ~ C t^-(p+1)`` with ``C > 0``, hence
``beta' ~ -(p+1) C t^-(p+2)/L -> -inf``, ``beta'' -> +inf``, ``beta''' -> -inf``
(the smooth bump, ``beta ~ exp(c/t)`` up to algebraic factors, has the same signs).
For ``s <= A`` (``|q_ij| <= a_ij``, a collision) this module returns those limits:
``(beta, beta', beta'', beta''') = (+inf, -inf, +inf, -inf)``. The paper writes them all
as "infinity" (after (21)); the signs are the one-sided limits from ``s > A``. Where
``1 - h`` underflows to 0 for ``s > A`` (only the smooth bump, gap below ~1e-3 of B - A),
beta exceeds the largest double and the same signed infinities are returned.

For ``s >= B`` (``|q_ij| >= b_ij``) all four are exactly 0 (property 3). Strictly inside
``(A, B)`` all four are finite. No input (0, A, B, huge, tiny, inf) gives NaN.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.control.bump import PolynomialBump, SmoothBump

BetaDerivs = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def beta_derivs(s, A, B, bump: PolynomialBump | SmoothBump) -> BetaDerivs:
    """Eq. (22) of [Do2008] and its s-derivatives: ``(beta, beta', beta'', beta''')``.

    ``s = |q_ij|^2/2`` [m^2], ``A = a_ij^2/2``, ``B = b_ij^2/2`` [m^2], ``A < B``;
    beta is dimensionless, ``beta^(k)`` has units m^(-2k). Elementwise, broadcasting.
    """
    h, one_minus_h, h1, h2, h3 = bump.derivs(s, A, B)
    collided = one_minus_h <= 0.0  # s <= A, or 1 - h underflowed: beta beyond any double
    finite = ~collided
    d = np.where(finite, one_minus_h, 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        r1 = h1 / d
        r2 = h2 / d
        r3 = h3 / d
        beta = np.where(finite, h / d, np.inf)
        beta1 = np.where(finite, r1 / d, -np.inf)
        beta2 = np.where(finite, (r2 + 2.0 * r1**2) / d, np.inf)
        beta3 = np.where(finite, (r3 + 6.0 * r1 * r2 + 6.0 * r1**3) / d, -np.inf)
    # Terms overflow only next to A, where 1 - h is nearly 0 and the signs are those of
    # the limits (+inf, -inf, +inf, -inf): an inf - inf there resolves to that limit.
    beta2 = np.where(np.isnan(beta2), np.inf, beta2)
    beta3 = np.where(np.isnan(beta3), -np.inf, beta3)
    return beta, beta1, beta2, beta3
