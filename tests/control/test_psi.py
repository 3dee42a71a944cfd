"""The bounded function psi of eq. (25)-(26) of [Do2008] and condition (26)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import fd5
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.control.psi import Psi, k0_bound, make_psi
from formation_ctrl.errors import ConfigError

PSIS = [make_psi("arctan"), make_psi("tanh")]
IDS = [p.name for p in PSIS]
xs = st.floats(-300.0, 300.0)


@pytest.mark.parametrize("psi", PSIS, ids=IDS)
@settings(max_examples=200, deadline=None)
@given(x=xs, y=xs)
def test_properties_below_25(psi, x, y):
    """1) |psi| <= rho_1; 2) psi(0) = 0, x psi(x) > 0 for x != 0; 3) odd and monotone;
    4) |psi(x)/x| <= 1 = psi'(0), 0 < psi' <= 1."""
    v = psi.value(x)
    assert abs(v) <= psi.rho_1
    assert psi.value(-x) == -v
    assert (x - y) * (v - psi.value(y)) >= 0.0
    assert 0.0 < psi.d1(x) <= 1.0
    if x != 0.0:
        assert np.sign(v) == np.sign(x)  # x psi(x) > 0 (the product may underflow)
        assert abs(v / x) <= 1.0


@pytest.mark.parametrize("psi", PSIS, ids=IDS)
def test_values_at_zero_and_far(psi):
    assert psi.value(0.0) == 0.0 and psi.d1(0.0) == 1.0 and psi.d2(0.0) == 0.0
    np.testing.assert_allclose(psi.value(1e12), psi.rho_1, rtol=1e-11)
    np.testing.assert_allclose(psi.value(-1e12), -psi.rho_1, rtol=1e-11)


@pytest.mark.parametrize("psi", PSIS, ids=IDS)
@settings(max_examples=100, deadline=None)
@given(x=st.floats(-30.0, 30.0))
def test_derivatives_match_finite_differences(psi, x):
    e = 1e-3 * max(1.0, abs(x))

    checks = ((psi.d1(x), fd5(psi.value, x, e), 1.0), (psi.d2(x), fd5(psi.d1, x, e), psi.d1(x)))
    for an, num, scale in checks:
        assert abs(num - an) <= 1e-6 * abs(an) + 1e-10 * scale, (an, num)


def test_closed_forms():
    x = np.linspace(-5, 5, 41)
    arctan, tanh = make_psi("arctan"), make_psi("tanh")
    np.testing.assert_allclose(arctan.d2(x), -2 * x / (1 + x**2) ** 2, rtol=1e-15)
    np.testing.assert_allclose(tanh.d1(x), 1 / np.cosh(x) ** 2, rtol=1e-14)
    # 1 - tanh^2 by subtraction is the less accurate side: absolute agreement only
    np.testing.assert_allclose(tanh.d1(x), 1 - np.tanh(x) ** 2, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(
        tanh.d2(x), -2 * np.tanh(x) * (1 - np.tanh(x) ** 2), rtol=1e-13, atol=1e-15
    )
    # elementwise over any shape
    assert arctan.value(np.zeros((3, 2))).shape == (3, 2)
    assert tanh.d2(np.zeros((4, 1, 2))).shape == (4, 1, 2)
    assert arctan.rho_1 == np.pi / 2 and tanh.rho_1 == 1.0
    assert isinstance(arctan, Psi)


def test_k0_bound_condition_26():
    """Section V: psi = arctan, u_od_max = 2 sqrt(2) (the sinusoid), k0 = 0.1 satisfies (26)."""
    bound = k0_bound(make_psi("arctan"), 2.0 * np.sqrt(2.0))
    np.testing.assert_allclose(bound, 1.0 / (np.pi * 2.0 * np.sqrt(2.0)), rtol=1e-15)
    assert 0.1 < bound < 0.1126
    assert k0_bound(make_psi("tanh"), 4.0) == 0.125
    for bad in (0.0, -1.0, np.inf, np.nan):
        with pytest.raises(ValueError):
            k0_bound(make_psi("tanh"), bad)


def test_make_psi_errors():
    with pytest.raises(ConfigError, match="arctan, tanh"):
        make_psi("sigmoid")
