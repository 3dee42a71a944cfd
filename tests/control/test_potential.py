"""Collision potential beta_ij, eq. (20)-(22) of [Do2008], properties 1)-6) of (21)."""

from __future__ import annotations

from fractions import Fraction
from math import comb, factorial

import numpy as np
import pytest
from conftest import fd5
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.control.bump import PolynomialBump, SmoothBump
from formation_ctrl.control.potential import beta_derivs

BUMPS = [PolynomialBump(3), PolynomialBump(4), PolynomialBump(5), SmoothBump()]
IDS = [repr(b) for b in BUMPS]
PAPER = {"a": 3.6, "b": 5.0}  # a_ij = 2 R_lo, b_ij = R_hi (Section V)

a_vals = st.floats(0.5, 4.0)
widths = st.floats(0.3, 3.0)


def beta_pair(q_ij, a_ij, b_ij, bump):
    """Eq. (22) of [Do2008] for relative positions: ``beta_ij`` and its s-derivatives.

    ``q_ij = q_i - q_j`` has shape ``(..., 2)`` [m]; ``a_ij < b_ij`` [m] broadcast with
    ``q_ij[..., 0]``. Returns :func:`beta_derivs` at ``s = |q_ij|^2/2``, ``A = a_ij^2/2``,
    ``B = b_ij^2/2``.
    """
    q_ij = np.asarray(q_ij, dtype=float)
    s = 0.5 * np.sum(q_ij**2, axis=-1)
    a_ij = np.asarray(a_ij, dtype=float)
    b_ij = np.asarray(b_ij, dtype=float)
    return beta_derivs(s, 0.5 * a_ij**2, 0.5 * b_ij**2, bump)


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
@settings(max_examples=50, deadline=None)
@given(a=a_vals, w=widths, extra=st.floats(0.0, 1e6), angle=st.floats(-4.0, 4.0))
def test_property_3_zero_at_and_beyond_b(bump, a, w, extra, angle):
    """3) beta = beta' = beta'' = beta''' = 0 if |q_ij| >= b_ij (derivation.md §2)."""
    b = a + w
    r = b + extra
    q = r * np.array([np.cos(angle), np.sin(angle)])
    out = beta_pair(q, a, b, bump)
    if 0.5 * np.sum(q**2) >= 0.5 * b**2:  # rounding of |q| may put it a hair inside
        assert all(v == 0.0 for v in out)
    # exactly at s = B
    assert all(v == 0.0 for v in beta_derivs(0.5 * b**2, 0.5 * a**2, 0.5 * b**2, bump))


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
@settings(max_examples=50, deadline=None)
@given(a=a_vals, w=widths, frac=st.floats(0.0, 1.0))
def test_property_4_infinite_at_and_below_a(bump, a, w, frac):
    """4) beta = inf if |q_ij| <= a_ij; the derivatives are the one-sided limits."""
    b = a + w
    A, B = 0.5 * a**2, 0.5 * b**2
    for s in (frac * A, A):
        assert beta_derivs(s, A, B, bump) == (np.inf, -np.inf, np.inf, -np.inf)


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
@settings(max_examples=50, deadline=None)
@given(a=a_vals, w=widths, frac=st.floats(1e-3, 1.0 - 1e-9))
def test_property_2_positive_and_finite_inside(bump, a, w, frac):
    """2) beta > 0 for |q_ij| < b_ij; beta' < 0 (h decreasing); all finite inside,
    for gaps |q_ij| - a_ij down to 0.1% of b_ij - a_ij."""
    b = a + w
    r = a + frac * w
    A, B = 0.5 * a**2, 0.5 * b**2
    out = beta_derivs(0.5 * r**2, A, B, bump)
    assert not any(np.isnan(v) for v in out)
    # the smooth bump's beta ~ exp(1/(s - A)) leaves the doubles first (documented)
    if isinstance(bump, PolynomialBump) or 0.5 * r**2 - A > 1.0 / 400.0:
        assert all(np.isfinite(v) for v in out)
    if r < b:
        h_small = bump.derivs(0.5 * r**2, 0.5 * a**2, 0.5 * b**2)[0]
        if h_small > 0:  # h itself representable (else beta rounds to 0 correctly)
            assert out[0] > 0 and out[1] < 0


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
def test_blows_up_towards_a(bump):
    """4) beta -> +inf as |q_ij| -> a_ij+, with beta' -> -inf, beta'' -> +inf, beta''' -> -inf."""
    a, b = PAPER["a"], PAPER["b"]
    gaps = [1e-1, 3e-2, 1e-2, 3e-3, 1e-3]
    vals = np.array([beta_derivs(0.5 * (a + g) ** 2, 0.5 * a**2, 0.5 * b**2, bump) for g in gaps])
    assert np.all(np.diff(vals[:, 0]) > 0) and np.all(np.diff(vals[:, 2]) > 0)
    assert np.all(np.diff(vals[:, 1]) < 0) and np.all(np.diff(vals[:, 3]) < 0)
    assert vals[-1, 0] > 1e10
    assert np.all(vals[:, 0] > 0) and np.all(vals[:, 2] > 0)


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
def test_never_nan(bump):
    A, B = 0.5 * 3.6**2, 0.5 * 5.0**2
    s = np.array(
        [
            0.0,
            5e-324,
            1e-300,
            1e-10,
            A * (1 - 1e-16),
            A,
            np.nextafter(A, np.inf),
            A + 1e-14,
            A + 1e-9,
            A + 1e-4,
            0.5 * (A + B),
            np.nextafter(B, 0),
            B,
            np.nextafter(B, np.inf),
            1e10,
            1e300,
            np.inf,
        ]
    )
    out = beta_derivs(s, A, B, bump)
    for v in out:
        assert not np.any(np.isnan(v))
    # tiny and huge pair geometries too
    for A_, B_ in ((1e-12, 2e-12), (1e-3, 1e6), (1e5, 1e7)):
        grid = np.concatenate(
            [[0.0, A_, B_], np.linspace(A_, B_, 101), A_ + np.logspace(-30, 0, 31) * (B_ - A_)]
        )
        for v in beta_derivs(grid, A_, B_, bump):
            assert not np.any(np.isnan(v))


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
@settings(max_examples=60, deadline=None)
@given(a=a_vals, w=widths, frac=st.floats(0.0, 1.0))
def test_derivatives_match_finite_differences_in_s(bump, a, w, frac):
    """beta', beta'', beta''' against 5-point differences of beta, beta', beta'' in s, for
    gaps |q_ij| - a_ij from 1e-3 m (the design note's worst case) to b_ij - 1e-3 m."""
    b = a + w
    gap = 1e-3 + frac * (w - 2e-3)
    s = 0.5 * (a + gap) ** 2
    A, B = 0.5 * a**2, 0.5 * b**2
    u, v = s - A, B - s
    m = min(u, v)
    ell = m * min(1.0, m) if isinstance(bump, SmoothBump) else m
    e = 1e-3 * ell
    out = beta_derivs(s, A, B, bump)
    if not all(np.isfinite(out)):  # smooth bump only: a derivative beyond the largest double
        assert isinstance(bump, SmoothBump) and u < 1.0 / 300.0
        return
    for k in (1, 2, 3):
        num = fd5(lambda x, k=k: beta_derivs(x, A, B, bump)[k - 1], s, e)
        an = out[k]
        tol = 1e-6 * abs(an) + 1e-9 * abs(out[k - 1]) / ell
        assert abs(num - an) <= tol, (k, an, num)


