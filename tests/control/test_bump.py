"""Bump functions, Definition 1 / Lemma 1 / eq. (12)-(14) of [Do2008]."""

from __future__ import annotations

from math import comb, factorial

import numpy as np
import pytest
from conftest import fd5
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, special

from formation_ctrl.control.bump import PolynomialBump, SmoothBump, make_bump
from formation_ctrl.errors import ConfigError

BUMPS = [PolynomialBump(p) for p in (1, 2, 3, 4, 5, 7)] + [SmoothBump()]
IDS = [repr(b) for b in BUMPS]

lengths = st.floats(0.05, 20.0)
starts = st.floats(0.0, 20.0)
fractions = st.floats(0.0, 1.0)


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
@settings(max_examples=60, deadline=None)
@given(a=starts, L=lengths, ts=st.lists(st.floats(-2.0, 3.0), min_size=2, max_size=20))
def test_definition_1_properties(bump, a, L, ts):
    """(12) 1)-3): h = 1 for x <= a, 0 for x >= b, in (0, 1) inside; non-increasing."""
    b = a + L
    x = np.sort(a + np.array(ts) * L)
    h, omh, *_ = bump.derivs(x, a, b)
    below, above = x <= a, x >= b
    inside = ~below & ~above
    assert np.all(h[below] == 1.0) and np.all(omh[below] == 0.0)
    assert np.all(h[above] == 0.0) and np.all(omh[above] == 1.0)
    # strictly inside, h and 1 - h are both > 0 wherever the smaller of them is a normal
    # double (it is computed directly; the larger may round to 1)
    tau = np.maximum(np.minimum(x - a, b - x) / L, 1e-300)
    if isinstance(bump, SmoothBump):
        representable = (1 - 2 * tau) ** 2 / (tau * (1 - tau)) / L < 700
    else:
        representable = tau ** (bump.p + 1) > 1e-300
    clear = inside & representable
    assert np.all((h[clear] > 0.0) & (omh[clear] > 0.0))
    assert np.all(h <= 1.0) and np.all(omh <= 1.0)
    assert np.all((omh[inside] >= 0.0) & (h[inside] >= 0.0))
    assert np.all(np.diff(h) <= 0.0)
    assert np.all(np.diff(omh) >= 0.0)
    np.testing.assert_allclose(h + omh, 1.0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
def test_exact_values_outside(bump):
    x = np.array([-1e300, -1.0, 0.0, 1.0, 2.0, 3.0, 1e300, np.inf])
    out = bump.derivs(x, 1.0, 2.0)
    for arr, lo_val, hi_val in zip(out, (1, 0, 0, 0, 0), (0, 1, 0, 0, 0), strict=True):
        assert np.all(arr[:4] == lo_val)
        assert np.all(arr[4:] == hi_val)
        assert np.all(np.isfinite(arr))


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
@settings(max_examples=40, deadline=None)
@given(a=starts, L=st.floats(0.2, 20.0), t=st.floats(0.05, 0.95))
def test_derivatives_match_finite_differences(bump, a, L, t):
    """h1 = dh/dx, h2 = dh1/dx, h3 = dh2/dx against 5-point central differences."""
    b = a + L
    x = a + t * L
    # the smooth bump varies on the scale min(u, v)^2 near the ends, the polynomial on L
    m = min(t, 1 - t) * L
    e = 1e-3 * (m * min(1.0, m) if isinstance(bump, SmoothBump) else m)
    _, _, h1, h2, h3 = bump.derivs(x, a, b)

    def part(k):
        return lambda y: bump.derivs(y, a, b)[k]

    # d/dx of h via 1 - h where that side is the small one (full relative precision)
    num_h1 = -fd5(part(1), x, e) if t < 0.5 else fd5(part(0), x, e)
    for an, num, scale in (
        (h1, num_h1, 1.0),
        (h2, fd5(part(2), x, e), h1),
        (h3, fd5(part(3), x, e), h2),
    ):
        tol = 1e-6 * abs(an) + 1e-9 * abs(scale) / m
        assert abs(num - an) <= tol, (an, num)


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5])
def test_polynomial_is_exactly_p_times_differentiable(p):
    """(12) 4): derivatives up to order p are continuous at a and b (order < p+1 -> 0 at the
    ends, matching 0 outside); the (p+1)-th jumps to -K p!/L^(p+1) at a."""
    bump = PolynomialBump(p)
    a, b = 1.0, 3.0
    L = b - a
    K = factorial(2 * p + 1) / factorial(p) ** 2
    for delta in (1e-4, 1e-6):
        left_a = bump.derivs(a - delta, a, b)
        right_a = bump.derivs(a + delta, a, b)
        left_b = bump.derivs(b - delta, a, b)
        right_b = bump.derivs(b + delta, a, b)
        for k in range(1, min(p, 3) + 1):
            # continuity: the jump across the end vanishes as delta -> 0
            bound = 2 * K * factorial(p) / L**k * (delta / L)
            assert abs(right_a[k + 1] - left_a[k + 1]) < bound
            assert abs(left_b[k + 1] - right_b[k + 1]) < bound
        if p + 1 <= 3:
            jump = -K * factorial(p) / L ** (p + 1)
            np.testing.assert_allclose(right_a[p + 2], jump, rtol=1e-3)
            # at b, P^(p)(1) = (-1)^p p!
            np.testing.assert_allclose(left_b[p + 2], (-1) ** p * jump, rtol=1e-3)


