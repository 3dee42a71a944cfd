"""Bump functions of [Do2008]: Definition 1, Lemma 1, eq. (12)-(14).

``h(x; a, b) = 1 - I(x) / I(b)`` with ``I(x) = int_a^x f(tau - a) f(b - tau) dtau``:
``h = 1`` for ``x <= a``, ``h = 0`` for ``x >= b`` and ``0 < h < 1`` in between.

Two choices of ``f`` (eq. 14):

* :class:`PolynomialBump`, ``f(y) = y^p``: h is p times differentiable and has a closed
  form. With ``t = (x - a)/(b - a)``, ``I(x)/I(b)`` is the regularised incomplete beta
  function ``I_t(p+1, p+1)``, a polynomial in t.
* :class:`SmoothBump`, ``f(y) = exp(-1/y)``: h is C-infinity; ``I`` has no closed form
  and is computed by quadrature (Remark 2). Its derivatives are closed form.

Both return ``h`` *and* ``1 - h`` evaluated directly (never one from the other by a
subtraction that cancels): near ``a`` the collision potential (22) divides by ``1 - h``,
which is then ~ t^(p+1) and would lose all its digits (derivation.md §1).

Every function is elementwise over numpy arrays; ``x``, ``a``, ``b`` broadcast together.
"""

from __future__ import annotations

from math import comb, factorial

import numpy as np
from scipy import integrate

from formation_ctrl.errors import ConfigError

BumpDerivs = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]

BUMP_KINDS = ("polynomial", "smooth")