def _exact_beta(s: Fraction, A: float, B: float, p: int) -> list[Fraction]:
    """Eq. (22) and the derivative formulas of derivation.md §2 in exact rational arithmetic."""
    s, A, B = Fraction(s), Fraction(A), Fraction(B)
    L = B - A
    t = (s - A) / L
    n = 2 * p + 1
    omh = sum(comb(n, j) * t**j * (1 - t) ** (n - j) for j in range(p + 1, n + 1))
    h = 1 - omh
    K = Fraction(factorial(n), factorial(p) ** 2)
    P = t**p * (1 - t) ** p
    P1 = p * t ** (p - 1) * (1 - t) ** (p - 1) * (1 - 2 * t)
    P2 = p * (
        (p - 1) * t ** (p - 2) * (1 - t) ** (p - 2) * (1 - 2 * t) ** 2
        - 2 * t ** (p - 1) * (1 - t) ** (p - 1)
    )
    h1, h2, h3 = -K * P / L, -K * P1 / L**2, -K * P2 / L**3
    return [
        h / omh,
        h1 / omh**2,
        (h2 * omh + 2 * h1**2) / omh**3,
        h3 / omh**2 + 6 * h1 * h2 / omh**3 + 6 * h1**3 / omh**4,
    ]


@pytest.mark.parametrize("p", [3, 4])
@pytest.mark.parametrize("gap", [1e-6, 1e-3, 1e-2, 0.05, 0.5, 1.3, 1.399])
def test_exact_values_near_the_barrier(p, gap):
    """Against exact rational arithmetic at the paper's a = 3.6, b = 5: rel. error < 1e-11
    even at a gap of 1e-6 m, where subtracting 1 - h would leave no correct digit."""
    a, b = PAPER["a"], PAPER["b"]
    s, A, B = 0.5 * (a + gap) ** 2, 0.5 * a**2, 0.5 * b**2
    got = beta_derivs(s, A, B, PolynomialBump(p))
    # the float code sees t = fl((s - A)/fl(B - A)); feed exactly that t to the reference
    t = (s - A) / (B - A)
    exact = _exact_beta(Fraction(A) + Fraction(t) * (Fraction(B) - Fraction(A)), A, B, p)
    for g, x in zip(got, exact, strict=True):
        assert abs(float(g) / float(x) - 1) < 1e-11, (float(g), float(x))