def test_smooth_bump_derivatives_vanish_at_the_ends():
    bump = SmoothBump()
    a, b = 0.5, 1.5
    for x in (a + 1e-2, b - 1e-2):
        _, _, h1, h2, h3 = bump.derivs(x, a, b)
        assert 0 < abs(h1) < 1e-30 and abs(h2) < 1e-25 and abs(h3) < 1e-20


@pytest.mark.parametrize("p", [1, 3, 4, 6])
@settings(max_examples=40, deadline=None)
@given(a=starts, L=lengths, t=st.floats(1e-12, 1.0))
def test_one_minus_h_direct(p, a, L, t):
    """1 - h agrees with subtraction where that is safe, and with the regularised
    incomplete beta function I_t(p+1, p+1) (scipy, independent code) near a."""
    bump = PolynomialBump(p)
    x = a + t * L
    b = a + L
    h, omh, *_ = bump.derivs(x, a, b)
    if x >= b:
        assert h == 0.0 and omh == 1.0
        return
    tt = (x - a) / (b - a)  # the t the bump sees after rounding x and b
    np.testing.assert_allclose(omh, special.betainc(p + 1, p + 1, tt), rtol=1e-12, atol=0)
    np.testing.assert_allclose(h, special.betainc(p + 1, p + 1, 1 - tt), rtol=1e-10, atol=1e-300)
    if tt >= 0.3:
        assert abs(omh - (1.0 - h)) <= 1e-15


def test_direct_form_keeps_precision_near_a():
    """At t = 1e-6 subtraction 1 - h keeps no correct digit; the tail form keeps all."""
    bump = PolynomialBump(4)
    a, b = 6.48, 12.5
    x = a + 1e-6 * (b - a)
    h, omh, *_ = bump.derivs(x, a, b)
    exact = special.betainc(5, 5, (x - a) / (b - a))  # ~ 126 t^5 = 1.3e-28
    assert abs(omh / exact - 1) < 1e-13
    assert 1.0 - h == 0.0  # the subtraction has lost everything


@pytest.mark.parametrize("p", [1, 2, 4, 5])
def test_polynomial_I_b_closed_form(p):
    bump = PolynomialBump(p)
    for a, b in ((0.0, 1.0), (6.48, 12.5), (2.0, 2.3)):
        num, _ = integrate.quad(
            lambda s, a=a, b=b: (s - a) ** p * (b - s) ** p, a, b, epsabs=0, epsrel=1e-13
        )
        np.testing.assert_allclose(bump.I_b(a, b), num, rtol=1e-12)
        expected = (b - a) ** (2 * p + 1) * factorial(p) ** 2 / factorial(2 * p + 1)
        np.testing.assert_allclose(bump.I_b(a, b), expected, rtol=1e-14)
    # h from the definition (13) with I by quadrature
    a, b = 1.0, 2.5
    for x in (1.2, 1.75, 2.4):
        # h = 1 - I(x)/I(b) = int_x^b / I(b), integrated directly (no cancellation)
        rest, _ = integrate.quad(
            lambda s: (s - a) ** p * (b - s) ** p, x, b, epsabs=0, epsrel=1e-13
        )
        np.testing.assert_allclose(bump.h(x, a, b), rest / bump.I_b(a, b), rtol=1e-12)
    assert comb(2 * p + 1, p) > 0