def _broadcast(x, a, b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x, a, b = np.broadcast_arrays(
        np.asarray(x, dtype=float), np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    )
    if not np.all(a < b):
        raise ValueError("bump function needs a < b elementwise")
    return x, a, b


class PolynomialBump:
    """Lemma 1 of [Do2008] with ``f(y) = y^p`` (eq. 14): a p times differentiable bump.

    Closed form (derivation.md §1), ``t = clip((x - a)/(b - a), 0, 1)``, ``L = b - a``,
    ``K = (2p+1)!/(p!)^2``, ``P(t) = t^p (1-t)^p``:

    * ``1 - h = I_t(p+1, p+1) = sum_{j=p+1}^{2p+1} C(2p+1, j) t^j (1-t)^(2p+1-j)`` and
      ``h = I_(1-t)(p+1, p+1)``: the smaller of the two is this sum of positive terms (full
      relative precision, ~126 t^5 near a for p = 4), the other (>= 1/2) is 1 minus it;
    * ``dh/dx = -K P(t)/L``, ``d2h/dx2 = -K P'(t)/L^2``, ``d3h/dx3 = -K P''(t)/L^3`` on
      ``(a, b)``, zero outside; ``I(b) = L^(2p+1) (p!)^2/(2p+1)!``.

    The k-th derivative for ``k <= p - 1`` vanishes at ``a`` and ``b``; the p-th is
    continuous there; for ``p < 3`` the returned ``h2``/``h3`` beyond the p-th derivative
    are the one-sided values of the polynomial inside ``(a, b)`` and 0 outside.
    """

    def __init__(self, p: int):
        if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or p < 1:
            raise ConfigError(f"polynomial bump: p must be an integer >= 1, got {p!r}")
        self.p: int = int(p)
        self.K: float = factorial(2 * self.p + 1) / factorial(self.p) ** 2
        """``(2p+1)!/(p!)^2`` (derivation.md §1)."""
        n = 2 * self.p + 1
        self.binom: np.ndarray = np.array([comb(n, j) for j in range(n + 1)], dtype=float)
        """(2p+2,) the binomials ``C(2p+1, j)`` of ``1 - h``'s sum."""

    def __repr__(self) -> str:
        return f"PolynomialBump(p={self.p})"

    def I_b(self, a, b) -> np.ndarray:
        """Eq. (13) denominator in closed form: ``I(b) = (b-a)^(2p+1) (p!)^2/(2p+1)!``."""
        L = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
        return L ** (2 * self.p + 1) / self.K

    def _tail(self, tau: np.ndarray) -> np.ndarray:
        """``I_tau(p+1, p+1) = sum_{j=p+1}^{2p+1} C(2p+1, j) tau^j (1-tau)^(2p+1-j)``."""
        n = 2 * self.p + 1
        s = 1.0 - tau
        out = np.zeros_like(tau)
        for j in range(self.p + 1, n + 1):
            out += self.binom[j] * tau**j * s ** (n - j)
        return out

    def h(self, x, a, b) -> np.ndarray:
        """Eq. (13) with f = y^p: the bump ``h(x; a, b)`` (dimensionless)."""
        return self.derivs(x, a, b)[0]

    def derivs(self, x, a, b) -> BumpDerivs:
        """Eq. (13)-(14): ``(h, 1 - h, dh/dx, d2h/dx2, d3h/dx3)``, each evaluated directly."""
        x, a, b = _broadcast(x, a, b)
        p = self.p
        L = b - a
        # exactly 0 / 1 at and beyond the ends, whatever the rounding of (x - a)/L
        t = np.where(x >= b, 1.0, np.where(x <= a, 0.0, np.clip((x - a) / L, 0.0, 1.0)))
        # the smaller of h, 1 - h as the binomial tail (full relative precision); the other,
        # >= 1/2, from it. By symmetry h(t) = I_(1-t)(p+1, p+1).
        left = t <= 0.5
        small = self._tail(np.where(left, t, 1.0 - t))
        one_minus_h = np.where(left, small, 1.0 - small)
        h = np.where(left, 1.0 - small, small)
        inside = (x > a) & (x < b)
        s = 1.0 - t
        P = t**p * s**p
        P1 = p * t ** (p - 1) * s ** (p - 1) * (1.0 - 2.0 * t)
        if p == 1:
            P2 = np.full_like(t, -2.0)
        else:
            P2 = p * (
                (p - 1) * t ** (p - 2) * s ** (p - 2) * (1.0 - 2.0 * t) ** 2
                - 2.0 * t ** (p - 1) * s ** (p - 1)
            )
        K = self.K
        h1 = np.where(inside, -K * P / L, 0.0)
        h2 = np.where(inside, -K * P1 / L**2, 0.0)
        h3 = np.where(inside, -K * P2 / L**3, 0.0)
        return h, one_minus_h, h1, h2, h3


# Gauss-Legendre rule used by SmoothBump: _GL_PANELS equal panels of _GL_NODES nodes.
_GL_NODES = 48
_GL_PANELS = 4
# The integrand is cut where it has fallen by exp(-_CUTOFF) below its value at the end.
_CUTOFF = 45.0
_TAU_FLOOR = 1e-100


def _phi(t, c):
    """``c (1/t + 1/(1-t) - 4) = c (1 - 2t)^2/(t (1-t))``: minus the log of the normalised
    integrand of (13) for ``f = exp(-1/y)``, ``t in (0, 1)``."""
    return c * (1.0 - 2.0 * t) ** 2 / (t * (1.0 - t))


class SmoothBump:
    """Lemma 1 of [Do2008] with ``f(y) = exp(-1/y)`` (eq. 14, property 4'): a C-infinity bump.

    With ``L = b - a``, ``c = 1/L``, ``t = (x - a)/L`` the integrand of (13) is
    ``f(tau - a) f(b - tau) = exp(-4c) exp(-phi(t))`` with
    ``phi(t) = c (1/t + 1/(1-t) - 4) = c (1 - 2t)^2/(t (1-t)) >= 0`` (evaluated in the
    second, cancellation-free form), symmetric about its minimum 0 at t = 1/2; so ``h``
    depends on ``(x - a)/L`` and L only.

    * ``I(b)`` (normalised, ``J_b = int_0^1 exp(-phi)``) by ``scipy.integrate.quad``, once
      per distinct L (cached on the instance; a scenario has few distinct ``b - a``).
    * ``I(x)`` (Remark 2) by quadrature over the *shorter* side, ``J(tau) = int_0^tau
      exp(-phi)`` with ``tau = min(t, 1-t) <= 1/2``: the side that is small is computed
      directly and the other (>= 1/2) from it. The substitution ``t = tau exp(-xi)`` turns
      the steep ``exp(-c/t)`` end into a smooth, doubly exponentially decaying integrand in
      xi; ``exp(-phi(tau))`` is factored out, so tiny values keep full relative precision,
      and the range of xi ends where the integrand has fallen by ``exp(-45)``. Composite
      Gauss-Legendre (4 panels x 48 nodes), vectorised; relative error ~1e-14.
    * ``dh/dx = -g/I(b)``, ``d2h/dx2 = dh/dx (1/u^2 - 1/v^2)``,
      ``d3h/dx3 = dh/dx [(1/u^2 - 1/v^2)^2 - 2/u^3 - 2/v^3]`` with ``u = x - a``, ``v = b - x``
      and ``g = f(u) f(v)``: closed form.
    """

    p = None

    def __init__(self) -> None:
        self._J_b_cache: dict[float, float] = {}
        nodes, weights = np.polynomial.legendre.leggauss(_GL_NODES)
        edges = np.linspace(0.0, 1.0, _GL_PANELS + 1)
        half = 0.5 * (edges[1:] - edges[:-1])
        mid = 0.5 * (edges[1:] + edges[:-1])
        # nodes and weights of the composite rule on [0, 1]
        self._nodes = (mid[:, None] + half[:, None] * nodes[None, :]).ravel()
        self._weights = (half[:, None] * weights[None, :]).ravel()

    def __repr__(self) -> str:
        return "SmoothBump()"

    def _J_b(self, L: float) -> float:
        """Normalised eq. (13) denominator ``J_b = I(b) exp(4/L)/L = int_0^1 exp(-phi(t)) dt``."""
        cached = self._J_b_cache.get(L)
        if cached is None:
            c = 1.0 / L

            def integrand(t: float) -> float:
                if t <= 0.0 or t >= 1.0:
                    return 0.0
                return float(np.exp(-_phi(t, c)))

            # Symmetric about 1/2: integrate one half. Near 1/2, phi ~ 16 c (t - 1/2)^2, a
            # Gaussian of sd sqrt(L/32); split [0, 1/2] at 1/2 - width (1/8, 1/4, 1/2, 1)
            # with width ~ 11 sd, so quad resolves the peak (checked for L from 1e-9 to 1e6).
            width = min(0.5, 2.0 * np.sqrt(L))
            pts = sorted({0.5 - width * f for f in (0.125, 0.25, 0.5, 1.0)} - {0.0})
            half = 0.0
            lo = 0.0
            for hi in [*pts, 0.5]:
                val, _ = integrate.quad(integrand, lo, hi, epsabs=0.0, epsrel=1e-13, limit=200)
                half += val
                lo = hi
            cached = 2.0 * half
            self._J_b_cache[L] = cached
        return cached

    def I_b(self, a, b) -> np.ndarray:
        """Eq. (13) denominator ``I(b) = int_a^b exp(-1/(tau-a)) exp(-1/(b-tau)) dtau``."""
        a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        L = b - a
        out = np.empty(L.shape)
        for Lk in np.unique(L):
            out[L == Lk] = Lk * self._J_b(float(Lk)) * np.exp(-4.0 / Lk)
        return out

    def _log_J_side(self, tau: np.ndarray, c: np.ndarray) -> np.ndarray:
        """``log int_0^tau exp(-phi(t)) dt`` for ``0 < tau <= 1/2`` (quadrature in xi)."""
        phi_tau = _phi(tau, c)
        # cut-off t_cut < tau where phi(t_cut) = phi(tau) + _CUTOFF, i.e.
        # t_cut (1 - t_cut) = tau (1 - tau)/r with r = 1 + e, e = _CUTOFF tau (1 - tau)/c;
        # xi_max = log(tau/t_cut) = log1p(e) + log1p(2 e tau/(r (w + 1 - 2 tau))),
        # w = sqrt(((1 - 2 tau)^2 + e)/r): no cancellation, even for tau -> 0 or 1/2.
        e = _CUTOFF * tau * (1.0 - tau) / c
        r = 1.0 + e
        w = np.sqrt(((1.0 - 2.0 * tau) ** 2 + e) / r)
        xi_max = np.log1p(e) + np.log1p(2.0 * e * tau / (r * (w + 1.0 - 2.0 * tau)))
        xi = xi_max[..., None] * self._nodes
        tc = tau[..., None]
        t = tc * np.exp(-xi)
        # phi(t) - phi(tau) = c (tau - t)(1 - t - tau)/(t tau (1-t)(1-tau)), tau - t >= 0
        dphi = (
            c[..., None]
            * (-tc * np.expm1(-xi))
            * (1.0 - t - tc)
            / (t * tc * (1.0 - t) * (1.0 - tc))
        )
        Q = xi_max * np.sum(self._weights * t * np.exp(-dphi), axis=-1)
        with np.errstate(divide="ignore"):  # Q = 0 only where exp(-phi_tau) = 0 as well
            return -phi_tau + np.log(Q)

    def h(self, x, a, b) -> np.ndarray:
        """Eq. (13) with f = exp(-1/y): the smooth bump ``h(x; a, b)`` (dimensionless)."""
        return self.derivs(x, a, b)[0]

    def derivs(self, x, a, b) -> BumpDerivs:
        """Eq. (13)-(14): ``(h, 1 - h, dh/dx, d2h/dx2, d3h/dx3)``, each evaluated directly."""
        x, a, b = _broadcast(x, a, b)
        L = b - a
        inside = (x > a) & (x < b)
        h = np.where(x <= a, 1.0, 0.0)
        one_minus_h = np.where(x <= a, 0.0, 1.0)
        h1 = np.zeros(x.shape)
        h2 = np.zeros(x.shape)
        h3 = np.zeros(x.shape)
        if not np.any(inside):
            return h, one_minus_h, h1, h2, h3
        xi, ai, bi, Li = x[inside], a[inside], b[inside], L[inside]
        c = 1.0 / Li
        t = (xi - ai) / Li
        left = t <= 0.5
        # below 1e-100 the side integral is exp(-c/tau) = 0 already; the floor keeps t tau normal
        tau = np.maximum(np.where(left, t, 1.0 - t), _TAU_FLOOR)
        J_b = np.empty(Li.shape)
        for Lk in np.unique(Li):
            J_b[Li == Lk] = self._J_b(float(Lk))
        log_J_b = np.log(J_b)
        small = np.exp(self._log_J_side(tau, c) - log_J_b)  # the side <= 1/2, directly
        one_minus_h[inside] = np.where(left, small, 1.0 - small)
        h[inside] = np.where(left, 1.0 - small, small)
        u = xi - ai
        v = bi - xi
        # g/I(b) = exp(-phi(t))/(L J_b), computed in log form (no underflow of the parts)
        phi = _phi(tau, c)
        dh = -np.exp(-phi - np.log(Li * J_b))
        nonzero = dh != 0.0  # where g underflows, 1/u^3 may overflow: keep 0, never 0*inf
        u = np.where(nonzero, u, 1.0)
        v = np.where(nonzero, v, 1.0)
        g1 = 1.0 / u**2 - 1.0 / v**2
        g2 = g1**2 - 2.0 / u**3 - 2.0 / v**3
        h1[inside] = dh
        h2[inside] = np.where(nonzero, dh * g1, 0.0)
        h3[inside] = np.where(nonzero, dh * g2, 0.0)
        return h, one_minus_h, h1, h2, h3


def make_bump(kind: str, p: int | None = None) -> PolynomialBump | SmoothBump:
    """Lemma 1 of [Do2008]: the bump of eq. (13) with the ``f`` of eq. (14) named by ``kind``.

    ``"polynomial"`` needs an integer ``p >= 1`` (``f = y^p``); ``"smooth"`` takes no p
    (``f = exp(-1/y)``).
    """
    if kind == "polynomial":
        if p is None:
            raise ConfigError("bump 'polynomial' needs an integer p >= 1")
        return PolynomialBump(p)
    if kind == "smooth":
        if p is not None:
            raise ConfigError(f"bump 'smooth' takes no p (got p={p!r}); it is C-infinity")
        return SmoothBump()
    raise ConfigError(f"unknown bump kind {kind!r}; valid kinds: {', '.join(BUMP_KINDS)}")