@pytest.mark.parametrize("bump", BUMPS, ids=IDS)
def test_ratio_form_equals_paper_form(bump):
    """The once-dividing forms equal (22) and the formulas of derivation.md §2 as written
    (with the directly evaluated 1 - h)."""
    A, B = 0.5 * 3.6**2, 0.5 * 5.0**2
    s = np.linspace(A + 0.01, B - 1e-3, 200)
    h, omh, h1, h2, h3 = bump.derivs(s, A, B)
    paper = (
        h / omh,
        h1 / omh**2,
        (h2 * omh + 2 * h1**2) / omh**3,
        h3 / omh**2 + 6 * h1 * h2 / omh**3 + 6 * h1**3 / omh**4,
    )
    for mine, ref in zip(beta_derivs(s, A, B, bump), paper, strict=True):
        np.testing.assert_allclose(mine, ref, rtol=1e-11, atol=1e-300)


@pytest.mark.parametrize("p", [2, 3, 4])
def test_property_6_needs_p_at_least_3(p):
    """6) beta three times differentiable: with p >= 3, beta''' -> 0 at b_ij (continuous with
    the zero outside); with p = 2 it jumps there, which is why (22) asks p >= 3."""
    A, B = 0.5 * 3.6**2, 0.5 * 5.0**2
    bump = PolynomialBump(p)
    near = [beta_derivs(B - d, A, B, bump)[3] for d in (1e-3, 1e-5)]
    if p >= 3:
        assert abs(near[1]) <= 0.011 * abs(near[0])  # -> 0 at least linearly in B - s
    else:
        assert abs(near[1]) > 1e-2 and abs(near[1] / near[0] - 1) < 1e-2
    for k in (0, 1, 2):
        assert abs(beta_derivs(B - 1e-6, A, B, bump)[k]) < 1e-4


def test_property_1_at_the_desired_distance():
    """1) beta = beta' = 0 and beta'' >= 0 at |q_ij| = |q_ijd| (>= b_ij by construction)."""
    a, b = PAPER["a"], PAPER["b"]
    for q_ijd in (b, 6.18, 20.0):  # 6.18 m ~ the Section V polygon's side
        beta, beta1, beta2, _ = beta_pair(np.array([q_ijd, 0.0]), a, b, PolynomialBump(4))
        assert beta == 0.0 and beta1 == 0.0 and beta2 >= 0.0


def test_beta_pair_shapes_and_values():
    bump = PolynomialBump(4)
    rng = np.random.default_rng(0)
    q = rng.uniform(-6, 6, size=(5, 4, 2))
    a = np.full((5, 4), 3.6)
    b = np.full((5, 4), 5.0)
    out = beta_pair(q, a, b, bump)
    s = 0.5 * np.sum(q**2, axis=-1)
    ref = beta_derivs(s, 0.5 * 3.6**2, 12.5, bump)
    for x, y in zip(out, ref, strict=True):
        assert x.shape == (5, 4)
        np.testing.assert_array_equal(x, y)
    # a zero vector (a robot paired with itself in padded layouts) gives the collided limits
    assert beta_pair(np.zeros(2), 3.6, 5.0, bump) == (np.inf, -np.inf, np.inf, -np.inf)