def _side_reference(L: float, tau: float) -> float:
    """log int_0^tau exp(-c(1/t + 1/(1-t) - 4)) dt by adaptive quadrature, graded to tau."""
    c = 1.0 / L

    def phi(t):
        return c * (1 / t + 1 / (1 - t) - 4)

    def f(t):
        return np.exp(-(phi(t) - phi(tau))) if t > 0 else 0.0

    pts = sorted({tau * (1 - 2.0**-k) for k in range(1, 45)} - {tau})
    total, lo = 0.0, 0.0
    for hi in [*pts, tau]:
        total += integrate.quad(f, lo, hi, epsabs=0, epsrel=1e-12, limit=200)[0]
        lo = hi
    return np.log(total) - phi(tau)


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@pytest.mark.parametrize("L", [1e-2, 0.5, 6.02, 300.0])
def test_smooth_bump_quadrature(L):
    """I(x)/I(b) of the smooth bump against graded adaptive quadrature, to ~1e-12 relative
    on the small side (values down to 1e-150)."""
    bump = SmoothBump()
    a = 1.0
    log_J_b = np.log(2.0) + _side_reference(L, 0.5)
    ts = np.array([1e-3, 0.02, 0.1, 0.3, 0.5, 0.8, 0.97, 0.999])
    x = a + ts * L
    h, omh, *_ = bump.derivs(x, a, a + L)
    for t, xi, hk, ok in zip(ts, x, h, omh, strict=True):
        tt = (xi - a) / L
        small = np.exp(_side_reference(L, min(tt, 1 - tt)) - log_J_b)
        mine = ok if tt <= 0.5 else hk
        if small > 1e-300:
            assert abs(mine / small - 1) < 1e-11, (t, mine, small)
        else:
            assert mine < 1e-290
    # I(b) itself, against the raw integrand of (13) where it does not underflow
    if L >= 0.5:
        raw, _ = integrate.quad(
            lambda s: np.exp(-1 / (s - a) - 1 / (a + L - s)) if a < s < a + L else 0.0,
            a,
            a + L,
            epsabs=0,
            epsrel=1e-12,
            limit=200,
        )
        np.testing.assert_allclose(bump.I_b(a, a + L), raw, rtol=1e-11)


def test_broadcasting_and_shapes():
    bump = PolynomialBump(4)
    a = np.array([[0.0], [1.0], [2.0]])
    b = a + np.array([[1.0], [2.0], [0.5]])
    x = np.linspace(0.0, 3.0, 5)
    for arr in bump.derivs(x, a, b):
        assert arr.shape == (3, 5)
    assert bump.derivs(0.5, 0.0, 1.0)[0].shape == ()
    np.testing.assert_allclose(bump.h(0.5, 0.0, 1.0), 0.5, rtol=1e-15)
    np.testing.assert_allclose(SmoothBump().h(0.5, 0.0, 1.0), 0.5, rtol=1e-13)
    sb = SmoothBump().derivs(x, a, b)
    assert all(arr.shape == (3, 5) for arr in sb)
    with pytest.raises(ValueError, match="a < b"):
        bump.derivs(1.0, 2.0, 2.0)


def test_make_bump():
    assert isinstance(make_bump("polynomial", 4), PolynomialBump)
    assert make_bump("polynomial", 4).p == 4
    assert isinstance(make_bump("smooth"), SmoothBump)
    assert make_bump("smooth").p is None
    with pytest.raises(ConfigError, match="polynomial, smooth"):
        make_bump("gaussian", 4)
    with pytest.raises(ConfigError, match="p >= 1"):
        make_bump("polynomial")
    with pytest.raises(ConfigError, match="takes no p"):
        make_bump("smooth", 3)
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ConfigError):
            make_bump("polynomial", bad)
